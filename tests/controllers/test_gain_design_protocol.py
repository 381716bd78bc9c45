"""A law declares its gain design (controllers.laws.design.GainDesigner): the built-in designs go
through the same door as a user's, give the gains the design functions give (to the last digit),
and a user's law with a design of its own needs no edit of the package."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.errors import ConfigError
from controllers.laws import Gains, gain_design_of
from controllers.laws.design import (
    DesignedGains,
    GainDesigner,
    PaperDesign,
    TorqueSpaceDesign,
    design_gamma,
    design_torque_gain,
    designed_gains,
    gain_design,
    register_gain_design,
)
from controllers.laws.smc import SlidingModeSat
from controllers.model.closed_chain import ClosedChainModel, ModelScaling
from controllers.trajectory import Quintic
from cooparm_mj.plant.params import load_preset

MODEL = ClosedChainModel(load_preset("paper"), ModelScaling(n_knot_intervals=4))
TRAJ = Quintic((0.0, 2.0, 0.0), (0.15, 2.1, 0.2), 1.0)
GRID = np.linspace(0.0, 1.0, 3)
CFG = {"lam": 80.0, "gamma": "design", "layer_bandwidth": 300.0, "torque_layer_bandwidth": 420.0, "kd": 160.0}


def test_the_built_in_designs_are_registered_designers():
    assert isinstance(gain_design("paper"), PaperDesign) and isinstance(gain_design("torque"), TorqueSpaceDesign)
    for spec in ("smc", "smc-sat", "smc-torque"):
        assert isinstance(gain_design_of(spec), GainDesigner)
    assert gain_design_of("ct") is None and gain_design_of("pd") is None


def test_the_papers_design_is_gamma_over_the_box_and_phi_gamma_over_the_bandwidth():
    got = designed_gains("paper", MODEL, TRAJ, GRID, CFG, layer="vector")
    gamma = design_gamma(MODEL, TRAJ, GRID, lam=80.0, layer="vector").gamma
    want = Gains(lam=80.0, gamma=tuple(gamma.tolist()), layer_width=tuple((gamma / 300.0).tolist()), kd=160.0)
    assert got.gains == want  # exactly: same numbers to the last digit
    assert np.array_equal(got.joint_bound, want.error_bound())
    assert got.info["kind"] == "paper"


def test_the_torque_space_design_is_its_gain_layer_and_bound():
    got = designed_gains("torque", MODEL, TRAJ, GRID, CFG)
    td = design_torque_gain(MODEL, TRAJ, GRID, lam=80.0)
    width = td.layer_width(420.0, 160.0)
    want = Gains(lam=80.0, gamma=tuple(td.gamma.tolist()), layer_width=tuple(width.tolist()), kd=160.0)
    assert got.gains == want
    assert np.array_equal(got.joint_bound, td.bound(width, 80.0, 160.0).joint)


class HalfPaper:
    """A user's design: half the paper's switching gain, its layer and bound from the same rule."""

    name = "half-paper"

    def resolve(self, cfg: dict, problem) -> DesignedGains:
        paper = PaperDesign().resolve({**cfg, "layer_bandwidth": None}, problem)
        gamma = np.asarray(paper.gains.gamma) / 2.0
        gains = Gains(**{**paper.gains.__dict__, "gamma": tuple(gamma), "layer_width": tuple(gamma / 300.0)})
        return DesignedGains(gains, gains.error_bound(), {"kind": self.name})


class MyLaw(SlidingModeSat):
    gain_design = HalfPaper()


def test_a_users_law_declares_its_own_design(tmp_path):
    paper = designed_gains("paper", MODEL, TRAJ, GRID, CFG)
    mine = designed_gains(gain_design_of(MyLaw.from_context), MODEL, TRAJ, GRID, CFG)
    assert np.allclose(np.asarray(mine.gains.gamma), np.asarray(paper.gains.gamma) / 2.0)
    assert mine.info["kind"] == "half-paper"
    register_gain_design("half-paper", HalfPaper(), replace=True)  # or by name, as the built-ins are
    assert isinstance(gain_design("half-paper"), HalfPaper)


@pytest.mark.parametrize("bad", [42, "no-such-design", object()])
def test_a_bad_gain_design_is_one_line(bad):
    class Bad(SlidingModeSat):
        gain_design = bad

    with pytest.raises(ConfigError, match="gain_design = .*expected"):
        gain_design_of(Bad.from_context)
