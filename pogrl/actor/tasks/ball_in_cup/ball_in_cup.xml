<!-- Ball-in-a-cup: a 3-joint arm (shoulder, elbow, wrist pitch, all about y) holds a cup at its end;
     a ball hangs from the cup's underside on a string (a spatial tendon whose length is limited, so it
     only pulls when taut). Position actuators track joint targets; the arm's weight is compensated
     (gravcomp), as on a torque-controlled arm with gravity compensation. The string length, masses,
     friction and damping are set again by the task from its options (the robot side perturbs them). -->
<mujoco model="pogrl_ball_in_cup">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" gravity="0 0 -9.81"/>
  <default>
    <joint type="hinge" axis="0 1 0" damping="0.5" frictionloss="0.01" armature="0.02"/>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>
    <position kp="120" kv="6" ctrllimited="true" forcelimited="true" forcerange="-60 60"/>
    <default class="cup">
      <geom contype="1" conaffinity="1" rgba="0.85 0.3 0.2 1" friction="0.6 0.005 0.0001" solref="0.01 1"
            mass="0.01"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 -1 2.5" dir="0 0.4 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1" rgba="0.9 0.9 0.9 1"/>
    <body name="base" pos="0 0 1.2">
      <geom name="base" type="cylinder" size="0.06 0.06" mass="5"/>
      <body name="upper_arm" gravcomp="1">
        <joint name="shoulder" range="-1.6 1.6"/>
        <geom name="upper_arm" type="capsule" fromto="0 0 0 0.35 0 0" size="0.03" mass="1.5"/>
        <body name="forearm" pos="0.35 0 0" gravcomp="1">
          <joint name="elbow" range="-2.4 2.4"/>
          <geom name="forearm" type="capsule" fromto="0 0 0 0.3 0 0" size="0.025" mass="1.0"/>
          <body name="hand" pos="0.3 0 0" gravcomp="1">
            <joint name="wrist" range="-1.8 1.8"/>
            <geom name="hand" type="capsule" fromto="0 0 0 0.06 0 0" size="0.02" mass="0.3"/>
            <body name="cup" pos="0.1 0 0" gravcomp="1">
              <geom name="cup_mount" type="capsule" fromto="-0.04 0 0 0 0 0" size="0.012" mass="0.05"/>
              <geom name="cup_base" class="cup" type="cylinder" size="0.056 0.01" pos="0 0 -0.002"/>
          <geom name="cup_wall_0" class="cup" type="box" size="0.004 0.0145 0.045" pos="0.0520 0.0000 0.05" euler="0 0 0.0000"/>
          <geom name="cup_wall_1" class="cup" type="box" size="0.004 0.0145 0.045" pos="0.0450 0.0260 0.05" euler="0 0 0.5236"/>
          <geom name="cup_wall_2" class="cup" type="box" size="0.004 0.0145 0.045" pos="0.0260 0.0450 0.05" euler="0 0 1.0472"/>
          <geom name="cup_wall_3" class="cup" type="box" size="0.004 0.0145 0.045" pos="0.0000 0.0520 0.05" euler="0 0 1.5708"/>
          <geom name="cup_wall_4" class="cup" type="box" size="0.004 0.0145 0.045" pos="-0.0260 0.0450 0.05" euler="0 0 2.0944"/>
          <geom name="cup_wall_5" class="cup" type="box" size="0.004 0.0145 0.045" pos="-0.0450 0.0260 0.05" euler="0 0 2.6180"/>
          <geom name="cup_wall_6" class="cup" type="box" size="0.004 0.0145 0.045" pos="-0.0520 0.0000 0.05" euler="0 0 3.1416"/>
          <geom name="cup_wall_7" class="cup" type="box" size="0.004 0.0145 0.045" pos="-0.0450 -0.0260 0.05" euler="0 0 3.6652"/>
          <geom name="cup_wall_8" class="cup" type="box" size="0.004 0.0145 0.045" pos="-0.0260 -0.0450 0.05" euler="0 0 4.1888"/>
          <geom name="cup_wall_9" class="cup" type="box" size="0.004 0.0145 0.045" pos="-0.0000 -0.0520 0.05" euler="0 0 4.7124"/>
          <geom name="cup_wall_10" class="cup" type="box" size="0.004 0.0145 0.045" pos="0.0260 -0.0450 0.05" euler="0 0 5.2360"/>
          <geom name="cup_wall_11" class="cup" type="box" size="0.004 0.0145 0.045" pos="0.0450 -0.0260 0.05" euler="0 0 5.7596"/>
              <site name="cup_frame" pos="0 0 0" size="0.005"/>
              <site name="cup_target" pos="0 0 0.03" size="0.005" rgba="0 1 0 0.5"/>
              <site name="string_anchor" pos="0 0 -0.013" size="0.004"/>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="ball" pos="0.75 0 0.8">
      <freejoint name="ball"/>
      <geom name="ball" type="sphere" size="0.02" mass="0.03" contype="1" conaffinity="1" rgba="0.2 0.4 0.9 1"
            friction="0.6 0.005 0.0001" solref="0.01 1"/>
      <site name="ball" pos="0 0 0" size="0.004"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="string" limited="true" range="0 0.35" width="0.002" solreflimit="0.01 1" rgba="0.3 0.3 0.3 1">
      <site site="string_anchor"/>
      <site site="ball"/>
    </spatial>
  </tendon>
  <actuator>
    <position name="shoulder" joint="shoulder" ctrlrange="-1.6 1.6"/>
    <position name="elbow" joint="elbow" ctrlrange="-2.4 2.4"/>
    <position name="wrist" joint="wrist" ctrlrange="-1.8 1.8"/>
  </actuator>
</mujoco>
