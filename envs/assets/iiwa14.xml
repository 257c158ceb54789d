<!--
  KUKA LBR iiwa14 with the air hockey rod, passive universal joint and mallet.

  Written from the facts in shared/DESIGN.md (chain offsets, link inertials, joint limits,
  damping, PD gains, torque limits); no mesh files: links are drawn with capsules.
  Frames: every joint turns about its body's local z. The body `base` is the robot base
  frame in which the robot observes and acts.

  Actuation (all at every 1 ms substep, inside MuJoCo):
    j*_pos  position actuator, kp            ctrl = q_desired(t)
    j*_vel  velocity actuator, kv            ctrl = qdot_desired(t)
    j*_ff   motor                            ctrl = inertia feed-forward M(q) qddot_desired(t)
  Gravity feed-forward is body `gravcomp`, routed through the actuators
  (`actuatorgravcomp`) so it counts against each joint's torque limit (`actuatorfrcrange`).
  The universal joint keeps the mallet vertical with its own weak PD (kp 4, kv 0.31).
-->
<mujoco model="iiwa14_air_hockey">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="iiwa">
      <joint axis="0 0 1" frictionloss="0.45" actuatorgravcomp="true"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0" rgba="0.95 0.5 0.1 1"/>
      </default>
      <!-- Only the mallet collides, and only with the puck (bit 4 of the contact mask). -->
      <default class="mallet_collision">
        <geom type="cylinder" contype="4" conaffinity="1" group="3" density="0" priority="1"
              condim="1" solref="0.02 0.25" solimp="0.99 0.999 0.001 0.5 2" rgba="0.8 0.1 0.1 1"/>
      </default>
      <default class="universal">
        <joint type="hinge" range="-1.5707963 1.5707963" damping="0" frictionloss="0"
               actuatorgravcomp="false"/>
      </default>
      <default class="j1"><joint range="-2.96706 2.96706" damping="0.330" actuatorfrcrange="-320 320"/></default>
      <default class="j2"><joint range="-2.0944 2.0944" damping="0.212" actuatorfrcrange="-320 320"/></default>
      <default class="j3"><joint range="-2.96706 2.96706" damping="0.1" actuatorfrcrange="-176 176"/></default>
      <default class="j4"><joint range="-2.0944 2.0944" damping="0.219" actuatorfrcrange="-176 176"/></default>
      <default class="j5"><joint range="-2.96706 2.96706" damping="0.186" actuatorfrcrange="-110 110"/></default>
      <default class="j6"><joint range="-2.0944 2.0944" damping="0.1" actuatorfrcrange="-40 40"/></default>
      <default class="j7"><joint range="-3.05433 3.05433" damping="0.1" actuatorfrcrange="-40 40"/></default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="iiwa">
      <geom class="visual" type="cylinder" size="0.1 0.08" pos="0 0 0.08" rgba="0.3 0.3 0.3 1"/>
      <body name="link1" pos="0 0 0.1575" gravcomp="1">
        <inertial pos="0 -0.033936 0.122467" mass="8.2405" fullinertia="0.021981 0.022182 0.008234 0 0 0.003285"/>
        <joint name="j1" class="j1"/>
        <geom class="visual" size="0.075" fromto="0 0 0 0 0 0.2025"/>
        <body name="link2" pos="0 0 0.2025" quat="0 0 0.707107 0.707107" gravcomp="1">
          <inertial pos="0.003402 0.034792 0.046725" mass="6.3579" fullinertia="0.015565 0.005180 0.015484 0 0 0.002538"/>
          <joint name="j2" class="j2"/>
          <geom class="visual" size="0.07" fromto="0 0 0 0 0.2045 0"/>
          <body name="link3" pos="0 0.2045 0" quat="0 0 0.707107 0.707107" gravcomp="1">
            <inertial pos="-0.001452 0.031526 0.133584" mass="4.0428" fullinertia="0.010914 0.010381 0.003139 0 0 -0.002128"/>
            <joint name="j3" class="j3"/>
            <geom class="visual" size="0.065" fromto="0 0 0 0 0 0.2155"/>
            <body name="link4" pos="0 0 0.2155" quat="0.707107 0.707107 0 0" gravcomp="1">
              <inertial pos="-0.002527 0.053508 0.037205" mass="3.6422" fullinertia="0.007536 0.002538 0.007206 0 0 0.001256"/>
              <joint name="j4" class="j4"/>
              <geom class="visual" size="0.06" fromto="0 0 0 0 0.1845 0"/>
              <site name="elbow" size="0.01" group="4"/>
              <body name="link5" pos="0 0.1845 0" quat="0 0 0.707107 0.707107" gravcomp="1">
                <inertial pos="0.001855 0.024573 0.080131" mass="2.5809" fullinertia="0.005201 0.004488 0.002242 0 0 -0.001613"/>
                <joint name="j5" class="j5"/>
                <geom class="visual" size="0.055" fromto="0 0 0 0 0 0.2155"/>
                <body name="link6" pos="0 0 0.2155" quat="0.707107 0.707107 0 0" gravcomp="1">
                  <inertial pos="-0.001739 -0.001973 -0.002502" mass="2.7606" fullinertia="0.002534 0.001821 0.002393 0 0 0.000134"/>
                  <joint name="j6" class="j6"/>
                  <geom class="visual" size="0.055" fromto="0 0 0 0 0.081 0"/>
                  <body name="link7" pos="0 0.081 0" quat="0 0 0.707107 0.707107" gravcomp="1">
                    <inertial pos="0.000735 0.000387 0.026460" mass="1.2854" fullinertia="0.000151 0.000150 0.000187 0 0 0"/>
                    <joint name="j7" class="j7"/>
                    <site name="wrist" size="0.01" group="4"/>
                    <geom class="visual" size="0.015" fromto="0 0 0 0 0 0.585" rgba="0.7 0.7 0.7 1"/>
                    <!-- The end of the rod: the end-effector point. -->
                    <body name="ee" pos="0 0 0.585" gravcomp="1">
                      <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
                      <site name="ee" size="0.01" group="4"/>
                      <body name="mallet" gravcomp="1">
                        <inertial pos="0 0 0.0683" mass="0.283" diaginertia="0.005 0.005 0.005"/>
                        <joint name="universal_y" class="universal" axis="0 1 0"/>
                        <joint name="universal_x" class="universal" axis="1 0 0"/>
                        <!-- Centre 0.0445 m below the end-effector: at the desired height
                             (0.0645 m above the table) the mallet spans z in [-0.01, 0.05] and
                             its side meets the 0.02 m puck anywhere in the height band. -->
                        <geom name="mallet" class="mallet_collision" size="0.04815 0.03" pos="0 0 0.0445"/>
                        <site name="mallet_touch" type="cylinder" size="0.0495 0.032" pos="0 0 0.0445" group="4"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="j1_pos" joint="j1" kp="1500"/>
    <position name="j2_pos" joint="j2" kp="1500"/>
    <position name="j3_pos" joint="j3" kp="1200"/>
    <position name="j4_pos" joint="j4" kp="1200"/>
    <position name="j5_pos" joint="j5" kp="1000"/>
    <position name="j6_pos" joint="j6" kp="1000"/>
    <position name="j7_pos" joint="j7" kp="500"/>
    <velocity name="j1_vel" joint="j1" kv="60"/>
    <velocity name="j2_vel" joint="j2" kv="80"/>
    <velocity name="j3_vel" joint="j3" kv="60"/>
    <velocity name="j4_vel" joint="j4" kv="30"/>
    <velocity name="j5_vel" joint="j5" kv="10"/>
    <velocity name="j6_vel" joint="j6" kv="1"/>
    <velocity name="j7_vel" joint="j7" kv="0.5"/>
    <motor name="j1_ff" joint="j1"/>
    <motor name="j2_ff" joint="j2"/>
    <motor name="j3_ff" joint="j3"/>
    <motor name="j4_ff" joint="j4"/>
    <motor name="j5_ff" joint="j5"/>
    <motor name="j6_ff" joint="j6"/>
    <motor name="j7_ff" joint="j7"/>
    <position name="universal_y_pos" joint="universal_y" kp="4" kv="0.31"/>
    <position name="universal_x_pos" joint="universal_x" kp="4" kv="0.31"/>
  </actuator>

  <sensor>
    <touch name="mallet_touch" site="mallet_touch"/>
  </sensor>
</mujoco>
