<!--
  The two-player scene: the table and two iiwa14 arms, `home/` at world (-1.51, 0, -0.1)
  unrotated and `away/` at (1.51, 0, -0.1) turned 180 degrees about z, so each robot's base
  frame sees the table the same way. Timing: 1 ms physics step, 20 steps per 50 Hz control step.
-->
<mujoco model="air_hockey_scene">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" iterations="20"
          ls_iterations="50">
    <flag warmstart="enable"/>
  </option>
  <size memory="2M"/>
  <statistic center="0 0 0.3" extent="2.2"/>
  <visual>
    <global offwidth="1920" offheight="1080" azimuth="90" elevation="-50"/>
    <!-- No multisampling: in a software renderer 4x MSAA triples a frame's time (26 vs 8 ms at 1280 x 720). -->
    <quality offsamples="0"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3"/>
  </visual>

  <include file="table.xml"/>

  <asset>
    <model name="iiwa14" file="iiwa14.xml"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- Video cameras: `broadcast` from the side and above, the whole table and both arms in
         a 16:9 frame; `top` straight down. -->
    <camera name="broadcast" pos="0 -2.2 2.0" xyaxes="1 0 0 0 0.62 0.78" fovy="45"/>
    <camera name="top" pos="0 0 5.0" xyaxes="1 0 0 0 1 0" fovy="27"/>
    <frame name="home_base_frame" pos="-1.51 0 -0.1">
      <attach model="iiwa14" body="base" prefix="home/"/>
    </frame>
    <frame name="away_base_frame" pos="1.51 0 -0.1" quat="0 0 0 1">
      <attach model="iiwa14" body="base" prefix="away/"/>
    </frame>
  </worldbody>

  <!-- Both arms at the reference initial pose (end-effector at (0.65, 0, 0.1645) in the robot
       frame, the rod tilted 30 degrees, the mallet vertical); puck at rest in home's half. -->
  <keyframe>
    <key name="home"
         qpos="-0.5 0 0  0 -0.1961 0 -1.8436 0 0.9704 0 0.5236927 0  0 -0.1961 0 -1.8436 0 0.9704 0 0.5236927 0"
         ctrl="0 -0.1961 0 -1.8436 0 0.9704 0  0 0 0 0 0 0 0  0 0 0 0 0 0 0  0.5236927 0  0 -0.1961 0 -1.8436 0 0.9704 0  0 0 0 0 0 0 0  0 0 0 0 0 0 0  0.5236927 0"/>
  </keyframe>
</mujoco>
