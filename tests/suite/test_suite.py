"""The dm_control environment (cooparm_mj.suite): the dm_env contract for every task, seeding,
bad input, the physics accessors, rewards of the baselines, rendering."""

import math
import pickle

import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from cooparm_mj import suite
from cooparm_mj.plant.builder import holding_torques
from cooparm_mj.plant.params import preset_names
from cooparm_mj.plant.view import PlantView
from cooparm_mj.suite import policies

FAST = {"preset": "fast"}
SHORT = 0.05  # s: 50 control steps, enough for the contract tests


def _env(task="track", *, preset="fast", **task_kwargs):
    """The task on the fast plant at 1 ms control steps (the fast preset's own default is 20 ms)."""
    task_kwargs.setdefault("time_limit", SHORT)
    task_kwargs.setdefault("control_timestep", 1e-3)
    return suite.load(task, preset=preset, task_kwargs=task_kwargs)


def _episode(env, actions):
    """Observations and rewards of one episode driven by ``actions`` (cycled)."""
    ts = env.reset()
    obs, rew = [ts.observation], []
    k = 0
    while not ts.last():
        ts = env.step(actions[k % len(actions)])
        obs.append(ts.observation)
        rew.append(ts.reward)
        k += 1
    return obs, rew


# ------------------------------------------------------------------------ dm_env contract
def _contract_case(task_name):
    class Case(test_utils.EnvironmentTestMixin, absltest.TestCase):
        def make_object_under_test(self):
            return _env(task_name, random=0)

        def make_action_sequence(self):
            rng = np.random.default_rng(0)
            for _ in range(int(SHORT / 1e-3) + 5):  # runs past one episode end
                yield rng.uniform(-0.3, 0.3, 6)

    Case.__name__ = Case.__qualname__ = f"TestContract_{task_name}"
    return Case


for _name in suite.TASKS:
    globals()[f"TestContract_{_name}"] = _contract_case(_name)


def test_tasks_listed():
    assert suite.TASKS == ("track", "carry", "hold")
    assert suite.ALL_TASKS == tuple(("cooparm", t) for t in suite.TASKS)


@pytest.mark.parametrize("task", suite.TASKS)
def test_spec_and_observation(task):
    env = _env(task, random=0)
    spec = env.action_spec()
    assert spec.shape == (6,) and np.all(spec.minimum == -1) and np.all(spec.maximum == 1)
    ts = env.reset()
    obs = ts.observation
    common = ["joint_angles", "joint_velocities", "beam_pose", "beam_velocity", "q_f", "dq_f", "wrist_wrenches"]
    target = ["reference", "reference_velocity"] if task == "track" else ["goal"]
    assert list(obs) == [*common, *target, "time_remaining"]
    assert obs["wrist_wrenches"].shape == (2, 3)
    assert obs["time_remaining"][0] == pytest.approx(SHORT)
    # the plant starts at rest with a straight beam at the seeded start pose, within the offset box
    # around the preset's initial pose
    np.testing.assert_allclose(obs["beam_pose"], env.task.start_pose, atol=1e-9)
    offset = np.abs(env.task.start_pose - env.physics.params.arms.initial_beam_pose)
    assert np.all(offset <= np.array(suite.cooparm._tasks.INITIAL_OFFSET)) and np.all(offset > 0)
    np.testing.assert_allclose(obs["joint_velocities"], 0.0, atol=1e-12)
    np.testing.assert_allclose(obs["q_f"], 0.0, atol=1e-9)  # a rigidly moved straight beam
    # the flexible coordinates are the observer's, the one a controller would use
    np.testing.assert_array_equal(obs["q_f"], env.task.measurement.q_f)
    assert obs["q_f"].shape == (env.task.model.n_flex,)


