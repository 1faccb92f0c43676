<!-- open_door: a counter-balanced door (gravcomp) whose leaf turns about a hinge along x at
     (0.0000 -0.1411 0.3546). The handle bar runs across the fingers at (0.0000 -0.0350 0.3900) on two 50 mm standoffs; the leaf
     faces the palm and the wrist, so pulling the bar towards the palm and the wrist (the direction
     flexing fingers pull a hooked bar) opens the door: positive hinge angle. Positions in the hand
     base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="open_door">
  <compiler angle="radian"/>
  <asset>
    <material name="door_mat" rgba="0.55 0.40 0.25 1"/>
    <material name="handle_mat" rgba="0.75 0.75 0.78 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="frame" pos="0.0000 -0.1411 0.3546">
      <geom name="frame_post" type="box" size="0.08 0.006 0.006" pos="-0.0000 -0.0085 -0.0085" euler="-0.7854 0 0" material="door_mat"/>
    </body>
    <body name="door" pos="0.0000 -0.1411 0.3546" gravcomp="1">
      <joint name="door_hinge" type="hinge" axis="-1 0 0" range="-0.05 1.2" damping="0.02" stiffness="0.02" springref="0"/>
      <geom name="door_leaf" type="box" size="0.07 0.003 0.065" pos="0.0000 0.0460 0.0460" euler="-0.7854 0 0" mass="0.15" material="door_mat"/>
      <geom name="handle_post_a" type="box" size="0.004 0.025 0.004" pos="0.0550 0.0884 0.0530" euler="-0.7854 0 0" mass="0.005" material="handle_mat"/>
      <geom name="handle_post_b" type="box" size="0.004 0.025 0.004" pos="-0.0550 0.0884 0.0530" euler="-0.7854 0 0" mass="0.005" material="handle_mat"/>
      <geom name="handle" type="capsule" fromto="-0.0590 0.1061 0.0354 0.0590 0.1061 0.0354" size="0.007" mass="0.02" material="handle_mat"/>
    </body>
  </worldbody>
  <contact>
    <exclude body1="door" body2="frame"/>
  </contact>
</mujoco>
