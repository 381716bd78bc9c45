"""The property-based layer of the fault-injection suite (Hypothesis): whatever a file, a flag or a
controller gives, the answer is a result or the project's one-line error, never another exception.

Drawn here: scenario tables (top-level numbers and the observer, task and trajectory tables),
sweep options, controller outputs, sweep-table rows and Ray addresses. The examples are bounded
(``max_examples``) and nothing is simulated, so the layer is fast; the closed-loop consequences
of each guarantee are tested in the modules docs/guarantees.md names.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from controllers.errors import ConfigError, CooparmError
from controllers.laws.contract import ControlOutput, Measurement
from controllers.laws.guard import ControllerOutputError, checked_output, read_only
from controllers.trajectory import JointSample
from cooparm_mj import configs

# any value a TOML file or a Python caller could put in a field
_scalar = (
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**12), max_value=10**12)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8)
)
_value = st.recursive(_scalar, lambda inner: st.lists(inner, max_size=4), max_leaves=8)
_numberish = st.floats(allow_nan=True, allow_infinity=True) | st.integers(-(10**12), 10**12) | _scalar

_BASE = configs.read("scenarios", "point-to-point")
_FIELDS = ("duration", "control_rate", "settle_time", "initial_error", "f2_blend", "f2_source", "layer")
_TABLE_FIELDS = {
    "observer": ("delay_ticks", "joint_angle"),
    "task": ("waypoints", "amplitude", "speed", "start_offset"),
    "trajectory": ("duration", "t0", "goal"),
}
_SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@_SETTINGS
@given(st.sampled_from(_FIELDS), _value)
def test_a_scenario_top_level_value_gives_a_scenario_or_one_line(field, value):
    from cooparm_mj.closedloop.scenario import MAX_SETTLE_TIME, MAX_TICKS, scenario_from_mapping

    data = {**_BASE, field: value}
    try:
        s = scenario_from_mapping(data, name="drawn")
    except ConfigError as exc:
        message = str(exc)
        assert "\n" not in message and (field in message or "scenario" in message)
        return
    # what is accepted is within the bounds, checked before any work
    assert 0 < s.duration and s.duration * s.control_rate <= MAX_TICKS * (1 + 1e-12)
    assert 0 <= s.settle_time <= MAX_SETTLE_TIME


@_SETTINGS
@given(st.sampled_from(sorted(_TABLE_FIELDS)), st.data())
def test_a_scenario_table_value_gives_a_scenario_or_one_line(table, data):
    from cooparm_mj.closedloop.scenario import MAX_DELAY_TICKS, MAX_WAYPOINTS, scenario_from_mapping

    key = data.draw(st.sampled_from(_TABLE_FIELDS[table]))
    value = data.draw(_value)
    spec = {**_BASE, table: {**_BASE.get(table, {}), key: value}}
    try:
        s = scenario_from_mapping(spec, name="drawn")
    except ConfigError as exc:
        assert "\n" not in str(exc)
        return
    assert s.observer.get("delay_ticks", 0) <= MAX_DELAY_TICKS
    assert s.task.get("waypoints", 2) <= MAX_WAYPOINTS


@_SETTINGS
@given(
    samples=_numberish,
    duration=_numberish,
    timeout_s=_numberish,
    controllers=st.lists(st.sampled_from(["ct", "pd", "smc-sat", "", "nope", "os:nothing"]), max_size=4),
)
def test_sweep_options_give_a_config_or_one_line(samples, duration, timeout_s, controllers):
    from cooparm_mj.experiments.sweep import load_sweep_config
    from cooparm_mj.experiments.sweep.config import MAX_SAMPLES

    try:
        cfg = load_sweep_config(samples=samples, duration=duration, timeout_s=timeout_s, controllers=controllers)
    except ConfigError as exc:
        assert "\n" not in str(exc)
        return
    assert 1 <= cfg.samples <= MAX_SAMPLES and len(set(cfg.controllers)) == len(cfg.controllers)
    assert math.isfinite(cfg.duration) and cfg.duration > 0


def _meas() -> Measurement:
    z = np.zeros(6)
    return Measurement(0.0, z, z, np.zeros(4), np.zeros(4), np.zeros(3))


_REF = JointSample(np.zeros(6), np.zeros(6), np.zeros(6))
_LAM = np.full(6, 80.0)
_outputs = (
    _value
    | st.lists(_numberish, min_size=6, max_size=6)
    | st.builds(np.array, st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=8))
    | st.builds(lambda v: ControlOutput(v, v, v, False, v, v, v), st.lists(_numberish, min_size=6, max_size=6))
)


@settings(max_examples=300, deadline=None)
@given(_outputs)
def test_a_controller_output_is_six_finite_reals_or_one_controller_error(out):
    try:
        checked = checked_output(out, _meas(), _REF, _LAM)
    except ControllerOutputError as exc:
        assert isinstance(exc, CooparmError) and "\n" not in str(exc)
        return
    tau = checked.tau
    assert isinstance(tau, np.ndarray) and tau.dtype == float and tau.shape == (6,) and np.isfinite(tau).all()


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(allow_nan=False), min_size=1, max_size=8), st.dictionaries(st.text(max_size=4), _scalar))
def test_read_only_copies_refuse_writes_and_share_nothing(values, options):
    original = np.array(values)
    copy = read_only(original)
    with pytest.raises(ValueError):
        copy[0] = 1.0
    with pytest.raises(ValueError):
        copy.flags.writeable = True
    frozen = read_only(options)
    with pytest.raises(TypeError):
        frozen["new"] = 1
    base = copy.base  # immutable bytes, or a read-only array over them
    if isinstance(base, np.ndarray):
        with pytest.raises(ValueError):
            base.flags.writeable = True
    else:
        assert isinstance(base, bytes)
    assert not np.shares_memory(copy, original)
    assert np.array_equal(copy, original, equal_nan=True)


_row_fields = st.fixed_dictionaries(
    {
        "index": st.integers(-2, 5) | _scalar,
        "controller": st.sampled_from(["ct", "smc-sat", ""]) | _scalar,
        "status": st.sampled_from(["ok", "diverged", "failed", "no", "torque_saturated"]) | _scalar,
        "meets_bound": st.booleans() | _scalar,
        "params": st.dictionaries(st.sampled_from(["link_mass", "payload"]), _numberish, max_size=2),
        "metrics": st.dictionaries(st.sampled_from(["rms_position_error_m"]), _numberish, max_size=1),
        "reason": _scalar,
        "timing": st.just({}),
    }
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(_row_fields, st.booleans())
def test_a_table_row_is_refused_by_its_line_or_satisfies_the_schema(tmp_path, row, sign):
    from cooparm_mj.experiments.sweep import table as sweep_table
    from cooparm_mj.files import dumps_strict

    if sign:
        try:
            row = {**row, "checksum": sweep_table.row_checksum(row)}
        except (TypeError, ValueError):
            assume(False)
    path = tmp_path / "runs.jsonl"
    path.write_text(dumps_strict(row) + "\n")
    try:
        rows = sweep_table.read_table(path, warn=None)
    except ConfigError as exc:
        assert "line 1" in str(exc) and "\n" not in str(exc)
        return
    (r,) = rows
    assert sign and r["checksum"] == sweep_table.row_checksum(r)
    assert r["status"] in sweep_table.STATUSES and isinstance(r["meets_bound"], bool)
    assert not r["meets_bound"] or r["status"] in ("ok", "torque_saturated")
    assert all(isinstance(v, (int, float)) and math.isfinite(v) for v in r["params"].values())
    json.loads(path.read_text(), parse_constant=lambda t: pytest.fail(t))


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=40) | _scalar)
def test_an_address_parses_to_host_and_port_or_one_line(address):
    """Only the parser: a drawn address is never connected to."""
    from cooparm_mj.experiments.sweep.ray_backend import _split_address

    try:
        host, port = _split_address(address)
    except ConfigError as exc:
        assert str(exc).startswith("--address ") and "\n" not in str(exc)
        return
    assert host and 0 < port < 65536 and "/" not in host
