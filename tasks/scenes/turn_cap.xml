<!-- turn_cap: a cap (disk, radius 30 mm) on a fixed frame, rotating about the y axis (in the x-z plane),
     its face towards the palm. Positions in the hand base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="turn_cap">
  <compiler angle="radian"/>
  <asset>
    <material name="cap_mat" rgba="0.85 0.25 0.20 1"/>
    <material name="frame_mat" rgba="0.35 0.35 0.40 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="cap_frame" pos="0.0 -0.085 0.355">
      <geom name="bottle" type="cylinder" size="0.028 0.02" euler="1.5708 0 0" material="frame_mat"/>
    </body>
    <body name="cap" pos="0.0 -0.058 0.355">
      <joint name="cap_hinge" type="hinge" axis="0 1 0" damping="0.003" frictionloss="0.002"/>
      <geom name="cap_geom" type="cylinder" size="0.030 0.007" euler="1.5708 0 0" mass="0.02" material="cap_mat" condim="4"/>
      <geom name="cap_mark" type="box" size="0.004 0.0015 0.02" pos="0 0.0075 0.008" mass="0.0005" rgba="1 1 1 1" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <contact>
    <exclude body1="cap" body2="cap_frame"/>
  </contact>
</mujoco>
