"""The closed loop: MuJoCo plant at its physics step, observer and controller at the control rate,
zero-order hold between ticks.

At each tick k (t = k * control_dt) the observer samples the sensors, the estimator
(:mod:`controllers.estimation`, the scenario's ``[estimator]``) turns that measurement and the torque
applied over the previous tick into its estimate, the controller computes the torque from the
estimate and the reference (inverse kinematics of q_r,d(t)), and the plant steps
``substeps`` times with that torque held. The loop stops within one tick when the run diverges:
non-finite state, a MuJoCo warning, a grasp violation above ``GRASP_BOUND`` or a beam-pose error
above ``ERROR_BOUND``. A law, observer, estimator or plant hook that raises ends the run at that tick with
status ``"error"`` and the exception as its reason (one line; a law's names the controller), as
does a law that returns anything but six finite real torques. Every tick's signals are kept
(``Signals``) whatever happens.

The loop owns the torque limits, the state and the record: the controller is given read-only
copies of its context (torque limits, options) and of each measurement, and each reference sample
as a row of the run's reference table, which cannot be written (:mod:`controllers.laws.guard`),
and the torque is saturated against the loop's own copy of the plant's limits, so nothing a
controller writes can lift a limit or change what is recorded.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from controllers.errors import ConfigError, ControllerError
from controllers.estimation import make_estimator
from controllers.laws import ControlContext, Gains, gain_design_of, resolve
from controllers.laws import make as make_controller
from controllers.laws.guard import (
    ControllerOutputError,
    checked_output,
    read_only,
    read_only_context,
    read_only_measurement,
)
from controllers.model.closed_chain import ClosedChainModel, ModelScaling
from controllers.model.internal_force import internal_force
from controllers.trajectory import JointSample, beam_to_joint_table
from cooparm_mj.closedloop.scenario import Scenario
from cooparm_mj.plant import mj_warnings
from cooparm_mj.plant.observer import Observer
from cooparm_mj.plant.view import Plant, rod_arc_length

__all__ = [
    "build_loop",
    "design_gains",
    "ERROR_BOUND",
    "GRASP_BOUND",
    "prepare",
    "Prepared",
    "resolve_gains",
    "run_closed_loop",
    "RunResult",
    "Signals",
]

GRASP_BOUND = 1e-4  # m: a clamp this far off is no longer a rigid grasp
ERROR_BOUND = 0.5  # m or rad: a beam this far from its reference has been lost


class Signals:
    """Per-tick signals of a run, packed one tick per row of a single array (one write per tick);
    ``trimmed()`` returns each signal as its own array with the tick along axis 0 (SI units)."""

    def __init__(self, names: dict[str, tuple[int, ...]], n: int) -> None:
        self.columns: dict[str, tuple[slice, tuple[int, ...]]] = {}
        start = 0
        for name, shape in names.items():
            size = math.prod(shape)
            self.columns[name] = (slice(start, start + size), shape)
            start += size
        self.rows = np.full((n, start), np.nan)
        self.count = 0

    def append(self, parts) -> np.ndarray:
        """One tick: the signals ``parts`` (arrays, in the order of ``names``) concatenated, flattened,
        straight into the next row (no intermediate array); returns that row. A tick whose parts do
        not fit is not counted."""
        row = np.concatenate(parts, out=self.rows[self.count])
        self.count += 1
        return row

    def trimmed(self) -> dict[str, np.ndarray]:
        """The ticks recorded so far, one array per signal."""
        rows = self.rows[: self.count]
        return {k: rows[:, sl].reshape(-1, *shape) for k, (sl, shape) in self.columns.items()}


@dataclass
class RunResult:
    status: str  # "ok", "torque_saturated", "diverged", "interrupted", "error"
    reason: str
    diverged_at_s: float | None
    signals: dict[str, np.ndarray]
    wall_time_s: float
    sim_time_s: float
    controller: str
    gains: Gains
    mujoco_warnings: dict[str, int] = field(default_factory=dict)  # message -> count


def _sliding_record(signals: dict[str, np.ndarray], phi_b: np.ndarray, dt: float) -> None:
    """Fill ``outside_layer`` (some |r_i| > Phi_i) and ``sliding_ok`` (at such a tick, r_i rdot_i < 0
    for every component outside its layer, rdot by backward difference; NaN elsewhere and at the
    first tick), tick by tick, from the recorded r."""
    r = signals["r"]
    outside = np.abs(r) > phi_b
    any_out = np.any(outside, axis=1)
    ok = np.full(len(r), np.nan)
    if len(r) > 1:
        rdot = np.diff(r, axis=0) / dt
        held = np.all((r[1:] * rdot < 0) | ~outside[1:], axis=1)
        ok[1:] = np.where(any_out[1:], held.astype(float), np.nan)
    signals["outside_layer"][:] = np.where(np.arange(len(r)) > 0, any_out, False)
    signals["sliding_ok"][:] = ok


def design_gains(scenario: Scenario, model: ClosedChainModel, controller: str | None = None, *, with_bound=True):
    """The scenario's gains for ``controller`` (default the scenario's), with ``gamma = "design"``
    and ``layer_bandwidth`` resolved (see ``cooparm_mj.closedloop.scenario``) by the law's own
    design (the :class:`~controllers.laws.design.GainDesigner` its ``gain_design`` declares: the
    paper's for ``layer``, the torque-space law's, a user's, or none), and the law's guaranteed joint
    bound. The design samples the
    trajectory every 0.25 s."""
    from controllers.laws.design import designed_gains

    spec = controller if controller is not None else scenario.controller
    grid = np.arange(0.0, scenario.duration, 0.25)
    layer = scenario.controller_options.get("layer", "joint")
    kind = gain_design_of(spec)
    try:
        return designed_gains(
            kind, model, scenario.trajectory(), grid, dict(scenario.gains), layer=layer, with_bound=with_bound
        )
    except (ArithmeticError, np.linalg.LinAlgError) as exc:  # e.g. a mass matrix singular in floating point
        raise ConfigError(
            f"scenario {scenario.name!r}: gains.gamma = 'design' failed: the controller's model cannot be "
            f"evaluated for these parameters ({type(exc).__name__}: {exc}); expected a system it can represent"
        ) from None


def resolve_gains(scenario: Scenario, model: ClosedChainModel, controller: str | None = None) -> Gains:
    """The gains of :func:`design_gains` (``controller`` default the scenario's)."""
    return design_gains(scenario, model, controller, with_bound=False).gains


class Prepared(NamedTuple):
    """What :func:`prepare` made of a scenario without building the plant: the plant's parameters
    (start pose included), the controller's :class:`~controllers.laws.ControlContext` and the law."""

    params: Any
    context: ControlContext
    law: Any


def prepare(scenario: Scenario, *, controller: str | None = None) -> Prepared:
    """Everything about a run that can be refused, checked before the plant is built (the tables
    were checked when the scenario was made): the controller spec, the reach of the reference and of
    the start pose, the model, the gains (``gamma = "design"`` designed here) and the law itself."""
    spec = controller if controller is not None else scenario.controller
    resolve(spec)
    scenario.check_reachable()
    params = scenario.plant_params()
    model = ClosedChainModel(scenario.params, ModelScaling(**scenario.model))
    gains = resolve_gains(scenario, model, spec)
    limits = np.tile(params.arms.torque_limits, 2)
    context = ControlContext(
        model, gains, scenario.control_dt, limits, dict(scenario.controller_options), scenario.internal_force_spec
    )
    # the law gets read-only copies; the loop saturates against the plant's own limits (module docstring)
    return Prepared(params, context, make_controller(spec, read_only_context(context)))


def build_loop(
    scenario: Scenario, *, controller: str | None = None, seed: int = 0, plant_hook=None, prepared=None, stop=None
):
    """Plant, observer, estimator (the scenario's ``[estimator]``, made for this observer), controller,
    its :class:`~controllers.laws.ControlContext` (its model, gains, control step, torque limits and
    options) and the reference of ``scenario`` (not yet run), and the time (s from the start of
    settling) at which the plant diverged while it settled, or None.
    ``controller``: a controller spec (:mod:`controllers.laws.registry`) or factory; default the
    scenario's. ``prepared``: :func:`prepare`'s result, if already made.

    ``plant_hook`` (``cooparm_mj.experiments.mismatch.PlantHook``): plant-side effects the model does
    not know that act while it runs, ``on_step(plant, t)`` before each control tick's physics steps."""
    params, context, law = prepared if prepared is not None else prepare(scenario, controller=controller)
    plant = Plant(params)
    settle_failed = plant.settle(scenario.settle_time, stop=stop)  # a signal ends it within a step
    noise = scenario.noise
    observer = Observer(
        plant.view, context.model, noise=None if noise.is_zero else noise, delay_ticks=scenario.delay_ticks, seed=seed
    )
    estimator = make_estimator(
        scenario.estimator_kind,
        observer.estimator_context(context.model, scenario.control_dt, scenario.estimator_options),
    )
    return plant, observer, estimator, law, context, scenario.trajectory(), settle_failed


def _derived_signals(packed, times, ref_samples, ref_joint, length, setpoint=(0.0, 0.0, 0.0)) -> dict[str, np.ndarray]:
    """The run's signals (see ``run_closed_loop``) from the packed per-tick rows: the reference and
    time from the precomputed samples, ``e = phi_d - phi``, the ticks where the applied torque
    differs from the law's unsaturated one, the peak deflection and the rod's arc-length stretch
    from the recorded vertices, and the internal force ``f_int = (T, S, M)`` of the plant's two
    wrist wrenches in its chord frame (:func:`controllers.model.internal_force.internal_force`)
    beside its setpoint ``f_int_d``."""
    k = len(packed["phi"])
    wrenches = packed["wrenches"].reshape(k, 2, 3)
    phi_d = np.array([r.phi for r in ref_joint[:k]]).reshape(k, 6)
    tau = packed["tau"]
    return {
        "t": np.asarray(times[:k], dtype=float),
        "q_r": packed["q_r"],
        "dq_r": packed["dq_r"],
        "q_r_d": np.array([s.q for s in ref_samples[:k]]).reshape(k, 3),
        "dq_r_d": np.array([s.dq for s in ref_samples[:k]]).reshape(k, 3),
        "phi": packed["phi"],
        "phi_d": phi_d,
        "e": phi_d - packed["phi"],
        "r": packed["r"],
        "tau": tau,
        "tau_unsat": packed["tau_unsat"],
        "saturated": np.any(tau != packed["tau_unsat"], axis=1).astype(float),
        "q_f": packed["q_f"],
        "dq_f": packed["dq_f"],
        "f2": packed["f2"],
        "f_int": internal_force(wrenches[:, 0], wrenches[:, 1], packed["q_r"][:, 2], length),
        "f_int_d": np.tile(np.asarray(setpoint, dtype=float), (k, 1)),
        "sliding_ok": np.full(k, np.nan),
        "outside_layer": np.full(k, np.nan),
        "max_deflection": np.max(np.abs(packed["w"]), axis=1, initial=0.0),
        "grasp_violation": packed["grasp_violation"][:, 0],
        "rod_stretch": rod_arc_length(packed["rod_vertices"]) - length,
        # each jaw face's distance from the plane of motion (MuJoCo y): the middle of the rod edge
        # it clamps; zero in a planar plant, the held joints' servo deflection for a spatial arm
        "grasp_out_of_plane": _out_of_plane(packed["rod_vertices"]),
    }


def _out_of_plane(vertices: np.ndarray) -> np.ndarray:
    """(n, 2) |y| of the two jaw faces (middles of the first and last rod edges), m."""
    v = vertices.reshape(len(vertices), math.prod(vertices.shape[1:]) // 3, 3)  # no tick: (0, k, 3)
    return np.abs(np.stack([0.5 * (v[:, 0, 1] + v[:, 1, 1]), 0.5 * (v[:, -2, 1] + v[:, -1, 1])], axis=1))


def _tick_signals(n_flex: int, view, nticks: int) -> Signals:
    """What is written per tick (one packed row); everything else is derived after the loop."""
    shapes = {
        "q_r": (3,),
        "dq_r": (3,),
        "phi": (6,),
        "r": (6,),
        "tau_unsat": (6,),
        "tau": (6,),
        "q_f": (n_flex,),
        "dq_f": (n_flex,),
        "f2": (3,),
        "wrenches": (6,),
        "w": (len(view.layout.free_vertices),),
        "rod_vertices": (view.layout.nvert, 3),
        "grasp_violation": (1,),
    }
    return Signals(shapes, nticks)


def _reference_samples(reference, params, times: np.ndarray):
    """The reference is known in advance (as a planner's output would be): its beam-pose samples,
    their inverse kinematics (joint references, paper eq. 8, tabulated at once by
    :func:`~controllers.trajectory.beam_to_joint_table`, equal bit for bit to the per-sample
    :func:`~controllers.trajectory.beam_to_joint`) and the poses as lists, computed once before the
    loop. Each tick's joint sample is a row of one table that cannot be written (an array over an
    immutable buffer, :func:`controllers.laws.guard.read_only`), so the controller is handed it as
    it is: no copy per tick, and nothing it does can change what the loop records."""
    ref_samples = [reference(t) for t in times]
    table = beam_to_joint_table(ref_samples, params, times)
    phi, dphi, ddphi = (read_only(np.ascontiguousarray(x)) for x in table)
    ref_joint = [JointSample(phi[k], dphi[k], ddphi[k]) for k in range(len(ref_samples))]
    return ref_samples, ref_joint, [sample.q.tolist() for sample in ref_samples]


def _progress_bar(progress: bool | None, total: int, desc: str):
    """A tqdm bar when ``progress`` (default: when stderr is a terminal), else None."""
    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="tick", leave=False)


def _divergence(plant: Plant, row: np.ndarray, viol: float, pose_err: float) -> str:
    """Why the run has diverged at this tick, or "" when it has not. The row holds the state's images
    (encoders, vertices, deflections) and the torque: any non-finite value in the state or the law
    shows in its sum."""
    if not math.isfinite(row.sum()) or not plant.velocities_finite():
        return "non-finite state or torque"
    if plant.has_warnings():
        return f"MuJoCo warnings {plant.warnings()}"
    if viol > GRASP_BOUND:
        return f"grasp violation {viol:.3g} m > {GRASP_BOUND:g} m"
    if pose_err > ERROR_BOUND:
        return f"beam-pose error {pose_err:.3g} > {ERROR_BOUND:g}"
    return ""


def _settle_diverged(scenario, plant, model, law, context, t_fail: float) -> RunResult:
    """The result of a run whose plant diverged while it settled: no tick, every signal empty."""
    sig = _tick_signals(model.n_flex, plant.view, 0)
    signals = _derived_signals(sig.trimmed(), np.zeros(0), [], [], scenario.params.beam.length)
    return RunResult(
        status="diverged",
        reason=f"while settling, {t_fail:.4g} s after its start: {plant.divergence()}",
        diverged_at_s=t_fail - scenario.settle_time,
        signals=signals,
        wall_time_s=0.0,
        sim_time_s=0.0,
        controller=law.name,
        gains=context.gains,
    )


def run_closed_loop(
    scenario: Scenario,
    *,
    controller: str | None = None,
    seed: int = 0,
    on_tick: Callable[[float, Plant, Any, Any, Any, np.ndarray], None] | None = None,
    on_start: Callable[[Plant, ClosedChainModel], None] | None = None,
    progress: bool | None = None,
    plant_hook=None,
    stop: Any = None,
    prepared: Prepared | None = None,
) -> RunResult:
    """Run ``scenario`` to its end (or to divergence).

    MuJoCo's warnings are counted, not printed (:mod:`cooparm_mj.plant.mj_warnings`): the result's
    ``mujoco_warnings``. A plant that diverges while it settles gives a ``"diverged"`` result with no
    tick, at a negative ``diverged_at_s`` (before t = 0).

    Args:
        scenario: What to run.
        controller: A controller spec (:mod:`controllers.laws.registry`); default the scenario's.
        seed: Seed of the observer's noise.
        on_tick: Called after each control tick as ``on_tick(t, plant, meas, ref, out, q_r_d)``.
        on_start: Called once as ``on_start(plant, model)``, with the settled plant and the controller's
            own model, before the first tick.
        progress: Show a progress bar (None: when stderr is a terminal).
        plant_hook (PlantHook | None): An object whose hooks act on the plant between ticks (pushes, friction).
        stop: An object whose ``reason`` (a string) becomes non-empty to end the run at the next tick
            with status ``"interrupted"`` (:func:`cooparm_mj.closedloop.interrupt.stop_on_signals`).
        prepared: :func:`prepare`'s result for this scenario, if already made.

    Returns:
        The run's status, reason, every tick's signals, timings and the resolved gains.

    Raises:
        ConfigError: Before any work, for a controller, gains or scenario that cannot run.
    """
    with mj_warnings.counting() as warned:
        result = _run(scenario, controller, seed, on_tick, on_start, progress, plant_hook, stop, prepared)
    result.mujoco_warnings = warned.summary()
    return result


def _one_line(exc: BaseException) -> str:
    """An exception as one line: its type and the first line of its message."""
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text.splitlines()[0] if text else ''}".rstrip(": ")


class _LawError(ControllerError):
    """The controller raised, or returned no torque, at a tick: one line that names it."""

    def __init__(self, name: str, exc: BaseException) -> None:
        what = "returned" if isinstance(exc, ControllerOutputError) else "raised"
        detail = str(exc).strip().splitlines()[0] if isinstance(exc, ControllerOutputError) else _one_line(exc)
        super().__init__(f"controller {name!r} {what} {detail}")


def _run(scenario, controller, seed, on_tick, on_start, progress, plant_hook, stop, prepared) -> RunResult:
    plant, observer, estimator, law, context, reference, settle_failed = build_loop(
        scenario, controller=controller, seed=seed, plant_hook=plant_hook, prepared=prepared, stop=stop
    )
    model = context.model
    if on_start is not None:
        on_start(plant, model)
    if settle_failed is not None:
        return _settle_diverged(scenario, plant, model, law, context, settle_failed)
    on_step = plant_hook.on_step if plant_hook is not None and plant_hook.active else None
    nsub = scenario.substeps
    dt = scenario.control_dt
    nticks = int(math.floor(scenario.duration / dt + 1e-9)) + 1
    view = plant.view
    sig = _tick_signals(model.n_flex, view, nticks)
    times = np.arange(nticks) * dt
    ref_samples, ref_joint, ref_pose = _reference_samples(reference, scenario.params, times)
    # the law's boundary layer, if it has one: outside it the sliding condition is recorded
    phi_b = np.asarray(getattr(law, "layer_width", np.zeros(6)), dtype=float)
    lam = context.gains.vector("lam")
    limits = np.tile(plant.params.arms.torque_limits, 2).astype(float)  # the loop's own, never handed out
    lower = -limits
    bar = _progress_bar(progress, nticks, f"{scenario.name}/{law.name}")
    status, reason, t_div = "ok", "", None
    rod_vertices = view.rod_vertices
    t0 = time.perf_counter()
    k = 0
    tau = None  # the torque applied over the previous tick, which the estimator needs
    try:
        for k in range(nticks):
            t = times[k]
            snap = plant.tick_snapshot = view.beam_snapshot()
            meas = estimator.update(observer.measure(snap), tau)
            ref = ref_joint[k]
            try:
                out = checked_output(law.compute(t, read_only_measurement(meas), ref), meas, ref, lam)
            except Exception as exc:
                raise _LawError(law.name, exc) from exc
            tau = np.minimum(np.maximum(out.tau, lower), limits)  # the motors' limits
            frame = snap.frame
            viol = snap.grasp_violation[0]
            row = sig.append(
                (
                    frame.pose,
                    frame.velocity,
                    meas.phi,
                    out.r,
                    out.tau_unsat,
                    tau,
                    meas.q_f,
                    meas.dq_f,
                    meas.f2,
                    snap.wrenches.ravel(),
                    snap.w,
                    rod_vertices().ravel(),
                    (viol,),
                )
            )
            if on_tick is not None:
                on_tick(t, plant, meas, ref, out._replace(tau=tau), ref_samples[k].q)
            px, py, th = frame.pose.tolist()
            qx, qy, qth = ref_pose[k]
            pose_err = max(abs(px - qx), abs(py - qy), abs(th - qth))
            reason = _divergence(plant, row, viol, pose_err)
            if reason:
                status, t_div = "diverged", t
                break
            if stop is not None and stop.reason:
                status, reason = "interrupted", f"{stop.reason} at t = {t:.4g} s"
                break
            plant.tick_snapshot = None  # the hooks below may change the state
            if k < nticks - 1:
                if on_step is not None:
                    on_step(plant, t)
                plant.step(tau, nsub)
            if bar is not None:
                bar.update(1)
    except _LawError as exc:  # the law raised or returned no torque: the run ends here, what ran is kept
        status, t_div = "error", float(times[k])
        reason = f"{exc} (at t = {times[k]:.4g} s)"
    except Exception as exc:  # the observer or a hook raised: likewise
        status, t_div = "error", float(times[k])
        reason = f"{_one_line(exc)} (at t = {times[k]:.4g} s)"
    wall = time.perf_counter() - t0
    plant.tick_snapshot = None
    if bar is not None:
        bar.close()
    signals = _derived_signals(
        sig.trimmed(), times, ref_samples, ref_joint, scenario.params.beam.length, context.internal_force.setpoint
    )
    _sliding_record(signals, phi_b, dt)
    if status == "ok" and np.nanmax(signals["saturated"], initial=0.0) > 0:
        status, reason = "torque_saturated", "the torque limits were reached (torques saturated and recorded)"
    return RunResult(
        status=status,
        reason=reason,
        diverged_at_s=t_div,
        signals=signals,
        wall_time_s=wall,
        sim_time_s=float(signals["t"][-1]) if len(signals["t"]) else 0.0,
        controller=law.name,
        gains=context.gains,
    )
