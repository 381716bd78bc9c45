"""Named accessors of the plant state: the only place in the project that slices ``qpos``,
``qvel``, ``sensordata`` or other raw ``mjData`` arrays.

All outputs are in the paper's plane: a MuJoCo point (x, y, z) is the plane point (x, z), and an
angle or angular velocity is positive when it turns +x toward +y (about MuJoCo's -y axis).
Wrenches are (f_x, f_y, m) in the world frame, about the jaw face of the gripper.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import mujoco
import numpy as np

from cooparm_mj.plant.builder import ARMS, FLEX_NAME, build_model, centre_vertices, rod_vertex_coordinates
from cooparm_mj.plant.params import PlantConfig

__all__ = [
    "BeamSnapshot",
    "ChordFrame",
    "chord_coordinates",
    "hold_torque",
    "Layout",
    "Plant",
    "PlantView",
    "rod_arc_length",
]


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
            return _sensor_rows(model, name)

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


def _planar_arms(model: mujoco.MjModel, joints, sites: slice, held=()) -> tuple[float, ...]:
    """The y component (+1 or -1) of each arm hinge's world axis; ``RuntimeError`` unless the arms
    are planar in every pose: each hinge has a local axis ``(0, +-1, 0)``, and every body from it
    (or from a grasp site) to the world is turned about y only (its ``body_quat`` has no x or z
    part) and moves by these hinges only, as does each grasp site (``site_quat``). Rotations about
    one axis compose exactly, so the hinges' world axes stay exactly their local ones and the jaw
    faces' quaternions have no x or z part, which the one-pass readout uses.

    ``held``: the joints of a spatial arm that stiff servos hold at their angles
    (``plant.held_joints = "servo"``; ``joints`` are then the arm joints' ids, not consecutive).
    They may move the grasp sites too: the plant is then planar at the hold angles only, and the
    readout reads the in-plane projection of poses and wrenches (docs/ur5e.md: the pose readout
    measured equal to MuJoCo's jaw-face pose with the jaw faces 35 um out of the plane)."""

    def chain(body: int) -> list[int]:
        out = []
        while body > 0:
            out.append(body)
            body = int(model.body_parentid[body])
        return out

    def about_y(quat) -> bool:
        return quat[1] == 0.0 and quat[3] == 0.0

    hinges = set(range(joints.start, joints.stop)) if isinstance(joints, slice) else {int(j) for j in joints}
    signs = []
    for j in sorted(hinges):
        axis = model.jnt_axis[j]
        planar = model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and axis[0] == 0.0 and axis[2] == 0.0
        planar = (
            planar and abs(axis[1]) == 1.0 and all(about_y(model.body_quat[b]) for b in chain(int(model.jnt_bodyid[j])))
        )
        if not planar:
            raise RuntimeError(f"arm joint {model.joint(j).name!r} is not a hinge about the plane's normal (y)")
        signs.append(float(axis[1]))
    for site in range(sites.start, sites.stop):
        bodies = chain(int(model.site_bodyid[site]))
        moved = {
            int(j) for b in bodies for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b])
        }
        if not (
            about_y(model.site_quat[site])
            and all(about_y(model.body_quat[b]) for b in bodies)
            and moved <= hinges | {int(j) for j in held}
        ):
            raise RuntimeError(f"grasp site {model.site(site).name!r} does not stay in the plane (turned about y only)")
    return tuple(signs)


def _sensor_rows(model: mujoco.MjModel, name: str) -> np.ndarray:
    """The ``sensordata`` addresses of sensor ``name``."""
    s = model.sensor(name)
    return np.arange(s.adr[0], s.adr[0] + s.dim[0])


def _as_slice(what: str, addresses: np.ndarray) -> slice:
    """Consecutive ``addresses`` (of sensordata rows, sites, joints or dofs) as a slice; the hot
    paths read each group as a view."""
    addresses = np.asarray(addresses, dtype=int)
    start = int(addresses[0])
    if not np.array_equal(addresses, np.arange(start, start + len(addresses))):
        raise RuntimeError(f"the {what} are not consecutive in the model (addresses {addresses.tolist()})")
    return slice(start, start + len(addresses))


