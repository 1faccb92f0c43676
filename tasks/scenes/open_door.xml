<!-- open_door: a small cabinet door (leaf 140 x 52 mm, 0.15 kg, counter-balanced with gravcomp)
     hinged about x at (0 -0.112 0.385), below the fingers. Its handle bar (14 mm thick, across the
     fingers at (0 -0.045 0.405), the body "handle") stands 20 mm off the leaf on two posts outside
     the fingers, 15 mm above the leaf's top edge: fingers hooked round the bar touch neither the
     leaf nor the posts, and the leaf tips away from the hand as the door opens. Pulling the bar
     towards the wrist (-z), the way flexing fingers pull, opens the door (positive angle).
     Door closer (a self-closing cabinet hinge): a spring of 0.25 N m/rad preloaded to 0.06 N m at
     the closed stop (springref -0.24 rad), Coulomb friction 0.02 N m, damping 0.05 N m s/rad.
     Holding the door 0.8 rad open takes 0.25 x 1.04 + 0.02 = 0.28 N m, a 4.0 N pull on the bar
     (lever 70 mm): a light pull, as for a small cabinet door, about 1 N per hooked finger, and
     well inside what four Shadow fingers can pull (2 N m per joint).
     Positions in the hand base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="open_door">
  <compiler angle="radian"/>
  <asset>
    <material name="door_mat" rgba="0.55 0.40 0.25 1"/>
    <material name="frame_mat" rgba="0.35 0.35 0.40 1"/>
    <material name="handle_mat" rgba="0.75 0.75 0.78 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="frame" pos="0 -0.112 0.385">
      <geom name="frame_rail" type="box" size="0.085 0.008 0.012" pos="0 -0.012 -0.016" material="frame_mat"/>
    </body>
    <body name="door" pos="0 -0.112 0.385" gravcomp="1">
      <joint name="door_hinge" type="hinge" axis="-1 0 0" range="0 1.2" stiffness="0.25" springref="-0.24" frictionloss="0.02" damping="0.05"/>
      <geom name="door_leaf" type="box" size="0.07 0.026 0.003" pos="0 0.026 0.0" mass="0.15" material="door_mat"/>
      <geom name="handle_post_a" type="box" size="0.004 0.004 0.0075" pos="0.058 0.067 0.0105" mass="0.005" material="handle_mat"/>
      <geom name="handle_post_b" type="box" size="0.004 0.004 0.0075" pos="-0.058 0.067 0.0105" mass="0.005" material="handle_mat"/>
      <body name="handle" pos="0 0.067 0.020">
        <geom name="handle_bar" type="capsule" fromto="-0.062 0 0 0.062 0 0" size="0.007" mass="0.02" material="handle_mat"/>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="door" body2="frame"/>
  </contact>
</mujoco>
