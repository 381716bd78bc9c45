"""Verification of the plant's beam against Euler–Bernoulli theory.

The beam is built by ``plant.add_rod`` exactly as in the two-arm plant, with the grippers fixed in
place (``plant.fixed_beam_spec``). Quantities:

* static deflection under gravity (clamped–clamped midspan, cantilever tip), relative to the chord,
  at the equilibrium reached with a temporary Rayleigh damping (damping does not move it);
* natural frequencies and damping ratios of the first three in-plane bending modes, from a
  linearisation of one ``mj_step`` by central differences around the equilibrium (state set with
  ``mj_setState``, including the rod's parallel-transport state): the discrete-time eigenvalues
  ``lambda`` give ``s = log(lambda) / h``, the natural frequency ``|s| / 2 pi`` and the damping ratio
  ``-Re(s) / |s|`` (for the discrete integrator this is the numerical damping). A mode is in-plane
  when more than half of its eigenvector lies on the vertices' vertical (paper y) sliders;
* axial stretch of the rod under a 10 N pull along its axis (second gripper on an axial slider);
* grasp violation in the two-arm plant: distance between each jaw face and the midpoint of the rod
  edge it clamps, and the angle between that edge and the gripper's beam axis.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import mujoco
import numpy as np

from cooparm_mj.plant import builder as plant_mod
from cooparm_mj.plant.params import PlantConfig

__all__ = [
    "axial_stretch",
    "BETA_L",
    "convergence_rows",
    "exact_frequencies",
    "exact_static",
    "extra_rows",
    "METHOD",
    "modal_analysis",
    "model_figures",
    "MODEL_KNOT_INTERVALS",
    "PULL_FORCE",
    "Row",
    "STATIC_COEFF",
    "static_deflection",
    "verification_rows",
]

# Euler–Bernoulli: beta_n l for the first three modes, and the static deflection coefficient.
BETA_L = {
    "clamped-clamped": (4.73004074, 7.85320462, 10.99560784),
    "cantilever": (1.87510407, 4.69409113, 7.85475744),
}
STATIC_COEFF = {"clamped-clamped": 1.0 / 384.0, "cantilever": 1.0 / 8.0}
PULL_FORCE = 10.0  # N


MODEL_KNOT_INTERVALS = 12  # the controller's default basis (ModelScaling.n_knot_intervals)


class Row(NamedTuple):
    """One verification figure: Euler-Bernoulli ``exact``, the MuJoCo ``plant`` and, for the
    clamped-clamped static sag and f1..f3, the analytic B-spline ``model`` (None elsewhere)."""

    case: str
    quantity: str
    exact: float
    plant: float
    model: float | None = None

    @property
    def plant_err_pct(self) -> float:
        return 100.0 * (self.plant - self.exact) / self.exact if self.exact else float("nan")

    @property
    def model_err_pct(self) -> float | None:
        if self.model is None:
            return None
        return 100.0 * (self.model - self.exact) / self.exact if self.exact else float("nan")

    def as_dict(self) -> dict:
        return {**self._asdict(), "plant_err_pct": self.plant_err_pct, "model_err_pct": self.model_err_pct}


def model_figures(params: PlantConfig, n_intervals: int = MODEL_KNOT_INTERVALS) -> dict[str, float]:
    """The analytic model's clamped-clamped figures for the same beam (``controllers.model.bspline_beam``):
    static midspan sag (m, downward positive; only when gravity > 0) and f1..f3 (Hz), keyed by the
    verification row's quantity."""
    from controllers.model.bspline_beam import BSplineBeam

    b = params.beam
    beam = BSplineBeam(b.length, b.EI, b.rho_A, gravity=params.gravity, n_intervals=n_intervals)
    out = {f"f{n} [Hz]": float(f) for n, f in enumerate(beam.natural_frequencies(3), start=1)}
    if params.gravity > 0:
        out["static midspan sag [m]"] = beam.static_sag()
    return out


def exact_frequencies(params: PlantConfig, case: str) -> np.ndarray:
    """f_n = (beta_n l)^2 / (2 pi l^2) sqrt(EI / rho A), Hz, first three modes."""
    b = params.beam
    return np.array(BETA_L[case]) ** 2 / (2 * math.pi * b.length**2) * math.sqrt(b.EI / b.rho_A)


def exact_static(params: PlantConfig, case: str) -> float:
    """Static self-weight deflection (m, downward positive): q l^4 / (384 EI) or q l^4 / (8 EI)."""
    b = params.beam
    return STATIC_COEFF[case] * b.rho_A * params.gravity * b.length**4 / b.EI


def _deflection_profile(data: mujoco.MjData, params: PlantConfig):
    """Every vertex's coordinate along the undeformed beam axis, measured from the first jaw face,
    and its deflection normal to it (paper plane), m. The fixed grippers keep that axis the chord."""
    x = data.flexvert_xpos[:, [0, 2]]
    g1 = data.site("fixed1/grasp").xpos[[0, 2]]
    th = params.arms.initial_beam_pose[2]
    t = np.array([math.cos(th), math.sin(th)])
    nrm = np.array([-t[1], t[0]])
    rel = x - g1
    return rel @ t, rel @ nrm


