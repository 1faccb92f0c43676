<!-- open_door: a counter-balanced door (gravcomp) hinged about x at (0, -0.035, 0.475); its handle bar
     hangs 85 mm below the hinge, 60 mm in front of the door leaf, across the fingers. Pulling the bar towards the palm (+y) opens the door
     (positive hinge angle). Positions in the hand base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="open_door">
  <compiler angle="radian"/>
  <asset>
    <material name="door_mat" rgba="0.55 0.40 0.25 1"/>
    <material name="handle_mat" rgba="0.75 0.75 0.78 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="frame" pos="0 -0.035 0.475">
      <geom name="frame_bar" type="box" size="0.08 0.006 0.006" pos="0 -0.06 0.012" material="door_mat"/>
    </body>
    <body name="door" pos="0 -0.035 0.475" gravcomp="1">
      <joint name="door_hinge" type="hinge" axis="1 0 0" range="-0.05 1.2" damping="0.02" stiffness="0.02" springref="0"/>
      <geom name="door_leaf" type="box" size="0.07 0.003 0.05" pos="0 -0.06 -0.06" mass="0.15" material="door_mat"/>
      <geom name="handle_post_a" type="box" size="0.004 0.025 0.004" pos="0.055 -0.032 -0.085" mass="0.005" material="handle_mat"/>
      <geom name="handle_post_b" type="box" size="0.004 0.025 0.004" pos="-0.055 -0.032 -0.085" mass="0.005" material="handle_mat"/>
      <geom name="handle" type="capsule" fromto="-0.059 0 -0.085 0.059 0 -0.085" size="0.007" mass="0.02" material="handle_mat"/>
    </body>
  </worldbody>
</mujoco>
