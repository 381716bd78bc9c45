"""Beam theory beyond small sag: a clamped-clamped beam with IMMOVABLE ends under its own weight,
with finite axial stiffness E*A (moderate rotations, von Karman / Woinowsky-Krieger beam), and the
modes linearised about that sagged equilibrium. The linear Euler-Bernoulli values are its limit of
small sag over thickness (docs/physics.md, "Beyond small sag").

Pure numpy/scipy (no MuJoCo). SI units throughout; all functions take plain floats. The Taylor
coefficients below were derived once with sympy (exact rationals) for small kappa.

Static problem (w downward, q = rho*A*g downward, x in [0, l], xi = x - l/2, L = l/2):

    EI w'''' - N w'' = q,   w = w' = 0 at both ends,   N = (E A / (2 l)) * int_0^l w'^2 dx.

With k = sqrt(N / EI) and kappa = k L the closed form is

    w'(xi)  = (q L^3 / EI) P(xi/L, kappa),   P(s, kappa) = [sinh(kappa s)/sinh(kappa) - s] / kappa^2
    w(0)    = (q L^4 / EI) S(kappa),         S(kappa)    = [1/2 - tanh(kappa/2)/kappa] / kappa^2
    int w'^2 dx = (q L^3 / EI)^2 L J(kappa), J(kappa)    = G(kappa) / kappa^4,
    G(kappa) = -3 coth(kappa)/kappa - 1/sinh(kappa)^2 + 4/kappa^2 + 2/3,

and the tension equation becomes the scalar equation kappa^2 = (A L^2 / (4 I)) (q L^3/EI)^2 J(kappa),
solved by bracketing (J decreases with kappa, so the root is unique). S and J lose digits to
cancellation for small kappa; below kappa = 1 their Taylor series (exact rational coefficients
derived with sympy) are used instead. S(0) = 1/24 gives q l^4 / (384 EI).

Vibration (small oscillations about the sagged equilibrium w0, tension N0):

    EI phi'''' - N0 phi'' - dN(phi) w0'' = rho A omega^2 phi,   dN(phi) = (E A / l) int w0' phi' dx,

solved by Galerkin on Shen's Legendre basis for clamped ends (phi_k = P_k - 2(2k+5)/(2k+7) P_{k+2}
+ (2k+3)/(2k+7) P_{k+4}, each satisfying phi = phi' = 0 at both ends, parity of k). The dN term is
the symmetric rank-one stiffness (E A / l) g g^T with g_i = int w0' phi_i' dx; it vanishes
identically on antisymmetric (odd) functions, so antisymmetric modes feel only N0.
Matrices are integrated by Gauss-Legendre quadrature (exact for the polynomial terms).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import NamedTuple

import numpy as np
from numpy.polynomial import legendre as npleg
from scipy import linalg, optimize

# Clamped-clamped Euler-Bernoulli eigenvalues beta_n l (first six)
BETA_L_CC = (
    4.730040744862704,
    7.853204624095838,
    10.995607838001671,
    14.137165491257464,
    17.278759657399480,
    20.420352245626059,
)

# Taylor coefficients of J(kappa) and S(kappa) in kappa^2 (exact rationals, derived with sympy)
_J_COEFFS = tuple(
    float(Fraction(c))
    for c in (
        "4/945",
        "-4/4725",
        "4/31185",
        "-11056/638512875",
        "8/3648645",
        "-14468/54273594375",
        "175468/5568470782875",
        "-5587552/1531329465290625",
        "621464/1494206326738125",
        "-1890912728/40383914392751304375",
        "5263448/1008589270548234375",
        "-108568964704/188217886723358757890625",
        "27570692083216/435452215743775590313078125",
        "-30837284164868/4463587183644452943376171875",
        "606514790204/808696972095583239152859375",
        "-1684177379395422551872/20777977561866588586487628662044921875",
        "1233681647933288/141380448146610339784898640234375",
    )
)
_S_COEFFS = tuple(
    float(Fraction(c))
    for c in (
        "1/24",
        "-1/240",
        "17/40320",
        "-31/725760",
        "691/159667200",
        "-5461/12454041600",
        "929569/20922789888000",
        "-3202291/711374856192000",
        "221930581/486580401635328000",
        "-4722116521/102181884343418880000",
        "56963745931/12165654935945871360000",
        "-14717667114151/31022420086661971968000000",
        "2093660879252671/43555477801673408643072000000",
        "-86125672563201181/17683523987479403909087232000000",
        "129848163681107301953/263130836933693530167218012160000000",
        "-868320396104950823611/17366635237623772991036388802560000000",
        "209390615747646519456961/41332591865544579718666605350092800000000",
    )
)
_SERIES_BELOW = 1.0


def _series(coeffs, kappa: float) -> float:
    x = kappa * kappa
    out = 0.0
    for c in reversed(coeffs):
        out = out * x + c
    return out


def J_of_kappa(kappa: float) -> float:
    """J(kappa) = int_{-1}^{1} P(s, kappa)^2 ds (dimensionless); J(0) = 4/945."""
    kappa = abs(float(kappa))
    if kappa < _SERIES_BELOW:
        return _series(_J_COEFFS, kappa)
    if kappa > 30.0:
        coth, csch2 = 1.0, 4.0 * math.exp(-2.0 * kappa)
    else:
        coth, csch2 = 1.0 / math.tanh(kappa), 1.0 / math.sinh(kappa) ** 2
    g = -3.0 * coth / kappa - csch2 + 4.0 / kappa**2 + 2.0 / 3.0
    return g / kappa**4


def S_of_kappa(kappa: float) -> float:
    """S(kappa) = midspan sag / (q L^4 / EI), L = l/2; S(0) = 1/24."""
    kappa = abs(float(kappa))
    if kappa < _SERIES_BELOW:
        return _series(_S_COEFFS, kappa)
    return (0.5 - math.tanh(0.5 * kappa) / kappa) / kappa**2


def P_of(s: np.ndarray, kappa: float) -> np.ndarray:
    """P(s, kappa) = [sinh(kappa s)/sinh(kappa) - s]/kappa^2, stable for all kappa >= 0."""
    s = np.asarray(s, dtype=float)
    kappa = abs(float(kappa))
    if kappa < _SERIES_BELOW:
        # sinh(k s) - s sinh(k) = sum_{m>=1} k^(2m+1) (s^(2m+1) - s)/(2m+1)!  (m = 0 cancels exactly)
        num = np.zeros_like(s)
        for m in range(1, 14):
            num += kappa ** (2 * m - 2) * (s ** (2 * m + 1) - s) / math.factorial(2 * m + 1)
        sinhc = math.sinh(kappa) / kappa if kappa > 0 else 1.0
        return num / sinhc  # = (sinh(ks) - s sinh k) / (k^3 sinhc), sinhc = sinh(k)/k
    a = np.abs(s)
    # sinh(k s)/sinh(k) without overflow
    ratio = np.sign(s) * np.exp(kappa * (a - 1.0)) * (-np.expm1(-2.0 * kappa * a)) / (-math.expm1(-2.0 * kappa))
    return (ratio - s) / kappa**2


class StaticSolution(NamedTuple):
    """Static sag of the clamped-clamped beam with immovable ends (downward positive)."""

    tension: float  # N, uniform membrane tension N0
    kappa: float  # k L = sqrt(N0/EI) l/2, dimensionless
    sag: float  # m, midspan deflection with finite E*A
    sag_linear: float  # m, q l^4 / (384 EI) (Euler-Bernoulli, no membrane)
    sag_change: float  # sag / sag_linear - 1
    sag_over_thickness: float  # sag_linear / t, t = sqrt(12 I / A) (the thickness of a rectangle)
    axial_strain: float  # N0 / (E A)
    EA: float  # N, axial stiffness used
    EI: float  # N m^2
    q: float  # N/m, rho A g


def _params(length, E, I, A, rho, g, EA):
    EI = E * I
    EA = E * A if EA is None else float(EA)
    q = rho * A * g
    return float(length), EI, EA, q, rho * A


def static_sag(
    length: float, E: float, I: float, A: float, rho: float, g: float = 9.81, *, EA: float | None = None
) -> StaticSolution:
    """Static self-weight sag with immovable clamped ends. ``EA`` overrides E*A (the axial
    stiffness only; mass and bending keep rho*A and E*I)."""
    l, EI, EA_, q, _ = _params(length, E, I, A, rho, g, EA)
    L = 0.5 * l
    lam = q * L**3 / EI  # dimensionless load
    c = (EA_ / EI) * L**2 / 4.0 * lam**2  # kappa^2 = c J(kappa)
    sag_lin = q * l**4 / (384.0 * EI)
    t = math.sqrt(12.0 * I / A)
    if c <= 0.0:
        kappa = 0.0
    else:
        upper = math.sqrt(c * _J_COEFFS[0]) * (1 + 1e-12) + 1e-300
        kappa = optimize.brentq(lambda x: x * x - c * J_of_kappa(x), 0.0, upper, xtol=1e-300, rtol=1e-15, maxiter=500)
    N0 = EI * kappa**2 / L**2
    sag = q * L**4 / EI * S_of_kappa(kappa)
    return StaticSolution(
        N0,
        kappa,
        sag,
        sag_lin,
        sag / sag_lin - 1.0 if sag_lin else 0.0,
        sag_lin / t,
        N0 / EA_ if EA_ > 0 else 0.0,
        EA_,
        EI,
        q,
    )


def static_slope(sol: StaticSolution, length: float, x: np.ndarray) -> np.ndarray:
    """w0'(x) of ``sol`` at x in [0, l] (dimensionless; positive where the sag grows with x)."""
    L = 0.5 * length
    s = np.asarray(x, dtype=float) / L - 1.0
    return sol.q * L**3 / sol.EI * P_of(s, sol.kappa)


