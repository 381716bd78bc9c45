"""The loop owns the limits, the state and the record: what a hostile controller can and cannot do.

Each controller here breaks the contract on purpose (writes into its inputs, returns text or the
wrong shape, raises); the properties are that the plant's limits bound every applied torque, the
record is the observer's, and a broken controller ends the run as one line that names it.
"""

from __future__ import annotations

import json
import operator
import subprocess
import sys

import numpy as np
import pytest

from controllers.errors import ConfigError
from controllers.laws import ControlContext, make
from cooparm_mj.closedloop.run import run_scenario, simulate
from cooparm_mj.closedloop.scenario import load_scenario, with_overrides

DURATION = 0.02  # s: a few ticks are enough for every property here


@pytest.fixture(scope="module")
def scenario():
    return with_overrides(load_scenario("paper"), duration=DURATION, settle_time=0.01)


def _limits(scenario) -> np.ndarray:
    return np.tile(scenario.params.arms.torque_limits, 2)


class _Lifter:
    """Tries to lift the limits it was given, then asks for far more torque than any motor has."""

    name = "lifter"

    def __init__(self, context: ControlContext) -> None:
        self.lifted = []
        for attempt in (
            lambda: operator.setitem(context.torque_limits, slice(None), 1e9),
            lambda: setattr(context.torque_limits.flags, "writeable", True),
            lambda: operator.setitem(context.options, "layer", "none"),
        ):
            try:
                attempt()
                self.lifted.append(True)
            except (ValueError, TypeError):
                self.lifted.append(False)

    def compute(self, t, meas, ref):
        return np.full(6, 5000.0)


def test_a_controller_cannot_lift_the_limits(scenario):
    made = {}

    def factory(context):
        made["law"] = _Lifter(context)
        return made["law"]

    run = simulate(scenario, controller=factory)
    assert made["law"].lifted == [False, False, False]  # every write into its context is refused
    tau = run.result.signals["tau"]
    assert len(tau) > 1
    assert np.all(np.abs(tau) <= _limits(scenario) + 1e-12)  # the plant's limits, whatever it did
    assert run.metrics["max_abs_torque_Nm"] <= float(_limits(scenario).max())
    assert run.result.status == "torque_saturated"


def test_a_controller_cannot_force_its_copies_writable(scenario):
    """Not even through ``flags`` of the array or of its base: the copies are over immutable bytes."""
    refused = []

    def force(arr):
        for target in (arr, arr.base):
            try:
                target.flags.writeable = True
                target[...] = 123.0
                refused.append(False)
            except (ValueError, TypeError, AttributeError):  # AttributeError: the base is immutable bytes
                refused.append(True)

    class Forcer:
        name = "forcer"

        def __init__(self, context):
            force(context.torque_limits)

        def compute(self, t, meas, ref):
            force(meas.phi)
            force(ref.phi)
            return np.full(6, 5000.0)

    run = simulate(scenario, controller=Forcer)
    assert refused and all(refused)
    s = run.result.signals
    assert np.all(np.abs(s["tau"]) <= _limits(scenario) + 1e-12)
    assert not np.any(s["phi"] == 123.0) and not np.any(s["phi_d"] == 123.0)


def test_writes_into_the_measurement_and_reference_are_refused_and_change_no_record(scenario):
    refused = []

    class Writer:
        name = "writer"

        def __init__(self, context):
            pass

        def compute(self, t, meas, ref):
            for arr in (meas.phi, meas.dphi, meas.q_f, meas.f2, ref.phi, ref.dphi, ref.ddphi):
                try:
                    arr[:] = 123.0
                except ValueError:
                    refused.append(True)
            return np.zeros(6)

    plain = simulate(scenario, controller="pd")
    run = simulate(scenario, controller=Writer)
    assert refused and all(refused)
    s = run.result.signals
    assert not np.any(s["phi"] == 123.0) and not np.any(s["phi_d"] == 123.0)
    np.testing.assert_array_equal(s["phi_d"], plain.result.signals["phi_d"])  # the reference is the loop's


@pytest.mark.parametrize(
    "returned,needle",
    [
        (["1", "2", "3", "4", "5", "6"], "is not real numbers"),
        (np.zeros(5), "shape (5,)"),
        (np.array([np.nan, 0, 0, 0, 0, 0]), "not finite"),
        (np.array([np.inf, 0, 0, 0, 0, 0]), "not finite"),
        (np.zeros(6, dtype=complex), "is not real numbers"),
        (np.ones(6, dtype=bool), "is not real numbers"),
        (None, "is not real numbers"),
        ({"tau": 1}, "is not real numbers"),
    ],
)
def test_anything_but_six_finite_real_torques_ends_the_run_as_error(scenario, returned, needle):
    class Bad:
        name = "bad-output"

        def __init__(self, context):
            pass

        def compute(self, t, meas, ref):
            return returned

    run = simulate(scenario, controller=Bad)
    assert run.result.status == "error"
    reason = run.result.reason
    assert "\n" not in reason and "'bad-output' returned" in reason and needle in reason
    assert len(run.result.signals["tau"]) == 0  # no tick ran with it


def test_a_raising_controller_is_one_line_that_names_it_in_metrics(scenario, tmp_path):
    class Raiser:
        name = "raiser"

        def __init__(self, context):
            pass

        def compute(self, t, meas, ref):
            if t > 0.005:
                raise ZeroDivisionError("boom\nsecond line")
            return np.zeros(6)

    m = run_scenario(scenario, tmp_path / "out", controller=Raiser, log=False, figures=False, progress=False)
    assert m["status"] == "error"
    on_disk = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert on_disk["status"] == "error"
    assert on_disk["reason"].startswith("controller 'raiser' raised ZeroDivisionError: boom")
    assert "\n" not in on_disk["reason"]
    ts = np.load(tmp_path / "out" / "timeseries.npz")
    assert 0 < len(ts["t"]) and ts["t"][-1] <= 0.005 + 1e-9  # what ran before it is kept


def test_a_raising_factory_is_a_config_error_naming_the_controller(scenario):
    def factory(context):
        raise RuntimeError("cannot build\nat all")

    with pytest.raises(ConfigError, match=r"controller 'factory': its factory raised RuntimeError: cannot build"):
        make(factory, None)


def test_a_callable_that_is_not_a_factory_is_refused_in_one_line(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "cooparm_mj.cli", "run", "--controller", "os:system", "--duration", "0.01",
         "--out", str(tmp_path / "r"), "--no-log"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "controller 'os:system'" in lines[0]
    assert not (tmp_path / "r").exists()
