"""The MuJoCo plant: models compile and step cleanly, accessors, IK closure, determinism."""

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from cooparm_mj.plant.builder import build_spec
from cooparm_mj.plant.geometry import arm_fk, closed_chain_ik, grasp_poses
from cooparm_mj.plant.params import load_preset, preset_names
from cooparm_mj.plant.view import Plant, PlantView, hold_torque

MODELS = sorted((Path(__file__).resolve().parents[2] / "models").glob("*.xml"))


def _hold_step(model: mujoco.MjModel, data: mujoco.MjData, nstep: int) -> None:
    """Step while every actuated joint is held at qpos0 (``hold_torque``)."""
    qadr = model.jnt_qposadr[model.actuator_trnid[:, 0]]
    for _ in range(nstep):
        data.ctrl[:] = hold_torque(model, data, model.qpos0[qadr])
        mujoco.mj_step(model, data)


def _no_warnings(data: mujoco.MjData) -> dict:
    return {mujoco.mjtWarning(k).name: w.number for k, w in enumerate(data.warning) if w.number}


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.name)
def test_mjcf_file_steps_one_second_without_warnings(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    _hold_step(model, data, int(round(1.0 / model.opt.timestep)))
    assert _no_warnings(data) == {}
    assert np.all(np.isfinite(data.qpos))


@pytest.mark.parametrize("preset", preset_names())
def test_preset_steps_one_second_without_warnings(preset):
    plant = Plant(load_preset(preset))
    _hold_step(plant.model, plant.data, int(round(1.0 / plant.model.opt.timestep)))
    assert plant.warnings() == {}
    # held still, the beam stays clamped and its deflection stays at the static sag scale: below the
    # linear clamped-clamped sag rho A g l^4 / (384 EI) (a long beam's membrane tension only lowers it)
    _, w = plant.view.deflections()
    beam = plant.params.beam
    sag = beam.rho_A * abs(plant.params.gravity) * beam.length**4 / (384.0 * beam.EI)
    assert np.max(np.abs(w)) < 1.5 * sag + 1e-3


def test_exported_paper_mjcf_is_the_builder_output(paper, tmp_path):
    """models/cooparm_paper.xml must not drift from what the builder makes for the paper preset: the
    file is exactly what ``export_mjcf`` writes today, and the model it loads is the builder's."""
    from cooparm_mj.plant.builder import build_model, export_mjcf

    export_mjcf(paper, tmp_path / "paper.xml")
    filed_text = (Path(MODELS[0]).parent / "cooparm_paper.xml").read_text()
    assert (tmp_path / "paper.xml").read_text() == filed_text, "regenerate: cooparm export-mjcf"

    built = build_model(paper)
    filed = mujoco.MjModel.from_xml_path(str(Path(MODELS[0]).parent / "cooparm_paper.xml"))
    assert (built.nq, built.nv, built.nbody, built.nsensordata) == (filed.nq, filed.nv, filed.nbody, filed.nsensordata)
    np.testing.assert_allclose(built.body_mass, filed.body_mass, rtol=1e-6)
    np.testing.assert_allclose(built.body_inertia, filed.body_inertia, rtol=1e-5, atol=1e-12)
    np.testing.assert_allclose(built.flex_vert, filed.flex_vert, atol=1e-6)
    # MjSpec.to_xml writes 6 significant digits: the filed model agrees to that precision
    np.testing.assert_allclose(built.qpos0, filed.qpos0, atol=1e-5)


def test_grasp_accessors_match_hand_computed_pose(paper):
    """All joints at zero: every link lies along +x, so gripper j sits at base_j + (3 m, 0), psi = 0.
    At qpos0 the grasps are the beam ends of the initial pose and the chord frame is that pose."""
    plant = Plant(paper)
    view = plant.view
    np.testing.assert_allclose(view.grasp_poses(), grasp_poses(paper, paper.arms.initial_beam_pose), atol=1e-12)
    np.testing.assert_allclose(view.chord_frame().pose, paper.arms.initial_beam_pose, atol=1e-12)
    _, w = view.deflections()
    np.testing.assert_allclose(w, 0.0, atol=1e-12)

    view.set_joint_state(np.zeros(6))
    mujoco.mj_kinematics(plant.model, plant.data)
    for j, (bx, by) in enumerate(paper.arms.base_positions):
        np.testing.assert_allclose(view.grasp_poses()[j], [bx + 3.0, by, 0.0], atol=1e-12)


def test_grasp_velocity_matches_finite_difference_of_pose(paper, rng):
    plant = Plant(paper)
    view = plant.view
    phi = view.joint_angles() + rng.uniform(-0.05, 0.05, 6)
    dphi = rng.uniform(-1, 1, 6)
    h = 1e-7
    view.set_joint_state(phi, dphi)
    mujoco.mj_forward(plant.model, plant.data)
    vel = view.grasp_velocities()
    poses = []
    for sgn in (1, -1):
        view.set_joint_state(phi + sgn * h * dphi)
        mujoco.mj_kinematics(plant.model, plant.data)
        poses.append(view.grasp_poses())
    np.testing.assert_allclose(vel, (poses[0] - poses[1]) / (2 * h), atol=1e-6)


def test_forward_kinematics_agrees_with_mujoco(paper, rng):
    plant = Plant(paper)
    for _ in range(5):
        phi = rng.uniform(-math.pi, math.pi, 6)
        plant.view.set_joint_state(phi)
        mujoco.mj_kinematics(plant.model, plant.data)
        for j in range(2):
            fk = arm_fk(paper, j, phi[3 * j : 3 * j + 3])
            got = plant.view.grasp_poses()[j]
            np.testing.assert_allclose(got[:2], fk[:2], atol=1e-12)
            assert abs(math.remainder(got[2] - fk[2], 2 * math.pi)) < 1e-12


@pytest.mark.parametrize("dx,dy,dth", [(0.3, 0.3, 30), (-0.3, -0.3, -30), (0.3, -0.3, 30), (-0.3, 0.3, -30), (0, 0, 0)])
def test_ik_closes_the_chain_below_a_micrometre(paper, dx, dy, dth):
    """Across the workspace the later scenarios use (centre +-0.3 m, rotation +-30 deg), MuJoCo's
    jaw faces land on the beam ends computed from the beam pose."""
    q0 = np.array(paper.arms.initial_beam_pose)
    pose = q0 + [dx, dy, math.radians(dth)]
    plant = Plant(paper)
    plant.view.set_joint_state(closed_chain_ik(paper, pose))
    mujoco.mj_kinematics(plant.model, plant.data)
    got = plant.view.grasp_poses()
    want = grasp_poses(paper, pose)
    assert np.max(np.linalg.norm(got[:, :2] - want[:, :2], axis=1)) < 1e-6


def test_wrist_wrenches_carry_the_beam_weight(paper):
    """Held still, the two arms' vertical forces on the beam sum to its weight and the horizontal
    ones cancel (Newton's second law for the beam at rest)."""
    plant = Plant(paper)
    _hold_step(plant.model, plant.data, 3000)
    w = plant.view.wrist_wrenches()
    weight = paper.beam.mass * paper.gravity
    assert abs(w[:, 1].sum() - weight) < 0.01 * weight
    assert abs(w[:, 0].sum()) < 0.01 * weight


def _random_rollout(params, seed: int, nstep: int = 1500) -> np.ndarray:
    plant = Plant(params)
    rng = np.random.default_rng(seed)
    tau = rng.uniform(-20, 20, 6)
    joints = plant.model.actuator_trnid[:, 0]
    dadr = plant.model.jnt_dofadr[joints]
    for k in range(nstep):
        if k % 100 == 0:
            tau = rng.uniform(-20, 20, 6)
        plant.step(tau + plant.data.qfrc_bias[dadr])
    return plant.data.qpos.copy()


def test_same_seed_gives_the_same_trajectory(paper):
    a, b, c = (_random_rollout(paper, s) for s in (7, 7, 8))
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - c)) > 1e-6


