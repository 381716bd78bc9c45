"""The plant's beam against beam theory, through the verdict of ``cooparm verify`` (tolerances from
the plant issue; the time step's frequency warping sets the higher modes' tolerance, docs/physics.md)."""

import dataclasses
import math
from pathlib import Path

import pytest

from cooparm_mj.experiments import verify
from cooparm_mj.plant.params import load_config

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def _rows(params):
    rows = verify.extra_rows(params, verify.verification_rows(params))
    return {(r.case, r.quantity): r for r in rows}


@pytest.fixture(scope="module")
def paper_rows(paper):
    return _rows(paper)


@pytest.fixture(scope="module")
def steel_rows(steel):
    return _rows(steel)


@pytest.mark.parametrize("which", ["paper_rows", "steel_rows"])
def test_every_row_is_judged_and_passes_for_a_small_sag_beam(which, request):
    rows = request.getfixturevalue(which)
    judged = {k: r for k, r in rows.items() if r.verdict in ("pass", "FAIL")}
    expected = {("clamped-clamped", q) for q in ("static midspan sag [m]", "f1 [Hz]", "f2 [Hz]", "f3 [Hz]")} | {
        ("cantilever", q) for q in ("static tip sag [m]", "f1 [Hz]", "f2 [Hz]", "f3 [Hz]")
    }
    expected |= {("clamped-clamped", "axial stretch at 10 N [m]")}
    expected |= {
        (c, q) for c in ("two-arm hold", "two-arm carry") for q in ("grasp violation [m]", "grasp angle error [rad]")
    }
    assert set(judged) == expected
    assert all(r.verdict == "pass" for r in judged.values()), [r for r in judged.values() if r.verdict != "pass"]
    assert verify.passed(list(rows.values()))


@pytest.mark.parametrize("which", ["paper_rows", "steel_rows"])
def test_verdict_is_the_tolerance_applied_to_the_reference(which, request):
    for r in request.getfixturevalue(which).values():
        if r.verdict in ("pass", "FAIL") and r.reference:
            assert (r.verdict == "pass") == (abs(r.plant_err_pct) <= r.tolerance)


def test_stretch_under_a_pull_is_F_l_over_EA(paper_rows, paper):
    b = paper.beam
    r = paper_rows[("clamped-clamped", "axial stretch at 10 N [m]")]
    assert r.reference == pytest.approx(10.0 * b.length / (b.young * b.area))
    assert abs(r.plant / r.reference - 1) < 0.01  # measured 1.0001: well inside the 5 % tolerance


def test_rigid_edges_are_refused_by_the_stretch_row(paper):
    """The 0.1.0 plant's rigid edges stretch 5x too little: the verdict must see it."""
    rigid = paper.replace(plant={"axial": "rigid"})
    r = next(r for r in verify.verification_rows(rigid) if r.quantity.startswith("axial stretch"))
    assert r.verdict == "FAIL" and r.plant < 0.5 * r.reference


def test_paper_preset_numbers_did_not_get_worse(paper_rows):
    """Release 0.1.0's paper preset: sag -0.97 %, f1 +0.15 %, f2 -1.27 %, f3 -4.54 % (README then)."""
    before = {"static midspan sag [m]": 0.97, "f1 [Hz]": 0.15, "f2 [Hz]": 1.27, "f3 [Hz]": 4.54}
    for quantity, err in before.items():
        assert abs(paper_rows[("clamped-clamped", quantity)].plant_err_pct) <= err + 0.005, quantity


def test_planar_plant_is_the_3d_plant_in_its_plane(paper, paper_rows):
    """Dropping the y slides and twist joints (round section of the same in-plane I) changes no
    in-plane figure: the 3D rod's out-of-plane dofs stay at rest in planar motion."""
    rows3d = {(r.case, r.quantity): r for r in verify.verification_rows(paper.replace(plant={"planar": False}))}
    for key, r in rows3d.items():
        if r.quantity.startswith(("static", "f", "axial")):
            assert paper_rows[key].plant == pytest.approx(r.plant, rel=2e-4), key


