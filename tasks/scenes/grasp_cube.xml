<!-- grasp_cube: wooden cube, 44 mm edge, pine (600 kg/m3). Positions in the hand base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="grasp_cube">
  <compiler angle="radian"/>
  <asset>
    <material name="object_mat" rgba="0.80 0.60 0.35 1"/>
    <material name="support_mat" rgba="0.30 0.45 0.70 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="support" pos="0.005 -0.0970 0.352">
      <geom name="support_top" type="box" size="0.035 0.03 0.035" material="support_mat"/>
    </body>
    <body name="cube" pos="0.005 -0.045 0.352">
      <freejoint name="cube_free"/>
      <geom name="cube_geom" type="box" size="0.022 0.022 0.022" mass="0.064" material="object_mat" condim="4" friction="1 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
