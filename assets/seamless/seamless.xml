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
        <dcmotor input="pos" nominal="24 8.05 4.743805" saturation="0.2" controller="13.45 33.625 1.076 0.602833 0.000297 24" />
      </default>
      <default class="neck_yaw">
        <joint armature="0.001827" damping="0.005" frictionloss="0.005" />
        <dcmotor input="pos" nominal="24 2.415 15.812683" saturation="0.2" controller="2.324375 5.810937 0.18595 3.488296 0.001721 24" />
      </default>
      <default class="shoulder">
        <joint armature="1.545049" damping="0.5" frictionloss="0.3" />
        <dcmotor input="pos" nominal="24 80.682 3.938575" saturation="30" controller="429.840485 644.760727 57.312065 1.697676 0.017785 24" />
      </default>
      <default class="elbow">
        <joint armature="0.135" damping="0.15" frictionloss="0.1" />
        <dcmotor input="pos" nominal="24 26.6 6.398377" saturation="8" controller="125.397264 313.493161 10.031781 2.586375 0.010331 24" />
      </default>
      <default class="wrist">
        <joint armature="0.0203" damping="0.02" frictionloss="0.02" />
        <dcmotor input="pos" nominal="24 8.05 4.743805" saturation="2" controller="26.573378 93.006824 1.518479 3.320663 0.002842 24" />
      </default>
      <default class="gripper">
        <joint armature="0.003725" damping="0.01" frictionloss="0.01" />
        <dcmotor input="pos" nominal="12 2.6 13.194689" saturation="2.6" controller="3.815438 11.446313 0.254363 3.958407 0.002405 12" />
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
      <geom name="kinect" class="visual" type="box" size="0.03 0.125 0.02" pos="0.27 0 -0.18" rgba="0.18 0.19 0.21 1" />
      <body name="neck_yaw_link" pos="0 0 0.1">
        <inertial pos="0 0 -0.03" mass="0.25" diaginertia="0.000131 0.000131 0.000112" />
        <joint name="neck_yaw" class="neck_yaw" axis="0 0 1" range="-1.396263 1.396263" />
        <geom name="neck" class="collision" type="cylinder" size="0.03" fromto="0 0 -0.07 0 0 0.06" rgba="0.18 0.19 0.21 1" />
        <geom name="neck_visual" class="visual" type="cylinder" size="0.03" fromto="0 0 -0.07 0 0 0.06" rgba="0.18 0.19 0.21 1" />
        <body name="neck_roll_link" pos="0 0 0.14" quat="0.707107 -0.707107 0 0">
          <inertial pos="0 0 0" mass="0.6" diaginertia="0.002 0.00178 0.00122" />
          <joint name="neck_roll" class="neck_roll" axis="0 0 1" range="-0.523599 0.523599" />
          <geom name="head_shell" class="collision" type="box" size="0.05 0.09 0.12" pos="0.005 -0.02 0" rgba="0.92 0.92 0.90 1" />
          <geom name="head_shell_visual" class="visual" type="box" size="0.05 0.09 0.12" pos="0.005 -0.02 0" rgba="0.92 0.92 0.90 1" />
          <geom name="eyes_screen" class="visual" type="box" size="0.002 0.075 0.1" pos="0.058 -0.02 0" rgba="0.18 0.19 0.21 1" />
          <geom name="left_eye" class="visual" type="cylinder" size="0.016" fromto="0.059 -0.032 0.035 0.061 -0.032 0.035" rgba="0.10 0.45 0.80 1" />
          <geom name="right_eye" class="visual" type="cylinder" size="0.016" fromto="0.059 -0.032 -0.035 0.061 -0.032 -0.035" rgba="0.10 0.45 0.80 1" />
          <site name="head" pos="0.06 -0.02 0" quat="0.707107 0.707107 0 0" size="0.008" rgba="1 0.3 0.1 0.6" group="4" />
        </body>
      </body>
      <body name="left_q1_link" pos="0 0.2 0" quat="0.5 -0.5 0.5 0.5">
        <inertial pos="0 0 0" mass="0.6" diaginertia="0.000709 0.000709 0.000607" />
        <joint name="left_q1" class="shoulder" axis="0 0 1" range="-3.141593 1.047198" />
        <geom name="left_q1_drum" class="collision" type="cylinder" size="0.045" fromto="0 0 -0.045 0 0 0.045" rgba="0.18 0.19 0.21 1" />
        <geom name="left_q1_drum_visual" class="visual" type="cylinder" size="0.045" fromto="0 0 -0.045 0 0 0.045" rgba="0.18 0.19 0.21 1" />
        <body name="left_q2_link" pos="0 0 0" quat="0.5 -0.5 0.5 0.5">
          <inertial pos="0 0 0" mass="0.4" diaginertia="0.000373 0.000373 0.00032" />
          <joint name="left_q2" class="shoulder" axis="0 0 1" range="-2.792527 0.523599" />
          <geom name="left_q2_drum" class="collision" type="cylinder" size="0.04" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
          <geom name="left_q2_drum_visual" class="visual" type="cylinder" size="0.04" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
          <body name="left_q3_link" pos="0 -0.28 0" quat="0.5 0.5 -0.5 0.5">
            <inertial pos="0 0 -0.126" mass="1.4" diaginertia="0.009855 0.009855 0.001417" />
            <joint name="left_q3" class="elbow" axis="0 0 1" range="-1.570796 1.570796" />
            <geom name="left_q3_upper_arm" class="collision" type="capsule" size="0.045" fromto="0 0 -0.22 0 0 -0.05" rgba="0.62 0.64 0.67 1" />
            <geom name="left_q3_upper_arm_visual" class="visual" type="capsule" size="0.045" fromto="0 0 -0.22 0 0 -0.05" rgba="0.62 0.64 0.67 1" />
            <body name="left_q4_link" pos="0 0 0" quat="0.707107 -0.707107 0 0">
              <inertial pos="0 0 0" mass="0.3" diaginertia="0.000268 0.000268 0.000217" />
              <joint name="left_q4" class="elbow" axis="0 0 1" range="-2.530727 0" />
              <geom name="left_q4_drum" class="collision" type="cylinder" size="0.038" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
              <geom name="left_q4_drum_visual" class="visual" type="cylinder" size="0.038" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
              <body name="left_q5_link" pos="0 -0.27 0" quat="0.5 0.5 0.5 -0.5">
                <inertial pos="0 0 -0.1215" mass="0.8" diaginertia="0.005149 0.005149 0.000578" />
                <joint name="left_q5" class="wrist" axis="0 0 1" range="-1.570796 1.570796" />
                <geom name="left_q5_forearm" class="collision" type="capsule" size="0.038" fromto="0 0 -0.22 0 0 -0.045" rgba="0.62 0.64 0.67 1" />
                <geom name="left_q5_forearm_visual" class="visual" type="capsule" size="0.038" fromto="0 0 -0.22 0 0 -0.045" rgba="0.62 0.64 0.67 1" />
                <body name="left_q6_link" pos="0 0 0" quat="0.5 -0.5 -0.5 -0.5">
                  <inertial pos="0.035 0 0" mass="0.35" diaginertia="0.000214 0.00025 0.00025" />
                  <joint name="left_q6" class="wrist" axis="0 0 1" range="-1.22173 1.22173" />
                  <geom name="left_q6_wrist" class="collision" type="sphere" size="0.032" pos="0 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="left_q6_wrist_visual" class="visual" type="sphere" size="0.032" pos="0 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="left_palm" class="collision" type="cylinder" size="0.036" fromto="0.015 0 0 0.07 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="left_palm_visual" class="visual" type="cylinder" size="0.036" fromto="0.015 0 0 0.07 0 0" rgba="0.18 0.19 0.21 1" />
                  <site name="left_hand" pos="0.145 0 0" size="0.008" rgba="1 0.3 0.1 0.6" group="4" />
                  <body name="left_grip_link" pos="0.07 0.03 0" quat="0 0.953717 0.300706 0">
                    <inertial pos="0.0375 0 0" mass="0.02" diaginertia="0.000001 0.00001 0.00001" />
                    <joint name="left_grip" class="gripper" axis="0 0 1" range="0 1.396263" />
                    <geom name="left_grip_pad" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_grip_pad_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                  <body name="left_finger2_link" pos="0.07 -0.015 0.025981" quat="0.825943 -0.476858 -0.150353 -0.260419">
                    <inertial pos="0.0375 0 0" mass="0.02" diaginertia="0.000001 0.00001 0.00001" />
                    <joint name="left_finger2" class="finger" axis="0 0 1" range="0 1.396263" />
                    <geom name="left_finger2_pad" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_finger2_pad_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                  <body name="left_finger3_link" pos="0.07 -0.015 -0.025981" quat="0.825943 0.476858 0.150353 -0.260419">
                    <inertial pos="0.0375 0 0" mass="0.02" diaginertia="0.000001 0.00001 0.00001" />
                    <joint name="left_finger3" class="finger" axis="0 0 1" range="0 1.396263" />
                    <geom name="left_finger3_pad" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="left_finger3_pad_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_q1_link" pos="0 -0.2 0" quat="0.5 0.5 0.5 -0.5">
        <inertial pos="0 0 0" mass="0.6" diaginertia="0.000709 0.000709 0.000607" />
        <joint name="right_q1" class="shoulder" axis="0 0 1" range="-1.047198 3.141593" />
        <geom name="right_q1_drum" class="collision" type="cylinder" size="0.045" fromto="0 0 -0.045 0 0 0.045" rgba="0.18 0.19 0.21 1" />
        <geom name="right_q1_drum_visual" class="visual" type="cylinder" size="0.045" fromto="0 0 -0.045 0 0 0.045" rgba="0.18 0.19 0.21 1" />
        <body name="right_q2_link" pos="0 0 0" quat="0.5 -0.5 0.5 0.5">
          <inertial pos="0 0 0" mass="0.4" diaginertia="0.000373 0.000373 0.00032" />
          <joint name="right_q2" class="shoulder" axis="0 0 1" range="-2.792527 0.523599" />
          <geom name="right_q2_drum" class="collision" type="cylinder" size="0.04" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
          <geom name="right_q2_drum_visual" class="visual" type="cylinder" size="0.04" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
          <body name="right_q3_link" pos="0 -0.28 0" quat="0.5 0.5 -0.5 0.5">
            <inertial pos="0 0 -0.126" mass="1.4" diaginertia="0.009855 0.009855 0.001417" />
            <joint name="right_q3" class="elbow" axis="0 0 1" range="-1.570796 1.570796" />
            <geom name="right_q3_upper_arm" class="collision" type="capsule" size="0.045" fromto="0 0 -0.22 0 0 -0.05" rgba="0.62 0.64 0.67 1" />
            <geom name="right_q3_upper_arm_visual" class="visual" type="capsule" size="0.045" fromto="0 0 -0.22 0 0 -0.05" rgba="0.62 0.64 0.67 1" />
            <body name="right_q4_link" pos="0 0 0" quat="0.707107 -0.707107 0 0">
              <inertial pos="0 0 0" mass="0.3" diaginertia="0.000268 0.000268 0.000217" />
              <joint name="right_q4" class="elbow" axis="0 0 1" range="0 2.530727" />
              <geom name="right_q4_drum" class="collision" type="cylinder" size="0.038" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
              <geom name="right_q4_drum_visual" class="visual" type="cylinder" size="0.038" fromto="0 0 -0.04 0 0 0.04" rgba="0.18 0.19 0.21 1" />
              <body name="right_q5_link" pos="0 -0.27 0" quat="0.5 0.5 0.5 -0.5">
                <inertial pos="0 0 -0.1215" mass="0.8" diaginertia="0.005149 0.005149 0.000578" />
                <joint name="right_q5" class="wrist" axis="0 0 1" range="-1.570796 1.570796" />
                <geom name="right_q5_forearm" class="collision" type="capsule" size="0.038" fromto="0 0 -0.22 0 0 -0.045" rgba="0.62 0.64 0.67 1" />
                <geom name="right_q5_forearm_visual" class="visual" type="capsule" size="0.038" fromto="0 0 -0.22 0 0 -0.045" rgba="0.62 0.64 0.67 1" />
                <body name="right_q6_link" pos="0 0 0" quat="0.5 -0.5 -0.5 -0.5">
                  <inertial pos="0.035 0 0" mass="0.35" diaginertia="0.000214 0.00025 0.00025" />
                  <joint name="right_q6" class="wrist" axis="0 0 1" range="-1.22173 1.22173" />
                  <geom name="right_q6_wrist" class="collision" type="sphere" size="0.032" pos="0 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="right_q6_wrist_visual" class="visual" type="sphere" size="0.032" pos="0 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="right_palm" class="collision" type="cylinder" size="0.036" fromto="0.015 0 0 0.07 0 0" rgba="0.18 0.19 0.21 1" />
                  <geom name="right_palm_visual" class="visual" type="cylinder" size="0.036" fromto="0.015 0 0 0.07 0 0" rgba="0.18 0.19 0.21 1" />
                  <site name="right_hand" pos="0.145 0 0" size="0.008" rgba="1 0.3 0.1 0.6" group="4" />
                  <body name="right_grip_link" pos="0.07 0.03 0" quat="0 0.953717 0.300706 0">
                    <inertial pos="0.0375 0 0" mass="0.02" diaginertia="0.000001 0.00001 0.00001" />
                    <joint name="right_grip" class="gripper" axis="0 0 1" range="0 1.396263" />
                    <geom name="right_grip_pad" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_grip_pad_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                  <body name="right_finger2_link" pos="0.07 -0.015 0.025981" quat="0.825943 -0.476858 -0.150353 -0.260419">
                    <inertial pos="0.0375 0 0" mass="0.02" diaginertia="0.000001 0.00001 0.00001" />
                    <joint name="right_finger2" class="finger" axis="0 0 1" range="0 1.396263" />
                    <geom name="right_finger2_pad" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_finger2_pad_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                  </body>
                  <body name="right_finger3_link" pos="0.07 -0.015 -0.025981" quat="0.825943 0.476858 0.150353 -0.260419">
                    <inertial pos="0.0375 0 0" mass="0.02" diaginertia="0.000001 0.00001 0.00001" />
                    <joint name="right_finger3" class="finger" axis="0 0 1" range="0 1.396263" />
                    <geom name="right_finger3_pad" class="collision" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
                    <geom name="right_finger3_pad_visual" class="visual" type="capsule" size="0.009" fromto="0.006 0 0 0.075 0 0" rgba="0.92 0.92 0.90 1" />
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