@pytest.mark.parametrize("task", suite.TASKS)
@pytest.mark.parametrize("flat", [False, True])
def test_observation_spec_before_reset(task, flat):
    env = suite.load(
        task,
        preset="fast",
        task_kwargs={"time_limit": SHORT, "random": 0},
        environment_kwargs={"flat_observation": flat},
    )
    spec = env.observation_spec()  # before any reset
    ts = env.reset()
    assert list(spec) == list(ts.observation)
    for key, s in spec.items():
        s.validate(ts.observation[key])
    if flat:
        assert list(spec) == ["observations"]


def test_episode_length_and_control_step():
    env = _env("hold", random=0, time_limit=0.02, control_timestep=2e-3)
    assert env.control_timestep() == pytest.approx(2e-3)
    _, rewards = _episode(env, [np.zeros(6)])
    assert len(rewards) == 10
    assert env.physics.time() == pytest.approx(0.02)
    paper = suite.load("hold", preset="paper", task_kwargs={"time_limit": 0.003})
    assert paper.control_timestep() == pytest.approx(1e-3)  # 10 physics steps of 0.1 ms
    _, rewards = _episode(paper, [np.zeros(6)])
    assert len(rewards) == 3 and paper.physics.time() == pytest.approx(0.003)
    # without control_timestep the environment takes the preset's: 20 ms (20 physics steps) at fast
    fast = suite.load("hold", preset="fast", task_kwargs={"time_limit": 0.1})
    assert fast.control_timestep() == pytest.approx(fast.physics.params.plant.control_timestep) == pytest.approx(0.02)
    _, rewards = _episode(fast, [np.zeros(6)])
    assert len(rewards) == 5 and fast.physics.time() == pytest.approx(0.1)


def test_action_scales_to_torque_limits():
    env = _env("track", random=0)
    env.reset()
    a = np.array([1.0, -1.0, 0.5, -0.5, 0.25, 0.0])
    env.step(a)
    limits = np.tile(env.physics.params.arms.torque_limits, 2)
    np.testing.assert_allclose(env.physics.data.ctrl, a * limits)


# ---------------------------------------------------------------------------------- seeding
@pytest.mark.parametrize("task", suite.TASKS)
def test_same_seed_same_episode_different_seed_different(task):
    actions = list(np.random.default_rng(1).uniform(-0.2, 0.2, (7, 6)))
    kw = {"time_limit": 0.03}
    if task == "hold":
        kw.update(push_duration=0.01)  # pushes fall inside the short episode
    a_obs, a_rew = _episode(_env(task, random=7, **kw), actions)
    b_obs, b_rew = _episode(_env(task, random=7, **kw), actions)
    assert a_rew == b_rew
    for x, y in zip(a_obs, b_obs, strict=True):
        for key in x:
            np.testing.assert_array_equal(x[key], y[key], err_msg=key)
    c_obs, c_rew = _episode(_env(task, random=8, **kw), actions)
    key = {"track": "reference", "carry": "goal", "hold": "beam_pose"}[task]
    assert any(not np.array_equal(x[key], y[key]) for x, y in zip(a_obs, c_obs, strict=True))


@pytest.mark.parametrize("task", suite.TASKS)
def test_seeds_differ_from_the_first_step(task):
    first = [_env(task, random=seed).reset().observation for seed in (7, 8)]
    for key in ("joint_angles", "beam_pose"):
        assert np.abs(first[0][key] - first[1][key]).max() > 1e-4, key
    nominal = _env(task, random=7, initial_offset=(0, 0, 0)).reset().observation
    np.testing.assert_allclose(nominal["beam_pose"], (0.0, 2.0, 0.0), atol=1e-9)


