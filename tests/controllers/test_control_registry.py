"""The controller contract and registry: names, references, entry points and factories all reach the
same controllers; bad specs are one-line errors; a bare-torque controller runs through the loop,
which saturates it to the motors' limits and records it."""

import numpy as np
import pytest

from controllers.errors import ConfigError, CooparmError
from controllers.laws import BUILTIN, ControlContext, Gains, available, make, register, resolve
from controllers.laws import registry as registry_mod
from controllers.laws.contract import ControlOutput, as_output
from controllers.model.closed_chain import ClosedChainModel, ModelScaling
from controllers.trajectory import JointSample
from cooparm_mj.plant.params import load_preset

PARAMS = load_preset("paper")
MODEL = ClosedChainModel(PARAMS, ModelScaling(n_knot_intervals=4))
CONTEXT = ControlContext(MODEL, Gains(), 1e-3, np.full(6, 100.0), {})


class Constant:
    """A user controller: a constant torque, as a bare array."""

    name = "constant"

    def __init__(self, context):
        self.tau = np.linspace(-1.0, 1.0, 6) * 1e3  # beyond every limit at both ends

    def compute(self, t, meas, ref):
        return self.tau


def test_builtin_laws_register_through_the_public_path():
    assert {law.name for law in BUILTIN} <= set(available())
    for law in BUILTIN:
        name, factory = resolve(law.name)
        assert name == law.name and factory == law.from_context
        assert make(law.name, CONTEXT).name == law.name


def test_a_reference_a_file_and_a_factory_reach_the_same_controller(tmp_path):
    by_ref = make("test_control_registry:Constant", CONTEXT)
    path = tmp_path / "mine.py"
    path.write_text("import numpy as np\nclass C:\n    name = 'file'\n    def __init__(self, ctx): pass\n"
                    "    def compute(self, t, meas, ref): return np.zeros(6)\n")  # fmt: skip
    by_file = make(f"{path}:C", CONTEXT)
    assert by_ref.name == "constant" and by_file.name == "file"
    assert make(Constant, CONTEXT).name == "constant"


def test_entry_points_add_names(monkeypatch):
    class EntryPoint:
        value = "test_control_registry:Constant"

        def load(self):
            return Constant

    monkeypatch.setattr(registry_mod, "_entry_points", lambda: {"installed-law": EntryPoint()})
    assert "installed-law" in available()
    assert make("installed-law", CONTEXT).name == "constant"


@pytest.mark.parametrize(
    "spec, needle",
    [
        ("lqr", "controller 'lqr' is unknown; expected one of"),
        ("no_such_module:make", "cannot import module 'no_such_module'"),
        ("numpy:no_such_factory", "has no attribute 'no_such_factory'"),
        ("numpy:pi", "is not callable"),
        ("missing/file.py:make", "does not exist"),
        ("", "expected a name or 'package.module:factory'"),
    ],
)
def test_bad_specs_are_one_line_config_errors(spec, needle):
    with pytest.raises(ConfigError) as info:
        resolve(spec)
    assert needle in str(info.value) and "\n" not in str(info.value)
    assert isinstance(info.value, CooparmError)


def test_register_refuses_to_redefine_a_name_silently():
    with pytest.raises(ConfigError, match="registered already"):
        register("smc", Constant)


def test_a_bare_torque_becomes_a_control_output_with_the_surface():
    ref = JointSample(np.full(6, 0.1), np.full(6, 0.2), np.zeros(6))
    meas = type("M", (), {"phi": np.zeros(6), "dphi": np.zeros(6)})()
    out = as_output(np.ones(6), meas, ref, np.full(6, 10.0))
    assert isinstance(out, ControlOutput)
    np.testing.assert_allclose(out.r, 10.0 * 0.1 + 0.2)
    with pytest.raises(ValueError, match=r"shape \(5,\)"):
        as_output(np.ones(5), meas, ref, np.full(6, 10.0))


def test_the_loop_saturates_and_records_a_user_controller():
    from cooparm_mj.closedloop.loop import run_closed_loop
    from cooparm_mj.closedloop.scenario import load_scenario

    scenario = load_scenario("paper").replace(duration=0.01)
    result = run_closed_loop(scenario, controller=Constant, progress=False)
    limits = np.tile(PARAMS.arms.torque_limits, 2)
    tau = result.signals["tau"]
    assert result.controller == "constant"
    np.testing.assert_allclose(tau, np.broadcast_to(np.clip(Constant(None).tau, -limits, limits), tau.shape))
    assert np.all(result.signals["saturated"] == 1.0)
    np.testing.assert_allclose(result.signals["tau_unsat"], np.broadcast_to(Constant(None).tau, tau.shape))
