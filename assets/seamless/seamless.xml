<mujoco model="seamless">
  <compiler angle="radian" autolimits="true" />
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10" />
  <default>
    <default class="seamless">
      <geom solref="0.004 1" solimp="0.95 0.99 0.001" />
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0" />
      </default>
      <default class="collision">
        <geom group="3" density="0" friction="1.0 0.02 0.001" condim="4" />
      </default>
      <default class="neck_roll">
        <joint armature="0.0203" damping="0.01" frictionloss="0.005" />
        <dcmotor input="pos" nominal="24 8.05 4.744" saturation="0.2" controller="13.45 33.63 1.076 0.6028 0.0002974 24" />
      </default>
      <default class="neck_yaw">
        <joint armature="0.001827" damping="0.005" frictionloss="0.005" />
        <dcmotor input="pos" nominal="24 2.415 15.81" saturation="0.2" controller="2.325 5.812 0.186 3.488 0.001721 24" />
      </default>
      <default class="shoulder">
        <joint armature="1.545049" damping="0.5" frictionloss="0.3" />
        <dcmotor input="pos" nominal="24 80.68 3.939" saturation="30" controller="429.7 644.6 57.3 1.698 0.01778 24" />
      </default>
      <default class="elbow">
        <joint armature="0.135" damping="0.15" frictionloss="0.1" />
        <dcmotor input="pos" nominal="24 26.6 6.398" saturation="8" controller="125.2 313.1 10.02 2.589 0.01033 24" />
      </default>
      <default class="wrist">
        <joint armature="0.0203" damping="0.02" frictionloss="0.02" />
        <dcmotor input="pos" nominal="24 8.05 4.744" saturation="2" controller="26.51 92.8 1.515 3.321 0.002802 24" />
      </default>
      <default class="gripper">
        <joint armature="0.0037249" damping="0.01" frictionloss="0.01" />
        <dcmotor input="pos" nominal="12 2.6 13.19" saturation="2.6" controller="3.791 11.37 0.2527 3.958 0.002296 12" />
      </default>
      <default class="finger">
        <joint armature="0.0002" damping="0.01" frictionloss="0" />
      </default>
    </default>
  </default>
  <worldbody>
    <body name="trunk" pos="0 0 1.2" childclass="seamless">
      <inertial pos="0 0 -0.2" mass="12" diaginertia="0.2809 0.2701 0.146" />
      <geom name="torso" class="collision" type="box" size="0.12 0.13 0.2" pos="0 0 -0.19" rgba="0.92 0.92 0.90 1" />
      <geom name="torso_visual" class="visual" type="box" size="0.12 0.13 0.2" pos="0 0 -0.19" rgba="0.92 0.92 0.90 1" />
      <geom name="shoulder_bar" class="visual" type="capsule" size="0.04" fromto="0 -0.14 0 0 0.14 0" rgba="0.62 0.64 0.67 1" />
      <geom name="pedestal" class="collision" type="cylinder" size="0.08" fromto="0 0 -1.2 0 0 -0.39" rgba="0.18 0.19 0.21 1" />
      <geom name="pedestal_visual" class="visual" type="cylinder" size="0.08" fromto="0 0 -1.2 0 0 -0.39" rgba="0.18 0.19 0.21 1" />
      <geom name="kinect" class="visual" type="box" size="0.03 0.125 0.02" pos="0.19 0 0.1" rgba="0.18 0.19 0.21 1" />
      <geom name="kinect_bracket" class="visual" type="box" size="0.08 0.015 0.008" pos="0.1 0 0.08" rgba="0.62 0.64 0.67 1" />
      <body name="neck_yaw_link" pos="0 0 0.1">
        <inertial pos="0 0 -0.03" mass="0.25" diaginertia="0.00013125 0.00013125 0.0001125" />
        <joint name="neck_yaw" class="neck_yaw" axis="0 0 1" range="-1.3962634016 1.3962634016" />
        <geom name="neck" class="collision" type="cylinder" size="0.03" fromto="0 0 -0.07 0 0 0.06" rgba="0.18 0.19 0.21 1" />
        <geom name="neck_visual" class="visual" type="cylinder" size="0.03" fromto="0 0 -0.07 0 0 0.06" rgba="0.18 0.19 0.21 1" />
        <body name="neck_roll_link" pos="0 0 0.14" quat="0.7071067812 -0.7071067812 0 0">
          <inertial pos="0 0 0" mass="0.6" diaginertia="0.002 0.00178 0.00122" />
          <joint name="neck_roll" class="neck_roll" axis="0 0 1" range="-0.5235987756 0.5235987756" />
          <geom name="head_shell" class="collision" type="box" size="0.05 0.09 0.12" pos="0.005 -0.02 0" rgba="0.92 0.92 0.90 1" />
          <geom name="head_shell_visual" class="visual" type="box" size="0.05 0.09 0.12" pos="0.005 -0.02 0" rgba="0.92 0.92 0.90 1" />
          <geom name="eyes_screen" class="visual" type="box" size="0.002 0.075 0.1" pos="0.058 -0.02 0" rgba="0.18 0.19 0.21 1" />
          <geom name="left_eye" class="visual" type="cylinder" size="0.016" fromto="0.059 -0.032 0.035 0.061 -0.032 0.035" rgba="0.10 0.45 0.80 1" />
          <geom name="right_eye" class="visual" type="cylinder" size="0.016" fromto="0.059 -0.032 -0.035 0.061 -0.032 -0.035" rgba="0.10 0.45 0.80 1" />
          <site name="head" pos="0.06 -0.02 0" quat="0.7071067812 0.7071067812 0 0" size="0.008" rgba="1 0.3 0.1 0.6" group="4" />
        </body>
      </body>
      <body name="left_q1_link" pos="0 0.2 0" quat="0.5 -0.5 0.5 0.5">
        <inertial pos="0 0 0" mass="0.6" diaginertia="0.00070875 0.00070875 0.0006075" />
        <joint name="left_q1" class="shoulder" axis="0 0 1" range="-3.1415926536 1.0471975512" />
        <geom name="left_q1_drum" class="collision" type="cylinder" size="0.045" fromto="0 0 -0.045 0 0 0.045" rgba="0.18 0.19 0.21 1" />
        <geom name="left_q1_drum_visual" class="visual" type="cylinder" size="0.045" fromto="0 0 -0.045 0 0 0.045" rgba="0.18 0.19 0.21 1" />
        <body name="left_q2_link" pos="0 0 0" quat="0.5 -0.5 0.5 0.5">
          <inertial pos="0 0 0" mass="0.4" diaginertia="0.0003733333 0.0003733333 0.00032" />
          <joint name="left_q2" class="shoulder" axis="0 0 1" range="-2.7925268032 0.5235987756" />
          <geom name="left_q2_drum" class="collision" type="cylinder" size="0.04" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
          <geom name="left_q2_drum_visual" class="visual" type="cylinder" size="0.04" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
          <body name="left_q3_link" pos="0 -0.28 0" quat="0.5 0.5 -0.5 0.5">
            <inertial pos="0 0 -0.126" mass="1.4" diaginertia="0.0098554167 0.0098554167 0.0014175" />
            <joint name="left_q3" class="elbow" axis="0 0 1" range="-1.5707963268 1.5707963268" />
            <geom name="left_q3_upper_arm" class="collision" type="capsule" size="0.045" fromto="0 0 -0.22 0 0 -0.05" rgba="0.62 0.64 0.67 1" />
            <geom name="left_q3_upper_arm_visual" class="visual" type="capsule" size="0.045" fromto="0 0 -0.22 0 0 -0.05" rgba="0.62 0.64 0.67 1" />
            <body name="left_q4_link" pos="0 0 0" quat="0.7071067812 -0.7071067812 0 0">
              <inertial pos="0 0 0" mass="0.3" diaginertia="0.0002683 0.0002683 0.0002166" />
              <joint name="left_q4" class="elbow" axis="0 0 1" range="-2.5307274154 0" />
              <geom name="left_q4_drum" class="collision" type="cylinder" size="0.038" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
              <geom name="left_q4_drum_visual" class="visual" type="cylinder" size="0.038" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
              <body name="left_q5_link" pos="0 -0.27 0" quat="0.5 0.5 0.5 -0.5">
                <inertial pos="0 0 -0.1215" mass="0.8" diaginertia="0.0051488 0.0051488 0.0005776" />
                <joint name="left_q5" class="wrist" axis="0 0 1" range="-1.5707963268 1.5707963268" />
                <geom name="left_q5_forearm" class="collision" type="capsule" size="0.038" fromto="0 0 -0.22 0 0 -0.045" rgba="0.62 0.64 0.67 1" />
                <geom name="left_q5_forearm_visual" class="visual" type="capsule" size="0.038" fromto="0 0 -0.22 0 0 -0.045" rgba="0.62 0.64 0.67 1" />
                <body name="left_q6_link" pos="0 0 0" quat="0.5 -0.5 -0.5 -0.5">
                  <inertial pos="0.035 0 0" mass="0.35" diaginertia="0.000214375 0.0002501042 0.0002501042" />
                  <joint name="left_q6" class="wrist" axis="0 0 1" range="-1.2217304764 1.2217304764" />
                  <geom name="left_q6_wrist" class="collision" type="sphere" size="0.032" pos="0 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="left_q6_wrist_visual" class="visual" type="sphere" size="0.032" pos="0 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="left_palm" class="collision" type="cylinder" size="0.036" fromto="0.015 0 0 0.06 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="left_palm_visual" class="visual" type="cylinder" size="0.036" fromto="0.015 0 0 0.06 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="left_palm_plate" class="collision" type="cylinder" size="0.05" fromto="0.058 0 0 0.07 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="left_palm_plate_visual" class="visual" type="cylinder" size="0.05" fromto="0.058 0 0 0.07 0 0" rgba="0.18 0.19 0.21 1" />
                  <site name="left_hand" pos="0.145 0 0" size="0.008" rgba="1 0.3 0.1 0.6" group="4" />
                  <body name="left_grip_link" pos="0.07 0.042 0" quat="0 0.9762960071 0.2164396139 0">
                    <inertial pos="0.0275 0 0" mass="0.02" diaginertia="0.00000081 0.000013905 0.000013905" />
                    <joint name="left_grip" class="gripper" axis="0 0 1" range="0 1.3962634016" />
                    <geom name="left_grip_proximal" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_grip_proximal_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_grip_distal" class="collision" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_grip_distal_visual" class="visual" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                  <body name="left_finger2_link" pos="0.07 -0.021 0.036373067" quat="0.8454971438 -0.4881480036 -0.108219807 -0.1874422041">
                    <inertial pos="0.0275 0 0" mass="0.02" diaginertia="0.00000081 0.000013905 0.000013905" />
                    <joint name="left_finger2" class="finger" axis="0 0 1" range="0 1.3962634016" />
                    <geom name="left_finger2_proximal" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_finger2_proximal_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_finger2_distal" class="collision" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_finger2_distal_visual" class="visual" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                  <body name="left_finger3_link" pos="0.07 -0.021 -0.036373067" quat="0.8454971438 0.4881480036 0.108219807 -0.1874422041">
                    <inertial pos="0.0275 0 0" mass="0.02" diaginertia="0.00000081 0.000013905 0.000013905" />
                    <joint name="left_finger3" class="finger" axis="0 0 1" range="0 1.3962634016" />
                    <geom name="left_finger3_proximal" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_finger3_proximal_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_finger3_distal" class="collision" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_finger3_distal_visual" class="visual" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_q1_link" pos="0 -0.2 0" quat="0.5 0.5 0.5 -0.5">
        <inertial pos="0 0 0" mass="0.6" diaginertia="0.00070875 0.00070875 0.0006075" />
        <joint name="right_q1" class="shoulder" axis="0 0 1" range="-1.0471975512 3.1415926536" />
        <geom name="right_q1_drum" class="collision" type="cylinder" size="0.045" fromto="0 0 -0.045 0 0 0.045" rgba="0.18 0.19 0.21 1" />
        <geom name="right_q1_drum_visual" class="visual" type="cylinder" size="0.045" fromto="0 0 -0.045 0 0 0.045" rgba="0.18 0.19 0.21 1" />
        <body name="right_q2_link" pos="0 0 0" quat="0.5 -0.5 0.5 0.5">
          <inertial pos="0 0 0" mass="0.4" diaginertia="0.0003733333 0.0003733333 0.00032" />
          <joint name="right_q2" class="shoulder" axis="0 0 1" range="-2.7925268032 0.5235987756" />
          <geom name="right_q2_drum" class="collision" type="cylinder" size="0.04" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
          <geom name="right_q2_drum_visual" class="visual" type="cylinder" size="0.04" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
          <body name="right_q3_link" pos="0 -0.28 0" quat="0.5 0.5 -0.5 0.5">
            <inertial pos="0 0 -0.126" mass="1.4" diaginertia="0.0098554167 0.0098554167 0.0014175" />
            <joint name="right_q3" class="elbow" axis="0 0 1" range="-1.5707963268 1.5707963268" />
            <geom name="right_q3_upper_arm" class="collision" type="capsule" size="0.045" fromto="0 0 -0.22 0 0 -0.05" rgba="0.62 0.64 0.67 1" />
            <geom name="right_q3_upper_arm_visual" class="visual" type="capsule" size="0.045" fromto="0 0 -0.22 0 0 -0.05" rgba="0.62 0.64 0.67 1" />
            <body name="right_q4_link" pos="0 0 0" quat="0.7071067812 -0.7071067812 0 0">
              <inertial pos="0 0 0" mass="0.3" diaginertia="0.0002683 0.0002683 0.0002166" />
              <joint name="right_q4" class="elbow" axis="0 0 1" range="0 2.5307274154" />
              <geom name="right_q4_drum" class="collision" type="cylinder" size="0.038" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
              <geom name="right_q4_drum_visual" class="visual" type="cylinder" size="0.038" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
              <body name="right_q5_link" pos="0 -0.27 0" quat="0.5 0.5 0.5 -0.5">
                <inertial pos="0 0 -0.1215" mass="0.8" diaginertia="0.0051488 0.0051488 0.0005776" />
                <joint name="right_q5" class="wrist" axis="0 0 1" range="-1.5707963268 1.5707963268" />
                <geom name="right_q5_forearm" class="collision" type="capsule" size="0.038" fromto="0 0 -0.22 0 0 -0.045" rgba="0.62 0.64 0.67 1" />
                <geom name="right_q5_forearm_visual" class="visual" type="capsule" size="0.038" fromto="0 0 -0.22 0 0 -0.045" rgba="0.62 0.64 0.67 1" />
                <body name="right_q6_link" pos="0 0 0" quat="0.5 -0.5 -0.5 -0.5">
                  <inertial pos="0.035 0 0" mass="0.35" diaginertia="0.000214375 0.0002501042 0.0002501042" />
                  <joint name="right_q6" class="wrist" axis="0 0 1" range="-1.2217304764 1.2217304764" />
                  <geom name="right_q6_wrist" class="collision" type="sphere" size="0.032" pos="0 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="right_q6_wrist_visual" class="visual" type="sphere" size="0.032" pos="0 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="right_palm" class="collision" type="cylinder" size="0.036" fromto="0.015 0 0 0.06 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="right_palm_visual" class="visual" type="cylinder" size="0.036" fromto="0.015 0 0 0.06 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="right_palm_plate" class="collision" type="cylinder" size="0.05" fromto="0.058 0 0 0.07 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="right_palm_plate_visual" class="visual" type="cylinder" size="0.05" fromto="0.058 0 0 0.07 0 0" rgba="0.18 0.19 0.21 1" />
                  <site name="right_hand" pos="0.145 0 0" size="0.008" rgba="1 0.3 0.1 0.6" group="4" />
                  <body name="right_grip_link" pos="0.07 0.042 0" quat="0 0.9762960071 0.2164396139 0">
                    <inertial pos="0.0275 0 0" mass="0.02" diaginertia="0.00000081 0.000013905 0.000013905" />
                    <joint name="right_grip" class="gripper" axis="0 0 1" range="0 1.3962634016" />
                    <geom name="right_grip_proximal" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_grip_proximal_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_grip_distal" class="collision" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_grip_distal_visual" class="visual" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                  <body name="right_finger2_link" pos="0.07 -0.021 0.036373067" quat="0.8454971438 -0.4881480036 -0.108219807 -0.1874422041">
                    <inertial pos="0.0275 0 0" mass="0.02" diaginertia="0.00000081 0.000013905 0.000013905" />
                    <joint name="right_finger2" class="finger" axis="0 0 1" range="0 1.3962634016" />
                    <geom name="right_finger2_proximal" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_finger2_proximal_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_finger2_distal" class="collision" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_finger2_distal_visual" class="visual" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                  <body name="right_finger3_link" pos="0.07 -0.021 -0.036373067" quat="0.8454971438 0.4881480036 0.108219807 -0.1874422041">
                    <inertial pos="0.0275 0 0" mass="0.02" diaginertia="0.00000081 0.000013905 0.000013905" />
                    <joint name="right_finger3" class="finger" axis="0 0 1" range="0 1.3962634016" />
                    <geom name="right_finger3_proximal" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_finger3_proximal_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.055 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_finger3_distal" class="collision" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_finger3_distal_visual" class="visual" type="capsule" size="0.009" fromto="0.055 0 0 0.0797487373 0.0247487373 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="left_grip_link" body2="left_finger2_link" />
    <exclude body1="left_grip_link" body2="left_finger3_link" />
    <exclude body1="left_finger2_link" body2="left_finger3_link" />
    <exclude body1="trunk" body2="left_q1_link" />
    <exclude body1="trunk" body2="left_q2_link" />
    <exclude body1="left_q1_link" body2="left_q3_link" />
    <exclude body1="left_q3_link" body2="left_q5_link" />
    <exclude body1="right_grip_link" body2="right_finger2_link" />
    <exclude body1="right_grip_link" body2="right_finger3_link" />
    <exclude body1="right_finger2_link" body2="right_finger3_link" />
    <exclude body1="trunk" body2="right_q1_link" />
    <exclude body1="trunk" body2="right_q2_link" />
    <exclude body1="right_q1_link" body2="right_q3_link" />
    <exclude body1="right_q3_link" body2="right_q5_link" />
    <exclude body1="trunk" body2="neck_yaw_link" />
    <exclude body1="trunk" body2="neck_roll_link" />
  </contact>
  <equality>
    <joint name="left_finger2_coupling" joint1="left_finger2" joint2="left_grip" polycoef="0 1 0 0 0" solref="0.005 1" />
    <joint name="left_finger3_coupling" joint1="left_finger3" joint2="left_grip" polycoef="0 1 0 0 0" solref="0.005 1" />
    <joint name="right_finger2_coupling" joint1="right_finger2" joint2="right_grip" polycoef="0 1 0 0 0" solref="0.005 1" />
    <joint name="right_finger3_coupling" joint1="right_finger3" joint2="right_grip" polycoef="0 1 0 0 0" solref="0.005 1" />
  </equality>
  <actuator>
    <dcmotor name="neck_roll" joint="neck_roll" class="neck_roll" />
    <dcmotor name="neck_yaw" joint="neck_yaw" class="neck_yaw" />
    <dcmotor name="left_q1" joint="left_q1" class="shoulder" />
    <dcmotor name="left_q2" joint="left_q2" class="shoulder" />
    <dcmotor name="left_q3" joint="left_q3" class="elbow" />
    <dcmotor name="left_q4" joint="left_q4" class="elbow" />
    <dcmotor name="left_q5" joint="left_q5" class="wrist" />
    <dcmotor name="left_q6" joint="left_q6" class="wrist" />
    <dcmotor name="right_q1" joint="right_q1" class="shoulder" />
    <dcmotor name="right_q2" joint="right_q2" class="shoulder" />
    <dcmotor name="right_q3" joint="right_q3" class="elbow" />
    <dcmotor name="right_q4" joint="right_q4" class="elbow" />
    <dcmotor name="right_q5" joint="right_q5" class="wrist" />
    <dcmotor name="right_q6" joint="right_q6" class="wrist" />
    <dcmotor name="left_grip" joint="left_grip" class="gripper" />
    <dcmotor name="right_grip" joint="right_grip" class="gripper" />
  </actuator>
  <sensor>
    <jointpos name="neck_roll_pos" joint="neck_roll" />
    <jointpos name="neck_yaw_pos" joint="neck_yaw" />
    <jointpos name="left_q1_pos" joint="left_q1" />
    <jointpos name="left_q2_pos" joint="left_q2" />
    <jointpos name="left_q3_pos" joint="left_q3" />
    <jointpos name="left_q4_pos" joint="left_q4" />
    <jointpos name="left_q5_pos" joint="left_q5" />
    <jointpos name="left_q6_pos" joint="left_q6" />
    <jointpos name="right_q1_pos" joint="right_q1" />
    <jointpos name="right_q2_pos" joint="right_q2" />
    <jointpos name="right_q3_pos" joint="right_q3" />
    <jointpos name="right_q4_pos" joint="right_q4" />
    <jointpos name="right_q5_pos" joint="right_q5" />
    <jointpos name="right_q6_pos" joint="right_q6" />
    <jointpos name="left_grip_pos" joint="left_grip" />
    <jointpos name="right_grip_pos" joint="right_grip" />
    <framepos name="head_pos" objtype="site" objname="head" />
    <framepos name="left_hand_pos" objtype="site" objname="left_hand" />
    <framepos name="right_hand_pos" objtype="site" objname="right_hand" />
  </sensor>
  <keyframe>
    <key name="home" qpos="0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0" ctrl="0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0" />
  </keyframe>
</mujoco>