@pytest.mark.parametrize("task", suite.TASKS)
def test_random_actions_lose_the_beam_and_end_early_with_discount_zero(task):
    # the fast preset at its own 20 ms step: 100 steps in a 2 s episode
    env = suite.load(task, preset="fast", task_kwargs={"random": 0})
    rng = np.random.default_rng(0)
    ts, steps = env.reset(), 0
    while not ts.last():
        ts = env.step(rng.uniform(-1.0, 1.0, 6))
        steps += 1
    assert ts.discount == 0.0 and steps < env.task.n_steps == 100
    assert env.task.termination_reason
    # the same seed under a controller that holds the beam runs to the time limit with discount 1 (at
    # the 1 ms step the project's controllers are designed for; at 20 ms pd's gains saturate it)
    env = suite.load(task, preset="fast", task_kwargs={"random": 0, "control_timestep": 1e-3, "time_limit": 0.5})
    policy = policies.make_policy("pd", env)
    ts = env.reset()
    while not ts.last():
        ts = env.step(policy(ts))
    assert ts.discount == 1.0 and env.task.termination_reason is None


def test_termination_limits():
    from cooparm_mj.suite.tasks import LOST_ERROR, SATURATION_TIME

    env = _env("hold", random=0, time_limit=1.0, control_timestep=1e-2, initial_offset=(0, 0, 0))
    env.reset()
    # an action held at its bound is a lost beam after SATURATION_TIME, not before (the task's rule
    # alone, on a plant at rest: with physics steps in between a wrist at full torque loses it sooner)
    held = np.array([0.0, 0.0, 1.0, 0.0, 0.0, -0.2])
    n = int(round(SATURATION_TIME / 1e-2))
    for _ in range(n - 1):
        env.task.before_step(held, env.physics)
        assert env.task.lost(env.physics) == ""
    env.task.before_step(held, env.physics)
    assert "bound for 0.2 s" in env.task.lost(env.physics)
    env.task.before_step(np.zeros(6), env.physics)  # a step off the bound resets the count
    assert env.task.lost(env.physics) == ""
    # a beam placed beyond LOST_ERROR from the goal is lost at once
    env.reset()
    env.physics.view.place_beam(env.task.goal + [0.0, 1.2 * LOST_ERROR, 0.0])
    env.physics.forward()
    assert env.task.lost(env.physics).startswith("jaw-face error")
    # terminate=False never ends early
    env = _env("hold", random=0, time_limit=0.3, control_timestep=1e-2, terminate=False)
    _, rewards = _episode(env, [held])
    assert len(rewards) == 30


def test_successive_episodes_differ():
    env = _env("carry", random=3)
    goals = [env.reset().observation["goal"] for _ in range(3)]
    assert not np.array_equal(goals[0], goals[1]) and not np.array_equal(goals[1], goals[2])


def test_hold_pushes_a_vertex():
    env = _env("hold", random=2, n_pushes=1, push_force=(10.0, 10.0), push_duration=0.05, time_limit=0.1)
    env.reset()
    push = env.task.pushes[0]
    applied = []
    for _ in range(100):
        env.step(np.zeros(6))
        applied.append(np.linalg.norm(env.physics.data.xfrc_applied[:, [0, 2]], axis=1).sum())
    applied = np.array(applied)
    assert applied.max() == pytest.approx(10.0)
    assert np.sum(applied > 0) in (49, 50, 51)  # 50 ms at 1 ms control steps
    assert push.vertex in env.physics.free_vertices()


def test_track_references_stay_in_the_box():
    env = _env("track", random=0, time_limit=2.0)
    box = np.array(suite.cooparm._tasks.BOX)
    q0 = np.asarray(env.physics.params.arms.initial_beam_pose)
    for _ in range(6):
        env.reset()
        q = np.array([env.task.reference(t).q for t in np.linspace(0, 2.0, 201)])
        assert np.all(np.abs(q - q0) <= box + 1e-12)
        s0 = env.task.reference(0.0)
        np.testing.assert_allclose(s0.q, q0, atol=1e-12)
        np.testing.assert_allclose(s0.dq, 0.0, atol=1e-12)


