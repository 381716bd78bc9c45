"""The Gymnasium adapter (extra ``rl``): Gymnasium's own ``check_env`` passes on every task, seeds
reproduce and differ, and a lost beam is ``terminated`` while the time limit is ``truncated``.
Skipped with the reason when gymnasium or shimmy is not installed (CI installs the extra)."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="the extra cooparm[rl] (gymnasium, shimmy) is not installed")
pytest.importorskip("shimmy", reason="the extra cooparm[rl] (gymnasium, shimmy) is not installed")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from cooparm_mj import suite  # noqa: E402
from cooparm_mj.suite.gym_adapter import env_id, make  # noqa: E402

SHORT = {"time_limit": 0.2}


# check_env advises bounded Box observations; the plant's rates and wrenches have no finite bound, so
# the dm_env spec (unbounded Array) is the honest one. Every other warning still fails the test.
@pytest.mark.filterwarnings("ignore:.*A Box observation space (minimum|maximum) value is:UserWarning")
@pytest.mark.parametrize("task", suite.TASKS)
def test_check_env(task):
    env = make(task, preset="fast", task_kwargs=SHORT)
    check_env(env.unwrapped, skip_render_check=True)  # Gymnasium checks the raw (Dict-space) environment
    # the flattened one a learner takes: every observation key in one float64 vector
    n = {"track": 41, "carry": 38, "hold": 38}[task]  # 6+6+3+3+5+5+6 (fast: 5 flexible coordinates) + target + 1
    assert env.observation_space.shape == (n,) and env.observation_space.dtype == np.float64
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, *_ = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    env.close()


def test_registered_ids_and_seeds():
    env = gymnasium.make(env_id("hold", "fast"), task_kwargs=SHORT)
    a, _ = env.reset(seed=7)
    b, _ = env.reset(seed=7)
    c, _ = env.reset(seed=8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    env.close()


def test_terminated_and_truncated():
    env = make("track", preset="fast")  # 2 s episodes of 20 ms steps
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 6))
        steps += 1
    assert terminated and not truncated and steps < 100  # random torques lose the beam
    env = make("hold", preset="fast", task_kwargs={"time_limit": 0.1, "n_pushes": 0, "initial_offset": (0, 0, 0)})
    obs, _ = env.reset(seed=0)
    hold = np.zeros(6)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(hold)
        steps += 1
    assert truncated and not terminated and steps == 5  # 0.1 s is too short to lose it
    env.close()


def test_render_from_a_named_camera():
    from cooparm_mj.plant.render import gl_unavailable

    reason = gl_unavailable()
    if reason:
        pytest.skip(reason)
    env = make("hold", preset="fast", task_kwargs=SHORT, render_mode="rgb_array", camera="beam")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (360, 640, 3) and frame.dtype == np.uint8  # the default size
    # the beam camera's close-up shows the 0.5 m beam: its orange (hue 0.08, saturated) over ~370 pixels
    from matplotlib.colors import rgb_to_hsv

    hsv = rgb_to_hsv(frame / 255.0)
    assert ((np.abs(hsv[..., 0] - 0.08) < 0.04) & (hsv[..., 1] > 0.4)).sum() > 100
    env.close()


def test_step_before_reset_is_gymnasiums_reset_needed():
    from gymnasium.error import ResetNeeded

    from cooparm_mj.suite.gym_adapter import make

    env = make("hold", preset="fast")
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(6))
    env.close()
