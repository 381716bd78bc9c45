"""BatchedVectorEnv (cooparm_mj.suite.vector): several environments per worker process, and the
same episodes, autoresets, infos and seeds as Gymnasium's SyncVectorEnv of the same environments."""

from __future__ import annotations

import functools
import multiprocessing
import os
import signal

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="the extra cooparm[rl] (gymnasium, shimmy) is not installed")
pytest.importorskip("shimmy", reason="the extra cooparm[rl] (gymnasium, shimmy) is not installed")

from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402

from cooparm_mj.gym_ids import env_id  # noqa: E402
from cooparm_mj.suite.gym_adapter import make  # noqa: E402
from cooparm_mj.suite.vector import BatchedVectorEnv, _merge_infos, _split, make_vec  # noqa: E402

# 10 steps of 20 ms at fast: the time limit ends every episode inside the 25 steps stepped below
SHORT = {"time_limit": 0.2}
CHORD = functools.partial(make, "track", preset="fast", action_space="chord", task_kwargs=SHORT)

pytestmark = pytest.mark.xdist_group("vector_env")


def _assert_infos_equal(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    for key in a:
        if isinstance(a[key], dict):
            _assert_infos_equal(a[key], b[key])
        elif a[key].dtype == object:  # e.g. SAME_STEP's final_obs: one array (or None) per environment
            assert b[key].dtype == object and len(a[key]) == len(b[key])
            for x, y in zip(a[key], b[key], strict=True):
                np.testing.assert_array_equal(np.asarray(x, dtype=object), np.asarray(y, dtype=object), err_msg=key)
        else:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def _lockstep(batched, sync, steps: int, seed: int) -> int:
    """Step both with the same seeded actions; every return equal bit for bit. Returns the number
    of episode ends seen."""
    obs_b, info_b = batched.reset(seed=seed)
    obs_s, info_s = sync.reset(seed=seed)
    np.testing.assert_array_equal(obs_b, obs_s)
    _assert_infos_equal(info_b, info_s)
    rng, ends = np.random.default_rng(seed), 0
    for _ in range(steps):
        action = 0.1 * rng.uniform(-1.0, 1.0, (batched.num_envs, 6))
        out_b, out_s = batched.step(action), sync.step(action)
        for x, y in zip(out_b[:4], out_s[:4], strict=True):
            np.testing.assert_array_equal(x, y)
            assert x.dtype == y.dtype
        _assert_infos_equal(out_b[4], out_s[4])
        ends += int(np.sum(out_b[2] | out_b[3]))
    return ends


@pytest.mark.parametrize(
    "mode, in_process", [(AutoresetMode.NEXT_STEP, True), (AutoresetMode.SAME_STEP, False)]
)  # fmt: skip
def test_the_same_episodes_as_a_sync_vector_env_across_autoresets(mode, in_process):
    """5 environments on 2 workers (3 + 2; this process the first or not): observations, rewards,
    terminated, truncated and infos (SAME_STEP's final_obs and final_info among them) equal to a
    SyncVectorEnv's, bit for bit, over 25 steps in which every environment's 10-step episode ends
    at least twice."""
    before = len(multiprocessing.active_children())
    batched = BatchedVectorEnv([CHORD] * 5, workers=2, autoreset_mode=mode, context="spawn", in_process=in_process)
    assert len(multiprocessing.active_children()) - before == (1 if in_process else 2)
    sync = SyncVectorEnv([CHORD] * 5, autoreset_mode=mode)
    try:
        assert batched.metadata["autoreset_mode"] == mode
        assert [len(b) for b in batched.blocks] == [3, 2]
        assert batched.single_observation_space == sync.single_observation_space
        assert batched.action_space == sync.action_space and batched.observation_space == sync.observation_space
        ends = _lockstep(batched, sync, steps=25, seed=11)
        assert ends >= 2 * 5
    finally:
        batched.close()
        sync.close()


def test_make_vec_of_an_id_is_batched_seeded_and_passes_keywords():
    """gymnasium.make_vec without a vectorization mode takes the ids' vector entry point: workers
    as asked, the make() keywords for every environment, environment i seeded seed + i."""
    envs = gymnasium.make_vec(env_id("track", "fast"), num_envs=4, workers=2, action_space="chord", task_kwargs=SHORT)
    try:
        assert isinstance(envs, BatchedVectorEnv) and envs.workers == 2 and envs.num_envs == 4
        obs, _ = envs.reset(seed=7)
        single = CHORD()
        assert single.unwrapped.dm_env.task.n_steps == 10  # the wrapped task, public: 0.2 s of 20 ms steps
        for i in range(4):
            np.testing.assert_array_equal(obs[i], single.reset(seed=7 + i)[0])
        assert envs.spec.id == env_id("track", "fast") and envs.get_attr("render_mode") == (None,) * 4
        assert envs.call("render") == (None,) * 4  # no render mode: each environment's render() is None
        envs.set_attr("marker", [0, 1, 2, 3])
        assert envs.get_attr("marker") == (0, 1, 2, 3)
        obs, reward, terminated, truncated, _ = envs.step(np.zeros((4, 6)))
        assert obs.shape == (4, 41) and reward.shape == (4,) and np.all((reward >= 0) & (reward <= 1))
    finally:
        envs.close()
    envs.close()  # idempotent


def test_a_workers_error_is_one_runtime_error_naming_the_worker_and_closes():
    """A non-finite action makes the environment raise in its worker: raised here naming the
    worker, its environments and the environment's own one-line message; the vector environment
    is then closed."""
    for row, where in ((3, r"worker 1 \(environments 2-3\)"), (0, r"worker 0 \(this process, environments 0-1\)")):
        envs = make_vec(4, task="track", preset="fast", workers=2, action_space="chord", task_kwargs=SHORT)
        envs.reset(seed=0)
        action = np.zeros((4, 6))
        action[row, 0] = np.nan
        with pytest.raises(RuntimeError, match=rf"step: {where}: ValueError: action .* is not finite"):
            envs.step(action)
        assert envs.closed
        with pytest.raises(RuntimeError, match="the vector environment is closed"):
            envs.step(np.zeros((4, 6)))


def test_a_worker_that_dies_is_one_runtime_error():
    envs = BatchedVectorEnv([CHORD] * 2, workers=2)
    envs.reset(seed=0)
    for child in multiprocessing.active_children():
        if child.is_alive():
            os.kill(child.pid, signal.SIGKILL)
            child.join()
            break
    with pytest.raises(RuntimeError, match=r"step: worker \d \(environments \d-\d\): the worker process died"):
        envs.step(np.zeros((2, 6)))
    assert envs.closed


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"workers": 0}, r"workers = 0: expected an integer from 1 to num_envs = 2"),
        ({"workers": 3}, r"workers = 3: expected an integer from 1 to num_envs = 2"),
        ({"context": "thread"}, r"context = 'thread': expected None \(the platform's default\) or one of"),
        ({"spin_s": -1.0}, r"spin_s = -1.0: expected seconds in \[0, 1\)"),
        ({"autoreset_mode": "Later"}, r"autoreset_mode = 'Later': expected one of \['NextStep', 'SameStep',"),
    ],
)  # fmt: skip
def test_bad_arguments_are_one_line_before_any_worker_starts(kwargs, message):
    before = len(multiprocessing.active_children())
    with pytest.raises(ValueError, match=message):
        BatchedVectorEnv([CHORD] * 2, **kwargs)
    assert len(multiprocessing.active_children()) == before
    with pytest.raises(ValueError, match=r"env_fns = \[\]: expected at least one"):
        BatchedVectorEnv([])
    with pytest.raises(ValueError, match="num_envs = 0: expected a positive integer"):
        make_vec(0, task="track")


