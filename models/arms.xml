<!--
  cooparm: two planar three-link arms in the vertical x-z plane, at the paper preset's initial pose.

  Sources: "paper" = Al-Yahmadi & Hsia 2007, section III (links 1 m, 3 kg); "choice" = project
  choice stated in README and controllers/params.py; "PHYSICS" = docs/physics.md.
  The paper's plane (x, y) is MuJoCo's (x, z): hinge axes are 0 -1 0, so a positive angle turns
  +x toward +z (PHYSICS). Each body is placed at its joint's reference angle (joint "ref"), so
  qpos0 is the initial closed-chain pose computed by inverse kinematics of the beam pose
  (0, 2.0, 0): the beam added by cooparm_mj.plant.builder is straight and unstressed in qpos0, which is
  also its reference shape (MuJoCo takes a rod's rest curvature from qpos0).
  The beam itself is added by cooparm_mj.plant.builder.build_spec from the parameters; see
  models/cooparm_paper.xml for the complete model of the paper preset.
-->
<mujoco model="cooparm_arms">
  <compiler angle="radian" autolimits="true"/>
  <!-- discrete: the only integrator that treats rod elasticity implicitly (PHYSICS); Newton is
       2.6x faster than CG here (measured). timestep 1e-4 s: the paper preset's plant step (choice,
       PHYSICS: numerical damping zeta ~ omega h / 2). gravity -z = the paper's -y (paper, G_j). -->
  <option timestep="1e-4" integrator="discrete" solver="Newton" gravity="0 0 -9.81">
    <!-- planar arms overlap in projection: no contacts in this testbed (choice). The two arms and
         the beam are one constraint island, so island discovery only costs time: off, 22 % less
         per step at the paper preset, same results (measured, scripts/bench_plant_levers.py) -->
    <flag contact="disable" island="disable"/>
  </option>

  <!-- what a viewer or the offscreen renderer shows (no effect on the physics): a light sky behind
       the vertical working plane, a headlight for the head-on cameras, an offscreen buffer for
       1280 x 720 video frames (cooparm run --video), and a scaled-down frame/joint decor. -->
  <visual>
    <global offwidth="1280" offheight="720" elevation="-10" azimuth="90"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <map znear="0.01"/>
    <quality shadowsize="2048"/>
  </visual>
  <!-- the free camera's default target and distance (viewers), framing both arms and the beam -->
  <statistic center="0 0 1.15" extent="2.0"/>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.93 0.95 0.98" rgb2="0.62 0.7 0.8"
             width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.86 0.86 0.86" rgb2="0.78 0.78 0.78"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="6 2" reflectance="0"/>
  </asset>

  <default>
    <default class="link">
      <joint type="hinge" axis="0 -1 0"/>
      <geom type="capsule" size="0.03" contype="0" conaffinity="0" rgba="0.55 0.6 0.7 1"/>
    </default>
    <!-- torque motors; ctrlrange = torque limits [400, 250, 120] N m (choice) -->
    <default class="motor1"><motor ctrlrange="-400 400"/></default>
    <default class="motor2"><motor ctrlrange="-250 250"/></default>
    <default class="motor3"><motor ctrlrange="-120 120"/></default>
  </default>

  <worldbody>
    <light pos="0 -4 4" dir="0 1 -1"/>
    <geom name="floor" type="plane" size="3 1 0.1" material="floor" contype="0" conaffinity="0"/>
    <!-- named cameras (world-fixed; the paper's plane is MuJoCo's x-z plane, seen from -y):
         "workspace": perspective, from the front and a little above and to the side, both arms and
         the beam's whole +-0.3 m travel in view; "planar": head-on orthographic (fovy = the frame's
         height, 2.6 m, centred at z = 1.1 m), the paper's plane without perspective; "beam": head-on orthographic close-up
         of the beam's region (1.2 m high around the initial beam pose (0, 2.0 m)). -->
    <camera name="workspace" mode="fixed" pos="1.5 -4.3 2.3" xyaxes="0.944 0.329 0 -0.077 0.222 0.972" fovy="40"/>
    <camera name="planar" mode="fixed" pos="0 -6 1.1" xyaxes="1 0 0 0 0 1" projection="orthographic" fovy="2.6"/>
    <camera name="beam" mode="fixed" pos="0 -3 2.0" xyaxes="1 0 0 0 0 1" projection="orthographic" fovy="1.2"/>

    <!-- arm 1; base at (-0.75, 0) (choice: keeps |sin phi2| >= 0.66 over beam moves of
         +-0.3 m and +-30 deg, README) -->
    <body name="arm1/base" pos="-0.75 0 0">
      <geom type="cylinder" size="0.08 0.05" zaxis="0 1 0" contype="0" conaffinity="0"/>
      <!-- axisangle and ref: IK of the initial beam pose (cooparm_mj.plant.geometry.closed_chain_ik) -->
      <body name="arm1/link1" axisangle="0 -1 0 2.084745268439" childclass="link">
        <joint name="arm1/j1" ref="2.084745268439"/>
        <!-- uniform link: mass 3 kg (paper), centre at L/2 = 0.5 m (paper), I_c = m L^2/12 = 0.25 kg m^2
             about the hinge-parallel axis (choice, PHYSICS) -->
        <inertial pos="0.5 0 0" mass="3" diaginertia="1e-4 0.25 0.25"/>
        <geom name="arm1/link1" fromto="0 0 0 1 0 0"/>
        <!-- link length 1 m (paper) -->
        <body name="arm1/link2" pos="1 0 0" axisangle="0 -1 0 -1.955193101291">
          <joint name="arm1/j2" ref="-1.955193101291"/>
          <inertial pos="0.5 0 0" mass="3" diaginertia="1e-4 0.25 0.25"/>
          <geom name="arm1/link2" fromto="0 0 0 1 0 0"/>
          <body name="arm1/link3" pos="1 0 0" axisangle="0 -1 0 1.441244159646">
            <joint name="arm1/j3" ref="1.441244159646"/>
            <inertial pos="0.5 0 0" mass="3" diaginertia="1e-4 0.25 0.25"/>
            <geom name="arm1/link3" fromto="0 0 0 1 0 0"/>
            <!-- gripper at the tip of link 3; its origin is the jaw face, which holds the beam end.
                 Welded to link 3 (no joint) so that the wrist force/torque sensor measures what the
                 arm transmits to the beam. Its inertial is the clamped beam stub, set by the builder. -->
            <body name="arm1/gripper" pos="1 0 0">
              <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>
              <geom type="box" size="0.02 0.02 0.01" pos="-0.02 0 0" contype="0" conaffinity="0" rgba="0.3 0.3 0.35 1"/>
              <site name="arm1/grasp" size="0.005"/>
            </body>
          </body>
        </body>
      </body>
    </body>

    <!-- arm 2; base at (0.75, 0) (choice), mirror image of arm 1 -->
    <body name="arm2/base" pos="0.75 0 0">
      <geom type="cylinder" size="0.08 0.05" zaxis="0 1 0" contype="0" conaffinity="0"/>
      <body name="arm2/link1" axisangle="0 -1 0 1.056847385150" childclass="link">
        <joint name="arm2/j1" ref="1.056847385150"/>
        <inertial pos="0.5 0 0" mass="3" diaginertia="1e-4 0.25 0.25"/>
        <geom name="arm2/link1" fromto="0 0 0 1 0 0"/>
        <body name="arm2/link2" pos="1 0 0" axisangle="0 -1 0 1.955193101291">
          <joint name="arm2/j2" ref="1.955193101291"/>
          <inertial pos="0.5 0 0" mass="3" diaginertia="1e-4 0.25 0.25"/>
          <geom name="arm2/link2" fromto="0 0 0 1 0 0"/>
          <body name="arm2/link3" pos="1 0 0" axisangle="0 -1 0 -1.441244159646">
            <joint name="arm2/j3" ref="-1.441244159646"/>
            <inertial pos="0.5 0 0" mass="3" diaginertia="1e-4 0.25 0.25"/>
            <geom name="arm2/link3" fromto="0 0 0 1 0 0"/>
            <body name="arm2/gripper" pos="1 0 0">
              <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>
              <geom type="box" size="0.02 0.02 0.01" pos="-0.02 0 0" contype="0" conaffinity="0" rgba="0.3 0.3 0.35 1"/>
              <site name="arm2/grasp" size="0.005"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="arm1/m1" joint="arm1/j1" class="motor1"/>
    <motor name="arm1/m2" joint="arm1/j2" class="motor2"/>
    <motor name="arm1/m3" joint="arm1/j3" class="motor3"/>
    <motor name="arm2/m1" joint="arm2/j1" class="motor1"/>
    <motor name="arm2/m2" joint="arm2/j2" class="motor2"/>
    <motor name="arm2/m3" joint="arm2/j3" class="motor3"/>
  </actuator>

  <sensor>
    <!-- joint encoders -->
    <jointpos name="arm1/q1" joint="arm1/j1"/>
    <jointpos name="arm1/q2" joint="arm1/j2"/>
    <jointpos name="arm1/q3" joint="arm1/j3"/>
    <jointpos name="arm2/q1" joint="arm2/j1"/>
    <jointpos name="arm2/q2" joint="arm2/j2"/>
    <jointpos name="arm2/q3" joint="arm2/j3"/>
    <jointvel name="arm1/dq1" joint="arm1/j1"/>
    <jointvel name="arm1/dq2" joint="arm1/j2"/>
    <jointvel name="arm1/dq3" joint="arm1/j3"/>
    <jointvel name="arm2/dq1" joint="arm2/j1"/>
    <jointvel name="arm2/dq2" joint="arm2/j2"/>
    <jointvel name="arm2/dq3" joint="arm2/j3"/>
    <!-- wrist force/torque sensors at the jaw face (the paper's controller needs f2) -->
    <force name="arm1/wrist_force" site="arm1/grasp"/>
    <torque name="arm1/wrist_torque" site="arm1/grasp"/>
    <force name="arm2/wrist_force" site="arm2/grasp"/>
    <torque name="arm2/wrist_torque" site="arm2/grasp"/>
    <!-- jaw-face twists (linear and angular velocity of the grasp sites, world frame): one
         contiguous block that PlantView reads as one slice instead of calling mj_objectVelocity
         per arm -->
    <framelinvel name="arm1/grasp_linvel" objtype="site" objname="arm1/grasp"/>
    <frameangvel name="arm1/grasp_angvel" objtype="site" objname="arm1/grasp"/>
    <framelinvel name="arm2/grasp_linvel" objtype="site" objname="arm2/grasp"/>
    <frameangvel name="arm2/grasp_angvel" objtype="site" objname="arm2/grasp"/>
    <!-- jaw-face pose and the hinge anchors (the link frames' origins), world frame, per arm: with
         the groups above, one contiguous block of sensordata that PlantView.beam_snapshot reads
         with one call (no effect on the physics) -->
    <framepos name="arm1/grasp_pos" objtype="site" objname="arm1/grasp"/>
    <framequat name="arm1/grasp_quat" objtype="site" objname="arm1/grasp"/>
    <framepos name="arm1/anchor1" objtype="xbody" objname="arm1/link1"/>
    <framepos name="arm1/anchor2" objtype="xbody" objname="arm1/link2"/>
    <framepos name="arm1/anchor3" objtype="xbody" objname="arm1/link3"/>
    <framepos name="arm2/grasp_pos" objtype="site" objname="arm2/grasp"/>
    <framequat name="arm2/grasp_quat" objtype="site" objname="arm2/grasp"/>
    <framepos name="arm2/anchor1" objtype="xbody" objname="arm2/link1"/>
    <framepos name="arm2/anchor2" objtype="xbody" objname="arm2/link2"/>
    <framepos name="arm2/anchor3" objtype="xbody" objname="arm2/link3"/>
  </sensor>
</mujoco>
