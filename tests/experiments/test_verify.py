"""The plant's beam against Euler–Bernoulli theory (tolerances from the plant issue; the time step's
numerical damping sets the frequency tolerance of the higher modes, docs/physics.md)."""

import pytest

from cooparm_mj.experiments import verify

# (quantity, tolerance in %) for the clamped-clamped beam
CC_TOL = {"static midspan sag [m]": 2.0, "f1 [Hz]": 1.0, "f2 [Hz]": 2.0, "f3 [Hz]": 6.0}


def _rows(params):
    rows = verify.extra_rows(params, verify.verification_rows(params))
    return {(r.case, r.quantity): r for r in rows}


@pytest.fixture(scope="module")
def paper_rows(paper):
    return _rows(paper)


@pytest.fixture(scope="module")
def steel_rows(steel):
    return _rows(steel)


@pytest.mark.slow
@pytest.mark.parametrize("which", ["paper_rows", "steel_rows"])
def test_clamped_clamped_beam_matches_euler_bernoulli(which, request):
    rows = request.getfixturevalue(which)
    for quantity, tol in CC_TOL.items():
        r = rows[("clamped-clamped", quantity)]
        assert abs(r.plant_err_pct) < tol, (quantity, r)
    assert rows[("clamped-clamped", "zeta1 [-]")].plant < 0.05


@pytest.mark.parametrize("which", ["paper_rows", "steel_rows"])
def test_cantilever_matches_euler_bernoulli(which, request):
    rows = request.getfixturevalue(which)
    for quantity, tol in {"static tip sag [m]": 2.0, "f1 [Hz]": 1.0, "f2 [Hz]": 2.0, "f3 [Hz]": 6.0}.items():
        r = rows[("cantilever", quantity)]
        assert abs(r.plant_err_pct) < tol, (quantity, r)


@pytest.mark.parametrize("which", ["paper_rows", "steel_rows"])
def test_grasps_are_rigid_and_rod_inextensible(which, request):
    rows = request.getfixturevalue(which)
    assert rows[("clamped-clamped", "axial stretch at 10 N [m]")].plant < 1e-6
    for case in ("two-arm hold", "two-arm carry"):
        assert rows[(case, "grasp violation [m]")].plant < 1e-7
        assert rows[(case, "rod stretch |s - l| [m]")].plant < 1e-6


@pytest.mark.slow
def test_errors_shrink_as_segments_are_added(paper):
    """The clamp geometry makes the spatial error O(1/N^2): doubling N must cut each error by well
    over half (a factor 4 in theory; 2.5 leaves room for the higher-order terms at N = 8)."""
    coarse, fine = verify.convergence_rows(paper, segments=(8, 16))
    for key in ("sag_err_pct", "f1_err_pct", "f2_err_pct", "f3_err_pct"):
        assert abs(fine[key]) < abs(coarse[key]) / 2.5, (key, coarse[key], fine[key])
