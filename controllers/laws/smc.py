"""Sliding-mode control of the closed chain and its baselines (Al-Yahmadi & Hsia 2007, section II).

Plant in joint space (paper eq. 9): ``phidd = A + B tau`` with ``(A, B)`` of
:meth:`controllers.model.closed_chain.ClosedChainModel.estimate`; the controller only knows the estimates
``(A_hat, B_hat)`` of its own (nominal) model. All vectors are the six joints ``(phi_1, phi_2)``:
angles in rad, rates rad/s, accelerations rad/s^2, torques N m.

Shared by every law (the base class :class:`Controller`)::

    e = phi_d - phi,   r = Lambda e + ed          (paper eq. 10), shape (6,)

Laws (``make_controller(name, model, gains=...)``):

* ``smc``     ``tau = B_hat^-1 (tau_eq + Gamma sign(r))``, ``tau_eq = phidd_d + Lambda ed - A_hat``
  (paper section II).
* ``smc-sat`` the same with the boundary layer ``sat(r_i / Phi_i)`` in place of ``sign(r_i)``
  (elementwise): inside the layer the switching term is the linear feedback ``Gamma_i r_i / Phi_i``.
* ``ct``      computed torque on the same model, no switching:
  ``tau = B_hat^-1 (phidd_d + K_d ed + K_p e - A_hat)``.
* ``pd``      ``tau = K_p e + K_d ed + G_arm(phi) + J^T f_share``: PD plus the gravity torque of the
  arms' own links (no beam model) and, with ``beam_share=True`` (default), a static share of the beam
  weight: each grasp carries the vertical force ``m_beam g / 2`` and no moment,
  ``f_share = (0, m_beam g / 2, 0)``. That is the symmetric solution of the beam's static balance at
  any pose (the moments of the two end forces about the beam centre cancel), it needs only the beam
  mass, and it leaves the beam's statically indeterminate internal wrench at zero.

Every law saturates the torque elementwise to ``params.arms.torque_limits`` (both arms) and reports it in
:class:`ControlOutput`. ``meas`` is any object with fields ``phi, dphi`` (6,), ``q_f, dq_f`` (n,) and
``f2`` (3,) (the wrench arm 2 applies to the beam, world frame), e.g. the plant observer's
``Measurement``; ``ref`` is a :class:`controllers.trajectory.JointSample`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np

from controllers.model.closed_chain import ClosedChainModel, solve3
from controllers.params import ConfigError

__all__ = [
    "CONTROLLERS",
    "ComputedTorque",
    "ControlOutput",
    "Controller",
    "Gains",
    "PDGravity",
    "SlidingMode",
    "SlidingModeSat",
    "make_controller",
    "min_norm_wrench",
    "sliding_condition_held",
]

N_JOINTS = 6


def _show(value: Any) -> str:
    """``repr`` on one line (numpy arrays print over several)."""
    return " ".join(repr(value).split())


def _joint_vector(name: str, value: Any, *, strict: bool, owner: str = "Gains") -> tuple[float, ...]:
    """A scalar or 6 numbers, finite and positive (``strict``) or non-negative, as a 6-tuple."""
    try:
        arr = np.asarray(value, dtype=float) if not isinstance(value, str) else None
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim > 1 or arr.size not in (1, N_JOINTS) or (arr.ndim == 1 and arr.size == 1):
        raise ConfigError(f"{owner}.{name} = {_show(value)}: expected a scalar or {N_JOINTS} numbers")
    arr = np.broadcast_to(arr, (N_JOINTS,))
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{owner}.{name} = {_show(value)}: expected finite numbers")
    if (strict and np.any(arr <= 0)) or np.any(arr < 0):
        kind = "positive" if strict else "non-negative"
        raise ConfigError(f"{owner}.{name} = {_show(value)}: expected {kind} numbers")
    return tuple(float(x) for x in arr)


@dataclass(frozen=True)
class Gains:
    """Controller gains, each a scalar or one value per joint (stored as 6-tuples).

    ``lam`` Lambda of ``r = Lambda e + ed`` (1/s, > 0); ``gamma`` Gamma, switching gain (rad/s^2,
    >= 0); ``phi`` Phi, boundary-layer width on ``r`` (rad/s, > 0); ``kp`` (1/s^2 for ``ct``,
    N m/rad for ``pd``, >= 0) and ``kd`` (1/s for ``ct``, N m s/rad for ``pd``, >= 0).
    With a boundary layer, ``|r_i| <= Phi_i`` for good implies ``|e_i| <= Phi_i / Lambda_i``.
    """

    lam: Any = 20.0
    gamma: Any = 10.0
    phi: Any = 0.1
    kp: Any = 400.0
    kd: Any = 40.0

    def __post_init__(self) -> None:
        for name, strict in (("lam", True), ("gamma", False), ("phi", True), ("kp", False), ("kd", False)):
            object.__setattr__(self, name, _joint_vector(name, getattr(self, name), strict=strict))

    def vector(self, name: str) -> np.ndarray:
        """The named gain as an array of shape (6,)."""
        return np.array(getattr(self, name))

    def error_bound(self) -> np.ndarray:
        """``Phi_i / Lambda_i`` (rad): the bound on ``|e_i|`` once ``|r_i| <= Phi_i`` holds."""
        return self.vector("phi") / self.vector("lam")


class Measurement(NamedTuple):
    """What a controller is given each tick (the observer in ``cooparm_mj`` produces it): sample time
    ``t`` (s), ``phi``, ``dphi`` (6,) rad and rad/s, ``q_f``, ``dq_f`` (n,) m and m/s (the model's
    flexible coordinates), ``f2`` (3,) N, N, N m (the wrench arm 2 applies to the beam)."""

    t: float
    phi: np.ndarray
    dphi: np.ndarray
    q_f: np.ndarray
    dq_f: np.ndarray
    f2: np.ndarray


class ControlOutput(NamedTuple):
    """One control tick. ``tau`` (6,) applied (saturated) torque, N m; ``tau_unsat`` (6,) before the
    limits; ``r`` (6,) sliding variable, rad/s; ``saturated`` True when any joint hit its limit;
    ``e``, ``de`` (6,) tracking error and its rate; ``switching`` (6,) sign(r), sat(r/Phi) or zeros."""

    tau: np.ndarray
    tau_unsat: np.ndarray
    r: np.ndarray
    saturated: bool
    e: np.ndarray
    de: np.ndarray
    switching: np.ndarray


class Controller:
    """Base class: the sliding surface, the boundary layer and the torque limits.

    Subclasses implement :meth:`torque` (the unsaturated torque of the law). ``f2_blend`` in [0, 1]
    (with ``f2_source="measured"``): the wrench used in ``A_hat`` is ``f2_meas + f2_blend (f2_ln -
    f2_meas)`` with ``f2_ln`` the least-norm wrench. The closed chain leaves the internal (squeeze)
    wrench uncontrolled: six torques move three rigid-body coordinates, and with the sensed wrench
    fed back any model error in the squeeze directions accumulates tick by tick (measured on the
    MuJoCo plant: 120 N of squeeze and saturated torques within 3 s of the paper scenario). A small
    blend (0.1) makes that drift decay toward the least-norm distribution; 0 is the paper's law.
    ``f2_source``:
    ``"measured"`` (the paper: ``A_hat`` uses the sensed wrench ``meas.f2``) or ``"min-norm"`` (``A_hat``
    uses the ``f_2`` that minimises ``|tau|`` for the commanded acceleration, see :meth:`model_terms`).
    """

    name: ClassVar[str] = "base"

    def __init__(
        self,
        model: ClosedChainModel,
        *,
        gains: Gains,
        torque_limits: Any | None = None,
        f2_source: str = "measured",
        f2_blend: float = 0.0,
        layer: str = "joint",
    ) -> None:
        if not isinstance(gains, Gains):
            raise ConfigError(f"gains = {gains!r}: expected a controllers.laws.smc.Gains")
        if f2_source not in ("measured", "min-norm"):
            raise ConfigError(f"f2_source = {f2_source!r}: expected 'measured' or 'min-norm'")
        if not (isinstance(f2_blend, (int, float)) and 0.0 <= f2_blend <= 1.0):
            raise ConfigError(f"f2_blend = {f2_blend!r}: expected a fraction in [0, 1]")
        self.model, self.gains, self.f2_source, self.f2_blend = model, gains, f2_source, float(f2_blend)
        if layer not in ("joint", "vector"):
            raise ConfigError(f"layer = {layer!r}: expected 'joint' or 'vector'")
        self.layer = layer
        lim = np.tile(model.params.arms.torque_limits, 2) if torque_limits is None else torque_limits
        self.torque_limits = np.asarray(_joint_vector("torque_limits", lim, strict=True, owner="controller"))
        self.lam, self.gamma, self.phi_b = gains.vector("lam"), gains.vector("gamma"), gains.vector("phi")

    # ---------------------------------------------------------------- shared math
    def surface(self, meas: Any, ref: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``e = phi_d - phi``, ``ed = phid_d - phid``, ``r = Lambda e + ed`` (paper eq. 10)."""
        e = np.subtract(ref.phi, meas.phi, dtype=float)
        de = np.subtract(ref.dphi, meas.dphi, dtype=float)
        r = self.lam * e
        r += de
        return e, de, r

    def boundary_layer(self, r: np.ndarray) -> np.ndarray:
        """``sat(r_i / Phi_i)`` elementwise (``layer="joint"``, the usual cure), or ``r / Phi``
        scaled as a whole so that its largest component is at most 1 (``layer="vector"``): in [-1, 1].

        With ``Gamma_i / Phi_i`` equal for all joints, the vector layer keeps ``Gamma s`` parallel to
        ``r``. The closed chain's joint errors lie (to first order) on the motions the chain can
        make, so ``Gamma s`` then asks only for such motions; the elementwise clip does not, and the
        difference goes into squeezing the beam."""
        x = r / self.phi_b
        if self.layer == "vector":
            peak = float(np.abs(x).max())
            return x / peak if peak > 1.0 else x
        return np.clip(x, -1.0, 1.0)

    def model_terms(self, meas: Any, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(A_hat, B_hat)`` at the measured state. With ``f2_source="min-norm"`` the wrench is
        ``f_2 = argmin |M_hat accel + N_hat - R_hat^T f_2|`` (the least-norm torque that produces the
        commanded ``accel``); ``A_hat`` is linear in ``f_2``, so this is one 6x3 least-squares solve."""
        est = self.model.estimate_affine(meas.phi, meas.dphi, meas.q_f, meas.dq_f)
        f2 = self._wrench(meas, est.R_hat_T, est.M_hat @ (np.asarray(accel, dtype=float) - est.A0))
        return est.A0 + est.G @ f2, est.B

    def _wrench(self, meas: Any, RT: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """The wrench ``f_2`` this controller puts in ``A_hat``, given ``R_hat^T`` and ``rhs = M_hat accel
        + N_hat`` (the torque that ``accel`` needs with no wrench)."""
        if self.f2_source == "measured" and self.f2_blend == 0.0:
            return np.asarray(meas.f2, dtype=float)
        f2 = _least_squares_wrench(RT, rhs)
        if self.f2_source == "measured":
            # internal-force regulation: move the wrench used in A_hat a fraction f2_blend of the
            # way from the sensed one toward the least-norm load distribution
            f2_meas = np.asarray(meas.f2, dtype=float)
            f2 = f2_meas + self.f2_blend * (f2 - f2_meas)
        return f2

    def _torque_for(self, meas: Any, accel: np.ndarray) -> np.ndarray:
        """``tau = B_hat^-1 (accel - A_hat)``, evaluated without inverses as ``M_hat accel + N_hat -
        R_hat^T f_2`` (paper eq. 9: ``A_hat = M_hat^-1 (R_hat^T f_2 - N_hat)``, ``B_hat = M_hat^-1``) (6,)."""
        js = self.model.inverse_dynamics(meas.phi, meas.dphi, meas.q_f, meas.dq_f)
        rhs = js.M_hat @ accel
        rhs += js.N_hat
        return rhs - js.R_hat_T @ self._wrench(meas, js.R_hat_T, rhs)

    def limit(self, tau: np.ndarray) -> tuple[np.ndarray, bool]:
        """Elementwise saturation to ``+-torque_limits``; returns the torque and whether it clipped."""
        out = np.minimum(np.maximum(tau, -self.torque_limits), self.torque_limits)
        return out, bool((out != tau).any())

    def compute(self, t: float, meas: Any, ref: Any) -> ControlOutput:
        """One control tick at time ``t`` (s): the law's torque, saturated."""
        e, de, r = self.surface(meas, ref)
        tau_unsat, switching = self.torque(meas, ref, e, de, r)
        tau, sat = self.limit(tau_unsat)
        return ControlOutput(tau, tau_unsat, r, sat, e, de, switching)

    def torque(
        self, meas: Any, ref: Any, e: np.ndarray, de: np.ndarray, r: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Unsaturated torque (6,) and the switching term (6,); implemented by each law."""
        raise NotImplementedError


class SlidingMode(Controller):
    """Paper section II: ``tau = B_hat^-1 (phidd_d + Lambda ed - A_hat + Gamma s(r))``, ``s = sign``."""

    name = "smc"

    def switch(self, r: np.ndarray) -> np.ndarray:
        """``sign(r)`` elementwise (``layer="joint"``: the paper), or with ``layer="vector"`` the
        unit vector ``x / max|x_i|``, ``x = r / Phi`` (pure switching: no linear region; it keeps
        ``Gamma s`` parallel to ``r`` like the vector boundary layer, see :meth:`boundary_layer`)."""
        if self.layer == "vector":
            x = r / self.phi_b
            peak = float(np.max(np.abs(x)))
            return x / peak if peak > 0 else np.zeros_like(x)
        return np.sign(r)

    def torque(self, meas, ref, e, de, r):
        s = self.switch(r)
        accel = self.lam * de
        accel += ref.ddphi
        accel += self.gamma * s
        return self._torque_for(meas, accel), s


class SlidingModeSat(SlidingMode):
    """:class:`SlidingMode` with the boundary layer ``s(r) = sat(r / Phi)`` elementwise."""

    name = "smc-sat"

    def switch(self, r: np.ndarray) -> np.ndarray:
        return self.boundary_layer(r)


class ComputedTorque(Controller):
    """``tau = B_hat^-1 (phidd_d + K_d ed + K_p e - A_hat)`` on the same model, no switching."""

    name = "ct"

    def torque(self, meas, ref, e, de, r):
        g = self.gains
        accel = np.asarray(ref.ddphi, dtype=float) + g.vector("kd") * de + g.vector("kp") * e
        return self._torque_for(meas, accel), np.zeros(N_JOINTS)


class PDGravity(Controller):
    """``tau = K_p e + K_d ed + G_arm(phi) + J^T (0, m_beam g / 2, 0)`` per arm (module docstring)."""

    name = "pd"

    def __init__(self, model: ClosedChainModel, *, gains: Gains, beam_share: bool = True, **kw: Any) -> None:
        super().__init__(model, gains=gains, **kw)
        self.beam_share = bool(beam_share)
        self._f_share = np.array([0.0, 0.5 * model.beam.integrals.mass * model.beam.gravity, 0.0])

    def torque(self, meas, ref, e, de, r):
        g = self.gains
        phi = np.asarray(meas.phi, dtype=float)
        tau = g.vector("kp") * e + g.vector("kd") * de
        for j, arm in enumerate(self.model.arms):
            pj = phi[3 * j : 3 * j + 3]
            tau[3 * j : 3 * j + 3] += arm.gravity_torque(pj)
            if self.beam_share:
                tau[3 * j : 3 * j + 3] += arm.jacobian(pj).T @ self._f_share
        return tau, np.zeros(N_JOINTS)


CONTROLLERS: dict[str, type[Controller]] = {c.name: c for c in (SlidingMode, SlidingModeSat, ComputedTorque, PDGravity)}


def make_controller(name: str, model: ClosedChainModel, *, gains: Gains, **options: Any) -> Controller:
    """The controller registered under ``name`` (one of :data:`CONTROLLERS`), built on ``model``."""
    if name not in CONTROLLERS:
        raise ValueError(f"controller {name!r} is unknown; expected one of {sorted(CONTROLLERS)}")
    return CONTROLLERS[name](model, gains=gains, **options)


def sliding_condition_held(r: np.ndarray, r_dot: np.ndarray, phi_boundary: Any) -> bool:
    """Per tick: ``r_i rd_i < 0`` for every joint outside its boundary layer (``|r_i| > Phi_i``).

    This per-component condition is what :func:`controllers.laws.design.design_gamma` guarantees; it
    implies ``d/dt (|r_i| - Phi_i) < 0`` outside the layer for each joint and hence ``r^T rd < 0``
    whenever every component lies outside. True when no component is outside (nothing to check).
    """
    r, r_dot = np.asarray(r, dtype=float), np.asarray(r_dot, dtype=float)
    out = np.abs(r) > np.broadcast_to(np.asarray(phi_boundary, dtype=float), r.shape)
    return bool(np.all(r[out] * r_dot[out] < 0.0))


def _least_squares_wrench(RT: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``argmin_f |R^T f - rhs|`` for ``R^T`` (6, 3) of full column rank, by the 3x3 normal equations."""
    return np.array(solve3((RT.T @ RT).tolist(), (rhs @ RT).tolist()))


def min_norm_wrench(
    model: ClosedChainModel,
    phi: np.ndarray,
    dphi: np.ndarray,
    q_f: np.ndarray,
    dq_f: np.ndarray,
    accel: np.ndarray,
) -> np.ndarray:
    """The wrench ``f_2`` (3,) (N, N, N m) for which the torque producing ``phidd = accel`` is least:
    ``tau = M_hat (accel - A(f_2))`` with ``A(f_2) = A_0 + M_hat^-1 R_hat^T f_2`` (paper eq. 9), so
    ``f_2 = argmin |M_hat accel + N_hat - R_hat^T f_2|``, a 6x3 least-squares problem.
    The closed chain leaves the internal wrench free (6 torques, 3 rigid-body accelerations); this is
    the least-norm load distribution between the two arms."""
    js = model.joint_space(phi, dphi, q_f, dq_f)
    f2, *_ = np.linalg.lstsq(js.R_hat_T, js.M_hat @ np.asarray(accel, dtype=float) + js.N_hat, rcond=None)
    return f2