def _kicked(params, seed: int = 3) -> Plant:
    """A plant in a generic moving state: random torque kicks over the holding torques for 50 ms
    (the arms and the rod move, bend and stretch; every quantity of the snapshot is non-trivial)."""
    plant = Plant(params)
    rng = np.random.default_rng(seed)
    dadr = plant.model.jnt_dofadr[plant.model.actuator_trnid[:, 0]]
    for k in range(500):
        if k % 100 == 0:
            kick = rng.uniform(-30, 30, 6)
        plant.step(kick + plant.data.qfrc_bias[dadr])
    return plant


@pytest.mark.parametrize("preset,planar", [("paper", True), ("fast", True), ("paper", False)])
def test_one_pass_snapshot_equals_the_accessors_mujoco_computes(preset, planar):
    """The one-pass ``beam_snapshot`` (analytic hinge Jacobian, twist sensors, persistent views)
    gives what MuJoCo's own functions give, to round-off, in a moving, bending state: jaw-face
    twists from ``mj_objectVelocity``, wrist wrenches from ``mj_jacSite`` and a LAPACK solve,
    jaw-face poses by the arms' forward kinematics, and the same grasp violation and encoders as
    the separate accessors."""
    params = load_preset(preset)
    params = dataclasses.replace(params, plant=dataclasses.replace(params.plant, planar=planar))
    plant = _kicked(params)
    m, d, view = plant.model, plant.data, plant.view
    snap = view.beam_snapshot()
    vel, twists = np.empty(6), []
    for sid in view.layout.sites:
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, int(sid), vel, 0)
        twists.append((vel[3], vel[5], -vel[1]))
    np.testing.assert_allclose(snap.grasp_velocities, twists, rtol=0, atol=1e-12 * np.abs(twists).max())
    jacp, jacr = np.empty((3, m.nv)), np.empty((3, m.nv))
    for j, sid in enumerate(view.layout.sites):
        mujoco.mj_jacSite(m, d, jacp, jacr, int(sid))
        dofs = view.layout.dof_arm[3 * j : 3 * j + 3]
        JT = np.stack([jacp[0, dofs], jacp[2, dofs], -jacr[1, dofs]], axis=1)
        rod = np.linalg.solve(JT, d.qfrc_spring[dofs] + d.qfrc_constraint[dofs])
        R = d.site_xmat[sid].reshape(3, 3)
        f = R @ d.sensordata[view.layout.sens_force[j]]
        t = R @ d.sensordata[view.layout.sens_torque[j]]
        want = np.array([f[0], f[2], -t[1]]) - rod
        np.testing.assert_allclose(snap.wrenches[j], want, rtol=1e-9, atol=1e-9 * np.abs(want).max())
    fk = [arm_fk(params, j, view.joint_angles()[3 * j : 3 * j + 3]) for j in (0, 1)]
    np.testing.assert_allclose(snap.grasp_poses, fk, atol=1e-12)
    np.testing.assert_allclose(snap.grasp_violation, view.grasp_violation(), rtol=1e-9, atol=1e-15)
    np.testing.assert_array_equal(snap.encoders, np.concatenate([view.joint_angles(), view.joint_velocities()]))


