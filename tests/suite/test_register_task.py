"""Tasks register through a public function, the path the built-in ones take: a user's task loads
with ``suite.load`` like ``track``, and a name taken or a bad factory is refused."""

import pytest

from cooparm_mj import suite
from cooparm_mj.suite import cooparm, tasks


def test_the_built_in_tasks_are_registered_like_a_users():
    assert set(suite.TASKS) <= set(cooparm.SUITE) and set(suite.TASKS) == {"track", "carry", "hold"}
    assert all(cooparm.DEFAULT_TIME_LIMIT[t] > 0 for t in suite.TASKS)


def test_a_users_task_loads_like_the_built_in_ones():
    name = "hold-short-test"
    if name not in cooparm.SUITE:

        @suite.register_task(name, time_limit=0.06)
        class ShortHold(tasks.Hold):
            """Hold, for 60 ms."""

        assert ShortHold.__name__ == "ShortHold"  # the decorator leaves the class as it was
    env = suite.load(name, preset="fast", task_kwargs={"random": 0})
    ts = env.reset()
    steps = 0
    while not ts.last():
        ts = env.step([0.0] * 6)
        steps += 1
    assert steps == round(0.06 / env.control_timestep())


def test_a_taken_name_or_a_bad_factory_is_refused():
    with pytest.raises(ValueError, match="'track' is registered already"):
        suite.register_task("track", tasks.Track)
    with pytest.raises(ValueError, match="not callable"):
        suite.register_task("x-not-callable", 3)
    with pytest.raises(ValueError, match="time_limit = -1"):
        suite.register_task("x-bad-limit", tasks.Hold, time_limit=-1)
