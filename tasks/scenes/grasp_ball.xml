<!-- grasp_ball: a ball, 50 mm diameter (tennis-ball mass scaled). The object rests on a post (a mocap body,
     40 mm across the fingers x 22 mm along them: narrower than the object along the grasp
     axis, so the thumb and the fingers close around the object >= 6 mm clear of it); the post is
     lowered 50 mm in 0.5 s from t = 3.6 s (tasks/grasp_*.yaml, events). A ring of four capsules on its top (12 mm from the axis) seats the ball, which rolls off a flat top when the thumb touches it.
     Positions in the hand base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="grasp_ball">
  <compiler angle="radian"/>
  <asset>
    <material name="object_mat" rgba="0.80 0.60 0.35 1"/>
    <material name="support_mat" rgba="0.30 0.45 0.70 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="support" mocap="true" pos="0.0120 -0.1143 0.3500">
      <geom name="support_post" type="box" size="0.02 0.03 0.011" material="support_mat"/>
      <geom name="support_cup0" type="capsule" size="0.003" fromto="-0.0120 0.0330 0.0120 0.0120 0.0330 0.0120" material="support_mat"/>
      <geom name="support_cup1" type="capsule" size="0.003" fromto="-0.0120 0.0330 -0.0120 0.0120 0.0330 -0.0120" material="support_mat"/>
      <geom name="support_cup2" type="capsule" size="0.003" fromto="0.0120 0.0330 -0.0120 0.0120 0.0330 0.0120" material="support_mat"/>
      <geom name="support_cup3" type="capsule" size="0.003" fromto="-0.0120 0.0330 -0.0120 -0.0120 0.0330 0.0120" material="support_mat"/>
    </body>
    <body name="ball" pos="0.0120 -0.0560 0.3500">
      <freejoint name="ball_free"/>
      <geom name="ball_geom" type="sphere" size="0.025" mass="0.057" material="object_mat" condim="4" friction="1 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
