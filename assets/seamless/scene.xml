<mujoco model="seamless scene">
  <include file="seamless.xml" />
  <statistic center="0.5 0 1.0" extent="1.6" />
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0" />
    <global azimuth="150" elevation="-20" offwidth="1280" offheight="960" />
    <quality shadowsize="2048" />
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.15 0.2" width="512" height="512" mark="edge" markrgb="0.8 0.8 0.8" />
    <material name="grid" texture="grid" texrepeat="4 4" reflectance="0.1" />
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072" />
  </asset>
  <default>
    <default class="prop">
      <geom friction="0.8 0.02 0.001" condim="4" solref="0.004 1" solimp="0.95 0.99 0.001" />
    </default>
  </default>
  <worldbody>
    <light name="key" pos="1.5 -1.0 3.0" dir="-0.4 0.3 -1" directional="true" castshadow="true" />
    <light name="fill" pos="-1 1 3" dir="0.3 -0.3 -1" directional="true" castshadow="false" diffuse="0.3 0.3 0.3" />
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" class="prop" />
    <body name="table" pos="0.55 0.1 0.68" childclass="prop">
      <geom name="table_top" type="box" size="0.25 0.45 0.02" rgba="0.55 0.42 0.30 1" />
      <geom name="table_leg0" type="box" size="0.02 0.02 0.33" pos="0.22 0.42 -0.35" rgba="0.45 0.33 0.22 1" />
      <geom name="table_leg1" type="box" size="0.02 0.02 0.33" pos="0.22 -0.42 -0.35" rgba="0.45 0.33 0.22 1" />
      <geom name="table_leg2" type="box" size="0.02 0.02 0.33" pos="-0.22 0.42 -0.35" rgba="0.45 0.33 0.22 1" />
      <geom name="table_leg3" type="box" size="0.02 0.02 0.33" pos="-0.22 -0.42 -0.35" rgba="0.45 0.33 0.22 1" />
    </body>
    <body name="box_a" pos="0.45 0.4 0.7" childclass="prop">
      <geom name="box_a_bottom" type="box" size="0.093 0.093 0.004" pos="0 0 0.004" rgba="0.85 0.25 0.2 1" />
      <geom name="box_a_wall0" type="box" size="0.004 0.093 0.06" pos="0.089 0 0.06" rgba="0.85 0.25 0.2 1" />
      <geom name="box_a_wall1" type="box" size="0.004 0.093 0.06" pos="-0.089 0 0.06" rgba="0.85 0.25 0.2 1" />
      <geom name="box_a_wall2" type="box" size="0.085 0.004 0.06" pos="0 0.089 0.06" rgba="0.85 0.25 0.2 1" />
      <geom name="box_a_wall3" type="box" size="0.085 0.004 0.06" pos="0 -0.089 0.06" rgba="0.85 0.25 0.2 1" />
      <site name="box_a_inside" pos="0 0 0.06" size="0.085 0.085 0.06" type="box" rgba="0 0 0 0" group="5" />
    </body>
    <body name="box_b" pos="0.45 0.1 0.7" childclass="prop">
      <geom name="box_b_bottom" type="box" size="0.093 0.093 0.004" pos="0 0 0.004" rgba="0.2 0.55 0.85 1" />
      <geom name="box_b_wall0" type="box" size="0.004 0.093 0.06" pos="0.089 0 0.06" rgba="0.2 0.55 0.85 1" />
      <geom name="box_b_wall1" type="box" size="0.004 0.093 0.06" pos="-0.089 0 0.06" rgba="0.2 0.55 0.85 1" />
      <geom name="box_b_wall2" type="box" size="0.085 0.004 0.06" pos="0 0.089 0.06" rgba="0.2 0.55 0.85 1" />
      <geom name="box_b_wall3" type="box" size="0.085 0.004 0.06" pos="0 -0.089 0.06" rgba="0.2 0.55 0.85 1" />
      <site name="box_b_inside" pos="0 0 0.06" size="0.085 0.085 0.06" type="box" rgba="0 0 0 0" group="5" />
    </body>
    <body name="ball" pos="0.45 0.25 1.034" childclass="prop">
      <freejoint name="ball" />
      <geom name="ball" type="sphere" size="0.034" mass="0.058" rgba="0.85 0.9 0.2 1" condim="6" priority="1" friction="1.2 0.02 0.002" />
    </body>
    <camera name="kinect" pos="0.22 0 1.3" xyaxes="0 -1 0 0 0 1" fovy="60" />
    <camera name="front" pos="2.1 -0.9 1.6" xyaxes="0.475517 0.879707 0 -0.222587 0.120317 0.96746" fovy="45" />
    <camera name="side" pos="0.5 -2.2 1.3" xyaxes="1 0 0 0 0.11291 0.993605" fovy="45" />
    <camera name="overview" pos="1.35 -2.7 1.75" xyaxes="0.999363 0.035692 0 -0.010362 0.290127 0.956932" fovy="50" />
  </worldbody>
</mujoco>
