<!-- Kinova Gen3 7-DoF with a Robotiq 2F-85-sized two-finger gripper, written for ttc-gym.
     Kinematic and inertial figures: Kinova's published robot description (BSD-3), as collected
     in shared/reference/gen3.md. Shapes are primitives sized like the real links (no meshes).
     Frames: each body's pose in its parent's frame; every arm joint is a hinge about local z.
     Joints 1, 3, 5, 7 are continuous (no range). Links carry gravcomp="1": the arm is gravity
     compensated, as the real Gen3's low-level controller does. The joints have no frictionloss,
     as in MuJoCo Menagerie's Gen3: joint friction is a constraint row per joint, and those seven
     rows alone made the constraint solver run on every step (about a quarter of a step's cost)
     for a torque of 0.05-0.1 N m against servos of 500-2000 N m/rad. -->
<mujoco model="gen3">
  <default>
    <default class="gen3">
      <joint axis="0 0 1" damping="0.1" armature="0.1"/>
      <geom type="capsule" rgba="0.75 0.75 0.78 1" contype="1" conaffinity="1" group="2"/>
      <default class="large">
        <general gaintype="fixed" biastype="affine" gainprm="2000" biasprm="0 -2000 -100"
                 forcerange="-105 105" forcelimited="true"/>
      </default>
      <default class="small">
        <general gaintype="fixed" biastype="affine" gainprm="500" biasprm="0 -500 -50"
                 forcerange="-52 52" forcelimited="true"/>
      </default>
      <default class="finger">
        <joint type="slide" axis="1 0 0" range="0 0.0425" damping="5" armature="0.01"/>
        <geom type="box" rgba="0.15 0.15 0.15 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base_link" childclass="gen3" gravcomp="1">
      <inertial pos="-0.000648 -0.000166 0.084487" mass="1.697" diaginertia="0.00462407 0.00449437 0.00207755"/>
      <geom name="base" fromto="0 0 0.01 0 0 0.13" size="0.055"/>
      <!-- the lamp: the shield's state (clear / warning / stopped) in its colour, as on the
           real Gen3's base lights; contype 0: light only, it touches nothing -->
      <geom name="lamp" type="cylinder" pos="0 0 0.09" size="0.0565 0.012" rgba="0.1 0.8 0.2 1"
            contype="0" conaffinity="0" group="1"/>
      <body name="shoulder_link" pos="0 0 0.15643" quat="0 1 0 0" gravcomp="1">
        <inertial pos="-2.3e-05 -0.010364 -0.07336" mass="1.3773" diaginertia="0.00488868 0.00457 0.00135132"/>
        <joint name="joint_1" class="large"/>
        <geom name="shoulder" fromto="0 0 -0.02 0 0.005375 -0.11" size="0.05"/>
        <body name="half_arm_1_link" pos="0 0.005375 -0.12838" quat="1 1 0 0" gravcomp="1">
          <inertial pos="-4.4e-05 -0.09958 -0.013278" mass="1.1636" diaginertia="0.0113017 0.011088 0.00102532"/>
          <joint name="joint_2" class="large" range="-2.24 2.24"/>
          <geom name="half_arm_1" fromto="0 -0.02 0 0 -0.19 -0.006375" size="0.046"/>
          <body name="half_arm_2_link" pos="0 -0.21038 -0.006375" quat="1 -1 0 0" gravcomp="1">
            <inertial pos="-4.4e-05 -0.006641 -0.117892" mass="1.1636" diaginertia="0.0111633 0.010932 0.00100671"/>
            <joint name="joint_3" class="large"/>
            <geom name="half_arm_2" fromto="0 0 -0.02 0 0.006375 -0.19" size="0.046"/>
            <body name="forearm_link" pos="0 0.006375 -0.21038" quat="1 1 0 0" gravcomp="1">
              <inertial pos="-1.8e-05 -0.075478 -0.015006" mass="0.9302" diaginertia="0.00834839 0.008147 0.000598606"/>
              <joint name="joint_4" class="large" range="-2.57 2.57"/>
              <geom name="forearm" fromto="0 -0.02 0 0 -0.19 -0.006375" size="0.042"/>
              <body name="spherical_wrist_1_link" pos="0 -0.20843 -0.006375" quat="1 -1 0 0" gravcomp="1">
                <inertial pos="1e-06 -0.009432 -0.063883" mass="0.6781" diaginertia="0.00165901 0.001596 0.000346988"/>
                <joint name="joint_5" class="small"/>
                <geom name="wrist_1" fromto="0 0 -0.015 0 0.0001 -0.09" size="0.038"/>
                <body name="spherical_wrist_2_link" pos="0 0.00017505 -0.10593" quat="1 1 0 0" gravcomp="1">
                  <inertial pos="1e-06 -0.045483 -0.00965" mass="0.6781" diaginertia="0.00170087 0.001641 0.00035013"/>
                  <joint name="joint_6" class="small" range="-2.09 2.09"/>
                  <geom name="wrist_2" fromto="0 -0.015 0 0 -0.09 -0.0001" size="0.038"/>
                  <body name="bracelet_link" pos="0 -0.10593 -0.00017505" quat="1 -1 0 0" gravcomp="1">
                    <inertial pos="0.000281 0.011402 -0.029798" mass="0.5" diaginertia="0.000657336 0.000587019 0.000320645"/>
                    <joint name="joint_7" class="small"/>
                    <geom name="bracelet" type="cylinder" pos="0 0 -0.035" size="0.04 0.022"/>
                    <site name="flange" pos="0 0 -0.061525" quat="0 1 0 0" size="0.005" group="4"/>
                    <!-- tool centre point of the 2F-85 (the Kortex tool frame); z: approach -->
                    <site name="tcp" pos="0 0 -0.181525" quat="0 1 0 0" size="0.008" rgba="1 0.2 0.2 1" group="4"/>
                    <!-- Robotiq 2F-85: about 0.9 kg, 85 mm stroke; pads end 5 mm past the TCP -->
                    <body name="gripper_base" pos="0 0 -0.06149039" quat="0 -1 1 0" gravcomp="1">
                      <inertial pos="0 0 0.04" mass="0.78" diaginertia="0.0009 0.0009 0.0006"/>
                      <geom name="gripper_body" type="cylinder" pos="0 0 0.03" size="0.0375 0.03" rgba="0.15 0.15 0.15 1"/>
                      <geom name="palm" type="box" pos="0 0 0.07" size="0.0475 0.012 0.01" rgba="0.15 0.15 0.15 1"/>
                      <body name="left_finger" pos="0.0075 0 0.08" gravcomp="1">
                        <inertial pos="0.005 0 0.03" mass="0.06" diaginertia="2e-05 2e-05 5e-06"/>
                        <joint name="left_finger" class="finger"/>
                        <geom name="left_pad" class="finger" pos="0.005 0 0.0225" size="0.005 0.011 0.0225"/>
                      </body>
                      <body name="right_finger" pos="-0.0075 0 0.08" gravcomp="1">
                        <inertial pos="-0.005 0 0.03" mass="0.06" diaginertia="2e-05 2e-05 5e-06"/>
                        <joint name="right_finger" class="finger" axis="-1 0 0"/>
                        <geom name="right_pad" class="finger" pos="-0.005 0 0.0225" size="0.005 0.011 0.0225"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="base_link" body2="shoulder_link"/>
    <exclude body1="shoulder_link" body2="half_arm_1_link"/>
    <exclude body1="half_arm_1_link" body2="half_arm_2_link"/>
    <exclude body1="half_arm_2_link" body2="forearm_link"/>
    <exclude body1="forearm_link" body2="spherical_wrist_1_link"/>
    <exclude body1="spherical_wrist_1_link" body2="spherical_wrist_2_link"/>
    <exclude body1="spherical_wrist_2_link" body2="bracelet_link"/>
    <exclude body1="bracelet_link" body2="gripper_base"/>
    <exclude body1="gripper_base" body2="left_finger"/>
    <exclude body1="gripper_base" body2="right_finger"/>
    <exclude body1="left_finger" body2="right_finger"/>
  </contact>

  <equality>
    <!-- the fingers open and close together -->
    <joint joint1="left_finger" joint2="right_finger" polycoef="0 1 0 0 0"/>
  </equality>

  <!-- Position servos (gains as in MuJoCo Menagerie): force = kp (ctrl - q) - kv qdot. The
       controller sends ctrl = q_cmd + (kv / kp) qdot_cmd, which cancels the damping lag. -->
  <actuator>
    <general name="joint_1" joint="joint_1" class="large"/>
    <general name="joint_2" joint="joint_2" class="large" ctrlrange="-2.24 2.24" ctrllimited="false"/>
    <general name="joint_3" joint="joint_3" class="large"/>
    <general name="joint_4" joint="joint_4" class="large"/>
    <general name="joint_5" joint="joint_5" class="small"/>
    <general name="joint_6" joint="joint_6" class="small"/>
    <general name="joint_7" joint="joint_7" class="small"/>
    <position name="gripper" joint="left_finger" kp="200" kv="10" ctrlrange="0 0.0425" forcerange="-40 40" forcelimited="true"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0.26179939 3.14159265 -2.26892803 0 0.95993109 1.57079633 0 0"
         ctrl="0 0.26179939 3.14159265 -2.26892803 0 0.95993109 1.57079633 0"/>
    <key name="retract" qpos="0 -0.34906585 3.14159265 -2.54818071 0 -0.87266463 1.57079633 0 0"
         ctrl="0 -0.34906585 3.14159265 -2.54818071 0 -0.87266463 1.57079633 0"/>
  </keyframe>
</mujoco>
