"""Tests of cooparm_mj.experiments.beam_theory: linear limits, small-sag scaling, antisymmetric modes,
independent static (solve_bvp shooting and finite differences) and modal (finite differences) checks."""

import math

import numpy as np
import pytest
from scipy import integrate, linalg, optimize

from cooparm_mj.experiments import beam_theory as br

PAPER = br.BEAMS["paper (0.5 m, 30x5 mm Al)"]
CARBON = br.BEAMS["carbon strip (0.8 m, 40x3 mm)"]
LONG = br.BEAMS["paper section at 3 m"]
R01 = br.beam_with_sag_ratio(0.1)


def test_series_and_closed_forms_agree_at_the_switch():
    for f in (br.J_of_kappa, br.S_of_kappa):
        a, b = f(1 - 1e-12), f(1 + 1e-12)
        assert abs(a / b - 1) < 2e-12  # the closed form loses ~3 digits at kappa = 1
    assert br.J_of_kappa(0.0) == pytest.approx(4 / 945, rel=1e-15)
    assert br.S_of_kappa(0.0) == pytest.approx(1 / 24, rel=1e-15)
    s = np.linspace(-1, 1, 11)
    assert np.allclose(br.P_of(s, 1 - 1e-9), br.P_of(s, 1 + 1e-9), rtol=1e-8, atol=1e-14)
    np.testing.assert_allclose(br.P_of(s, 1e-8), -s * (1 - s * s) / 6, atol=1e-15)


@pytest.mark.parametrize("kappa", [0.01, 0.3, 0.9, 1.5, 4.0, 20.0, 60.0])
def test_J_is_the_integral_of_P_squared(kappa):
    x, w = np.polynomial.legendre.leggauss(400)
    assert np.sum(w * br.P_of(x, kappa) ** 2) == pytest.approx(br.J_of_kappa(kappa), rel=1e-12)


@pytest.mark.parametrize("kappa", [0.0005, 0.5, 3.0, 40.0])
def test_deflection_closed_form_is_consistent(kappa):
    """w0(l/2) equals the sag formula and dw0/dx equals the slope formula."""
    l = 1.3
    st = br.StaticSolution(0.0, kappa, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0)
    assert br.static_deflection(st, l, np.array([l / 2]))[0] == pytest.approx(
        st.q * (l / 2) ** 4 / st.EI * br.S_of_kappa(kappa), rel=1e-9
    )
    x = np.linspace(0.05, l - 0.05, 9)
    dx = 1e-6
    num = (br.static_deflection(st, l, x + dx) - br.static_deflection(st, l, x - dx)) / (2 * dx)
    np.testing.assert_allclose(num, br.static_slope(st, l, x), rtol=1e-6, atol=1e-12)


def test_galerkin_reproduces_euler_bernoulli_without_load():
    m = br.natural_frequencies(*PAPER, g=0.0, nmodes=6, nbasis=24)
    np.testing.assert_allclose(m.f, br.linear_frequencies(*PAPER, nmodes=6), rtol=1e-12)
    assert m.symmetric == (True, False, True, False, True, False)


@pytest.mark.parametrize("scale", [1e-4, 1e-6])
def test_small_EA_or_small_load_tends_to_linear(scale):
    l, E, I, A, rho = CARBON
    flin = np.array(br.linear_frequencies(*CARBON))
    for kw in ({"EA": scale * E * A}, {"g": 9.81 * scale}):
        m = br.natural_frequencies(*CARBON, **kw)
        st = m.static
        # first-order: sag change and f change scale with EA (or with q^2)
        assert abs(st.sag_change) < 0.01 * scale ** (1 if "EA" in kw else 2) + 1e-13
        assert np.max(np.abs(np.array(m.f) / flin - 1)) < 0.02 * scale ** (1 if "EA" in kw else 2) + 1e-11
    st = br.static_sag(*CARBON, g=0.0)
    assert st.tension == 0.0 and st.sag == 0.0


def test_small_sag_scaling_coefficients():
    """sag change -> -(1728 * 4/945 / 10) r^2 = -0.7314 r^2; f1 change -> 1.0774 r^2, f2 change ->
    0.1771 r^2 (PHYSICS.md: -0.7 r^2 and +1.1 r^2)."""
    for r in (0.005, 0.01):
        b = br.beam_with_sag_ratio(r)
        m = br.natural_frequencies(*b, nbasis=32)
        assert m.static.sag_over_thickness == pytest.approx(r, rel=1e-12)
        assert m.static.sag_change / r**2 == pytest.approx(-1728 * (4 / 945) / 10, rel=2e-3)
        assert m.change[0] / r**2 == pytest.approx(1.0774, rel=2e-3)
        assert m.change[1] / r**2 == pytest.approx(0.1771, rel=2e-3)


def test_issue_figures():
    c = br.natural_frequencies(*CARBON)
    assert c.static.sag_change == pytest.approx(-0.0022, abs=1e-4)
    assert c.change[0] == pytest.approx(0.0033, abs=1e-4)
    r = br.natural_frequencies(*R01)
    assert r.static.sag_change == pytest.approx(-0.0072, abs=1e-4)
    assert r.change[0] == pytest.approx(0.0106, abs=1e-4)