def static_deflection(sol: StaticSolution, length: float, x: np.ndarray) -> np.ndarray:
    """w0(x), m, downward, x in [0, l] (closed form; w0 = (q/N)[(L/k)(cosh k xi - cosh kL)/sinh kL
    - (xi^2 - L^2)/2] written in terms of kappa, with the linear limit for tiny kappa)."""
    L = 0.5 * length
    s = np.asarray(x, dtype=float) / L - 1.0
    scale = sol.q * L**4 / sol.EI
    k = sol.kappa
    if k < 0.1:  # Taylor series in kappa^2 (sympy), error ~ kappa^10 * 1e-8
        u = (1.0 - s * s) ** 2
        s2 = s * s
        x = k * k
        ser = (
            1 / 24
            + x * (s2 - 3) / 720
            + x**2 * (3 * s2**2 - 22 * s2 + 51) / 120960
            + x**3 * (s2 - 5) * (s2**2 - 8 * s2 + 31) / 3628800
            + x**4 * (s2**4 - 20 * s2**3 + 190 * s2**2 - 964 * s2 + 2073) / 479001600
        )
        return scale * u * ser
    # (cosh(k s) - cosh k)/(k sinh k) = -(2/k) sinh(k(1+s)/2) sinh(k(1-s)/2)/sinh k
    a, b = 0.5 * k * (1 + s), 0.5 * k * (1 - s)
    # sinh(a) sinh(b)/sinh(k) with a + b = k, without overflow
    frac = -(1.0 / k) * (-np.expm1(-2 * a)) * (-np.expm1(-2 * b)) / (-math.expm1(-2 * k))
    return scale * (frac + 0.5 * (1.0 - s * s)) / k**2


