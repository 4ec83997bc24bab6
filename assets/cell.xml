<!-- The ttc-gym collaborative cell: a Kinova Gen3 at the origin on a table top (z = 0), facing
     +x, a human across the table, a tray between them and a token feeder on each side. The tray
     grid, the tokens and their grasp welds are added by ttc_gym.sim.scene (the tray's size is a
     parameter). The human is kinematic (mocap bodies) and touches nothing (contype 0): it never
     pushes the robot; contacts are measured on the sphere sets the shields watch. -->
<mujoco model="ttc_gym_cell">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <size memory="8M"/>
  <visual>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.3 0.3 0.3"/>
    <global offwidth="1280" offheight="960" azimuth="150" elevation="-25"/>
    <quality shadowsize="2048"/>
  </visual>

  <include file="gen3.xml"/>

  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.82 0.82 0.8" rgb2="0.72 0.72 0.7" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="6 6"/>
    <material name="table" rgba="0.55 0.42 0.3 1"/>
    <material name="skin" rgba="0.93 0.75 0.62 1"/>
    <material name="shirt" rgba="0.2 0.35 0.65 1"/>
  </asset>

  <worldbody>
    <light name="top" pos="0.5 0 2.2" dir="0 0 -1" diffuse="0.7 0.7 0.7" castshadow="true"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="3 3 0.05" material="floor"/>
    <!-- the table top collides as a plane (cheap, analytic contacts for the tokens); the box is
         what is drawn -->
    <geom name="table_top" type="plane" pos="0 0 0" size="0.75 0.65 0.05" rgba="0 0 0 0" group="3"/>
    <geom name="table" type="box" pos="0.45 0 -0.025" size="0.75 0.65 0.025" material="table" contype="0" conaffinity="0"/>
    <geom name="robot_feeder" type="box" pos="0.28 -0.38 0.0005" size="0.07 0.07 0.0005" rgba="0.2 0.4 0.85 1" contype="0" conaffinity="0"/>
    <geom name="human_feeder" type="box" pos="0.72 0.38 0.0005" size="0.07 0.07 0.0005" rgba="0.85 0.25 0.2 1" contype="0" conaffinity="0"/>
    <site name="robot_feeder" pos="0.28 -0.38 0.0" size="0.01" group="4"/>
    <site name="human_feeder" pos="0.72 0.38 0.0" size="0.01" group="4"/>
    <camera name="overview" pos="1.55 -1.35 1.15" xyaxes="0.66 0.75 0 -0.38 0.33 0.86"/>
    <camera name="top" pos="0.5 0 1.9" xyaxes="0 -1 0 1 0 0"/>

    <!-- the human, kinematic: torso fixed per episode, arm segments placed every tick -->
    <body name="human_torso" mocap="true" pos="1.12 0.05 -0.05">
      <geom name="human_torso" type="capsule" fromto="0 0 -0.25 0 0 0.38" size="0.14" material="shirt" contype="0" conaffinity="0"/>
      <geom name="human_head" type="sphere" pos="0 0 0.58" size="0.1" material="skin" contype="0" conaffinity="0"/>
    </body>
    <body name="human_upper_arm" mocap="true">
      <geom name="human_upper_arm" type="capsule" size="0.045 0.15" material="shirt" contype="0" conaffinity="0"/>
    </body>
    <body name="human_forearm" mocap="true">
      <geom name="human_forearm" type="capsule" size="0.04 0.135" material="skin" contype="0" conaffinity="0"/>
    </body>
    <body name="human_hand" mocap="true">
      <!-- the chapter's hand: a sphere of radius 0.05 m -->
      <geom name="human_hand" type="sphere" size="0.05" material="skin" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
