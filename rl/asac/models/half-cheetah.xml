<!-- taskgeo planar half-cheetah, written for this project from the published
     dimensions of Gymnasium's HalfCheetah (Wawrzynski 2009): a torso capsule
     1 m long (radius 0.046) at height 0.7 m with a head; back and front legs
     of three capsule segments each (thigh, shin, foot); joint ranges,
     stiffnesses and dampings per segment; motor gears 120, 90, 60 (back) and
     120, 60, 30 (front) on controls in [-1, 1]; a 0.01 s step (5 per control
     step: 0.05 s). The root is planar: slides along x and z and a pitch
     hinge. Angles in radians. -->
<mujoco model="taskgeo_half_cheetah">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4"/>
  <default>
    <joint armature="0.1" damping="0.01" limited="true" solimplimit="0 0.8 0.03" solreflimit="0.02 1" stiffness="8"/>
    <geom condim="3" contype="1" conaffinity="0" friction="0.4 0.1 0.1" solimp="0.0 0.8 0.01" solref="0.02 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true"/>
    <geom name="ground" type="plane" size="40 40 40" conaffinity="1" condim="3" friction="0.8 0.1 0.1"/>
    <body name="torso" pos="0 0 0.7">
      <joint name="root_x" type="slide" axis="1 0 0" pos="0 0 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="root_z" type="slide" axis="0 0 1" pos="0 0 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="root_pitch" type="hinge" axis="0 1 0" pos="0 0 0" limited="false" armature="0" damping="0"
             stiffness="0"/>
      <geom name="torso" type="capsule" fromto="-0.5 0 0 0.5 0 0" size="0.046"/>
      <geom name="head" type="capsule" pos="0.6 0 0.1" axisangle="0 1 0 0.87" size="0.046 0.15"/>
      <body name="back_thigh" pos="-0.5 0 0">
        <joint name="back_thigh" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.52 1.05" stiffness="240" damping="6"/>
        <geom name="back_thigh" type="capsule" pos="0.1 0 -0.13" axisangle="0 1 0 -3.8" size="0.046 0.145"/>
        <body name="back_shin" pos="0.16 0 -0.25">
          <joint name="back_shin" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.785 0.785" stiffness="180"
                 damping="4.5"/>
          <geom name="back_shin" type="capsule" pos="-0.14 0 -0.07" axisangle="0 1 0 -2.03" size="0.046 0.15"/>
          <body name="back_foot" pos="-0.28 0 -0.14">
            <joint name="back_foot" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.4 0.785" stiffness="120"
                   damping="3"/>
            <geom name="back_foot" type="capsule" pos="0.03 0 -0.097" axisangle="0 1 0 -0.27" size="0.046 0.094"/>
          </body>
        </body>
      </body>
      <body name="front_thigh" pos="0.5 0 0">
        <joint name="front_thigh" type="hinge" axis="0 1 0" pos="0 0 0" range="-1 0.7" stiffness="180" damping="4.5"/>
        <geom name="front_thigh" type="capsule" pos="-0.07 0 -0.12" axisangle="0 1 0 0.52" size="0.046 0.133"/>
        <body name="front_shin" pos="-0.14 0 -0.24">
          <joint name="front_shin" type="hinge" axis="0 1 0" pos="0 0 0" range="-1.2 0.87" stiffness="120" damping="3"/>
          <geom name="front_shin" type="capsule" pos="0.065 0 -0.09" axisangle="0 1 0 -0.6" size="0.046 0.106"/>
          <body name="front_foot" pos="0.13 0 -0.18">
            <joint name="front_foot" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.5 0.5" stiffness="60"
                   damping="1.5"/>
            <geom name="front_foot" type="capsule" pos="0.045 0 -0.07" axisangle="0 1 0 -0.6" size="0.046 0.07"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="back_thigh" joint="back_thigh" gear="120"/>
    <motor name="back_shin" joint="back_shin" gear="90"/>
    <motor name="back_foot" joint="back_foot" gear="60"/>
    <motor name="front_thigh" joint="front_thigh" gear="120"/>
    <motor name="front_shin" joint="front_shin" gear="60"/>
    <motor name="front_foot" joint="front_foot" gear="30"/>
  </actuator>
</mujoco>
