"""Mismatch cases and spaces: validation, application to a scenario, plant-side effects, seeding."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.params import ConfigError
from cooparm_mj.closedloop.scenario import load_scenario
from cooparm_mj.experiments.mismatch import (
    MismatchCase,
    SweepSpace,
    apply,
    load_cases,
    plant_hook,
)
from cooparm_mj.plant.builder import build_spec, centre_vertices
from cooparm_mj.plant.view import Plant


def test_the_project_cases_load_and_one_exceeds_the_box():
    cases = load_cases()
    assert {"nominal", "mass+30", "EI-30", "payload0.5", "push", "beyond-box"} <= set(cases)
    assert cases["beyond-box"].expect == "exceed"


@pytest.mark.parametrize(
    "values,needle",
    [
        ({"lnk_mass": 1.0}, "unknown mismatch parameter case 'x'.lnk_mass"),
        ({"beam_EI": -0.3}, "case 'x'.beam_EI = -0.3: expected a positive scale factor"),
        ({"delay_ticks": 1.5}, "delay_ticks = 1.5: expected a non-negative integer"),
        ({"payload": -1}, "payload = -1: expected a non-negative"),
        ({"n_knot_intervals": 1}, "case 'x': ModelScaling.n_knot_intervals"),
    ],
)
def test_bad_cases_name_field_value_and_expectation(values, needle):
    with pytest.raises(ConfigError, match=needle.replace("(", r"\(").replace(".", r"\.")) as exc:
        MismatchCase("x", values)
    assert "\n" not in str(exc.value)


def test_bad_range_and_bad_file(tmp_path):
    with pytest.raises(ConfigError, match=r"ranges\.gravity = \[1\.2, 0\.8\]: expected low <= high"):
        SweepSpace({"gravity": (1.2, 0.8)})
    path = tmp_path / "c.toml"
    path.write_text('[case.a]\nexpect = "maybe"\n')
    with pytest.raises(ConfigError, match="expect = 'maybe'"):
        load_cases(path)
    with pytest.raises(ConfigError, match="does not exist"):
        load_cases(tmp_path / "nope.toml")


def test_apply_sets_model_observer_and_torque_limits():
    s = load_scenario("point-to-point")
    case = MismatchCase(
        "c",
        {"link_mass": 1.3, "beam_EI": 0.7, "noise_force": 0.5, "delay_ticks": 2, "torque_limit_scale": 0.5},
    )
    m = apply(s, case)
    assert m.model == {"link_mass": 1.3, "link_inertia": 1.3, "beam_EI": 0.7}
    assert m.observer == {"force": 0.5, "delay_ticks": 2}
    assert m.params.arms.torque_limits == tuple(0.5 * v for v in s.params.arms.torque_limits)
    assert s.model == {} and s.params.beam == m.params.beam


def test_plant_hook_adds_friction_and_payload_and_pushes(paper):
    case = MismatchCase(
        "c",
        {
            "joint_viscous_friction": 2.0,
            "joint_coulomb_friction": 1.5,
            "payload": 0.5,
            "push_force_y": 20.0,
            "push_start": 0.002,
            "push_duration": 0.002,
        },
    )
    hook = plant_hook(case)
    assert hook.active
    scenario = apply(load_scenario("paper"), case)
    params = scenario.params
    nominal = build_spec(paper).compile()
    model = build_spec(params).compile()
    assert np.sum(model.body_mass) - np.sum(nominal.body_mass) == pytest.approx(0.5)
    (mid,) = centre_vertices(paper)
    bid = model.body(f"beam/v{mid}").id
    assert model.body_mass[bid] - nominal.body_mass[bid] == pytest.approx(0.5)
    j = model.joint("arm1/j2")
    assert model.dof_frictionloss[j.dofadr[0]] == 1.5 and model.dof_damping[j.dofadr[0]] == 2.0
    plant = Plant(params, model=model)
    forces = []
    for _ in range(6):
        hook.on_step(plant, plant.time)
        plant.step(np.zeros(6), 10)  # 1 ms per call at the paper's 0.1 ms step
        forces.append(plant.data.xfrc_applied[bid, 2])
    assert forces == [0.0, 0.0, 20.0, 20.0, 0.0, 0.0]


def test_a_nominal_hook_does_nothing():
    assert not plant_hook(MismatchCase("n")).active


def test_samples_depend_on_seed_and_index_only():
    space = SweepSpace({"link_mass": (0.7, 1.3), "delay_ticks": (0, 3)})
    a, seed_a = space.sample(5, 11)
    b, seed_b = space.sample(5, 11)
    c, _ = space.sample(6, 11)
    assert a.values == b.values and seed_a == seed_b and a.values != c.values
    assert 0.7 <= a.values["link_mass"] <= 1.3 and isinstance(a.values["delay_ticks"], int)
    child = np.random.SeedSequence(11).spawn(8)[5]
    assert np.random.default_rng(child).uniform(0.7, 1.3) == a.values["link_mass"]
