<!-- grasp_ball: ball, 50 mm diameter (tennis-ball mass scaled). Positions in the hand base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="grasp_ball">
  <compiler angle="radian"/>
  <asset>
    <material name="object_mat" rgba="0.80 0.60 0.35 1"/>
    <material name="support_mat" rgba="0.30 0.45 0.70 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="support" pos="0.005 -0.1000 0.352">
      <geom name="support_top" type="box" size="0.035 0.03 0.035" material="support_mat"/>
    </body>
    <body name="ball" pos="0.005 -0.045 0.352">
      <freejoint name="ball_free"/>
      <geom name="ball_geom" type="sphere" size="0.025" mass="0.057" material="object_mat" condim="4" friction="1 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