def _settle(model: mujoco.MjModel, data: mujoco.MjData, *, t_max: float, vtol: float = 1e-9) -> None:
    nstep = int(t_max / model.opt.timestep)
    for k in range(nstep):
        mujoco.mj_step(model, data)
        if k % 200 == 0 and np.max(np.abs(data.qvel)) < vtol:
            break


def _damped(params: PlantConfig, omega1: float) -> PlantConfig:
    """Same beam with Rayleigh damping giving mode 1 a damping ratio ~0.7, to reach equilibrium."""
    return dataclasses.replace(params, plant=dataclasses.replace(params.plant, beam_damping=1.4 / omega1))


def static_deflection(params: PlantConfig, *, cantilever: bool = False) -> float:
    """Plant's static deflection (m, downward positive) at midspan (clamped–clamped) or the tip."""
    case = "cantilever" if cantilever else "clamped-clamped"
    omega1 = 2 * math.pi * exact_frequencies(params, case)[0]
    damped = _damped(params, omega1)
    model = plant_mod.fixed_beam_spec(damped, cantilever=cantilever).compile()
    data = mujoco.MjData(model)
    _settle(model, data, t_max=60.0 / omega1)
    s, w = _deflection_profile(data, params)
    target = params.beam.length if cantilever else 0.5 * params.beam.length
    return -float(np.interp(target, s, w))


def modal_analysis(params: PlantConfig, *, cantilever: bool = False, nmodes: int = 3) -> list[tuple[float, float]]:
    """(natural frequency Hz, damping ratio) of the first ``nmodes`` in-plane bending modes of the
    plant's beam, by central-difference linearisation of ``mj_step`` around static equilibrium."""
    case = "cantilever" if cantilever else "clamped-clamped"
    omega1 = 2 * math.pi * exact_frequencies(params, case)[0]
    # equilibrium from the damped model, then linearise the undamped one there
    damped_model = plant_mod.fixed_beam_spec(_damped(params, omega1), cantilever=cantilever).compile()
    dd = mujoco.MjData(damped_model)
    _settle(damped_model, dd, t_max=60.0 / omega1)
    model = plant_mod.fixed_beam_spec(params, cantilever=cantilever).compile()
    data = mujoco.MjData(model)
    sig = mujoco.mjtState.mjSTATE_INTEGRATION
    state0 = np.empty(mujoco.mj_stateSize(model, sig))
    mujoco.mj_getState(damped_model, dd, state0, sig)
    return _modes_from_linearisation(model, data, state0, sig, nmodes)


def _modes_from_linearisation(model, data, state0, sig, nmodes: int, eps: float = 1e-7):
    nv = model.nv
    mujoco.mj_setState(model, data, state0, sig)
    qpos_ref = data.qpos.copy()

    def step(dx: np.ndarray) -> np.ndarray:
        mujoco.mj_setState(model, data, state0, sig)
        qpos = qpos_ref.copy()
        mujoco.mj_integratePos(model, qpos, dx[:nv], 1.0)
        data.qpos[:] = qpos
        data.qvel[:] += dx[nv:]
        mujoco.mj_step(model, data)
        dq = np.zeros(nv)
        mujoco.mj_differentiatePos(model, dq, 1.0, qpos_ref, data.qpos)
        return np.concatenate([dq, data.qvel])

    nx = 2 * nv
    A = np.empty((nx, nx))
    for k in range(nx):
        e = np.zeros(nx)
        e[k] = eps
        A[:, k] = (step(e) - step(-e)) / (2 * eps)
    lam, vec = np.linalg.eig(A)
    s = np.log(lam.astype(complex)) / model.opt.timestep
    vertical = [model.jnt_dofadr[j] for j in range(model.njnt) if model.joint(j).name.endswith("_z")]
    modes = []
    for i in np.flatnonzero(s.imag > 0):
        v = vec[:nv, i]
        if np.sum(np.abs(v[vertical]) ** 2) > 0.5 * np.sum(np.abs(v) ** 2):
            modes.append((abs(s[i]) / (2 * math.pi), -s[i].real / abs(s[i])))
    modes.sort()
    return modes[:nmodes]


def axial_stretch(params: PlantConfig, force: float = PULL_FORCE) -> float:
    """Elongation (m) of the clamped rod under an axial pull ``force`` on the second gripper,
    relative to the unloaded equilibrium, gravity included in both."""
    omega1 = 2 * math.pi * exact_frequencies(params, "clamped-clamped")[0]
    model = plant_mod.fixed_beam_spec(_damped(params, omega1), pull_axis=True).compile()
    data = mujoco.MjData(model)
    dof = model.joint("pull").dofadr[0]
    positions = []
    for f in (0.0, force):
        data.qfrc_applied[dof] = f
        _settle(model, data, t_max=60.0 / omega1)
        positions.append(float(data.qpos[model.joint("pull").qposadr[0]]))
    return positions[1] - positions[0]