@pytest.mark.parametrize("preset", ["paper", "fast"])
def test_drawing_points_are_the_accessors_points_written_in_place(preset):
    """``drawing_points`` (what the recorder buffers per scene tick) holds exactly the values of
    ``arm_points``, ``vertex_positions`` and ``free_vertex_positions`` in a moving, bending state,
    writes them into a slice of a larger row without touching the rest of it, and refuses an
    ``out`` it could not write in place."""
    view = _kicked(load_preset(preset)).view
    want = np.concatenate([view.arm_points().reshape(-1, 2), view.vertex_positions(), view.free_vertex_positions()])
    assert len(want) == view.n_drawing_points == 8 + view.layout.nvert + len(view.layout.free_vertices)
    np.testing.assert_array_equal(view.drawing_points(), want)
    row = np.full(3 + 2 * view.n_drawing_points + 2, -7.0)
    assert np.shares_memory(view.drawing_points(out=row[3:-2]), row)
    np.testing.assert_array_equal(row[3:-2], want.ravel())
    assert np.all(row[:3] == -7.0) and np.all(row[-2:] == -7.0)
    with pytest.raises(ValueError, match="C-contiguous"):  # reshaped, a strided out may be a copy
        view.drawing_points(out=np.zeros((view.n_drawing_points, 4))[:, ::2])


@pytest.mark.parametrize(
    "tilt, what",
    [
        (lambda spec: setattr(spec.joint("arm1/j2"), "axis", [0.1, -1.0, 0.0]), "arm joint 'arm1/j2'"),
        (lambda spec: setattr(spec.body("arm2/gripper"), "quat", [0.99, 0.1, 0.0, 0.0]), "grasp site 'arm2/grasp'"),
    ],
)
def test_readout_refuses_arms_that_leave_the_plane(paper, tilt, what):
    """The one-pass readout's planar formulas (hinge Jacobian, jaw-face rotation) hold only for arms
    that turn about the plane's normal; a model with a tilted hinge or gripper is refused by name
    instead of read wrongly."""
    spec = build_spec(paper)
    tilt(spec)
    model = spec.compile()
    with pytest.raises(RuntimeError, match=what):
        PlantView(model, mujoco.MjData(model), paper)
