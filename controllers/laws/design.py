"""Switching-gain design for the sliding-mode law by sampling the uncertain model family
(Al-Yahmadi & Hsia 2007, section II: ``|Gamma| > E+ / C-``).

Error dynamics. With ``phidd = A + B tau`` (true plant, paper eq. 9), the law
``tau = B_hat^-1 (tau_eq + Gamma s)``, ``tau_eq = phidd_d + Lambda ed - A_hat`` and
``r = Lambda e + ed``::

    rd = Lambda ed + phidd_d - phidd
       = (tau_eq + A_hat) - A - B B_hat^-1 (tau_eq + Gamma s)
       = (I - C) tau_eq - (A - A_hat) - C Gamma s  =  d - C Gamma s,     C = B B_hat^-1   (6, 6)

with ``d = (I - C) tau_eq - (A - A_hat)`` (rad/s^2) and ``s = sign(r)`` (or ``sat(r / Phi)``).

Sufficient conditions.

* Vector (the paper's ``E+``, ``C-``): ``r^T rd <= |r| E+ - r^T C Gamma s``. For the unit-vector law
  ``s = r / |r|`` with scalar ``Gamma = gamma I`` one has ``r^T C r >= lambda_min(sym C) |r|^2``, so
  ``gamma > E+ / C-`` with ``C- = min lambda_min((C + C^T) / 2)`` gives ``r^T rd < 0``. The smallest
  singular value is *not* enough: ``sigma_min(C) >= lambda_min(sym C)`` (take ``x`` minimising
  ``|C x|``: ``x^T C x <= |C x|``) and ``x^T C x`` can be negative while ``sigma_min > 0``; so
  :func:`design_gamma` reports ``C-`` as the least eigenvalue of the symmetric part.
* Per component (what the elementwise ``sign`` / ``sat`` laws of :mod:`controllers.laws.smc` need, Slotine
  & Li, *Applied Nonlinear Control*, section 7.4): with ``|s_j| <= 1`` for ``j != i`` and
  ``s_i = sign(r_i)`` outside joint i's layer,
  ``r_i rd_i <= |r_i| (|d_i| + sum_{j != i} |C_ij| Gamma_j - C_ii Gamma_i)``. Hence
  ``r_i rd_i < 0`` for every joint outside its layer (and so ``r^T rd < 0`` when all are outside)
  if ``C~ Gamma > d+`` elementwise, with ``C~_ii = min C_ii``, ``C~_ij = -max |C_ij|`` and
  ``d+_i = max |d_i|`` over the samples. ``C~`` must be an M-matrix (positive diagonal, spectral
  radius of ``diag(C~)^-1 |offdiag C~|`` below 1) for a positive solution to exist; the design returns
  ``Gamma = margin * C~^-1 d+`` and raises ``ValueError`` when it is not.

Sampling. True model = the nominal with a sampled :class:`ModelScaling` (uniform in the box, plus all
its corners), estimate = the nominal. States lie on the desired trajectory (``phi = phi_d``,
``ed = 0``); ``q_f = q_f,static(theta) (1 + a u)``, ``qd_f = omega_1 |q_f,static| a u`` with
``u ~ U(-1, 1)^n`` (``a = flex_variation``); ``f_2`` is the true model's least-norm wrench for
``phidd_d`` (:func:`controllers.laws.smc.min_norm_wrench`), used in both ``A`` and ``A_hat`` as the paper
does with the measured wrench. Caveat: the closed chain leaves the internal wrench free, so ``f_2``
reacts to ``tau``; this analysis, like the paper's, treats the sensed ``f_2`` as exogenous.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from controllers.model.closed_chain import ClosedChainModel, ModelScaling, min_norm_wrench
from controllers.params import ConfigError
from controllers.trajectory import Sample, beam_to_joint

__all__ = ["GainDesign", "ScalingBox", "design_gamma", "sample_scalings", "sliding_terms"]

_FACTORS = ("link_mass", "link_inertia", "beam_EI", "beam_rhoA", "gravity")


@dataclass(frozen=True)
class ScalingBox:
    """Uncertainty box: ``(low, high)`` per :class:`ModelScaling` factor and a payload range (kg).

    Default: +-30 % on link masses and inertias, on EI and rho A, and a payload of 0 to 0.5 kg.
    """

    link_mass: tuple[float, float] = (0.7, 1.3)
    link_inertia: tuple[float, float] = (0.7, 1.3)
    beam_EI: tuple[float, float] = (0.7, 1.3)  # noqa: N815
    beam_rhoA: tuple[float, float] = (0.7, 1.3)  # noqa: N815
    gravity: tuple[float, float] = (1.0, 1.0)
    payload_mass: tuple[float, float] = (0.0, 0.5)

    def __post_init__(self) -> None:
        for f in (*_FACTORS, "payload_mass"):
            lo, hi = (float(x) for x in getattr(self, f))
            floor = 0.0 if f == "payload_mass" else 1e-12
            if not (math.isfinite(lo) and math.isfinite(hi) and floor <= lo <= hi):
                raise ConfigError(
                    f"ScalingBox.{f} = {getattr(self, f)!r}: expected (low, high) with {floor} <= low <= high"
                )
            object.__setattr__(self, f, (lo, hi))

    def ranges(self) -> dict[str, tuple[float, float]]:
        return {f: getattr(self, f) for f in (*_FACTORS, "payload_mass")}


def sample_scalings(box: ScalingBox, base: ModelScaling, n_random: int, rng: np.random.Generator) -> list[ModelScaling]:
    """All corners of ``box`` (over its non-degenerate ranges) then ``n_random`` uniform samples;
    the basis settings of ``base`` are kept."""
    ranges = {k: v for k, v in box.ranges().items() if v[1] > v[0]}
    out = [dataclasses.replace(base, **dict(zip(ranges, c, strict=True))) for c in itertools.product(*ranges.values())]
    for _ in range(n_random):
        out.append(dataclasses.replace(base, **{k: float(rng.uniform(*v)) for k, v in box.ranges().items()}))
    return out


class SlidingTerms(NamedTuple):
    """``C = B B_hat^-1`` (6, 6) and ``d = (I - C) tau_eq - (A - A_hat)`` (6,) at one state."""

    C: np.ndarray
    d: np.ndarray


def sliding_terms(
    truth: ClosedChainModel,
    nominal: ClosedChainModel,
    phi: np.ndarray,
    dphi: np.ndarray,
    q_f: np.ndarray,
    dq_f: np.ndarray,
    f2: np.ndarray,
    tau_eq_plus_ahat: np.ndarray,
) -> SlidingTerms:
    """``C`` and ``d`` of the module docstring; ``tau_eq_plus_ahat = phidd_d + Lambda ed`` (6,)."""
    A, B = truth.estimate(phi, dphi, q_f, dq_f, f2)
    A_hat, B_hat = nominal.estimate(phi, dphi, q_f, dq_f, f2)
    C = B @ np.linalg.inv(B_hat)
    tau_eq = tau_eq_plus_ahat - A_hat
    return SlidingTerms(C, (np.eye(6) - C) @ tau_eq - (A - A_hat))


class GainDesign(NamedTuple):
    """Result of :func:`design_gamma`.

    ``gamma`` (6,) per-joint switching gain (rad/s^2) satisfying the per-component condition with
    ``margin``; ``E_plus`` = max |d| (rad/s^2) and ``C_minus`` = min lambda_min(sym C) over the
    samples (the paper's numbers); ``margin``; ``n_samples`` (states x models); ``gamma_vector``
    = margin E+/C- (sufficient for the unit-vector law); ``d_plus`` (6,) = max |d_i|;
    ``C_tilde`` (6, 6) the comparison matrix of the per-component condition."""

    gamma: np.ndarray
    E_plus: float
    C_minus: float
    margin: float
    n_samples: int
    gamma_vector: float
    d_plus: np.ndarray
    C_tilde: np.ndarray


def design_gamma(
    nominal: ClosedChainModel,
    traj: Callable[[float], Sample],
    t_grid: Sequence[float],
    *,
    box: ScalingBox | None = None,
    lam: float | Sequence[float] = 20.0,
    margin: float = 1.5,
    n_models: int = 16,
    flex_variation: float = 0.5,
    seed: int = 0,
) -> GainDesign:
    """Bound ``E+``, ``C-`` over ``traj`` sampled at ``t_grid`` and the model family in ``box``
    (module docstring) and return per-joint ``Gamma = margin C~^-1 d+``. ``lam`` is only used to
    size ``tau_eq`` (``ed = 0`` on the trajectory, so it does not enter). Same ``seed``, same result."""
    if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 1.0):
        raise ConfigError(f"margin = {margin!r}: expected a finite factor >= 1")
    box = ScalingBox() if box is None else box
    rng = np.random.default_rng(seed)
    params = nominal.params
    lam_v = np.broadcast_to(np.asarray(lam, dtype=float), (6,))
    scalings = sample_scalings(box, nominal.scaling, n_models, rng)
    C_diag_min = np.full(6, np.inf)
    C_off_max = np.zeros((6, 6))
    d_plus = np.zeros(6)
    E_plus, C_minus, count = 0.0, np.inf, 0
    refs = [(float(t), traj(float(t))) for t in t_grid]
    joint_refs = [beam_to_joint(s, params, t=t) for t, s in refs]
    for sc in scalings:
        truth = ClosedChainModel(params, sc)
        w1 = 2.0 * math.pi * float(truth.beam.natural_frequencies(1)[0])
        for (_, s), js in zip(refs, joint_refs, strict=True):
            sag = truth.beam.static_deflection(float(s.q[2]))
            u = rng.uniform(-1.0, 1.0, truth.n_flex)
            q_f = sag * (1.0 + flex_variation * u)
            dq_f = w1 * np.max(np.abs(sag)) * flex_variation * rng.uniform(-1.0, 1.0, truth.n_flex)
            f2 = min_norm_wrench(truth, js.phi, js.dphi, q_f, dq_f, js.ddphi)
            C, d = sliding_terms(truth, nominal, js.phi, js.dphi, q_f, dq_f, f2, js.ddphi + lam_v * 0.0)
            E_plus = max(E_plus, float(np.linalg.norm(d)))
            C_minus = min(C_minus, float(np.linalg.eigvalsh(0.5 * (C + C.T))[0]))
            C_diag_min = np.minimum(C_diag_min, np.diag(C))
            C_off_max = np.maximum(C_off_max, np.abs(C - np.diag(np.diag(C))))
            d_plus = np.maximum(d_plus, np.abs(d))
            count += 1
    C_tilde = np.diag(C_diag_min) - C_off_max
    rho = (
        float(np.max(np.abs(np.linalg.eigvals(C_off_max / C_diag_min[:, None])))) if np.all(C_diag_min > 0) else np.inf
    )
    if rho >= 1.0:
        raise ValueError(
            f"uncertainty box too wide for elementwise switching: spectral radius {rho:.3g} of the "
            "normalised off-diagonal coupling of C = B B_hat^-1, expected < 1"
        )
    gamma = margin * np.linalg.solve(C_tilde, d_plus)
    gamma_vector = margin * E_plus / C_minus if C_minus > 0 else math.inf
    return GainDesign(gamma, E_plus, float(C_minus), float(margin), count, gamma_vector, d_plus, C_tilde)
