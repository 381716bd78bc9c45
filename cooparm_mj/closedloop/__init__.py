"""The closed loop: scenarios (:mod:`~cooparm_mj.closedloop.scenario`), the loop itself
(:mod:`~cooparm_mj.closedloop.loop`), running a scenario (:mod:`~cooparm_mj.closedloop.run`:
``simulate``, ``run_scenario``), metrics and figures (:mod:`~cooparm_mj.closedloop.report`) and Rerun
recording (:mod:`~cooparm_mj.closedloop.recording`)."""

from cooparm_mj.closedloop.loop import RunResult, run_closed_loop
from cooparm_mj.closedloop.run import Run, run_scenario, simulate
from cooparm_mj.closedloop.scenario import Scenario, load_scenario, scenario_from_mapping, scenario_names

__all__ = [
    "Run",
    "RunResult",
    "Scenario",
    "load_scenario",
    "run_closed_loop",
    "run_scenario",
    "scenario_from_mapping",
    "scenario_names",
    "simulate",
]
