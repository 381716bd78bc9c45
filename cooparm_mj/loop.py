"""The closed loop: MuJoCo plant at its physics step, observer and controller at the control rate,
zero-order hold between ticks.

At each tick k (t = k * control_dt) the observer samples the sensors, the controller computes the
torque from the measurement and the reference (inverse kinematics of q_r,d(t)), and the plant steps
``substeps`` times with that torque held. The loop stops within one tick when the run diverges:
non-finite state, a MuJoCo warning, a grasp violation above ``GRASP_BOUND`` or a beam-pose error
above ``ERROR_BOUND``. Every tick's signals are kept (``Signals``) whatever happens.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.closed_chain import ClosedChainModel, ModelScaling
from controllers.params import ConfigError
from controllers.smc import Gains, make_controller
from controllers.trajectory import beam_to_joint
from cooparm_mj.observer import NoiseSpec, Observer
from cooparm_mj.physics import Plant
from cooparm_mj.plant import build_spec
from cooparm_mj.scenario import Scenario

GRASP_BOUND = 1e-4  # m: a clamp this far off is no longer a rigid grasp
ERROR_BOUND = 0.5  # m or rad: a beam this far from its reference has been lost


@dataclass
class Signals:
    """Per-tick signals of a run, each an array with the tick along axis 0 (SI units)."""

    names: dict[str, tuple[int, ...]]
    n: int
    data: dict[str, np.ndarray] = field(default_factory=dict)
    count: int = 0

    def __post_init__(self) -> None:
        for name, shape in self.names.items():
            self.data[name] = np.full((self.n, *shape), np.nan)

    def append(self, **values: Any) -> None:
        k = self.count
        for name, v in values.items():
            self.data[name][k] = v
        self.count += 1

    def trimmed(self) -> dict[str, np.ndarray]:
        """The ticks recorded so far."""
        return {k: v[: self.count] for k, v in self.data.items()}


@dataclass
class RunResult:
    status: str  # "ok", "torque_saturated", "diverged"
    reason: str
    diverged_at_s: float | None
    signals: dict[str, np.ndarray]
    wall_time_s: float
    sim_time_s: float
    controller: str
    gains: Gains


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


def resolve_gains(scenario: Scenario, model: ClosedChainModel) -> Gains:
    """The scenario's gains, with ``gamma = "design"`` and ``layer_bandwidth`` resolved (see
    ``cooparm_mj.scenario``). The design samples the trajectory every 0.25 s."""
    cfg = dict(scenario.gains)
    bandwidth = cfg.pop("layer_bandwidth", None)
    if isinstance(cfg.get("gamma"), str):
        if cfg["gamma"] != "design":
            raise ConfigError(f'gains.gamma = {cfg["gamma"]!r}: expected numbers or "design"')
        from controllers.gains import design_gamma

        grid = np.arange(0.0, scenario.duration, 0.25)
        cfg["gamma"] = design_gamma(model, scenario.trajectory(), grid, lam=cfg.get("lam", 20.0)).gamma
    if bandwidth is not None:
        if not (isinstance(bandwidth, (int, float)) and bandwidth > 0):
            raise ConfigError(f"gains.layer_bandwidth = {bandwidth!r}: expected a positive rate in 1/s")
        cfg["phi"] = np.broadcast_to(np.asarray(cfg.get("gamma", 10.0), dtype=float), (6,)) / bandwidth
    return Gains(**{k: (tuple(np.atleast_1d(v).tolist()) if not np.isscalar(v) else v) for k, v in cfg.items()})


def build_loop(scenario: Scenario, *, controller: str | None = None, seed: int = 0, plant_hook=None):
    """Plant, observer, controller, model and reference of ``scenario`` (not yet run).

    ``plant_hook`` (``cooparm_mj.mismatch.PlantHook``): plant-side effects the model does not know,
    applied by ``edit_spec(spec, params)`` before the plant is compiled and ``on_step(plant, t)``
    before each control tick's physics steps."""
    scenario.check_reachable()
    params = scenario.plant_params()
    if plant_hook is not None and plant_hook.active:
        spec = build_spec(params)
        plant_hook.edit_spec(spec, params)
        plant = Plant(params, model=spec.compile())
    else:
        plant = Plant(params)
    plant.settle(scenario.settle_time)
    try:
        scaling = ModelScaling(**scenario.model)
    except TypeError as exc:
        raise ConfigError(f"scenario [model]: {exc}") from None
    model = ClosedChainModel(scenario.params, scaling)
    obs_cfg = dict(scenario.observer)
    delay = obs_cfg.pop("delay_ticks", 0)
    try:
        noise = NoiseSpec(**obs_cfg) if obs_cfg else None
        observer = Observer(plant.view, model, noise=noise, delay_ticks=delay, seed=seed)
        gains = resolve_gains(scenario, model)
    except TypeError as exc:
        raise ConfigError(f"scenario [observer] or [gains]: {exc}") from None
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    name = controller or scenario.controller
    try:
        law = make_controller(name, model, gains=gains, **scenario.controller_options)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    return plant, observer, law, model, scenario.trajectory()


