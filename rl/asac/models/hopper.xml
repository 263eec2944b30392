<!-- taskgeo planar hopper, written for this project from the published
     dimensions of Gymnasium's Hopper (Erez, Tassa and Todorov 2011): a torso
     capsule from z = 1.45 m to 1.05 m (radius 0.05), a thigh down to 0.6 m
     (0.05), a leg down to 0.1 m (0.04) and a foot from x = -0.13 m to 0.26 m
     at z = 0.1 m (0.06); density 1000 kg/m^3; hinge limits thigh and leg
     [-150, 0] deg, foot [-45, 45] deg; motors of gear 200 on controls in
     [-1, 1]; a 0.002 s step (4 per control step: 0.008 s). The root is planar:
     slides along x and z (z measured from 1.25 m, so qpos[1] is the torso's
     height) and a pitch hinge. -->
<mujoco model="taskgeo_hopper">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="Euler"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom condim="1" contype="1" conaffinity="1" density="1000" friction="0.8 0.1 0.1" margin="0.001"
          solimp="0.8 0.8 0.01" solref="0.02 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="200"/>
  </default>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true"/>
    <geom name="ground" type="plane" size="40 40 0.1" friction="0.9 0.1 0.1" condim="3"/>
    <body name="torso" pos="0 0 0">
      <joint name="root_x" type="slide" axis="1 0 0" pos="0 0 0" limited="false" armature="0" damping="0"/>
      <joint name="root_z" type="slide" axis="0 0 1" pos="0 0 0" ref="1.25" limited="false" armature="0" damping="0"/>
      <joint name="root_pitch" type="hinge" axis="0 1 0" pos="0 0 1.25" limited="false" armature="0" damping="0"/>
      <geom name="torso" type="capsule" fromto="0 0 1.45 0 0 1.05" size="0.05"/>
      <body name="thigh" pos="0 0 0">
        <joint name="thigh" type="hinge" axis="0 -1 0" pos="0 0 1.05" range="-150 0"/>
        <geom name="thigh" type="capsule" fromto="0 0 1.05 0 0 0.6" size="0.05"/>
        <body name="leg" pos="0 0 0">
          <joint name="leg" type="hinge" axis="0 -1 0" pos="0 0 0.6" range="-150 0"/>
          <geom name="leg" type="capsule" fromto="0 0 0.6 0 0 0.1" size="0.04"/>
          <body name="foot" pos="0 0 0">
            <joint name="foot" type="hinge" axis="0 -1 0" pos="0 0 0.1" range="-45 45"/>
            <geom name="foot" type="capsule" fromto="-0.13 0 0.1 0.26 0 0.1" size="0.06" friction="2.0 0.1 0.1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="thigh" joint="thigh"/>
    <motor name="leg" joint="leg"/>
    <motor name="foot" joint="foot"/>
  </actuator>
</mujoco>