class ChordFrame(NamedTuple):
    """The beam's floating frame as the plant measures it: origin midway between the jaw faces, x
    axis along the chord. ``pose = (p_ox, p_oy, theta)`` and its time derivative."""

    pose: np.ndarray  # (3,) m, m, rad
    velocity: np.ndarray  # (3,) m/s, m/s, rad/s


class BeamSnapshot(NamedTuple):
    """See :meth:`PlantView.beam_snapshot`. Shapes (2, 3), (2, 3), -, (nfree,) x 3; ``s``, ``w``,
    ``dw`` are the rows of one (3, nfree) array, ``s_w_dw``; ``wrenches`` (2, 3) as
    :meth:`PlantView.wrist_wrenches`; ``grasp_violation`` (m, rad) as :meth:`PlantView.grasp_violation`;
    ``encoders`` the 12 encoder readings (angles, then rates) and ``angles`` the jaw-face and chord
    angles and rates ``(psi_1, psi_2, omega_1, omega_2, theta, theta_dot)`` as floats (rad, rad/s),
    for the observer."""

    grasp_poses: np.ndarray
    grasp_velocities: np.ndarray
    frame: ChordFrame
    s: np.ndarray
    w: np.ndarray
    dw: np.ndarray
    s_w_dw: np.ndarray
    wrenches: np.ndarray
    grasp_violation: tuple[float, float]
    encoders: np.ndarray
    angles: tuple[float, float, float, float, float, float]


