<!-- grasp_cylinder: a wooden cylinder, 42 mm diameter x 60 mm, axis along x, across the fingers. The object rests on a post (a mocap body,
     40 mm across the fingers x 22 mm along them: narrower than the object along the grasp
     axis, so the thumb and the fingers close around the object >= 6 mm clear of it); the post is
     lowered 50 mm in 0.5 s from t = 3.6 s (tasks/grasp_*.yaml, events). Two rails along its top (9 mm either side of the axis) cradle the cylinder, which rolls off a flat top when the thumb touches it.
     Positions in the hand base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="grasp_cylinder">
  <compiler angle="radian"/>
  <asset>
    <material name="object_mat" rgba="0.80 0.60 0.35 1"/>
    <material name="support_mat" rgba="0.30 0.45 0.70 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="support" mocap="true" pos="0.0120 -0.1102 0.3540">
      <geom name="support_post" type="box" size="0.02 0.03 0.011" material="support_mat"/>
      <geom name="support_rail0" type="capsule" size="0.003" fromto="-0.0200 0.0330 0.0090 0.0200 0.0330 0.0090" material="support_mat"/>
      <geom name="support_rail1" type="capsule" size="0.003" fromto="-0.0200 0.0330 -0.0090 0.0200 0.0330 -0.0090" material="support_mat"/>
    </body>
    <body name="cylinder" pos="0.0120 -0.0550 0.3540">
      <freejoint name="cylinder_free"/>
      <geom name="cylinder_geom" type="cylinder" size="0.021 0.030" euler="0 1.5708 0" mass="0.05" material="object_mat" condim="4" friction="1 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