@pytest.mark.slow
def test_carbon_strip_is_within_tolerance_against_the_finite_EA_reference():
    """The carbon strip (sag/t 0.055): an axially rigid rod was -5.5 % in sag and +1.4 % in f1."""
    params = load_config(CONFIGS / "carbon_strip.toml")
    rows = {(r.case, r.quantity): r for r in verify.verification_rows(params)}
    assert verify.regime(params).name == "small sag"
    assert all(r.verdict != "FAIL" for r in rows.values())
    sag = rows[("clamped-clamped", "static midspan sag [m]")]
    assert sag.reference < sag.linear  # the membrane effect: -0.22 % of sag
    assert abs(sag.plant_err_pct) < 2.0 and abs(rows[("clamped-clamped", "f1 [Hz]")].plant_err_pct) < 1.0


@pytest.mark.slow
def test_long_beam_is_non_linear_and_its_sag_within_3_percent():
    params = load_config(CONFIGS / "long_beam.toml")
    reg = verify.regime(params)
    assert reg.name == "large sag" and reg.sag_over_thickness > 7
    rows = {(r.case, r.quantity): r for r in verify.verification_rows(params)}
    sag = rows[("clamped-clamped", "static midspan sag [m]")]
    assert sag.verdict == "pass" and abs(sag.plant_err_pct) < 3.0
    assert sag.plant < 0.3 * sag.linear  # linear theory is far off: the membrane carries the load
    assert rows[("clamped-clamped", "f1 [Hz]")].verdict == "not judged"
    assert rows[("cantilever", "static tip sag [m]")].verdict == "not judged"


def test_regime_thresholds_follow_sag_over_thickness(paper):
    """r = q l^4 / (384 EI t) grows as l^4: lengths for r just below and above each threshold."""
    b = paper.beam

    def at(r):
        length = (r * b.thickness * 384 * b.EI / (b.rho_A * paper.gravity)) ** 0.25
        return verify.regime(paper.replace(beam={"length": length}))

    assert at(verify.SMALL_SAG_MAX * 0.99).name == "small sag"
    assert at(verify.SMALL_SAG_MAX * 1.01).name == "large sag"
    assert at(verify.LARGE_SAG_MAX * 1.01).name == "beyond range"
    assert at(0.3).sag_over_thickness == pytest.approx(0.3)
    assert verify.regime(paper.replace(gravity=0.0)).sag_over_thickness == 0.0


def test_a_failing_row_fails_the_verdict():
    row = verify.Row("clamped-clamped", "f1 [Hz]", 100.0, 100.0, 101.5)
    assert verify._judge(row, 1.0).verdict == "FAIL"
    assert verify._judge(row, 2.0).verdict == "pass"
    assert verify._judge(row, 1.0, why_not="large sag").verdict == "not judged"
    assert not verify.passed([verify._judge(row, 1.0)])


@pytest.mark.slow
def test_errors_shrink_as_segments_are_added(paper):
    """The clamp geometry makes the spatial error O(1/N^2): doubling N must cut each error by well
    over half (a factor 4 in theory; 2.5 leaves room for the higher-order terms at N = 8)."""
    coarse, fine = verify.convergence_rows(paper, segments=(8, 16))
    for key in ("sag_err_pct", "f1_err_pct", "f2_err_pct", "f3_err_pct"):
        assert abs(fine[key]) < abs(coarse[key]) / 2.5, (key, coarse[key], fine[key])


def test_time_step_beyond_the_axial_limit_is_refused(paper):
    from controllers.errors import ConfigError
    from cooparm_mj.plant.builder import build_model, edge_constraint

    limit = edge_constraint(paper).max_timestep
    c = math.sqrt(paper.beam.young / paper.beam.density)
    h = paper.beam.length / (paper.plant.segments - 1)
    assert limit == pytest.approx(100 * h / c, rel=0.05)  # docs/physics.md: about 100 h / c
    with pytest.raises(ConfigError, match="plant.timestep"):
        build_model(paper.replace(plant={"timestep": 1.01 * limit, "control_timestep": 1.01 * limit}))


def test_stretch_holds_just_below_the_time_step_limit(paper):
    """At 0.95 of the limit the edge rows still carry E*A (above it they would soften)."""
    from cooparm_mj.plant.builder import edge_constraint

    dt = 0.95 * edge_constraint(paper).max_timestep
    p = dataclasses.replace(paper, plant=dataclasses.replace(paper.plant, timestep=dt, control_timestep=dt))
    b = p.beam
    assert verify.axial_stretch(p) / (10.0 * b.length / (b.young * b.area)) == pytest.approx(1.0, abs=0.05)
