"""Verification of the plant's beam against beam theory, with a verdict.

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

References and verdict (docs/physics.md, Verification). Each row carries linear Euler–Bernoulli
theory (``linear``) and the value the plant is judged against (``reference``): for the
clamped–clamped beam the finite-E·A (von Kármán) beam with immovable ends of
:mod:`cooparm_mj.experiments.beam_theory`, which tends to the linear one at small sag; for the
cantilever linear theory; for the stretch F l / (E A). Which rows are judged depends on the beam's
sag over thickness ``r`` (linear midspan sag / t) and the cantilever's tip slope: up to
``SMALL_SAG_MAX`` every clamped–clamped row is judged at ``TOLERANCE_PCT``; up to ``LARGE_SAG_MAX``
the static sag alone at ``LARGE_SAG_TOLERANCE_PCT`` (the modes are reported); beyond that no
clamped–clamped row is judged. The cantilever rows are judged while linear theory's tip slope is at
most ``CANTILEVER_SLOPE_MAX``. A judged row is ``pass`` or ``FAIL``; the others say why not.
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
    "finite_ea_reference",
    "model_figures",
    "passed",
    "Regime",
    "regime",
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


# Tolerances (%), as in the plant's issue: the higher modes' tolerance is set by the time step's
# frequency warping (docs/physics.md, Time integration)
TOLERANCE_PCT = {"sag": 2.0, "f1": 1.0, "f2": 2.0, "f3": 6.0}
LARGE_SAG_TOLERANCE_PCT = 3.0  # static sag of a large-sag clamped-clamped beam
STRETCH_TOLERANCE_PCT = 5.0  # stretch under the pull against F l / (E A)
GRASP_TOLERANCE = 1e-9  # m and rad: the grasps are exact by construction (round-off only)
SMALL_SAG_MAX = 0.5  # r = sag / t up to which every clamped-clamped row is judged
LARGE_SAG_MAX = 20.0  # r up to which the clamped-clamped static sag is judged
CANTILEVER_SLOPE_MAX = 0.1  # rad, linear theory's tip slope q l^3 / (6 EI) up to which the cantilever is judged


class Row(NamedTuple):
    """One verification figure.

    ``linear``: Euler–Bernoulli theory (None where it gives no value); ``reference``: the value the
    plant is judged against (module docstring), None for a row that is only reported; ``model``:
    the analytic B-spline model's value (clamped–clamped sag and f1..f3 only); ``tolerance``: in %
    of the reference, or absolute (same unit as the row) when the reference is 0; ``verdict``:
    ``"pass"``, ``"FAIL"``, ``"not judged"`` or ``"info"``; ``note``: why, or what else to know.
    """

    case: str
    quantity: str
    linear: float | None
    reference: float | None
    plant: float | None
    model: float | None = None
    tolerance: float | None = None
    verdict: str = "info"
    note: str = ""

    @property
    def plant_err_pct(self) -> float | None:
        """Plant against the reference, in % (None when the reference is None or 0)."""
        return _pct(self.plant, self.reference)

    @property
    def linear_err_pct(self) -> float | None:
        """Plant against linear theory, in %."""
        return _pct(self.plant, self.linear)

    @property
    def model_err_pct(self) -> float | None:
        return None if self.model is None else _pct(self.model, self.linear)

    def as_dict(self) -> dict:
        return {
            **self._asdict(),
            "plant_err_pct": self.plant_err_pct,
            "linear_err_pct": self.linear_err_pct,
            "model_err_pct": self.model_err_pct,
        }


def _pct(value: float | None, ref: float | None) -> float | None:
    if value is None or not ref:
        return None
    return 100.0 * (value - ref) / ref


def _judge(row: Row, tolerance: float | None, *, why_not: str = "") -> Row:
    """``row`` with its verdict: relative ``tolerance`` (%) against a non-zero reference, absolute
    against 0; ``why_not`` (a reason) leaves it not judged."""
    if why_not or tolerance is None or row.reference is None:
        return row._replace(verdict="not judged" if why_not else "info", note=why_not or row.note)
    if row.reference:
        ok = abs(row.plant - row.reference) <= tolerance * abs(row.reference) / 100.0
    else:
        ok = abs(row.plant) <= tolerance
    return row._replace(tolerance=tolerance, verdict="pass" if ok else "FAIL")


class Regime(NamedTuple):
    """Which references cover a beam (module docstring)."""

    sag_over_thickness: float  # r, linear clamped-clamped midspan sag / t
    cantilever_tip_slope: float  # rad, linear theory q l^3 / (6 EI)
    name: str  # "small sag", "large sag" or "beyond range"

    @property
    def describe(self) -> str:
        r = self.sag_over_thickness
        if self.name == "small sag":
            return f"sag/thickness {r:.3g} <= {SMALL_SAG_MAX:g}: small sag, every clamped-clamped row judged"
        if self.name == "large sag":
            return (
                f"sag/thickness {r:.3g} > {SMALL_SAG_MAX:g}: non-linear (large sag); the clamped-clamped static sag is "
                f"judged against the finite-E*A reference at {LARGE_SAG_TOLERANCE_PCT:g} %, the modes are reported"
            )
        return (
            f"sag/thickness {r:.3g} > {LARGE_SAG_MAX:g}: beyond the range of the references, "
            "no clamped-clamped row judged"
        )


def regime(params: PlantConfig) -> Regime:
    """The beam's sag over thickness, cantilever tip slope and regime (module docstring)."""
    b = params.beam
    r = exact_static(params, "clamped-clamped") / b.thickness
    slope = b.rho_A * params.gravity * b.length**3 / (6.0 * b.EI)
    name = "small sag" if r <= SMALL_SAG_MAX else "large sag" if r <= LARGE_SAG_MAX else "beyond range"
    return Regime(r, slope, name)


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
    """Same beam with Rayleigh damping giving mode 1 a damping ratio ~0.7, to reach equilibrium.
    A box section (the 3D plant) damps its weak, in-plane axis with sqrt(k1 k2) instead of k1
    (MuJoCo XML reference, Box sections), so there the coefficient is scaled by t / w."""
    beta = 1.4 / omega1
    if not params.plant.planar:
        beta *= params.beam.thickness / params.beam.width
    return dataclasses.replace(params, plant=dataclasses.replace(params.plant, beam_damping=beta))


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


