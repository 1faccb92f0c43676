<!-- grasp_cylinder: wooden cylinder, 42 mm diameter x 60 mm, axis along x, across the fingers. Positions in the hand base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="grasp_cylinder">
  <compiler angle="radian"/>
  <asset>
    <material name="object_mat" rgba="0.80 0.60 0.35 1"/>
    <material name="support_mat" rgba="0.30 0.45 0.70 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="support" pos="0.005 -0.0960 0.352">
      <geom name="support_top" type="box" size="0.035 0.03 0.035" material="support_mat"/>
    </body>
    <body name="cylinder" pos="0.005 -0.045 0.352">
      <freejoint name="cylinder_free"/>
      <geom name="cylinder_geom" type="cylinder" size="0.021 0.030" euler="0 1.5708 0" mass="0.05" material="object_mat" condim="4" friction="1 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
