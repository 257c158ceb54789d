<!--
  Air hockey table and puck (world frame: table centre at the origin, top at z = 0,
  x along the length). Facts from shared/DESIGN.md.

  Play area 1.948 x 1.038 m inside the rims; goals are the 0.25 m openings in the end rims.
  The puck moves on x/y slides and a yaw hinge; its friction with the table is the slides'
  damping, so the puck never touches the table geometrically. Contact mask bits:
  1 puck, 2 rim, 4 mallet. Puck-rim and puck-mallet collide; nothing else does.
-->
<mujoco model="air_hockey_table">
  <default>
    <default class="table_visual">
      <geom type="box" contype="0" conaffinity="0" group="2"/>
    </default>
    <default class="rim">
      <!-- The `challenge` physics profile (envs/physics.py, which writes the chosen profile
           over these): a bounce keeps ~0.72 of the normal and ~0.84 of the tangential speed. -->
      <geom type="box" contype="2" conaffinity="1" group="3" condim="3" priority="1"
            friction="1 0.005 0.0001" solref="0.02 0.104" solimp="0.99 0.999 0.001 0.5 2"
            rgba="0.2 0.2 0.6 1"/>
    </default>
  </default>

  <worldbody>
    <geom name="table_surface" class="table_visual" size="1.064 0.609 0.05" pos="0 0 -0.05"
          rgba="0.9 0.9 0.95 1"/>
    <geom name="centre_line" class="table_visual" size="0.003 0.519 0.0005" pos="0 0 0.0005"
          rgba="0.8 0.2 0.2 1"/>
    <geom name="rim_left" class="rim" size="1.064 0.045 0.02" pos="0 0.564 0.02"/>
    <geom name="rim_right" class="rim" size="1.064 0.045 0.02" pos="0 -0.564 0.02"/>
    <!-- End rims: two pieces each, inner ends at |y| = 0.125 leave the goal mouth open. -->
    <geom name="rim_home_left" class="rim" size="0.045 0.242 0.02" pos="-1.019 0.367 0.02"/>
    <geom name="rim_home_right" class="rim" size="0.045 0.242 0.02" pos="-1.019 -0.367 0.02"/>
    <geom name="rim_away_left" class="rim" size="0.045 0.242 0.02" pos="1.019 0.367 0.02"/>
    <geom name="rim_away_right" class="rim" size="0.045 0.242 0.02" pos="1.019 -0.367 0.02"/>

    <body name="puck" pos="0 0 0.01">
      <inertial pos="0 0 0" mass="0.01" diaginertia="2.5e-6 2.5e-6 5e-6"/>
      <joint name="puck_x" type="slide" axis="1 0 0" damping="0.005"/>
      <joint name="puck_y" type="slide" axis="0 1 0" damping="0.005"/>
      <joint name="puck_yaw" type="hinge" axis="0 0 1" damping="2e-6"/>
      <geom name="puck" type="cylinder" size="0.03165 0.01" contype="1" conaffinity="6"
            condim="3" friction="0.1 0.005 0.0001" group="3" rgba="0.1 0.1 0.1 1"/>
      <geom name="puck_mark" type="box" size="0.02 0.004 0.0005" pos="0 0 0.0105"
            contype="0" conaffinity="0" group="2" rgba="1 1 1 1"/>
    </body>
  </worldbody>
</mujoco>
