<!-- MJCF twin of pendulum2.urdf (same kinematics and inertias; armature 0.01 on both joints). -->
<mujoco model="pendulum2">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <body name="base">
      <body name="link1">
        <joint name="j1" type="hinge" axis="0 1 0" range="-3 3" armature="0.01" actuatorfrcrange="-20 20"/>
        <inertial pos="0 0 -0.25" mass="1.0" diaginertia="0.002 0.002 0.001"/>
        <geom type="cylinder" size="0.02 0.2" pos="0 0 -0.25"/>
        <body name="link2" pos="0 0 -0.5">
          <joint name="j2" type="hinge" axis="0 1 0" range="-3 3" armature="0.01" actuatorfrcrange="-10 10"/>
          <inertial pos="0 0 -0.2" mass="0.5" diaginertia="0.001 0.001 0.0005"/>
          <geom type="cylinder" size="0.02 0.15" pos="0 0 -0.2"/>
          <body name="tip" pos="0 0 -0.4"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor_j1" joint="j1" ctrllimited="true" ctrlrange="-20 20"/>
    <motor name="motor_j2" joint="j2" ctrllimited="true" ctrlrange="-10 10"/>
  </actuator>
</mujoco>