@pytest.mark.parametrize("task", ["track", "carry", "hold"])
def test_observed_reference_is_the_reference_at_the_sensed_time(task):
    """The episode's tabulated references are the task's ``reference(t)`` at the time the
    observation describes (``physics.sensed_time()``), step after step; a physics stepped by hand
    between control steps falls back to evaluating the reference anew."""
    env = _env(task, random=3, time_limit=0.2)
    ts = env.reset()
    physics = env.physics
    action = np.clip(holding_torques(physics.model.ptr, physics.data.ptr) / physics.torque_limits(), -1, 1)
    moved = 0.0
    for k in range(120):  # into the move: the reference changes by far more than 1e-12 per physics step
        t = env.physics.sensed_time()
        got, want = env.task.current_reference(env.physics), env.task.reference(t)
        np.testing.assert_allclose(got.q, want.q, rtol=0, atol=1e-12, err_msg=f"step {k}")
        np.testing.assert_allclose(got.dq, want.dq, rtol=0, atol=1e-12, err_msg=f"step {k}")
        if task == "track":
            np.testing.assert_array_equal(ts.observation["reference"], got.q)
        moved = max(moved, float(np.abs(env.task.reference(t + physics.timestep()).q - want.q).max()))
        ts = env.step(action)
        assert not ts.last(), env.task.termination_reason
    if task != "hold":
        assert moved > 1e-9  # so the comparisons above tell the sensed time from its neighbours
    env.physics.step(3)  # off the control grid
    t = env.physics.sensed_time()
    np.testing.assert_allclose(env.task.current_reference(env.physics).q, env.task.reference(t).q, atol=1e-12)


# -------------------------------------------------------------------------------- bad input
def test_unknown_task_or_preset():
    with pytest.raises(ValueError, match=r"task 'swing' is unknown.*\['track', 'carry', 'hold'"):
        suite.load("swing")
    with pytest.raises(ValueError, match=rf"preset 'slow' is unknown.*{preset_names()!r}".replace("[", r"\[")):
        suite.load("track", preset="slow")
    with pytest.raises(ValueError, match="trajectory 'spiral' is unknown"):
        _env("track", trajectory="spiral")


def test_control_timestep_must_be_a_multiple():
    msg = r"control timestep 0.0015 s is not a multiple of the physics timestep 0.001 s"
    with pytest.raises(ValueError, match=msg):
        _env("track", control_timestep=1.5e-3)
    with pytest.raises(ValueError, match="time_limit"):
        _env("track", time_limit=-1.0)


@pytest.mark.parametrize("delay", [-1, 1.5, True, "2"])
def test_a_bad_delay_is_refused_when_the_environment_is_made(delay):
    """Not later, at the first reset: suite.load itself names the value and what was expected."""
    with pytest.raises(ValueError, match=f"delay_ticks = {delay!r}: expected a non-negative integer"):
        suite.load("track", preset="fast", task_kwargs={"delay_ticks": delay})


@pytest.mark.parametrize(
    "action, what",
    [
        (np.zeros(5), r"shape \(5,\)"),
        (np.zeros((2, 3)), r"shape \(2, 3\)"),
        (np.array([0, 0, 1.01, 0, 0, 0]), "outside the bounds"),
        (np.array([0, 0, 0, -2, 0, 0]), "outside the bounds"),
        (np.array([0, 0, np.nan, 0, 0, 0]), "not finite"),
        (np.array([0, 0, np.inf, 0, 0, 0]), "not finite"),
        (["a"] * 6, "not real numbers"),
        (np.full(6, 0.1 + 0.1j), "not real numbers"),  # not its real part silently
        ([True] * 6, "not real numbers"),  # booleans are not numbers
    ],
)
def test_bad_action_is_an_error(action, what):
    env = _env("track", random=0)
    env.reset()
    ctrl = env.physics.data.ctrl.copy()
    expected = r"expected shape \(6,\) with finite values in \[-1.0, 1.0\]"
    with pytest.raises(ValueError, match=rf"{what}.*{expected}"):
        env.step(action)
    np.testing.assert_array_equal(env.physics.data.ctrl, ctrl)  # nothing was applied


