"""Which bound a run is judged against (cooparm_mj.experiments.judge.run_case), for a law with no
guarantee of its own run with the scenario's own gains."""

import numpy as np
import pytest

from cooparm_mj.closedloop.scenario import load_scenario
from cooparm_mj.experiments.judge import YARDSTICK, design_case, run_case
from cooparm_mj.experiments.mismatch import MismatchCase


@pytest.mark.parametrize("controller", ["ct", "impedance"])
def test_a_law_without_a_bound_of_its_own_is_judged_against_the_yardstick_with_the_scenarios_designed_gains(
    controller, tmp_path
):
    """The paper scenario designs its gains (``gamma = "design"``, layer bandwidths): computed torque
    and impedance, which have no bound of their own, are judged against the yardstick's bound for the
    same task, as when the sweep designs each task's gains, and run to a verdict."""
    scenario = load_scenario("paper").replace(duration=0.05)
    assert scenario.gains["gamma"] == "design"
    out = run_case(scenario, MismatchCase("nominal", {}), tmp_path, controller=controller, design=False)
    yard = design_case(scenario, YARDSTICK)
    assert out["bound_from"] == YARDSTICK
    np.testing.assert_array_equal(out["bound_joint_rad"], yard["bound_joint_rad"])
    assert out["status"] in ("ok", "torque_saturated") and isinstance(out["meets_bound"], bool)