# --------------------------------------------------------------------------------------------
# Galerkin modal analysis


def _shen_basis(n: int, s: np.ndarray):
    """phi_k, phi_k', phi_k'' (k = 0..n-1) at points s in [-1, 1]; shape (n, len(s))."""
    out = np.empty((3, n, len(s)))
    for k in range(n):
        c = np.zeros(k + 5)
        c[k] = 1.0
        c[k + 2] = -2.0 * (2 * k + 5) / (2 * k + 7)
        c[k + 4] = (2 * k + 3) / (2 * k + 7)
        out[0, k] = npleg.legval(s, c)
        out[1, k] = npleg.legval(s, npleg.legder(c, 1))
        out[2, k] = npleg.legval(s, npleg.legder(c, 2))
    # normalise by the bending norm (improves conditioning)
    nrm = np.sqrt(np.sum(out[2] ** 2, axis=1))
    return out / nrm[None, :, None]


class Modes(NamedTuple):
    """Natural frequencies of small vibrations about the sagged equilibrium."""

    f: tuple  # Hz, first nmodes, ascending
    symmetric: tuple  # bool per mode (symmetric about midspan)
    f_linear: tuple  # Hz, Euler-Bernoulli clamped-clamped (no tension, no sag)
    f_tension_only: tuple  # Hz, with N0 but without the dN coupling (what a prestressed beam gives)
    change: tuple  # f / f_linear - 1
    static: StaticSolution
    nbasis: int


def linear_frequencies(length: float, E: float, I: float, A: float, rho: float, nmodes: int = 3) -> tuple:
    """Euler-Bernoulli clamped-clamped f_n = (beta_n l)^2/(2 pi l^2) sqrt(EI/(rho A)), Hz."""
    return tuple((b**2) / (2 * math.pi * length**2) * math.sqrt(E * I / (rho * A)) for b in BETA_L_CC[:nmodes])