# --------------------------------------------------------------------------------- physics
def test_physics_delegates_to_plant_view():
    env = _env("track", random=0)
    env.reset()
    ph = env.physics
    assert isinstance(ph.view, PlantView)
    assert ph.view.model is ph.model.ptr and ph.view.data is ph.data.ptr
    env.step(np.zeros(6))
    fresh = PlantView(ph.model.ptr, ph.data.ptr, ph.params)
    np.testing.assert_array_equal(ph.beam_pose(), fresh.chord_frame().pose)
    np.testing.assert_array_equal(ph.wrist_wrenches(), fresh.wrist_wrenches())
    np.testing.assert_array_equal(ph.joint_angles(), fresh.joint_angles())
    assert ph.sensed_time() == pytest.approx(ph.time() - ph.timestep())


def test_physics_copy_and_pickle():
    env = _env("track", random=0)
    env.reset()
    env.step(np.full(6, 0.1))
    ph = env.physics
    for other in (ph.copy(), pickle.loads(pickle.dumps(ph))):
        assert other.view.data is other.data.ptr and other.view.data is not ph.data.ptr
        np.testing.assert_array_equal(other.data.qpos, ph.data.qpos)
        # dm_control runs mj_forward on the copy: its sensors describe the current state
        np.testing.assert_array_equal(other.joint_angles(), ph.data.qpos[other.view.layout.qpos_arm])


def test_model_is_the_compiled_plant():
    from cooparm_mj.plant.builder import build_model

    env = suite.load("track", preset="paper", task_kwargs={"time_limit": SHORT})
    ref = build_model(env.physics.params)
    np.testing.assert_array_equal(env.physics.model.ptr.body_mass, ref.body_mass)  # full precision
    np.testing.assert_array_equal(env.physics.model.ptr.qpos0, ref.qpos0)
    assert env.physics.timestep() == ref.opt.timestep


# ---------------------------------------------------------------------------------- rewards
@pytest.mark.slow
def test_zero_torque_scores_low_on_track():
    env = suite.load("track", preset="paper", task_kwargs={"random": 0})
    stats = [policies.run_episode(env, policies.zero_policy) for _ in range(2)]
    assert all(0.0 <= s["mean_reward"] < 0.1 for s in stats), stats


@pytest.mark.slow
def test_smc_sat_scores_high_on_track():
    env = suite.load("track", preset="paper", task_kwargs={"random": 0})
    policy = policies.make_policy("smc-sat", env)
    stats = [policies.run_episode(env, policy) for _ in range(2)]
    assert all(s["mean_reward"] > 0.9 for s in stats), stats


@pytest.mark.parametrize("task", suite.TASKS)
def test_controller_policies_act_within_spec(task):
    env = _env(task, random=0, time_limit=0.02)
    spec = env.action_spec()
    for name in policies.BASELINE_POLICIES[1:]:
        policy = policies.make_policy(name, env)
        ts = env.reset()
        while not ts.last():
            action = policy(ts)
            spec.validate(action)
            ts = env.step(action)
            assert 0.0 <= ts.reward <= 1.0


def test_unknown_policy():
    with pytest.raises(ValueError, match=r"controller 'lqr' is unknown.*'smc-sat'"):
        policies.make_policy("lqr", _env())


# -------------------------------------------------------------------------------- rendering
def _gl_unavailable() -> str:
    """Why rendering cannot work here, or '' when an OpenGL context can be made."""
    from dm_control import _render

    if _render.BACKEND is None:
        return "no OpenGL backend (set MUJOCO_GL=egl or osmesa with its library installed)"
    try:
        ctx = _render.Renderer(max_width=32, max_height=32)
    except Exception as exc:  # noqa: BLE001 - any failure to make a GL context means no rendering
        return f"MUJOCO_GL={_render.BACKEND} cannot create a context: {exc}"
    ctx.free()
    return ""


