<!--
  quadlab planar quadruped ("FullCheetahHeavy" numbers).

  Written for quadlab from the reference table in shared/reference/quadruped-reference.md
  (geometry, masses, joint ranges, springs, dampers, gears) of the model used by
  Chai & Hayashibe (EMBC 2021). A planar body: the three root joints (x slide, z slide,
  pitch hinge) keep it in the sagittal plane. Left legs hang at y = +0.1 (warm colour),
  right legs at y = -0.1 (cool colour); both share the plane, so only legs meet the floor.

  Variations (spring conditions, masses, per-joint values) are made in Python through
  mujoco.MjSpec (quadlab.sim.model), never by editing this file.
-->
<mujoco model="quadlab_planar_quadruped">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.01" gravity="0 0 -9.81"/>

  <visual>
    <!-- Fast software rendering by default: no shadows, no multisampling. -->
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="640" offheight="480"/>
    <map znear="0.05"/>
  </visual>

  <default>
    <!-- Leg joints: torsional springs with rest angle 0; limits enforced. -->
    <joint type="hinge" axis="0 1 0" armature="0.1" limited="true" springref="0"
           solimplimit="0 0.8 0.03" solreflimit="0.02 1"/>
    <!-- Body geoms collide with the floor only (conaffinity 0). -->
    <geom contype="1" conaffinity="0" condim="3" friction="0.4 0.1 0.1"
          solimp="0.0 0.8 0.01" solref="0.02 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
    <default class="left">
      <geom type="capsule" size="0.046" rgba="0.93 0.55 0.20 1"/>
    </default>
    <default class="right">
      <geom type="capsule" size="0.046" rgba="0.20 0.45 0.85 1"/>
    </default>
    <default class="foot_site">
      <site type="capsule" size="0.056" rgba="0 0 0 0"/>
    </default>
  </default>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.70 0.85" rgb2="0.95 0.97 1.0"
             width="64" height="64"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.70 0.72 0.75"
             width="256" height="256" mark="edge" markrgb="0.6 0.6 0.6"/>
    <material name="ground" texture="grid" texrepeat="40 40" texuniform="true" reflectance="0"/>
    <material name="body" rgba="0.85 0.82 0.76 1"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 5" dir="0 0.3 -1" castshadow="false"/>
    <geom name="floor" type="plane" size="200 2 0.1" pos="0 0 0" material="ground"
          conaffinity="1" friction="0.8 0.1 0.1"/>

    <body name="torso" pos="0 0 0.7">
      <camera name="track" mode="trackcom" pos="0 -3.2 0.35" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" type="slide" axis="1 0 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rooty" type="hinge" axis="0 1 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <geom name="torso" type="box" size="0.6 0.2 0.05" mass="30" material="body"/>
      <geom name="head" type="sphere" size="0.146" pos="0.55 0 0.15" mass="3" material="body"/>
      <geom name="tail" type="capsule" size="0.046 0.05" pos="-0.55 0 0.1" mass="1" material="body"/>
      <geom name="ear_l" type="box" size="0.02 0.01 0.035" pos="0.62 0.06 0.29" mass="0.02" material="body"/>
      <geom name="ear_r" type="box" size="0.02 0.01 0.035" pos="0.62 -0.06 0.29" mass="0.02" material="body"/>

      <!-- Left hind leg -->
      <body name="lh_thigh" pos="-0.5 0.1 0" childclass="left">
        <joint name="lh_thigh" range="-0.52 1.05" stiffness="240" damping="6"/>
        <geom name="lh_thigh" pos="0.1 0 -0.13" axisangle="0 1 0 -3.8" size="0.046 0.145" mass="3"/>
        <body name="lh_shin" pos="0.16 0 -0.25">
          <joint name="lh_shin" range="-0.785 0.785" stiffness="180" damping="4.5"/>
          <geom name="lh_shin" pos="-0.14 0 -0.07" axisangle="0 1 0 -2.03" size="0.046 0.15" mass="1"/>
          <body name="lh_foot" pos="-0.28 0 -0.14">
            <joint name="lh_foot" range="-0.4 0.785" stiffness="120" damping="3"/>
            <geom name="lh_foot" pos="0.03 0 -0.097" axisangle="0 1 0 -0.27" size="0.046 0.094" mass="0.5"/>
            <site name="lh_foot" class="foot_site" pos="0.03 0 -0.097" axisangle="0 1 0 -0.27" size="0.056 0.094"/>
          </body>
        </body>
      </body>

      <!-- Left fore leg -->
      <body name="lf_thigh" pos="0.45 0.1 0" childclass="left">
        <joint name="lf_thigh" range="-1 0.7" stiffness="180" damping="4.5"/>
        <geom name="lf_thigh" pos="-0.07 0 -0.12" axisangle="0 1 0 0.52" size="0.046 0.133" mass="3"/>
        <body name="lf_shin" pos="-0.14 0 -0.24">
          <joint name="lf_shin" range="-1.2 0.87" stiffness="120" damping="3"/>
          <geom name="lf_shin" pos="0.065 0 -0.09" axisangle="0 1 0 -0.6" size="0.046 0.106" mass="1"/>
          <body name="lf_foot" pos="0.13 0 -0.18">
            <joint name="lf_foot" range="-0.5 0.5" stiffness="60" damping="1.5"/>
            <geom name="lf_foot" pos="0.045 0 -0.07" axisangle="0 1 0 -0.6" size="0.046 0.07" mass="0.5"/>
            <site name="lf_foot" class="foot_site" pos="0.045 0 -0.07" axisangle="0 1 0 -0.6" size="0.056 0.07"/>
          </body>
        </body>
      </body>

      <!-- Right hind leg: same numbers at y = -0.1 -->
      <body name="rh_thigh" pos="-0.5 -0.1 0" childclass="right">
        <joint name="rh_thigh" range="-0.52 1.05" stiffness="240" damping="6"/>
        <geom name="rh_thigh" pos="0.1 0 -0.13" axisangle="0 1 0 -3.8" size="0.046 0.145" mass="3"/>
        <body name="rh_shin" pos="0.16 0 -0.25">
          <joint name="rh_shin" range="-0.785 0.785" stiffness="180" damping="4.5"/>
          <geom name="rh_shin" pos="-0.14 0 -0.07" axisangle="0 1 0 -2.03" size="0.046 0.15" mass="1"/>
          <body name="rh_foot" pos="-0.28 0 -0.14">
            <joint name="rh_foot" range="-0.4 0.785" stiffness="120" damping="3"/>
            <geom name="rh_foot" pos="0.03 0 -0.097" axisangle="0 1 0 -0.27" size="0.046 0.094" mass="0.5"/>
            <site name="rh_foot" class="foot_site" pos="0.03 0 -0.097" axisangle="0 1 0 -0.27" size="0.056 0.094"/>
          </body>
        </body>
      </body>

      <!-- Right fore leg -->
      <body name="rf_thigh" pos="0.45 -0.1 0" childclass="right">
        <joint name="rf_thigh" range="-1 0.7" stiffness="180" damping="4.5"/>
        <geom name="rf_thigh" pos="-0.07 0 -0.12" axisangle="0 1 0 0.52" size="0.046 0.133" mass="3"/>
        <body name="rf_shin" pos="-0.14 0 -0.24">
          <joint name="rf_shin" range="-1.2 0.87" stiffness="120" damping="3"/>
          <geom name="rf_shin" pos="0.065 0 -0.09" axisangle="0 1 0 -0.6" size="0.046 0.106" mass="1"/>
          <body name="rf_foot" pos="0.13 0 -0.18">
            <joint name="rf_foot" range="-0.5 0.5" stiffness="60" damping="1.5"/>
            <geom name="rf_foot" pos="0.045 0 -0.07" axisangle="0 1 0 -0.6" size="0.046 0.07" mass="0.5"/>
            <site name="rf_foot" class="foot_site" pos="0.045 0 -0.07" axisangle="0 1 0 -0.6" size="0.056 0.07"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Actuator order: left hind thigh, shin, foot; left fore thigh, shin, foot; then right. -->
  <actuator>
    <motor name="lh_thigh" joint="lh_thigh" gear="85"/>
    <motor name="lh_shin" joint="lh_shin" gear="40"/>
    <motor name="lh_foot" joint="lh_foot" gear="20"/>
    <motor name="lf_thigh" joint="lf_thigh" gear="70"/>
    <motor name="lf_shin" joint="lf_shin" gear="40"/>
    <motor name="lf_foot" joint="lf_foot" gear="20"/>
    <motor name="rh_thigh" joint="rh_thigh" gear="85"/>
    <motor name="rh_shin" joint="rh_shin" gear="40"/>
    <motor name="rh_foot" joint="rh_foot" gear="20"/>
    <motor name="rf_thigh" joint="rf_thigh" gear="70"/>
    <motor name="rf_shin" joint="rf_shin" gear="40"/>
    <motor name="rf_foot" joint="rf_foot" gear="20"/>
  </actuator>

  <!-- Touch sensors: normal force of floor contacts on each foot (order LF, RF, LH, RH). -->
  <sensor>
    <touch name="lf_touch" site="lf_foot"/>
    <touch name="rf_touch" site="rf_foot"/>
    <touch name="lh_touch" site="lh_foot"/>
    <touch name="rh_touch" site="rh_foot"/>
  </sensor>
</mujoco>
