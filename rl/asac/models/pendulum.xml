<!-- taskgeo pendulum swing-up, written for this project: Gym's pendulum
     dynamics in MuJoCo. A uniform 1 kg rod of length 1 m hinged at one end
     (inertia 1/3 about the hinge) under g = 10 gives theta'' = 15 sin(theta)
     + 3 tau; the motor's gear of 2 caps the torque at 2, too little to lift
     the rod straight up, so it must swing. Angle 0 is upright. -->
<mujoco model="taskgeo_pendulum">
  <option timestep="0.01" gravity="0 0 -10" integrator="RK4"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <body name="pole">
      <joint name="hinge" type="hinge" axis="0 1 0"/>
      <geom name="rod" type="capsule" fromto="0 0 0 0 0 1" size="0.01" mass="1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="torque" joint="hinge" gear="2" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
</mujoco>