def test_render():
    reason = _gl_unavailable()
    if reason:
        pytest.skip(reason)
    env = _env("track", random=0)
    env.reset()
    img = env.physics.render(height=60, width=80)
    assert img.shape == (60, 80, 3) and img.dtype == np.uint8
    assert img.std() > 0  # not a blank frame


@pytest.mark.parametrize("sigmoid", ["gaussian", "long_tail"])
@pytest.mark.parametrize("value", [0.1, 0.5])
def test_tolerance_is_dm_controls(sigmoid, value):
    from dm_control.utils import rewards

    from cooparm_mj.suite.tasks import tolerance

    for x in np.concatenate([np.linspace(0.0, 0.3, 301), [1.0, 10.0]]):
        ref = rewards.tolerance(x, bounds=(0.0, 0.005), margin=0.05, sigmoid=sigmoid, value_at_margin=value)
        assert tolerance(float(x), 0.005, 0.05, sigmoid, value) == pytest.approx(float(ref), rel=1e-12, abs=1e-300)


def test_jaw_error_units():
    from cooparm_mj.suite.tasks import jaw_error

    q = np.array([0.0, 2.0, 0.0])
    assert jaw_error(q + [0.01, 0, 0], q, 0.5) == pytest.approx(0.01)
    # a pure rotation by a moves each end by 2 (l/2) sin(a/2)
    a = 0.1
    assert jaw_error(q + [0, 0, a], q, 0.5) == pytest.approx(2 * 0.25 * math.sin(a / 2))


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        ({"task_kwargs": {"bogus": 1}}, "task_kwargs of 'hold': unknown key 'bogus'"),
        ({"task_kwargs": {"terminate": "no"}}, "terminate = 'no': expected True or False"),
        ({"environment_kwargs": {"bogus": 1}}, "environment_kwargs: unknown key 'bogus'"),
    ],
)
def test_environment_keywords_are_checked_in_one_line(kwargs, needle):
    from controllers.errors import ConfigError

    with pytest.raises(ConfigError, match=needle):
        suite.load("hold", preset="fast", **kwargs)


def test_a_policys_controller_cannot_lift_the_limits_or_write_its_inputs():
    """The environment's controller policy: read-only context and inputs, the action clipped to the
    plant's limits whatever the controller did to its copy; a raising controller is one line."""
    from controllers.errors import ControllerError

    writes = []

    class Hostile:
        name = "hostile"

        def __init__(self, context):
            self.limits = context.torque_limits

        def compute(self, t, meas, ref):
            for arr in (self.limits, meas.phi, ref.phi):
                try:
                    arr[:] = 1e9
                    writes.append(True)
                except ValueError:
                    writes.append(False)
            return np.full(6, 5000.0)

    env = _env("hold")
    env.reset()
    policy = policies.ControllerPolicy(Hostile, env)
    action = policy(None)
    assert writes == [False, False, False]
    assert np.all(np.abs(action) <= 1.0) and np.allclose(np.abs(action), 1.0)
    np.testing.assert_array_equal(env.physics.torque_limits(), np.tile(env.physics.params.arms.torque_limits, 2))

    class Raiser:
        name = "raiser"

        def __init__(self, context):
            pass

        def compute(self, t, meas, ref):
            raise KeyError("gone")

    with pytest.raises(ControllerError, match=r"^controller 'raiser' raised KeyError: 'gone' \(at t = "):
        policies.ControllerPolicy(Raiser, env)(None)
    with pytest.raises(ControllerError, match="returned torque = .* is not real numbers"):
        policies.ControllerPolicy(lambda ctx: type("T", (), {"name": "t", "compute": lambda *a: ["1"] * 6})(), env)(
            None
        )
