<!-- turn_cap: a screw cap (disk, radius 30 mm, 20 mm high, 20 g) on a bottle neck (radius
     20 mm, scenery), turning about the y axis; its top towards the palm. The rim overhangs the
     neck by 10 mm, so fingertips on the rim stay clear of the bottle.
     It resists like a screw cap that was opened once and put back loosely:
       * a seal (the equality cap_seal holds the hinge at 0, stiff: solref 2 ms) that breaks, for
         good, when it has to carry more than 0.03 N m (scenario seals:, breakaway torque);
       * after that, Coulomb friction of 0.012 N m (frictionloss) and 3 mN m s/rad of damping.
     Sizes: a sealed PET-bottle cap needs 1-2 N m to break away; a cap that was opened and put
     back finger-loose, a few tens of mN m. 30 mN m is that, 15x the 2 mN m of friction
     of the old scene, and a fifth of what five fingertips squeezing 1 N each can pass on at
     mu = 1 on the 30 mm rim (0.15 N m); 12 mN m of running friction keeps it from spinning on.
     Positions in the hand base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="turn_cap">
  <compiler angle="radian"/>
  <asset>
    <material name="cap_mat" rgba="0.85 0.25 0.20 1"/>
    <material name="frame_mat" rgba="0.35 0.35 0.40 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="bottle" pos="0.0120 -0.0920 0.3610">
      <geom name="bottle_neck" type="cylinder" size="0.02 0.03" euler="1.5708 0 0" material="frame_mat"/>
    </body>
    <body name="cap" pos="0.0120 -0.0520 0.3610">
      <joint name="cap_hinge" type="hinge" axis="0 1 0" damping="0.003" frictionloss="0.012"/>
      <geom name="cap_geom" type="cylinder" size="0.03 0.01" euler="1.5708 0 0" mass="0.02" material="cap_mat" condim="4"/>
      <geom name="cap_mark" type="box" size="0.004 0.0015 0.02" pos="0 0.0105 0.008" mass="0.0005" rgba="1 1 1 1" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <equality>
    <joint name="cap_seal" joint1="cap_hinge" solref="0.002 1" solimp="0.99 0.99 0.001 0.5 2"/>
  </equality>
  <contact>
    <exclude body1="cap" body2="bottle"/>
  </contact>
</mujoco>