@pytest.mark.parametrize("beam", [CARBON, R01, LONG])
def test_antisymmetric_modes_feel_only_the_tension(beam):
    m = br.natural_frequencies(*beam, nmodes=5, nbasis=48)
    anti = [f for f, s in zip(m.f, m.symmetric, strict=True) if not s]
    # with the tension N0 alone (no dN coupling) the antisymmetric frequencies are the same
    t_only = br.natural_frequencies(*beam, nmodes=8, nbasis=48)
    # exact antisymmetric frequencies of a beam under tension N0 (transcendental equation)
    l, E, I, A, rho = beam
    EI, rhoA, N, L = E * I, rho * A, m.static.tension, l / 2

    def char(omega):
        disc = math.sqrt(N * N + 4 * EI * rhoA * omega**2)
        al, be = math.sqrt((N + disc) / (2 * EI)), math.sqrt((disc - N) / (2 * EI))
        # odd: phi = C1 sinh(al xi) + C2 sin(be xi); phi(L) = phi'(L) = 0
        return (be * math.cos(be * L) * math.tanh(al * L) - al * math.sin(be * L)) / (al + be)

    exact = []
    grid = np.linspace(1.0, 2 * math.pi * 1.2 * max(m.f), 20000)
    vals = [char(w) for w in grid]
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if fa * fb < 0:
            exact.append(optimize.brentq(char, a, b, xtol=1e-14) / (2 * math.pi))
    assert len(anti) >= 2
    np.testing.assert_allclose(anti, exact[: len(anti)], rtol=1e-9)
    # the coupling dN changes only symmetric modes: every antisymmetric frequency also appears
    # among the tension-only frequencies
    for f in anti:
        assert min(abs(f / ft - 1) for ft in t_only.f_tension_only) < 1e-12


def _static_bvp(beam, g=9.81):
    """Independent static solution: solve_bvp with the tension as an unknown parameter."""
    l, E, I, A, rho = beam
    EI, EA, q = E * I, E * A, rho * A * g
    lin = br.static_sag(*beam, g=g)
    x = np.linspace(0, l, 401)

    def f(x, y, p):
        N = p[0]
        return np.vstack([y[1], y[2], y[3], (q + N * y[2]) / EI, y[1] ** 2])

    def bc(ya, yb, p):
        return np.array([ya[0], ya[1], yb[0], yb[1], ya[4], yb[4] - 2 * l * p[0] / EA])

    # initial guess: linear Euler-Bernoulli shape
    w = q * x**2 * (l - x) ** 2 / (24 * EI)
    y0 = np.vstack([w, np.gradient(w, x), np.gradient(np.gradient(w, x), x), np.zeros_like(x), np.zeros_like(x)])
    sol = integrate.solve_bvp(f, bc, x, y0, p=[lin.tension * 0.5 + 1e-3], tol=1e-10, max_nodes=200000)
    assert sol.success, sol.message
    return sol.p[0], float(sol.sol(l / 2)[0])


@pytest.mark.parametrize("beam", [CARBON, R01, LONG])
def test_static_against_shooting_bvp(beam):
    N, sag = _static_bvp(beam)
    st = br.static_sag(*beam)
    assert st.tension == pytest.approx(N, rel=1e-6)
    assert st.sag == pytest.approx(sag, rel=1e-6)


def _fd_operators(l, n):
    """Second-order FD on n intervals, interior unknowns 1..n-1, clamped ends (ghost w_-1 = w_1)."""
    h = l / n
    m = n - 1
    D4 = (
        np.diag(6 * np.ones(m))
        + np.diag(-4 * np.ones(m - 1), 1)
        + np.diag(-4 * np.ones(m - 1), -1)
        + np.diag(np.ones(m - 2), 2)
        + np.diag(np.ones(m - 2), -2)
    )
    D4[0, 0] = D4[-1, -1] = 7.0
    D2 = np.diag(-2 * np.ones(m)) + np.diag(np.ones(m - 1), 1) + np.diag(np.ones(m - 1), -1)
    return D4 / h**4, D2 / h**2, h


def _fd_solution(beam, n, g=9.81):
    l, E, I, A, rho = beam
    EI, EA, q, rhoA = E * I, E * A, rho * A * g, rho * A
    D4, D2, h = _fd_operators(l, n)

    def shape(N):
        return linalg.solve(EI * D4 - N * D2, q * np.ones(n - 1))

    def resid(N):
        w = np.concatenate([[0.0], shape(N), [0.0]])
        return N - EA / (2 * l) * np.sum(np.diff(w) ** 2) / h

    N = optimize.brentq(resid, 0.0, EA * 1e-2, xtol=1e-14, rtol=1e-14)
    w = shape(N)
    w0pp = D2 @ w  # w0'' at interior nodes (w = 0 at ends)
    K = EI * D4 - N * D2 + (EA / l) * h * np.outer(w0pp, w0pp)
    lam = linalg.eigh(K, eigvals_only=True, subset_by_index=[0, 2]) / rhoA
    return N, w[(n - 1) // 2], np.sqrt(lam) / (2 * math.pi)


@pytest.mark.parametrize("beam", [CARBON, R01])
def test_static_and_modes_against_finite_differences(beam):
    """Second-order FD at n and 2n intervals, Richardson-extrapolated."""
    N1, s1, f1 = _fd_solution(beam, 400)
    N2, s2, f2 = _fd_solution(beam, 800)
    N, sag, f = ((4 * a - b) / 3 for a, b in ((N2, N1), (s2, s1), (f2, f1)))
    m = br.natural_frequencies(*beam, nmodes=3, nbasis=48)
    assert m.static.tension == pytest.approx(N, rel=1e-6)
    assert m.static.sag == pytest.approx(sag, rel=1e-6)
    np.testing.assert_allclose(m.f, f, rtol=1e-6)


@pytest.mark.parametrize("beam", [R01, LONG])
def test_galerkin_converged(beam):
    a = np.array(br.natural_frequencies(*beam, nbasis=16).f)
    b = np.array(br.natural_frequencies(*beam, nbasis=32).f)
    assert np.max(np.abs(a / b - 1)) < 1e-10
