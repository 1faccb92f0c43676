<!-- touch_mouse: a mouse-like curved surface (ellipsoid, semi-axes 0.045 x 0.018 x 0.055 m) fixed under the palm.
     Positions in the hand base (forearm) frame; gravity is -y (palm down). -->
<mujoco model="touch_mouse">
  <compiler angle="radian"/>
  <asset>
    <material name="mouse_mat" rgba="0.20 0.22 0.25 1"/>
  </asset>
  <worldbody>
    <light pos="0 0.4 0.35" dir="0 -1 0" diffuse="0.8 0.8 0.8"/>
    <body name="mouse" pos="0.0 -0.068 0.37">
      <geom name="mouse_shell" type="ellipsoid" size="0.045 0.018 0.055" material="mouse_mat" friction="0.6 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