def run_closed_loop(
    scenario: Scenario,
    *,
    controller: str | None = None,
    seed: int = 0,
    on_tick: Callable[[float, Plant, Any, Any, Any, np.ndarray], None] | None = None,
    progress: bool | None = None,
    plant_hook=None,
) -> RunResult:
    """Run ``scenario`` to its end (or to divergence). ``on_tick(t, plant, meas, ref, out, q_r_d)`` is
    called after each control tick (for logging)."""
    plant, observer, law, model, reference = build_loop(
        scenario, controller=controller, seed=seed, plant_hook=plant_hook
    )
    on_step = plant_hook.on_step if plant_hook is not None and plant_hook.active else None
    nsub = scenario.substeps
    dt = scenario.control_dt
    nticks = int(math.floor(scenario.duration / dt + 1e-9)) + 1
    n = model.n_flex
    sig = Signals(
        {
            "t": (),
            "q_r": (3,),
            "dq_r": (3,),
            "q_r_d": (3,),
            "dq_r_d": (3,),
            "phi": (6,),
            "phi_d": (6,),
            "e": (6,),
            "r": (6,),
            "tau": (6,),
            "tau_unsat": (6,),
            "saturated": (),
            "q_f": (n,),
            "dq_f": (n,),
            "f2": (3,),
            "sliding_ok": (),
            "outside_layer": (),
            "max_deflection": (),
            "grasp_violation": (),
            "rod_stretch": (),
        },
        nticks,
    )
    view = plant.view
    # The reference is known in advance (as a planner's output would be): its samples and their
    # inverse kinematics are computed once, before the loop.
    times = np.arange(nticks) * dt
    ref_samples = [reference(t) for t in times]
    ref_joint = [beam_to_joint(q, scenario.params, t=t) for q, t in zip(ref_samples, times, strict=True)]
    phi_b = law.gains.vector("phi") if law.name in ("smc-sat",) else np.zeros(6)
    if progress is None:
        progress = sys.stderr.isatty()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=nticks, desc=f"{scenario.name}/{law.name}", unit="tick", leave=False)
    status, reason, t_div = "ok", "", None
    D = sig.data
    view_has_warnings = plant.has_warnings
    length = scenario.params.beam.length
    t0 = time.perf_counter()
    for k in range(nticks):
        t = times[k]
        snap = view.beam_snapshot()
        meas = observer.measure(snap)
        ref = ref_joint[k]
        out = law.compute(t, meas, ref)
        frame, w = snap.frame, snap.w
        viol, _ = view.grasp_violation(snap.grasp_poses)
        sample = ref_samples[k]
        D["t"][k] = t
        D["q_r"][k] = frame.pose
        D["dq_r"][k] = frame.velocity
        D["q_r_d"][k] = sample.q
        D["dq_r_d"][k] = sample.dq
        D["phi"][k] = meas.phi
        D["phi_d"][k] = ref.phi
        D["e"][k] = out.e
        D["r"][k] = out.r
        D["tau"][k] = out.tau
        D["tau_unsat"][k] = out.tau_unsat
        D["saturated"][k] = out.saturated
        D["q_f"][k] = meas.q_f
        D["dq_f"][k] = meas.dq_f
        D["f2"][k] = meas.f2
        D["max_deflection"][k] = np.max(np.abs(w))
        D["grasp_violation"][k] = viol
        D["rod_stretch"][k] = view.rod_length() - length
        sig.count = k + 1
        if on_tick is not None:
            on_tick(t, plant, meas, ref, out, sample.q)
        pose_err = np.abs(frame.pose - sample.q)
        if not np.all(np.isfinite(plant.data.qpos)) or not np.all(np.isfinite(out.tau)):
            status, reason, t_div = "diverged", "non-finite state or torque", t
        elif view_has_warnings():
            status, reason, t_div = "diverged", f"MuJoCo warnings {plant.warnings()}", t
        elif viol > GRASP_BOUND:
            status, reason, t_div = "diverged", f"grasp violation {viol:.3g} m > {GRASP_BOUND:g} m", t
        elif np.max(pose_err) > ERROR_BOUND:
            status, reason, t_div = "diverged", f"beam-pose error {np.max(pose_err):.3g} > {ERROR_BOUND:g}", t
        if status == "diverged":
            break
        if k < nticks - 1:
            if on_step is not None:
                on_step(plant, t)
            plant.step(out.tau, nsub)
        if bar is not None:
            bar.update(1)
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    signals = sig.trimmed()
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
        gains=law.gains,
    )
