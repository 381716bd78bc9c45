"""BatchedSubprocVecEnv (cooparm_mj.suite.sb3): stable-baselines3's VecEnv over workers that step
several environments per message, returning what SubprocVecEnv returns for the same environments."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium", reason="the extra cooparm[rl] (gymnasium, shimmy) is not installed")
pytest.importorskip("stable_baselines3", reason="the extra cooparm[learn] (stable-baselines3) is not installed")

from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import SubprocVecEnv  # noqa: E402

from cooparm_mj.gym_ids import env_id  # noqa: E402
from cooparm_mj.suite.sb3 import BatchedSubprocVecEnv  # noqa: E402

SHORT = {"action_space": "chord", "task_kwargs": {"time_limit": 0.2}}  # 10-step episodes at fast

pytestmark = pytest.mark.xdist_group("vector_env")


def _venv(cls, n_envs=5, **kwargs):
    return make_vec_env(
        "cooparm_mj:" + env_id("track", "fast"), n_envs=n_envs, seed=3, vec_env_cls=cls, env_kwargs=SHORT, **kwargs
    )


def _assert_info_equal(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    for key in a:
        if key == "episode":  # Monitor's episode summary: its "t" is wall time
            assert a[key]["r"] == b[key]["r"] and a[key]["l"] == b[key]["l"]
        else:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_the_same_steps_as_subproc_vec_env_with_make_vec_env():
    """3 environments (2 + 1 on two workers) against SubprocVecEnv's 3 processes, the same
    seeds and actions: observations, rewards, dones, infos (terminal observations and time-limit
    flags among them) and reset infos equal bit for bit over 25 steps, each environment's 10-step
    episode ending twice."""
    ours = _venv(BatchedSubprocVecEnv, 3, vec_env_kwargs={"workers": 2})
    theirs = _venv(SubprocVecEnv, 3)
    try:
        assert ours.observation_space == theirs.observation_space and ours.action_space == theirs.action_space
        np.testing.assert_array_equal(ours.reset(), theirs.reset())
        rng, ends = np.random.default_rng(0), 0
        for _ in range(25):
            action = 0.1 * rng.uniform(-1.0, 1.0, (3, 6))
            a, b = ours.step(action), theirs.step(action)
            for x, y in zip(a[:3], b[:3], strict=True):
                np.testing.assert_array_equal(x, y)
                assert x.dtype == y.dtype
            for ia, ib in zip(a[3], b[3], strict=True):
                _assert_info_equal(ia, ib)
            ends += int(np.sum(a[2]))
        assert ends == 6 and all("terminal_observation" in i for i in a[3] if i["TimeLimit.truncated"])
        for ia, ib in zip(ours.reset_infos, theirs.reset_infos, strict=True):
            _assert_info_equal(ia, ib)
    finally:
        ours.close()
        theirs.close()


def test_attributes_and_methods_reach_the_environments_of_indices_only():
    venv = _venv(BatchedSubprocVecEnv, vec_env_kwargs={"workers": 2})
    try:
        assert venv.env_is_wrapped(Monitor) == [True] * 5
        venv.set_attr("marker", "set", indices=[1, 4])
        assert venv.has_attr("marker") is False  # not on environments 0, 2, 3
        assert venv.get_attr("marker", indices=[4, 1]) == ["set", "set"]
        assert venv.env_method("get_wrapper_attr", "marker", indices=4) == ["set"]
        with pytest.raises(RuntimeError, match=r"get_attr: worker 0 \(this process, environments 0-2\): AttributeError"):
            venv.get_attr("marker", indices=[0])
        assert venv.closed  # an error in a worker closes the vector environment
    finally:
        venv.close()
    with pytest.raises(ValueError, match="workers = 6: expected an integer from 1 to num_envs = 5"):
        _venv(BatchedSubprocVecEnv, vec_env_kwargs={"workers": 6})