def natural_frequencies(
    length: float,
    E: float,
    I: float,
    A: float,
    rho: float,
    g: float = 9.81,
    *,
    nmodes: int = 3,
    nbasis: int = 24,
    EA: float | None = None,
    nquad: int | None = None,
) -> Modes:
    """First ``nmodes`` natural frequencies (Hz) of the clamped-clamped beam with immovable ends,
    linearised about its static sag (finite ``EA``, default E*A), by Galerkin with ``nbasis``
    Shen-Legendre functions (half symmetric, half antisymmetric)."""
    l, EI, EA_, q, rhoA = _params(length, E, I, A, rho, g, EA)
    L = 0.5 * l
    st = static_sag(length, E, I, A, rho, g, EA=EA)
    nq = nquad or max(4 * nbasis, 200) + int(4 * st.kappa)
    s, wq = npleg.leggauss(nq)
    phi, dphi, ddphi = _shen_basis(nbasis, s)
    Kb = (EI / L**3) * (ddphi * wq) @ ddphi.T
    Kg = (st.tension / L) * (dphi * wq) @ dphi.T
    Mm = rhoA * L * (phi * wq) @ phi.T
    w0p = st.q * L**3 / EI * P_of(s, st.kappa)  # w0'(x) (dimensionless slope)
    gvec = (dphi * wq) @ w0p  # int w0'(x) phi_i'(x) dx = int w0'(s) phi_i'(s) ds
    Km = (EA_ / l) * np.outer(gvec, gvec)
    sym = np.arange(nbasis) % 2 == 0

    def solve(K):
        out = []
        for mask, flag in ((sym, True), (~sym, False)):
            lam = linalg.eigh(K[np.ix_(mask, mask)], Mm[np.ix_(mask, mask)], eigvals_only=True)
            out += [(math.sqrt(x) / (2 * math.pi), flag) for x in lam]
        out.sort()
        return out[:nmodes]

    full = solve(Kb + Kg + Km)
    tens = solve(Kb + Kg)
    flin = linear_frequencies(length, E, I, A, rho, nmodes)
    f = tuple(x for x, _ in full)
    return Modes(
        f,
        tuple(b for _, b in full),
        flin,
        tuple(x for x, _ in tens),
        tuple(a / b - 1.0 for a, b in zip(f, flin, strict=False)),  # the first six have a linear value
        st,
        nbasis,
    )


def convergence(length, E, I, A, rho, g=9.81, *, bases=(6, 8, 10, 12, 16, 24, 32, 48), nmodes=3, EA=None):
    """[(nbasis, f1..f_nmodes)] for a convergence table."""
    return [(n, natural_frequencies(length, E, I, A, rho, g, nmodes=nmodes, nbasis=n, EA=EA).f) for n in bases]


# --------------------------------------------------------------------------------------------
# Named beams of the issue


def rect(length, width, thickness, E, rho):
    """(length, E, I, A, rho) of a rectangular strip bending about its weak axis (in-plane size
    ``thickness``)."""
    return (length, E, width * thickness**3 / 12.0, width * thickness, rho)


BEAMS = {
    "paper (0.5 m, 30x5 mm Al)": (0.5, 7.1e10, 3.125e-10, 1.5e-4, 2712.0),
    "carbon strip (0.8 m, 40x3 mm)": rect(0.8, 0.040, 0.003, 135e9, 1600.0),
    "paper section at 3 m": (3.0, 7.1e10, 3.125e-10, 1.5e-4, 2712.0),
}


def beam_with_sag_ratio(r: float, base=BEAMS["paper (0.5 m, 30x5 mm Al)"], g: float = 9.81):
    """The ``base`` section and material with the length that makes sag_linear / t = r."""
    _, E, I, A, rho = base
    t = math.sqrt(12 * I / A)
    # r t = rho A g l^4 / (384 E I)
    length = (r * t * 384 * E * I / (rho * A * g)) ** 0.25
    return (length, E, I, A, rho)


def report(g: float = 9.81) -> str:
    rows = dict(BEAMS)
    rows["paper section, sag/t = 0.1"] = beam_with_sag_ratio(0.1, g=g)
    rows["paper section, sag/t = 0.05"] = beam_with_sag_ratio(0.05, g=g)
    lines = [
        "| beam | l [m] | sag/t | N0 [N] | sag lin | sag | sag change | f1 lin | f1 | f1 change | "
        "f2 change | f3 change |",
        "|---" * 12 + "|",
    ]
    for name, b in rows.items():
        m = natural_frequencies(*b, g, nmodes=3, nbasis=24)
        st = m.static
        lines.append(
            f"| {name} | {b[0]:.4g} | {st.sag_over_thickness:.4g} | {st.tension:.4g} | {st.sag_linear * 1e6:.5g} um | "
            f"{st.sag * 1e6:.5g} um | {100 * st.sag_change:+.4f} % | {m.f_linear[0]:.5g} Hz | {m.f[0]:.5g} Hz | "
            f"{100 * m.change[0]:+.4f} % | {100 * m.change[1]:+.2e} % | {100 * m.change[2]:+.4f} % |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    print(report())