PULL_SLIDER_MASS = 10.0  # kg


def axial_stretch(params: PlantConfig, force: float = PULL_FORCE) -> float:
    """Elongation (m) of the clamped rod under an axial pull ``force`` on the second gripper,
    relative to the unloaded equilibrium, without gravity (a sagging beam that is pulled also
    straightens, which is not stretch). The sliding gripper weighs ``PULL_SLIDER_MASS``: a gripper
    as light as the rod's stub would make its own edge row's diagonal 2 / (rho A h) instead of
    1 / (rho A h), and that edge half as stiff as the others (docs/physics.md, Axial stiffness)."""
    omega1 = 2 * math.pi * exact_frequencies(params, "clamped-clamped")[0]
    spec = plant_mod.fixed_beam_spec(dataclasses.replace(_damped(params, omega1), gravity=0.0), pull_axis=True)
    spec.body("fixed2/gripper").mass = PULL_SLIDER_MASS
    # critical damping of the slider on the rod's axial spring E A / l (moves no equilibrium)
    b = params.beam
    spec.joint("pull").damping = [2.0 * math.sqrt(b.young * b.area / b.length * PULL_SLIDER_MASS), 0.0, 0.0]
    model = spec.compile()
    data = mujoco.MjData(model)
    dof = model.joint("pull").dofadr[0]
    positions = []
    for f in (0.0, force):
        data.qfrc_applied[dof] = f
        _settle(model, data, t_max=60.0 / omega1)
        positions.append(float(data.qpos[model.joint("pull").qposadr[0]]))
    return positions[1] - positions[0]


def finite_ea_reference(params: PlantConfig) -> dict[str, float]:
    """The clamped–clamped beam with immovable ends and finite E·A
    (:mod:`cooparm_mj.experiments.beam_theory`): midspan sag (m, only when gravity > 0), f1..f3 (Hz)
    of the modes about the sagged equilibrium, and the static tension (N)."""
    from cooparm_mj.experiments import beam_theory

    b = params.beam
    modes = beam_theory.natural_frequencies(b.length, b.young, b.second_moment, b.area, b.density, params.gravity)
    out = {f"f{n} [Hz]": float(f) for n, f in enumerate(modes.f, start=1)}
    out["tension [N]"] = float(modes.static.tension)
    if params.gravity > 0:
        out["static midspan sag [m]"] = float(modes.static.sag)
    return out


def _frequency_note(f: float, dt: float) -> str:
    return f"omega dt = {2 * math.pi * f * dt:.3f}"