class PlantView:
    """Read access to one plant's ``MjData`` through named quantities."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, params: PlantConfig):
        self.model, self.data, self.params = model, data, params
        self.layout = lay = Layout.of(model, params)
        # Persistent views of mjData's arrays, made once: MjData never reallocates them, and every
        # attribute access or fancy index of the bindings builds a new array (the hot path,
        # beam_snapshot, reads them every tick). The builder makes every group consecutive.
        sd = data.sensordata
        sites = _as_slice("grasp sites", lay.sites)
        held = _held_joint_ids(model)
        if len(held) == 0:
            joints = _as_slice("arm joints", _arm_joint_ids(model))
            dofs = _as_slice("arm dofs", lay.dof_arm)
        else:  # a spatial arm's held joints sit between the arm joints in the tree
            joints, dofs = _arm_joint_ids(model), lay.dof_arm
        # The head of sensordata, one contiguous block (models/arms.xml declares it in this order):
        # encoders (12), wrist force/torque (12), jaw-face twists (12), then per arm the jaw-face
        # position (3) and quaternion (4) and the three hinge anchors (9).
        names = [f"{a}/q{k}" for a in ARMS for k in (1, 2, 3)] + [f"{a}/dq{k}" for a in ARMS for k in (1, 2, 3)]
        names += [f"{a}/wrist_{k}" for a in ARMS for k in ("force", "torque")]
        names += [f"{a}/grasp_{k}" for a in ARMS for k in ("linvel", "angvel")]
        names += [f"{a}/{k}" for a in ARMS for k in ("grasp_pos", "grasp_quat", "anchor1", "anchor2", "anchor3")]
        self._v_head = sd[_as_slice("head sensors", np.concatenate([_sensor_rows(model, n) for n in names]))]
        self._v_enc = self._v_head[:12]
        self._v_twist = self._v_head[24:36]
        for j in _arm_joint_ids(model):
            if np.any(model.jnt_pos[j] != 0.0):
                raise RuntimeError(
                    f"arm joint {model.joint(j).name!r} is not at its body's origin (the anchor sensors)"
                )
        self._v_vertices = sd[lay.vertex_rows].reshape(-1, 6).T  # (6, nfree): x, y, z, vx, vy, vz
        self._homog = np.ones((7, self._v_vertices.shape[1]))  # the vertex block and a row of ones
        self._homog6 = self._homog[:6]
        self._v_xpos, self._v_xmat = data.site_xpos[sites], data.site_xmat[sites]
        self._hinge_sign = _planar_arms(model, joints, sites, held)
        if isinstance(dofs, slice):  # views, read without indexing every tick
            self._v_spring, self._v_constraint, self._dof_index = (
                data.qfrc_spring[dofs],
                data.qfrc_constraint[dofs],
                None,
            )
        else:
            self._dof_index = np.asarray(dofs)
        self._v_rod = data.flexvert_xpos[lay.vert0 : lay.vert0 + lay.nvert]
        self._v_rod_flat = self._v_rod.reshape(-1)
        # drawing_points: the flat addresses of the plane coordinates (MuJoCo x, z) it reads
        self._v_xpos_flat = data.xpos.reshape(-1)

        def xz(rows) -> np.ndarray:
            return (3 * np.asarray(rows).reshape(-1, 1) + (0, 2)).ravel()

        self._draw_sources = (
            (self._v_xpos_flat, xz(lay.arm_bodies.ravel())),
            (self._v_rod_flat, xz(np.arange(lay.nvert))),
            (sd, lay.sens_vpos[:, [0, 2]].ravel()),
        )
        self.n_drawing_points = sum(len(idx) for _, idx in self._draw_sources) // 2
        self.ctrl = data.ctrl  # the motor torques (6,), N m: a view to write into
        self._grip = (params.arms.grasp_angle, math.pi - params.arms.grasp_angle)

    # -- arms --------------------------------------------------------------------------------
    def joint_angles(self) -> np.ndarray:
        """Encoder readings phi = (phi_1, phi_2), rad, shape (6,)."""
        return self._v_enc[:6].copy()

    def joint_velocities(self) -> np.ndarray:
        """Encoder rates, rad/s, shape (6,)."""
        return self._v_enc[6:].copy()

    def set_joint_state(self, phi, dphi=None) -> None:
        """Write arm joint angles (and rates) into qpos/qvel (no forward pass)."""
        self.data.qpos[self.layout.qpos_arm] = phi
        if dphi is not None:
            self.data.qvel[self.layout.dof_arm] = dphi

    def set_torques(self, tau) -> None:
        """Motor torques (6,), N m."""
        self.ctrl[:] = tau

    def arm_points(self) -> np.ndarray:
        """Joint and jaw positions of both arms for drawing: (2, 4, 2) = arm, (shoulder, elbow,
        wrist, jaw face), plane coordinates in m."""
        out = np.empty((2, 4, 2))
        for j, ids in enumerate(self.layout.arm_bodies):
            out[j] = self.data.xpos[ids][:, [0, 2]]
        return out

    def drawing_points(self, out: np.ndarray | None = None) -> np.ndarray:
        """What a drawing of the plant shows, as plane points (m), shape (n_drawing_points, 2) =
        (8 + nvert + nfree, 2): the arms' shoulder, elbow, wrist and jaw face (arm 1 then arm 2,
        :meth:`arm_points`), every rod vertex (:meth:`vertex_positions`), then the free vertices
        from their position sensors (:meth:`free_vertex_positions`); the same values, read with
        three calls. ``out``: a C-contiguous float array of ``2 * n_drawing_points`` elements (any
        shape) to write them into, e.g. a row of a recorder's buffer; returned (``ValueError`` for
        one that is not contiguous, which could not be written through one flat view)."""
        if out is None:
            out = np.empty((self.n_drawing_points, 2))
        elif not out.flags.c_contiguous:
            raise ValueError(f"drawing_points: out must be C-contiguous (got strides {out.strides})")
        flat, start = out.reshape(-1), 0  # a view of the contiguous out: written in place
        for source, idx in self._draw_sources:
            np.take(source, idx, out=flat[start : start + len(idx)], mode="clip")  # "clip": unbuffered
            start += len(idx)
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
        """Jaw-face poses (x, y, psi) of both grippers, shape (2, 3) (from the sites' kinematics:
        valid after ``mj_kinematics``)."""
        return np.array(self._grasp_poses())

    def _grasp_poses(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        (p0, p1), (m0, m1) = self._v_xpos.tolist(), self._v_xmat.tolist()
        # site_xmat is row-major 3x3; its column 0 is the site's x axis
        return (p0[0], p0[2], math.atan2(m0[6], m0[0])), (p1[0], p1[2], math.atan2(m1[6], m1[0]))

    def grasp_velocities(self) -> np.ndarray:
        """Jaw-face twists (v_x, v_y, omega), shape (2, 3), from the grasp sites' ``framelinvel`` and
        ``frameangvel`` sensors (valid after ``mj_forward`` or ``mj_step``, like every sensor)."""
        return np.array(self._grasp_velocities())

    def _grasp_velocities(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        v = self._v_twist.tolist()  # per arm: linvel (3), angvel (3)
        return (v[0], v[2], -v[4]), (v[6], v[8], -v[10])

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
        return self.beam_snapshot().wrenches.copy()

    def wrist_wrench(self, arm: int) -> np.ndarray:
        """Row ``arm`` (0 or 1) of :meth:`wrist_wrenches`, shape (3,)."""
        return self.beam_snapshot().wrenches[arm].copy()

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
        """Everything a control tick reads off the plant, computed in one pass for the current
        state: grasp poses and twists, chord frame, the free vertices' deflections and their rates
        in that frame (the quantities of :meth:`chord_frame`, :meth:`deflections` and
        :meth:`deflection_rates`: the sensor block ``(x, y, z, vx, vy, vz, 1)`` per free vertex
        times one affine 3x7 map), both wrist wrenches (:meth:`wrist_wrenches`), the grasp
        violation (:meth:`grasp_violation`) and the encoders.

        Written for speed: the sensors it needs are one contiguous block of ``sensordata`` (read
        with one call), the rest is Python floats and a dozen numpy calls (inside a stepping loop
        each numpy call costs about a microsecond of cold caches). The results are checked against
        MuJoCo's own ``mj_objectVelocity`` and ``mj_jacSite`` in ``tests/plant/test_plant.py``."""
        h = self._v_head.tolist()
        if self._dof_index is None:
            Q = np.add(self._v_spring, self._v_constraint).tolist()
        else:
            Q = np.add(self.data.qfrc_spring[self._dof_index], self.data.qfrc_constraint[self._dof_index]).tolist()
        sign = self._hinge_sign
        x0, y0, psi0, fx0, fy0, m0 = _jaw(h[36:52], h[12:18], Q[0:3], sign[0:3])
        x1, y1, psi1, fx1, fy1, m1 = _jaw(h[52:68], h[18:24], Q[3:6], sign[3:6])
        u0, v0, om0, u1, v1, om1 = h[24], h[26], -h[28], h[30], h[32], -h[34]  # per arm: linvel, angvel
        dx, dy, ddx, ddy = x1 - x0, y1 - y0, u1 - u0, v1 - v0
        px, py, th = 0.5 * (x0 + x1), 0.5 * (y0 + y1), math.atan2(dy, dx)
        vx, vy, thd = 0.5 * (u0 + u1), 0.5 * (v0 + v1), (dx * ddy - dy * ddx) / (dx * dx + dy * dy)
        c, sn = math.cos(th), math.sin(th)
        sp = c * px + sn * py
        # plane point (x, z) of MuJoCo; s = t.(x - p), w = n.(x - p), dw = n.(xd - pd) - thd s
        A = np.array(
            (c, 0.0, sn, 0.0, 0.0, 0.0, -sp,
             -sn, 0.0, c, 0.0, 0.0, 0.0, sn * px - c * py,
             -thd * c, 0.0, -thd * sn, -sn, 0.0, c, thd * sp + sn * vx - c * vy)
        ).reshape(3, 7)  # fmt: skip
        np.copyto(self._homog6, self._v_vertices)
        swd = np.dot(A, self._homog)  # (3, nfree)
        packed = np.array(
            (x0, y0, psi0, x1, y1, psi1, u0, v0, om0, u1, v1, om1, fx0, fy0, m0, fx1, fy1, m1, px, py, th, vx, vy, thd)
        )
        rows = packed[:24].reshape(4, 2, 3)
        return BeamSnapshot(
            rows[0],
            rows[1],
            ChordFrame(packed[18:21], packed[21:24]),
            swd[0],
            swd[1],
            swd[2],
            swd,
            rows[2],
            self._violation_from(((x0, y0, psi0), (x1, y1, psi1))),
            self._v_enc.copy(),
            (psi0, psi1, om0, om1, th, thd),
        )

    def rod_length(self) -> float:
        """Arc length of the rod between the two jaw faces (the middles of the clamped edges), m:
        equals l when the rod does not stretch, whatever it bends (bending shortens the chord)."""
        return float(rod_arc_length(self.rod_vertices()))

    def deflections(self, frame: ChordFrame | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Free vertices in the chord frame: coordinates ``s`` along the chord from its centre and
        deflections ``w`` normal to it (m), each shape (nfree,). ``frame``: a chord frame already
        computed for the current state (saves recomputing it)."""
        frame = frame or self.chord_frame()
        return chord_coordinates(self.free_vertex_positions(), frame.pose)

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
        g = self._grasp_poses() if poses is None else np.asarray(poses).tolist()
        return self._violation_from(g)

    def _violation_from(self, g) -> tuple[float, float]:
        r = self._v_rod_flat.tolist()  # (x, y, z) per vertex: the two clamped edges are the first and last pairs
        a0, a2, b0, b2, c0, c2, d0, d2 = r[0], r[2], r[3], r[5], r[-6], r[-4], r[-3], r[-1]
        (gx0, gy0, psi0), (gx1, gy1, psi1) = g
        dist = max(
            math.hypot(0.5 * (a0 + b0) - gx0, 0.5 * (a2 + b2) - gy0),
            math.hypot(0.5 * (c0 + d0) - gx1, 0.5 * (c2 + d2) - gy1),
        )
        tau = 2.0 * math.pi
        ang = max(
            abs(math.remainder(math.atan2(b2 - a2, b0 - a0) - psi0 + self._grip[0], tau)),
            abs(math.remainder(math.atan2(d2 - c2, d0 - c0) - psi1 + self._grip[1], tau)),
        )
        return dist, ang

    def rod_vertices(self) -> np.ndarray:
        """All rod vertices, MuJoCo world coordinates, shape (N+1, 3), m (a view of ``mjData``: copy to keep)."""
        return self._v_rod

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


def _jaw(block, ft, Q, sign) -> tuple[float, float, float, float, float, float]:
    """One arm's jaw-face pose ``(x, y, psi)`` and the wrench ``(f_x, f_y, m)`` it applies to the
    beam there (see :meth:`PlantView.wrist_wrenches`), from its sensor ``block`` (jaw-face
    position (3) and quaternion (4), then the three hinge anchors (9), world frame), its
    force/torque reading ``ft`` (site frame), the rod's joint-space forces ``Q`` on its hinges and
    the y components ``sign`` (+-1) of the hinges' axes (:func:`_planar_arms`).

    The jaw face is turned about y only: its quaternion is ``(cos(a/2), 0, sin(a/2), 0)``, a turn
    by ``a`` about +y, which maps the site's (x, z) to the world's by ``[[cos a, sin a], [-sin a,
    cos a]]`` and leaves y; the plane angle is ``psi = -a`` (positive from +x toward +z).

    The rod's wrench ``W = (r0, r1, r2)`` on the gripper maps to the joints through the jaw-face
    Jacobian, ``J^T W = Q``. Hinge ``k`` through ``x_k`` with axis ``a_k e_y`` moves the jaw face
    ``p`` at ``a_k e_y x (p - x_k)`` and turns it at ``a_k`` about y, so row ``k`` reads
    ``(p_z - z_k) r0 - (p_x - x_k) r1 - r2 = q_k = Q_k / a_k``. Differences of rows eliminate
    ``r2`` and ``p``: a 2x2 system in the anchors alone (Cramer), then ``r2`` from row 0. This is
    what ``mj_jacSite`` and a 3x3 solve give (checked in ``tests/plant/test_plant.py``)."""
    px, _, pz, qw, _, qy, _, x0, _, z0, x1, _, z1, x2, _, z2 = block
    ca, sa = 1.0 - 2.0 * qy * qy, 2.0 * qw * qy  # cos a, sin a
    f0, _, f2, _, t1, _ = ft
    q0, q1, q2 = Q[0] * sign[0], Q[1] * sign[1], Q[2] * sign[2]
    a1, b1, c1 = z0 - z1, x1 - x0, q1 - q0
    a2, b2, c2 = z0 - z2, x2 - x0, q2 - q0
    # rows k = 1, 2 minus row 0: (z_0 - z_k) r0 + (x_k - x_0) r1 = q_k - q_0
    det = a1 * b2 - a2 * b1
    w0 = (c1 * b2 - c2 * b1) / det
    w1 = (a1 * c2 - a2 * c1) / det
    w2 = (pz - z0) * w0 - (px - x0) * w1 - q0
    return px, pz, math.atan2(-sa, ca), ca * f0 + sa * f2 - w0, ca * f2 - sa * f0 - w1, -t1 - w2


def _held_joint_ids(model: mujoco.MjModel) -> np.ndarray:
    """Ids of a spatial arm's held joints (``{arm}/held{k}``, built by the builder; none for the
    paper's planar arms)."""
    names = [f"{a}/held{k}" for a in ARMS for k in (1, 2, 3)]
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
    return np.array([i for i in ids if i >= 0], dtype=int)


def _arm_joint_ids(model: mujoco.MjModel) -> np.ndarray:
    """Joint ids of the six arm hinges, arm 1 then arm 2, shoulder to wrist."""
    return np.array([model.joint(f"{a}/j{k}").id for a in ARMS for k in (1, 2, 3)])


def chord_coordinates(points: np.ndarray, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Plane ``points`` (n, 2) in the chord frame at ``pose`` (p_ox, p_oy, theta; m, m, rad): the
    coordinates ``s = t.(x - p_o)`` along the chord and ``w = n.(x - p_o)`` normal to it (m), each
    (n,), with ``t = (cos theta, sin theta)`` and ``n = (-sin theta, cos theta)``."""
    th = pose[2]
    t = np.array([math.cos(th), math.sin(th)])
    n = np.array([-t[1], t[0]])
    rel = points - pose[:2]
    return rel @ t, rel @ n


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
        # persistent views of mjData (it never reallocates; each attribute access builds a new array)
        self._warning_number, self._qpos, self._qvel = self.data.warning.number, self.data.qpos, self.data.qvel
        # the beam snapshot the closed loop read at the current control tick, for its hooks (the
        # recorder); None between ticks (cooparm_mj.closedloop.loop sets and clears it)
        self.tick_snapshot: BeamSnapshot | None = None
        mujoco.mj_forward(self.model, self.data)

    def reset(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)

    def step(self, tau, nstep: int = 1) -> None:
        """Apply joint torques ``tau`` (6,) for ``nstep`` physics steps (zero-order hold)."""
        self.view.ctrl[:] = tau  # the view's persistent ctrl array
        mujoco.mj_step(self.model, self.data, nstep)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def settle(self, duration: float, *, kp: float = HOLD_KP, kd: float = HOLD_KD, stop: Any = None) -> float | None:
        """Bring the plant to rest at its initial pose before a run: the arms hold qpos0 (stiff joint
        PD plus MuJoCo's own bias forces) while the beam sags to its static shape under gravity and
        its transient decays; then the clock is reset to 0. The beam starts straight in qpos0 (its
        rest shape), so without this a run would begin with the beam dropping into its sag.

        Returns None, or the settling time (s from its start) at which the plant diverged (a MuJoCo
        warning or a non-finite state); settling stops there and :meth:`divergence` says why.
        ``stop``: an object whose ``reason`` becomes non-empty to end the settling at the next
        physics step (:func:`cooparm_mj.closedloop.interrupt.stop_on_signals`); the caller sees
        the reason."""
        lay, m, d = self.view.layout, self.model, self.data
        q0 = m.qpos0[lay.qpos_arm]
        for k in range(int(round(duration / m.opt.timestep))):
            d.ctrl[:] = hold_torque(m, d, q0, kp=kp, kd=kd)
            mujoco.mj_step(m, d)
            if self.divergence():
                return (k + 1) * m.opt.timestep
            if stop is not None and stop.reason:
                break
        d.time = 0.0
        mujoco.mj_forward(m, d)
        return None

    def divergence(self) -> str:
        """Why the plant's state is no longer usable (a MuJoCo warning or a non-finite state), or ""."""
        if self.has_warnings():
            return f"MuJoCo warnings {self.warnings()}"
        if not (np.isfinite(self._qpos).all() and self.velocities_finite()):
            return "non-finite state"
        return ""

    def velocities_finite(self) -> bool:
        """Whether every joint velocity (``qvel``) is finite."""
        return bool(np.isfinite(self._qvel).all())

    def has_warnings(self) -> bool:
        """Whether MuJoCo raised any warning so far (cheap: one array test)."""
        return bool(self._warning_number.any())

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name (empty when none)."""
        out = {}
        for k, w in enumerate(self.data.warning):
            if w.number:
                out[mujoco.mjtWarning(k).name] = int(w.number)
        return out