def verification_rows(params: PlantConfig) -> list[Row]:
    """The verification table for ``params``: static deflection and f1..f3 for the clamped–clamped
    and the cantilever beam, the damping ratio of each mode, and the axial stretch under 10 N. The
    clamped-clamped sag and frequency rows also carry the analytic model's value (``model``, 12 knot
    intervals); every other row has ``model = None``."""
    rows: list[Row] = []
    model = model_figures(params)
    for cantilever in (False, True):
        case = "cantilever" if cantilever else "clamped-clamped"
        what = "tip" if cantilever else "midspan"
        if params.gravity > 0:
            rows.append(
                Row(
                    case,
                    f"static {what} sag [m]",
                    exact_static(params, case),
                    static_deflection(params, cantilever=cantilever),
                    None if cantilever else model.get(f"static {what} sag [m]"),
                )
            )
        exact = exact_frequencies(params, case)
        modes = modal_analysis(params, cantilever=cantilever)
        for n, (f, zeta) in enumerate(modes, start=1):
            f_model = None if cantilever else model[f"f{n} [Hz]"]
            rows.append(Row(case, f"f{n} [Hz]", float(exact[n - 1]), f, f_model))
            rows.append(Row(case, f"zeta{n} [-]", 0.0, zeta))
    rows.append(Row("clamped-clamped", f"axial stretch at {PULL_FORCE:g} N [m]", 0.0, axial_stretch(params)))
    return rows


def convergence_rows(params: PlantConfig, segments=(8, 16, 32), timestep: float = 1e-5) -> list[dict]:
    """Clamped–clamped static sag and f1..f3 errors (%) for several segment counts at a small time
    step, so that the spatial discretisation error shows alone."""
    out = []
    for n in segments:
        plant = dataclasses.replace(params.plant, segments=n, timestep=timestep)
        p = dataclasses.replace(params, plant=plant)
        sag = static_deflection(p)
        modes = modal_analysis(p)
        ex = exact_frequencies(p, "clamped-clamped")
        row = {"segments": n, "sag_err_pct": 100 * (sag / exact_static(p, "clamped-clamped") - 1)}
        for k, (f, _) in enumerate(modes, start=1):
            row[f"f{k}_err_pct"] = 100 * (f / ex[k - 1] - 1)
        out.append(row)
    return out


METHOD = (
    "Method: static deflection at the equilibrium reached with temporary Rayleigh damping; natural "
    "frequency |s|/2pi and damping ratio -Re(s)/|s| from s = log(eig)/h of a central-difference "
    "linearisation of one mj_step around that equilibrium (in-plane bending modes only); stretch "
    "under a 10 N axial pull on a sliding second gripper; two-arm rows: PD-held plant (still, then a "
    "1 s quintic carry of 0.2 m and 10 deg); model: the analytic cubic B-spline beam of controllers/ "
    "(12 knot intervals), clamped-clamped static sag K_q q_f = -c_f and f1..f3 from K_q phi = w^2 M_ff phi."
)


def _hold_and_carry(params: PlantConfig, *, carry: bool, duration: float = 1.0) -> tuple[float, float, float, float]:
    """Drive the two-arm plant along the IK of a beam-pose path with a stiff joint PD plus MuJoCo's
    own bias forces (a privileged tracker used only for verification). Returns the largest grasp
    violation (m), clamp angle error (rad), |rod arc length - l| (m), and the largest axial force in
    the beam (N, mean of the two wrist wrenches' components along the chord) seen."""
    from controllers.trajectory import Quintic, beam_to_joint
    from cooparm_mj.plant.view import Plant, hold_torque

    plant = Plant(params)
    view = plant.view
    q0 = np.array(params.arms.initial_beam_pose)
    dq = np.array([0.2, 0.0, math.radians(10.0)]) if carry else np.zeros(3)
    path = Quintic(q0, q0 + dq, duration)  # minimum jerk
    dt = params.plant.timestep
    worst = np.zeros(4)
    nstep = int(round(duration / dt))
    for k in range(nstep):
        js = beam_to_joint(path(k * dt), params)
        tau = hold_torque(plant.model, plant.data, js.phi, js.dphi)
        plant.step(tau)
        dist, ang = view.grasp_violation()
        th = view.chord_frame().pose[2]
        w = view.wrist_wrenches()
        axial = 0.5 * abs((w[1, :2] - w[0, :2]) @ [math.cos(th), math.sin(th)])
        worst = np.maximum(worst, [dist, ang, abs(view.rod_length() - params.beam.length), axial])
    return tuple(float(w) for w in worst)


def extra_rows(params: PlantConfig, rows: list[Row]) -> list[Row]:
    """``rows`` plus the two-arm plant's grasp violation and axial stretch, still and carrying."""
    out = list(rows)
    for carry in (False, True):
        case = "two-arm carry" if carry else "two-arm hold"
        dist, ang, stretch, axial = _hold_and_carry(params, carry=carry)
        out.append(Row(case, "grasp violation [m]", 0.0, dist))
        out.append(Row(case, "grasp angle error [rad]", 0.0, ang))
        out.append(Row(case, "rod stretch |s - l| [m]", 0.0, stretch))
        out.append(Row(case, "axial force in beam [N]", 0.0, axial))
    return out
