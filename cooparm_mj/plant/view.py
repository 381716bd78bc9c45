"""Named accessors of the plant state: the only place in the project that slices ``qpos``,
``qvel``, ``sensordata`` or other raw ``mjData`` arrays.

All outputs are in the paper's plane: a MuJoCo point (x, y, z) is the plane point (x, z), and an
angle or angular velocity is positive when it turns +x toward +y (about MuJoCo's -y axis).
Wrenches are (f_x, f_y, m) in the world frame, about the jaw face of the gripper.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from controllers.model.closed_chain import solve3
from cooparm_mj.plant.builder import ARMS, FLEX_NAME, build_model, centre_vertices, rod_vertex_coordinates
from cooparm_mj.plant.params import PlantConfig

__all__ = ["BeamSnapshot", "ChordFrame", "hold_torque", "Layout", "Plant", "PlantView", "rod_arc_length"]


class Layout(NamedTuple):
    """Addresses into the compiled model, found once by name."""

    qpos_arm: np.ndarray  # (6,) qpos addresses of the arm joints
    dof_arm: np.ndarray  # (6,) dof addresses of the arm joints
    sens_q: np.ndarray  # (6,) jointpos sensor addresses
    sens_dq: np.ndarray  # (6,)
    sens_force: np.ndarray  # (2, 3) wrist force sensor addresses
    sens_torque: np.ndarray  # (2, 3)
    sites: np.ndarray  # (2,) grasp site ids
    free_vertices: np.ndarray  # flex vertex indices that are free bodies
    sens_vpos: np.ndarray  # (nfree, 3)
    sens_vvel: np.ndarray  # (nfree, 3)
    vert0: int  # first vertex address of the beam flex
    nvert: int
    v_ref: np.ndarray  # (nvert,) undeformed coordinates of the vertices along the beam, m
    arm_bodies: np.ndarray  # (2, 4) body ids: link1, link2, link3, gripper of each arm
    centre_bodies: np.ndarray  # body ids of the free vertex (or two) at the beam centre
    q_rows: slice  # sens_q as a slice of sensordata (the builder makes each sensor group contiguous)
    dq_rows: slice  # sens_dq
    vertex_rows: slice  # sens_vpos and sens_vvel together: (nfree, 6) = (x, y, z, vx, vy, vz) per vertex

    @classmethod
    def of(cls, model: mujoco.MjModel, params: PlantConfig) -> Layout:
        def sens(name: str) -> np.ndarray:
            s = model.sensor(name)
            return np.arange(s.adr[0], s.adr[0] + s.dim[0])

        joints = [model.joint(f"{a}/j{k}") for a in ARMS for k in (1, 2, 3)]
        fid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, FLEX_NAME)
        vert0, nvert = int(model.flex_vertadr[fid]), int(model.flex_vertnum[fid])
        free = [i for i in range(nvert) if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"beam/v{i}") >= 0]
        sens_q = np.concatenate([sens(f"{a}/q{k}") for a in ARMS for k in (1, 2, 3)])
        sens_dq = np.concatenate([sens(f"{a}/dq{k}") for a in ARMS for k in (1, 2, 3)])
        sens_vpos = np.stack([sens(f"beam/v{i}_pos") for i in free])
        sens_vvel = np.stack([sens(f"beam/v{i}_vel") for i in free])
        vertex_rows = np.stack([sens_vpos, sens_vvel], axis=1).ravel()
        return cls(
            qpos_arm=np.array([j.qposadr[0] for j in joints]),
            dof_arm=np.array([j.dofadr[0] for j in joints]),
            sens_q=sens_q,
            sens_dq=sens_dq,
            sens_force=np.stack([sens(f"{a}/wrist_force") for a in ARMS]),
            sens_torque=np.stack([sens(f"{a}/wrist_torque") for a in ARMS]),
            sites=np.array([model.site(f"{a}/grasp").id for a in ARMS]),
            free_vertices=np.array(free),
            sens_vpos=sens_vpos,
            sens_vvel=sens_vvel,
            vert0=vert0,
            nvert=nvert,
            v_ref=rod_vertex_coordinates(params),
            centre_bodies=np.array([model.body(f"beam/v{i}").id for i in centre_vertices(params)]),
            arm_bodies=np.array(
                [[model.body(f"{a}/{b}").id for b in ("link1", "link2", "link3", "gripper")] for a in ARMS]
            ),
            q_rows=_as_slice("joint angle sensors", sens_q),
            dq_rows=_as_slice("joint rate sensors", sens_dq),
            vertex_rows=_as_slice("vertex position and velocity sensors", vertex_rows),
        )


def _as_slice(what: str, addresses: np.ndarray) -> slice:
    """``addresses`` as a slice of ``sensordata``; the hot paths read sensor groups as views."""
    start = int(addresses[0])
    if not np.array_equal(addresses, np.arange(start, start + len(addresses))):
        raise RuntimeError(f"the {what} are not contiguous in sensordata (addresses {addresses.tolist()})")
    return slice(start, start + len(addresses))


class ChordFrame(NamedTuple):
    """The beam's floating frame as the plant measures it: origin midway between the jaw faces, x
    axis along the chord. ``pose = (p_ox, p_oy, theta)`` and its time derivative."""

    pose: np.ndarray  # (3,) m, m, rad
    velocity: np.ndarray  # (3,) m/s, m/s, rad/s


class BeamSnapshot(NamedTuple):
    """See :meth:`PlantView.beam_snapshot`. Shapes (2, 3), (2, 3), -, (nfree,) x 3; ``s``, ``w``,
    ``dw`` are the rows of one (3, nfree) array, ``s_w_dw``."""

    grasp_poses: np.ndarray
    grasp_velocities: np.ndarray
    frame: ChordFrame
    s: np.ndarray
    w: np.ndarray
    dw: np.ndarray
    s_w_dw: np.ndarray


class PlantView:
    """Read access to one plant's ``MjData`` through named quantities."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, params: PlantConfig):
        self.model, self.data, self.params = model, data, params
        self.layout = Layout.of(model, params)
        self._jacp, self._jacr = np.empty((3, model.nv)), np.empty((3, model.nv))
        self._site_ids = [int(i) for i in self.layout.sites]
        lay = self.layout
        self._ft_rows = [
            _as_slice("wrist force and torque sensors", np.concatenate([lay.sens_force[j], lay.sens_torque[j]]))
            for j in range(2)
        ]
        dof = self.layout.dof_arm
        self._arm_dofs = [
            slice(int(dof[3 * j]), int(dof[3 * j]) + 3)
            if np.array_equal(np.diff(dof[3 * j : 3 * j + 3]), [1, 1])
            else dof[3 * j : 3 * j + 3]
            for j in range(2)
        ]

    # -- arms --------------------------------------------------------------------------------
    def joint_angles(self) -> np.ndarray:
        """Encoder readings phi = (phi_1, phi_2), rad, shape (6,)."""
        return self.data.sensordata[self.layout.q_rows].copy()

    def joint_velocities(self) -> np.ndarray:
        """Encoder rates, rad/s, shape (6,)."""
        return self.data.sensordata[self.layout.dq_rows].copy()

    def set_joint_state(self, phi, dphi=None) -> None:
        """Write arm joint angles (and rates) into qpos/qvel (no forward pass)."""
        self.data.qpos[self.layout.qpos_arm] = phi
        if dphi is not None:
            self.data.qvel[self.layout.dof_arm] = dphi

    def set_torques(self, tau) -> None:
        self.data.ctrl[:] = tau

    def arm_points(self) -> np.ndarray:
        """Joint and jaw positions of both arms for drawing: (2, 4, 2) = arm, (shoulder, elbow,
        wrist, jaw face), plane coordinates in m."""
        out = np.empty((2, 4, 2))
        for j, ids in enumerate(self.layout.arm_bodies):
            out[j] = self.data.xpos[ids][:, [0, 2]]
        return out

    def push_beam_centre(self, force) -> None:
        """Apply an external force (f_x, f_y) in N, in the plane, at the beam centre (shared by the
        centre vertex or vertices) until changed; zero removes it."""
        ids = self.layout.centre_bodies
        f = np.asarray(force, dtype=float) / len(ids)
        self.data.xfrc_applied[ids, 0] = f[0]
        self.data.xfrc_applied[ids, 2] = f[1]

    # -- grasps -----------------------------------------------------------------------------
    def grasp_poses(self) -> np.ndarray:
        """Jaw-face poses (x, y, psi) of both grippers, shape (2, 3)."""
        out = np.empty((2, 3))
        for j, sid in enumerate(self._site_ids):
            p = self.data.site_xpos[sid]
            xm = self.data.site_xmat[sid]  # row-major 3x3; column 0 is the site x axis
            out[j] = (p[0], p[2], math.atan2(xm[6], xm[0]))
        return out

    def grasp_velocities(self) -> np.ndarray:
        """Jaw-face twists (v_x, v_y, omega), shape (2, 3)."""
        out = np.empty((2, 3))
        vel = np.empty(6)
        for j, sid in enumerate(self.layout.sites):
            mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, sid, vel, 0)
            out[j] = (vel[3], vel[5], -vel[1])
        return out

    def wrist_wrenches(self) -> np.ndarray:
        """Wrench (f_x, f_y, m) that each arm applies to the beam at its jaw face, world frame,
        shape (2, 3); row 1 is the paper's f2.

        The wrist force/torque sensor is the wrench link 3 applies to the gripper body (which holds
        the clamped stub of the beam). MuJoCo 4.0.1 computes it in ``mj_rnePostConstraint``, which
        leaves out the forces of flexes: the rod's elastic (passive) forces and its edge-equality
        forces on the clamped vertices. Both act on the gripper only through the arm's own joints,
        so they are recovered exactly from their joint-space images ``qfrc_spring`` and
        ``qfrc_constraint`` at that arm's dofs, through the jaw-face Jacobian: W = J^{-T} Q.
        """
        return np.array([self.wrist_wrench(0), self.wrist_wrench(1)])

    def wrist_wrench(self, arm: int) -> np.ndarray:
        """Row ``arm`` (0 or 1) of :meth:`wrist_wrenches`, shape (3,)."""
        m, d = self.model, self.data
        sid = self._site_ids[arm]
        R = d.site_xmat[sid].tolist()  # row-major 3x3: world = R local
        f0, f1, f2, t0, t1, t2 = d.sensordata[self._ft_rows[arm]].tolist()
        f, t = (f0, f1, f2), (t0, t1, t2)
        fx = R[0] * f[0] + R[1] * f[1] + R[2] * f[2]
        fz = R[6] * f[0] + R[7] * f[1] + R[8] * f[2]
        ty = R[3] * t[0] + R[4] * t[1] + R[5] * t[2]
        dofs = self._arm_dofs[arm]
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, sid)
        # J^T (rows: the arm's dofs; columns: x, y of the jaw face and its plane angle)
        (jx0, jx1, jx2), (jz0, jz1, jz2) = self._jacp[::2, dofs].tolist()
        jr0, jr1, jr2 = self._jacr[1, dofs].tolist()
        JT = ((jx0, jz0, -jr0), (jx1, jz1, -jr1), (jx2, jz2, -jr2))
        Q = (d.qfrc_spring[dofs] + d.qfrc_constraint[dofs]).tolist()
        r0, r1, r2 = solve3(JT, Q)  # the rod's wrench on the gripper
        return np.array([fx - r0, fz - r1, -ty - r2])

    # -- beam -------------------------------------------------------------------------------
    def vertex_positions(self) -> np.ndarray:
        """All rod vertices in the plane, shape (N+1, 2), m."""
        lay = self.layout
        return self.data.flexvert_xpos[lay.vert0 : lay.vert0 + lay.nvert][:, [0, 2]].copy()

    def free_vertex_positions(self) -> np.ndarray:
        """Free (unclamped) vertices from the position sensors, shape (nfree, 2), m."""
        return self.data.sensordata[self.layout.sens_vpos][:, [0, 2]].copy()

    def free_vertex_velocities(self) -> np.ndarray:
        """Free vertex velocities from the velocity sensors, shape (nfree, 2), m/s."""
        return self.data.sensordata[self.layout.sens_vvel][:, [0, 2]].copy()

    def chord_frame(self, poses: np.ndarray | None = None, velocities: np.ndarray | None = None) -> ChordFrame:
        """The beam's floating frame (p_o, theta) from the two jaw faces, and its rate (from
        ``poses``/``velocities`` of the grasps when given)."""
        g = self.grasp_poses() if poses is None else poses
        gd = self.grasp_velocities() if velocities is None else velocities
        d = g[1, :2] - g[0, :2]
        dd = gd[1, :2] - gd[0, :2]
        pose = np.array([*(0.5 * (g[0, :2] + g[1, :2])), math.atan2(d[1], d[0])])
        vel = np.array([*(0.5 * (gd[0, :2] + gd[1, :2])), (d[0] * dd[1] - d[1] * dd[0]) / (d @ d)])
        return ChordFrame(pose, vel)

    def beam_snapshot(self) -> BeamSnapshot:
        """Grasp poses and twists, chord frame, and the free vertices' deflections and their rates
        in that frame, computed once for the current state (the same quantities as
        :meth:`chord_frame`, :meth:`deflections` and :meth:`deflection_rates`, in one pass: the
        sensor block ``(x, y, z, vx, vy, vz)`` per free vertex times one 6x3 matrix)."""
        g, gd = self.grasp_poses(), self.grasp_velocities()
        (x0, y0, _), (x1, y1, _) = g.tolist()
        (u0, v0, _), (u1, v1, _) = gd.tolist()
        dx, dy, ddx, ddy = x1 - x0, y1 - y0, u1 - u0, v1 - v0
        px, py, th = 0.5 * (x0 + x1), 0.5 * (y0 + y1), math.atan2(dy, dx)
        vx, vy, thd = 0.5 * (u0 + u1), 0.5 * (v0 + v1), (dx * ddy - dy * ddx) / (dx * dx + dy * dy)
        frame = ChordFrame(np.array([px, py, th]), np.array([vx, vy, thd]))
        c, sn = math.cos(th), math.sin(th)
        # plane point (x, z) of MuJoCo; s = t.(x - p), w = n.(x - p), dw = n.(xd - pd) - thd s
        A = (
            (c, 0.0, sn, 0.0, 0.0, 0.0),
            (-sn, 0.0, c, 0.0, 0.0, 0.0),
            (-thd * c, 0.0, -thd * sn, -sn, 0.0, c),
        )
        sp = c * px + sn * py
        swd = A @ self.data.sensordata[self.layout.vertex_rows].reshape(-1, 6).T  # (3, nfree)
        swd += ((-sp,), (sn * px - c * py,), (thd * sp + sn * vx - c * vy,))
        s, w, dw = swd
        return BeamSnapshot(g, gd, frame, s, w, dw, swd)

    def rod_length(self) -> float:
        """Arc length of the rod between the two jaw faces (the middles of the clamped edges), m:
        equals l when the rod does not stretch, whatever it bends (bending shortens the chord)."""
        return float(rod_arc_length(self.rod_vertices()))

    def deflections(self, frame: ChordFrame | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Free vertices in the chord frame: coordinates ``s`` along the chord from its centre and
        deflections ``w`` normal to it (m), each shape (nfree,). ``frame``: a chord frame already
        computed for the current state (saves recomputing it)."""
        frame = frame or self.chord_frame()
        th = frame.pose[2]
        t = np.array([math.cos(th), math.sin(th)])
        n = np.array([-t[1], t[0]])
        rel = self.free_vertex_positions() - frame.pose[:2]
        return rel @ t, rel @ n

    def deflection_rates(self, frame: ChordFrame | None = None) -> np.ndarray:
        """Time derivative of the free vertices' deflections ``w`` in the rotating chord frame, m/s,
        shape (nfree,): d/dt[(x - p_o) . n] = (xdot - pdot_o) . n - thetadot (x - p_o) . t."""
        frame = frame or self.chord_frame()
        th, thd = frame.pose[2], frame.velocity[2]
        t = np.array([math.cos(th), math.sin(th)])
        n = np.array([-t[1], t[0]])
        rel = self.free_vertex_positions() - frame.pose[:2]
        vrel = self.free_vertex_velocities() - frame.velocity[:2]
        return vrel @ n - thd * (rel @ t)

    def grasp_violation(self, poses: np.ndarray | None = None) -> tuple[float, float]:
        """How far each clamp is from rigid: the largest distance (m) between a jaw face and the
        midpoint of the rod edge it clamps, and the largest angle (rad) between that edge and the
        gripper's beam axis."""
        lay = self.layout
        xv = self.data.flexvert_xpos
        ends = (xv[lay.vert0 : lay.vert0 + 2].tolist(), xv[lay.vert0 + lay.nvert - 2 : lay.vert0 + lay.nvert].tolist())
        g = (self.grasp_poses() if poses is None else poses).tolist()
        a = self.params.arms.grasp_angle
        dist = ang = 0.0
        for j, (p0, p1) in enumerate(ends):
            x0, z0, x1, z1 = p0[0], p0[2], p1[0], p1[2]
            dist = max(dist, math.hypot(0.5 * (x0 + x1) - g[j][0], 0.5 * (z0 + z1) - g[j][1]))
            th_grip = g[j][2] - (a if j == 0 else math.pi - a)
            ang = max(ang, abs(math.remainder(math.atan2(z1 - z0, x1 - x0) - th_grip, 2 * math.pi)))
        return dist, ang

    def rod_vertices(self) -> np.ndarray:
        """All rod vertices, MuJoCo world coordinates, shape (N+1, 3), m (a view of ``mjData``: copy to keep)."""
        lay = self.layout
        return self.data.flexvert_xpos[lay.vert0 : lay.vert0 + lay.nvert]

    def place_beam(self, beam_pose) -> None:
        """Put the plant at rest with a straight beam at ``beam_pose`` (p_ox, p_oy, theta; m, m, rad):
        the arms at its closed-chain inverse kinematics, the free vertices moved rigidly with it from
        their ``qpos0`` places (a rigid motion leaves the rod unstressed), all velocities zero; then
        ``mj_forward``. ``ConfigError`` when the pose is out of reach (as the builder's)."""
        from cooparm_mj.plant.geometry import closed_chain_ik

        m, d, params = self.model, self.data, self.params
        pose = np.asarray(beam_pose, dtype=float)
        p0 = np.asarray(params.arms.initial_beam_pose, dtype=float)
        phi = closed_chain_ik(params, pose, what="beam pose")
        d.qpos[:] = m.qpos0
        d.qvel[:] = 0.0
        d.qpos[self.layout.qpos_arm] = phi
        c0, s0, c1, s1 = math.cos(p0[2]), math.sin(p0[2]), math.cos(pose[2]), math.sin(pose[2])
        for i in self.layout.free_vertices:
            body = m.body(f"beam/v{int(i)}")
            ref = m.body_pos[body.id]  # a world body at rest in qpos0: its place on the straight beam
            dx, dz = ref[0] - p0[0], ref[2] - p0[1]
            u, v = c0 * dx + s0 * dz, -s0 * dx + c0 * dz  # in the initial chord frame
            new = np.array([pose[0] + c1 * u - s1 * v, ref[1], pose[1] + s1 * u + c1 * v])
            delta = new - ref
            for j in range(int(m.body_jntadr[body.id]), int(m.body_jntadr[body.id] + m.body_jntnum[body.id])):
                if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
                    d.qpos[m.jnt_qposadr[j]] = float(m.jnt_axis[j] @ delta)
        mujoco.mj_forward(m, d)


def rod_arc_length(vertices: np.ndarray) -> np.ndarray:
    """Arc length (m) between the middles of the first and last edges of a rod's vertex chain
    ``(..., N+1, 3)`` (one length per chain, so a run's recorded vertices give one per tick)."""
    e = np.diff(vertices, axis=-2)
    n = np.sqrt(np.einsum("...ij,...ij->...i", e, e))
    return n.sum(axis=-1) - 0.5 * (n[..., 0] + n[..., -1])


HOLD_KP, HOLD_KD = 4000.0, 400.0  # N m/rad, N m s/rad: the stiff joint PD of a privileged hold


def hold_torque(model: mujoco.MjModel, data: mujoco.MjData, phi_d, dphi_d=0.0, *, kp=HOLD_KP, kd=HOLD_KD):
    """Torques (one per actuated joint, N m) that hold the arms at ``phi_d`` (rad) with rate
    ``dphi_d``: a stiff joint PD plus MuJoCo's own bias forces, ``kp (phi_d - phi) + kd (dphi_d -
    dphi) + qfrc_bias``. A privileged tracker (it reads the plant's state and bias forces), used only
    to settle, verify and test the plant, never as a controller."""
    joints = model.actuator_trnid[:, 0]
    qadr, dadr = model.jnt_qposadr[joints], model.jnt_dofadr[joints]
    return kp * (phi_d - data.qpos[qadr]) + kd * (dphi_d - data.qvel[dadr]) + data.qfrc_bias[dadr]


class Plant:
    """A compiled plant with its data and accessors: ``Plant(params).view.joint_angles()``."""

    def __init__(self, params: PlantConfig, model: mujoco.MjModel | None = None):
        self.params = params
        self.model = model if model is not None else build_model(params)
        self.data = mujoco.MjData(self.model)
        self.view = PlantView(self.model, self.data, params)
        mujoco.mj_forward(self.model, self.data)

    def reset(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)

    def step(self, tau, nstep: int = 1) -> None:
        """Apply joint torques ``tau`` (6,) for ``nstep`` physics steps (zero-order hold)."""
        self.data.ctrl[:] = tau
        mujoco.mj_step(self.model, self.data, nstep)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def settle(self, duration: float, *, kp: float = HOLD_KP, kd: float = HOLD_KD) -> float | None:
        """Bring the plant to rest at its initial pose before a run: the arms hold qpos0 (stiff joint
        PD plus MuJoCo's own bias forces) while the beam sags to its static shape under gravity and
        its transient decays; then the clock is reset to 0. The beam starts straight in qpos0 (its
        rest shape), so without this a run would begin with the beam dropping into its sag.

        Returns None, or the settling time (s from its start) at which the plant diverged (a MuJoCo
        warning or a non-finite state); settling stops there and :meth:`divergence` says why."""
        lay, m, d = self.view.layout, self.model, self.data
        q0 = m.qpos0[lay.qpos_arm]
        for k in range(int(round(duration / m.opt.timestep))):
            d.ctrl[:] = hold_torque(m, d, q0, kp=kp, kd=kd)
            mujoco.mj_step(m, d)
            if self.divergence():
                return (k + 1) * m.opt.timestep
        d.time = 0.0
        mujoco.mj_forward(m, d)
        return None

    def divergence(self) -> str:
        """Why the plant's state is no longer usable (a MuJoCo warning or a non-finite state), or ""."""
        if self.has_warnings():
            return f"MuJoCo warnings {self.warnings()}"
        if not (np.isfinite(self.data.qpos).all() and np.isfinite(self.data.qvel).all()):
            return "non-finite state"
        return ""

    def has_warnings(self) -> bool:
        """Whether MuJoCo raised any warning so far (cheap: one array test)."""
        return bool(self.data.warning.number.any())

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name (empty when none)."""
        out = {}
        for k, w in enumerate(self.data.warning):
            if w.number:
                out[mujoco.mjtWarning(k).name] = int(w.number)
        return out
