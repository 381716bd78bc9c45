"""Tasks in the mismatch space: the task transform (start pose, amplitude, speed, waypoints) and
the bound map over workspace x mismatch."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.params import ConfigError
from controllers.trajectory import TaskTransform, carry, resample_waypoints
from cooparm_mj.closedloop.scenario import load_scenario, with_overrides
from cooparm_mj.experiments.mismatch import MismatchCase, SweepSpace, apply, apply_task
from cooparm_mj.experiments.sweep.maps import bound_map, format_map, outcome

WAYPOINTS = [[0.0, 2.0, 0.0], [0.15, 2.1, 0.2], [-0.1, 1.9, -0.15], [0.0, 2.0, 0.0]]
DURATIONS = [1.8, 1.8, 1.4]


def test_task_transform_is_the_base_moved_scaled_and_retimed():
    base = carry(WAYPOINTS, DURATIONS)
    off = np.array([0.3, -0.2, 0.4])
    task = TaskTransform(base, amplitude=0.5, speed=2.0, start_offset=off)
    assert np.allclose(task(0.0).q, np.array(WAYPOINTS[0]) + off)
    # mirrored toward the box centre on the axes the start is offset on, where the tour points outward
    assert task.sign.tolist() == [-1.0, 1.0, -1.0]
    for t in (0.3, 0.9, 1.7):
        s, b = task(t), base(2.0 * t)
        assert np.allclose(s.q - task(0.0).q, 0.5 * task.sign * (b.q - base(0.0).q))
        h = 1e-6  # qd, qdd are the derivatives of q
        assert np.allclose((task(t + h).q - task(t - h).q) / (2 * h), s.dq, atol=1e-6)
        assert np.allclose((task(t + h).dq - task(t - h).dq) / (2 * h), s.ddq, atol=1e-4)
    with pytest.raises(ValueError, match=r"task.speed = 0: expected a positive factor"):
        TaskTransform(base, speed=0)


def test_resampled_waypoints_keep_the_path_ends_and_the_time():
    pts, durs = resample_waypoints(WAYPOINTS, DURATIONS, 7)
    assert len(pts) == 7 and len(durs) == 6 and sum(durs) == pytest.approx(sum(DURATIONS))
    assert pts[0] == WAYPOINTS[0] and np.allclose(pts[-1], WAYPOINTS[-1])
    two, _ = resample_waypoints(WAYPOINTS, DURATIONS, 2)
    assert np.allclose(two, [WAYPOINTS[0], WAYPOINTS[-1]])
    with pytest.raises(ValueError, match=r"waypoints = 1: expected an integer >= 2"):
        resample_waypoints(WAYPOINTS, DURATIONS, 1)


def test_cases_carry_the_task_into_the_scenario():
    s = load_scenario("point-to-point")
    case = MismatchCase("c", {"task_start_x": -0.2, "task_waypoints": 3, "task_speed": 1.5, "link_mass": 1.1})
    t = apply_task(s, case)
    assert t.task == {"speed": 1.5, "start_offset": [-0.2, 0.0, 0.0], "waypoints": 3}
    assert t.model == s.model  # only the task
    assert np.allclose(t.trajectory()(0.0).q, s.trajectory()(0.0).q + [-0.2, 0.0, 0.0])
    full = apply(s, case)
    assert full.task == t.task and full.model["link_mass"] == 1.1
    with pytest.raises(ConfigError, match=r"case 'bad'.task_waypoints = 2.5: expected a integer number of waypoints"):
        MismatchCase("bad", {"task_waypoints": 2.5})
    with pytest.raises(ConfigError, match=r"task.amplitude = -1"):
        with_overrides(s, task={"amplitude": -1})
    with pytest.raises(ConfigError, match=r"unknown key 'task.size'; expected one of \['amplitude'"):
        with_overrides(s, task={"size": 2})
    sin = load_scenario("sinusoid")
    with pytest.raises(ConfigError, match=r"task.waypoints = 3: applies to 'carry' and 'quintic'"):
        with_overrides(sin, task={"waypoints": 3})
    space = SweepSpace({"task_start_theta": (-0.5, 0.5), "task_waypoints": (2, 8)})
    values = [space.sample(i, 0)[0].values for i in range(20)]
    assert all(-0.5 <= v["task_start_theta"] <= 0.5 and 2 <= v["task_waypoints"] <= 8 for v in values)
    assert all(isinstance(v["task_waypoints"], int) for v in values)


def test_bound_map_counts_every_run_once():
    rng = np.random.default_rng(1)
    rows = []
    for i in range(60):
        status = rng.choice(["ok", "torque_saturated", "diverged", "no_gain", "failed"])
        rows.append(
            {
                "index": i,
                "controller": "a" if i % 2 else "b",
                "status": str(status),
                "meets_bound": bool(status in ("ok", "torque_saturated") and rng.random() < 0.7),
                "params": {
                    "task_start_theta": float(rng.uniform(-0.5, 0.5)),
                    "link_mass": float(rng.uniform(0.7, 1.3)),
                },
            }
        )
    m = bound_map(rows, {"task_start_theta": (-0.5, 0.5), "link_mass": (0.7, 1.3)}, bins=3)
    assert m["pairs"] == [["task_start_theta", "link_mass"]]
    for ctrl, entry in m["controllers"].items():
        mine = [r for r in rows if r["controller"] == ctrl]
        cells = entry["cells"]["task_start_theta|link_mass"]
        assert np.sum(cells["runs"]) == len(mine) == sum(entry["outcomes"].values())
        assert np.sum(cells["meets"]) == sum(outcome(r) == "meets" for r in mine) == entry["outcomes"]["meets"]
        assert np.sum(cells["no_gain"]) == sum(r["status"] == "no_gain" for r in mine)
        assert np.all(np.array(cells["meets"]) + np.array(cells["no_gain"]) <= np.array(cells["runs"]))
    text = format_map(m)
    assert text.splitlines()[0].startswith("bound map: task_start_theta (rows") and "no gain" in text