def verification_rows(params: PlantConfig) -> list[Row]:
    """The verification table for ``params``, judged (module docstring): static deflection and f1..f3
    for the clamped–clamped and the cantilever beam, the damping ratio of each mode (reported), and
    the axial stretch under 10 N against F l / (E A). The clamped-clamped sag and frequency rows also
    carry the analytic model's value (12 knot intervals)."""
    rows: list[Row] = []
    model = model_figures(params)
    reg = regime(params)
    dt = params.plant.timestep
    finite = finite_ea_reference(params)
    for cantilever in (False, True):
        case = "cantilever" if cantilever else "clamped-clamped"
        what = "tip" if cantilever else "midspan"
        if cantilever:
            out_of_range = (
                f"tip slope {reg.cantilever_tip_slope:.3g} rad > {CANTILEVER_SLOPE_MAX:g}: beyond linear theory"
                if reg.cantilever_tip_slope > CANTILEVER_SLOPE_MAX
                else ""
            )
            sag_why, sag_tol, f_why = out_of_range, TOLERANCE_PCT["sag"], out_of_range
        else:
            sag_why = (
                f"sag/thickness {reg.sag_over_thickness:.3g} > {LARGE_SAG_MAX:g}" if reg.name == "beyond range" else ""
            )
            sag_tol = TOLERANCE_PCT["sag"] if reg.name == "small sag" else LARGE_SAG_TOLERANCE_PCT
            f_why = "" if reg.name == "small sag" else f"sag/thickness {reg.sag_over_thickness:.3g}: {reg.name}"
        if params.gravity > 0:
            linear = exact_static(params, case)
            row = Row(
                case,
                f"static {what} sag [m]",
                linear,
                linear if cantilever else finite[f"static {what} sag [m]"],
                static_deflection(params, cantilever=cantilever),
                None if cantilever else model.get(f"static {what} sag [m]"),
            )
            rows.append(_judge(row, sag_tol, why_not=sag_why))
        exact = exact_frequencies(params, case)
        modes = modal_analysis(params, cantilever=cantilever)
        for n, (f, zeta) in enumerate(modes, start=1):
            key = f"f{n} [Hz]"
            ref = float(exact[n - 1]) if cantilever else finite[key]
            row = Row(
                case, key, float(exact[n - 1]), ref, f, None if cantilever else model[key], note=_frequency_note(f, dt)
            )
            rows.append(_judge(row, TOLERANCE_PCT[f"f{n}"], why_not=f_why))
            rows.append(
                Row(
                    case,
                    f"zeta{n} [-]",
                    None,
                    None,
                    zeta,
                    note="numerical damping of the discrete integrator (plus plant.beam_damping)",
                )
            )
    b = params.beam
    stretch = PULL_FORCE * b.length / (b.young * b.area)
    row = Row("clamped-clamped", f"axial stretch at {PULL_FORCE:g} N [m]", None, stretch, axial_stretch(params))
    rows.append(_judge(row, STRETCH_TOLERANCE_PCT))
    return rows


def passed(rows: list[Row]) -> bool:
    """True when no judged row failed."""
    return all(r.verdict != "FAIL" for r in rows)


def convergence_rows(params: PlantConfig, segments=(8, 16, 32), timestep: float = 1e-5) -> list[dict]:
    """Clamped–clamped static sag and f1..f3 errors (%, against the finite-E·A reference) for several
    segment counts at a small time step, so that the spatial discretisation error shows alone."""
    out = []
    for n in segments:
        plant = dataclasses.replace(params.plant, segments=n, timestep=timestep)
        p = dataclasses.replace(params, plant=plant)
        ref = finite_ea_reference(p)
        row = {"segments": n}
        if p.gravity > 0:
            row["sag_err_pct"] = 100 * (static_deflection(p) / ref["static midspan sag [m]"] - 1)
        for k, (f, _) in enumerate(modal_analysis(p), start=1):
            row[f"f{k}_err_pct"] = 100 * (f / ref[f"f{k} [Hz]"] - 1)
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
    from controllers.trajectory import Quintic, beam_to_joint_table
    from cooparm_mj.plant.view import Plant, hold_torque

    plant = Plant(params)
    view = plant.view
    q0 = np.array(params.arms.initial_beam_pose)
    dq = np.array([0.2, 0.0, math.radians(10.0)]) if carry else np.zeros(3)
    path = Quintic(q0, q0 + dq, duration)  # minimum jerk
    dt = params.plant.timestep
    worst = np.zeros(4)
    nstep = int(round(duration / dt))
    times = [k * dt for k in range(nstep)]
    # the path's joint references at every step, tabulated at once (equal to beam_to_joint per step)
    joint = beam_to_joint_table([path(t) for t in times], params, times)
    for k in range(nstep):
        tau = hold_torque(plant.model, plant.data, joint.phi[k], joint.dphi[k])
        plant.step(tau)
        dist, ang = view.grasp_violation()
        th = view.chord_frame().pose[2]
        w = view.wrist_wrenches()
        axial = 0.5 * abs((w[1, :2] - w[0, :2]) @ [math.cos(th), math.sin(th)])
        worst = np.maximum(worst, [dist, ang, abs(view.rod_length() - params.beam.length), axial])
    return tuple(float(w) for w in worst)


def extra_rows(params: PlantConfig, rows: list[Row]) -> list[Row]:
    """``rows`` plus the two-arm plant's grasp violation (judged: exact to ``GRASP_TOLERANCE``), rod
    stretch and axial force (reported), still and carrying. Raises ``ConfigError`` when the arms
    cannot hold the beam at the initial pose."""
    out = list(rows)
    for carry in (False, True):
        case = "two-arm carry" if carry else "two-arm hold"
        dist, ang, stretch, axial = _hold_and_carry(params, carry=carry)
        out.append(_judge(Row(case, "grasp violation [m]", None, 0.0, dist), GRASP_TOLERANCE))
        out.append(_judge(Row(case, "grasp angle error [rad]", None, 0.0, ang), GRASP_TOLERANCE))
        out.append(Row(case, "rod stretch |s - l| [m]", None, None, stretch))
        out.append(Row(case, "axial force in beam [N]", None, None, axial))
    return out