def test_bad_actions_and_seeds_are_one_line_and_keep_the_workers():
    envs = BatchedVectorEnv([CHORD] * 2, workers=1)
    try:
        with pytest.raises(ValueError, match=r"seed has 3 entries: expected one per environment, 2"):
            envs.reset(seed=[1, 2, 3])
        obs, _ = envs.reset(seed=[4, None])
        np.testing.assert_array_equal(obs[0], CHORD().reset(seed=4)[0])
        with pytest.raises(ValueError, match=r"actions of shape \(3, 6\): expected 2 rows, one per environment"):
            envs.step(np.zeros((3, 6)))
        assert envs.step(np.zeros((2, 6)))[0].shape == (2, 41)  # still running
    finally:
        envs.close()


def test_blocks_cover_every_environment_once_in_order():
    for n in range(1, 12):
        for w in range(1, n + 1):
            blocks = _split(n, w)
            assert [i for b in blocks for i in b] == list(range(n))
            assert max(map(len, blocks)) - min(map(len, blocks)) <= 1


def test_infos_merge_as_gymnasium_merges_them():
    """Blocks whose infos set different keys (one a nested dict, one an int): each key over all
    environments, zero and masked out where a block did not set it; the dtype the values share."""
    blocks = [range(0, 2), range(2, 3)]
    parts = [
        {"a": np.array([1.5, 2.5]), "_a": np.array([True, False]),
         "f": {"x": np.array([1, 2]), "_x": np.array([True, True])}, "_f": np.array([True, True])},
        {"a": np.array([3]), "_a": np.array([True]), "b": np.array(["s"], dtype=object), "_b": np.array([True])},
    ]  # fmt: skip
    out = _merge_infos(parts, blocks, 3)
    np.testing.assert_array_equal(out["a"], [1.5, 2.5, 3.0])
    np.testing.assert_array_equal(out["_a"], [True, False, True])
    assert list(out["b"]) == [None, None, "s"] and list(out["_b"]) == [False, False, True]
    np.testing.assert_array_equal(out["f"]["x"], [1, 2, 0])
    np.testing.assert_array_equal(out["f"]["_x"], [True, True, False])
    np.testing.assert_array_equal(out["_f"], [True, True, False])
