<?xml version="1.0"?>
<robot name="seamless">
  <link name="world" />
  <link name="trunk">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0" />
      <mass value="12" />
      <inertia ixx="0.2809" ixy="0" ixz="0" iyy="0.2701" iyz="0" izz="0.146" />
    </inertial>
    <visual name="torso_visual">
      <origin xyz="0 0 -0.19" rpy="0 0 0" />
      <geometry>
        <box size="0.24 0.26 0.4" />
      </geometry>
      <material name="torso_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="torso">
      <origin xyz="0 0 -0.19" rpy="0 0 0" />
      <geometry>
        <box size="0.24 0.26 0.4" />
      </geometry>
    </collision>
    <visual name="shoulder_bar_visual">
      <origin xyz="0 0 0" rpy="0 -1.5707963268 -1.5707963268" />
      <geometry>
        <cylinder radius="0.04" length="0.36" />
      </geometry>
      <material name="shoulder_bar_material">
        <color rgba="0.62 0.64 0.67 1" />
      </material>
    </visual>
    <visual name="pedestal_visual">
      <origin xyz="0 0 -0.795" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.08" length="0.81" />
      </geometry>
      <material name="pedestal_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="pedestal">
      <origin xyz="0 0 -0.795" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.08" length="0.81" />
      </geometry>
    </collision>
    <visual name="kinect_visual">
      <origin xyz="0.19 0 0.1" rpy="0 0 0" />
      <geometry>
        <box size="0.06 0.25 0.04" />
      </geometry>
      <material name="kinect_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <visual name="kinect_bracket_visual">
      <origin xyz="0.1 0 0.08" rpy="0 0 0" />
      <geometry>
        <box size="0.16 0.03 0.016" />
      </geometry>
      <material name="kinect_bracket_material">
        <color rgba="0.62 0.64 0.67 1" />
      </material>
    </visual>
  </link>
  <joint name="world_to_trunk" type="fixed">
    <parent link="world" />
    <child link="trunk" />
    <origin xyz="0 0 1.2" rpy="0 0 0" />
  </joint>
  <link name="neck_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0" />
      <mass value="0.25" />
      <inertia ixx="0.00013125" ixy="0" ixz="0" iyy="0.00013125" iyz="0" izz="0.0001125" />
    </inertial>
    <visual name="neck_visual">
      <origin xyz="0 0 -0.005" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.03" length="0.13" />
      </geometry>
      <material name="neck_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="neck">
      <origin xyz="0 0 -0.005" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.03" length="0.13" />
      </geometry>
    </collision>
  </link>
  <joint name="neck_yaw" type="revolute">
    <parent link="trunk" />
    <child link="neck_yaw_link" />
    <origin xyz="0 0 0.1" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="-1.3962634016" upper="1.3962634016" effort="0.2" velocity="15.8126830231" />
  </joint>
  <link name="neck_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.6" />
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.00178" iyz="0" izz="0.00122" />
    </inertial>
    <visual name="head_shell_visual">
      <origin xyz="0.005 -0.02 0" rpy="0 0 0" />
      <geometry>
        <box size="0.1 0.18 0.24" />
      </geometry>
      <material name="head_shell_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="head_shell">
      <origin xyz="0.005 -0.02 0" rpy="0 0 0" />
      <geometry>
        <box size="0.1 0.18 0.24" />
      </geometry>
    </collision>
    <visual name="eyes_screen_visual">
      <origin xyz="0.058 -0.02 0" rpy="0 0 0" />
      <geometry>
        <box size="0.004 0.15 0.2" />
      </geometry>
      <material name="eyes_screen_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <visual name="left_eye_visual">
      <origin xyz="0.06 -0.032 0.035" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.016" length="0.002" />
      </geometry>
      <material name="left_eye_material">
        <color rgba="0.10 0.45 0.80 1" />
      </material>
    </visual>
    <visual name="right_eye_visual">
      <origin xyz="0.06 -0.032 -0.035" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.016" length="0.002" />
      </geometry>
      <material name="right_eye_material">
        <color rgba="0.10 0.45 0.80 1" />
      </material>
    </visual>
  </link>
  <joint name="neck_roll" type="revolute">
    <parent link="neck_yaw_link" />
    <child link="neck_roll_link" />
    <origin xyz="0 0 0.14" rpy="-1.5707963268 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="-0.5235987756" upper="0.5235987756" effort="0.2" velocity="4.7438049069" />
  </joint>
  <link name="head" />
  <joint name="head_site" type="fixed">
    <parent link="neck_roll_link" />
    <child link="head" />
    <origin xyz="0.06 -0.02 0" rpy="1.5707963268 0 0" />
  </joint>
  <link name="left_q1_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.6" />
      <inertia ixx="0.00070875" ixy="0" ixz="0" iyy="0.00070875" iyz="0" izz="0.0006075" />
    </inertial>
    <visual name="left_q1_drum_visual">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.045" length="0.09" />
      </geometry>
      <material name="left_q1_drum_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="left_q1_drum">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.045" length="0.09" />
      </geometry>
    </collision>
  </link>
  <joint name="left_q1" type="revolute">
    <parent link="trunk" />
    <child link="left_q1_link" />
    <origin xyz="0 0.2 0" rpy="0 1.5707963268 1.5707963268" />
    <axis xyz="0 0 1" />
    <limit lower="-3.1415926536" upper="1.0471975512" effort="30" velocity="3.9385748607" />
  </joint>
  <link name="left_q2_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.4" />
      <inertia ixx="0.0003733333" ixy="0" ixz="0" iyy="0.0003733333" iyz="0" izz="0.00032" />
    </inertial>
    <visual name="left_q2_drum_visual">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.04" length="0.08" />
      </geometry>
      <material name="left_q2_drum_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="left_q2_drum">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.04" length="0.08" />
      </geometry>
    </collision>
  </link>
  <joint name="left_q2" type="revolute">
    <parent link="left_q1_link" />
    <child link="left_q2_link" />
    <origin xyz="0 0 0" rpy="0 1.5707963268 1.5707963268" />
    <axis xyz="0 0 1" />
    <limit lower="-2.7925268032" upper="0.5235987756" effort="30" velocity="3.9385748607" />
  </joint>
  <link name="left_q3_link">
    <inertial>
      <origin xyz="0 0 -0.126" rpy="0 0 0" />
      <mass value="1.4" />
      <inertia ixx="0.0098554167" ixy="0" ixz="0" iyy="0.0098554167" iyz="0" izz="0.0014175" />
    </inertial>
    <visual name="left_q3_upper_arm_visual">
      <origin xyz="0 0 -0.135" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.045" length="0.26" />
      </geometry>
      <material name="left_q3_upper_arm_material">
        <color rgba="0.62 0.64 0.67 1" />
      </material>
    </visual>
    <collision name="left_q3_upper_arm">
      <origin xyz="0 0 -0.135" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.045" length="0.26" />
      </geometry>
    </collision>
  </link>
  <joint name="left_q3" type="revolute">
    <parent link="left_q2_link" />
    <child link="left_q3_link" />
    <origin xyz="0 -0.28 0" rpy="0 -1.5707963268 1.5707963268" />
    <axis xyz="0 0 1" />
    <limit lower="-1.5707963268" upper="1.5707963268" effort="8" velocity="6.3983770378" />
  </joint>
  <link name="left_q4_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.3" />
      <inertia ixx="0.0002683" ixy="0" ixz="0" iyy="0.0002683" iyz="0" izz="0.0002166" />
    </inertial>
    <visual name="left_q4_drum_visual">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.038" length="0.08" />
      </geometry>
      <material name="left_q4_drum_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="left_q4_drum">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.038" length="0.08" />
      </geometry>
    </collision>
  </link>
  <joint name="left_q4" type="revolute">
    <parent link="left_q3_link" />
    <child link="left_q4_link" />
    <origin xyz="0 0 0" rpy="-1.5707963268 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="-2.5307274154" upper="0" effort="8" velocity="6.3983770378" />
  </joint>
  <link name="left_q5_link">
    <inertial>
      <origin xyz="0 0 -0.1215" rpy="0 0 0" />
      <mass value="0.8" />
      <inertia ixx="0.0051488" ixy="0" ixz="0" iyy="0.0051488" iyz="0" izz="0.0005776" />
    </inertial>
    <visual name="left_q5_forearm_visual">
      <origin xyz="0 0 -0.1325" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.038" length="0.251" />
      </geometry>
      <material name="left_q5_forearm_material">
        <color rgba="0.62 0.64 0.67 1" />
      </material>
    </visual>
    <collision name="left_q5_forearm">
      <origin xyz="0 0 -0.1325" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.038" length="0.251" />
      </geometry>
    </collision>
  </link>
  <joint name="left_q5" type="revolute">
    <parent link="left_q4_link" />
    <child link="left_q5_link" />
    <origin xyz="0 -0.27 0" rpy="0 1.5707963268 -1.5707963268" />
    <axis xyz="0 0 1" />
    <limit lower="-1.5707963268" upper="1.5707963268" effort="2" velocity="4.7438049069" />
  </joint>
  <link name="left_q6_link">
    <inertial>
      <origin xyz="0.035 0 0" rpy="0 0 0" />
      <mass value="0.35" />
      <inertia ixx="0.000214375" ixy="0" ixz="0" iyy="0.0002501042" iyz="0" izz="0.0002501042" />
    </inertial>
    <visual name="left_q6_wrist_visual">
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.032" />
      </geometry>
      <material name="left_q6_wrist_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="left_q6_wrist">
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.032" />
      </geometry>
    </collision>
    <visual name="left_palm_visual">
      <origin xyz="0.0375 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.036" length="0.045" />
      </geometry>
      <material name="left_palm_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="left_palm">
      <origin xyz="0.0375 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.036" length="0.045" />
      </geometry>
    </collision>
    <visual name="left_palm_plate_visual">
      <origin xyz="0.064 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.05" length="0.012" />
      </geometry>
      <material name="left_palm_plate_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="left_palm_plate">
      <origin xyz="0.064 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.05" length="0.012" />
      </geometry>
    </collision>
  </link>
  <joint name="left_q6" type="revolute">
    <parent link="left_q5_link" />
    <child link="left_q6_link" />
    <origin xyz="0 0 0" rpy="0 -1.5707963268 -1.5707963268" />
    <axis xyz="0 0 1" />
    <limit lower="-1.2217304764" upper="1.2217304764" effort="2" velocity="4.7438049069" />
  </joint>
  <link name="left_hand" />
  <joint name="left_hand_site" type="fixed">
    <parent link="left_q6_link" />
    <child link="left_hand" />
    <origin xyz="0.145 0 0" rpy="0 0 0" />
  </joint>
  <link name="left_grip_link">
    <inertial>
      <origin xyz="0.0275 0 0" rpy="0 0 0" />
      <mass value="0.02" />
      <inertia ixx="0.00000081" ixy="0" ixz="0" iyy="0.000013905" iyz="0" izz="0.000013905" />
    </inertial>
    <visual name="left_grip_proximal_visual">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
      <material name="left_grip_proximal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="left_grip_proximal">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
    </collision>
    <visual name="left_grip_distal_visual">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
      <material name="left_grip_distal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="left_grip_distal">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
    </collision>
  </link>
  <joint name="left_grip" type="revolute">
    <parent link="left_q6_link" />
    <child link="left_grip_link" />
    <origin xyz="0.07 0.042 0" rpy="3.1415926536 0 0.436332313" />
    <axis xyz="0 0 1" />
    <limit lower="0" upper="1.3962634016" effort="2.6" velocity="13.1946891451" />
  </joint>
  <link name="left_finger2_link">
    <inertial>
      <origin xyz="0.0275 0 0" rpy="0 0 0" />
      <mass value="0.02" />
      <inertia ixx="0.00000081" ixy="0" ixz="0" iyy="0.000013905" iyz="0" izz="0.000013905" />
    </inertial>
    <visual name="left_finger2_proximal_visual">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
      <material name="left_finger2_proximal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="left_finger2_proximal">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
    </collision>
    <visual name="left_finger2_distal_visual">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
      <material name="left_finger2_distal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="left_finger2_distal">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
    </collision>
  </link>
  <joint name="left_finger2" type="revolute">
    <parent link="left_q6_link" />
    <child link="left_finger2_link" />
    <origin xyz="0.07 -0.021 0.036373067" rpy="-1.0035890186 -0.3747051476 -0.2290616907" />
    <axis xyz="0 0 1" />
    <limit lower="0" upper="1.3962634016" effort="2.6" velocity="13.1946891451" />
    <mimic joint="left_grip" multiplier="1" offset="0" />
  </joint>
  <link name="left_finger3_link">
    <inertial>
      <origin xyz="0.0275 0 0" rpy="0 0 0" />
      <mass value="0.02" />
      <inertia ixx="0.00000081" ixy="0" ixz="0" iyy="0.000013905" iyz="0" izz="0.000013905" />
    </inertial>
    <visual name="left_finger3_proximal_visual">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
      <material name="left_finger3_proximal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="left_finger3_proximal">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
    </collision>
    <visual name="left_finger3_distal_visual">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
      <material name="left_finger3_distal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="left_finger3_distal">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
    </collision>
  </link>
  <joint name="left_finger3" type="revolute">
    <parent link="left_q6_link" />
    <child link="left_finger3_link" />
    <origin xyz="0.07 -0.021 -0.036373067" rpy="1.0035890186 0.3747051476 -0.2290616907" />
    <axis xyz="0 0 1" />
    <limit lower="0" upper="1.3962634016" effort="2.6" velocity="13.1946891451" />
    <mimic joint="left_grip" multiplier="1" offset="0" />
  </joint>
  <link name="right_q1_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.6" />
      <inertia ixx="0.00070875" ixy="0" ixz="0" iyy="0.00070875" iyz="0" izz="0.0006075" />
    </inertial>
    <visual name="right_q1_drum_visual">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.045" length="0.09" />
      </geometry>
      <material name="right_q1_drum_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="right_q1_drum">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.045" length="0.09" />
      </geometry>
    </collision>
  </link>
  <joint name="right_q1" type="revolute">
    <parent link="trunk" />
    <child link="right_q1_link" />
    <origin xyz="0 -0.2 0" rpy="0 1.5707963268 -1.5707963268" />
    <axis xyz="0 0 1" />
    <limit lower="-1.0471975512" upper="3.1415926536" effort="30" velocity="3.9385748607" />
  </joint>
  <link name="right_q2_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.4" />
      <inertia ixx="0.0003733333" ixy="0" ixz="0" iyy="0.0003733333" iyz="0" izz="0.00032" />
    </inertial>
    <visual name="right_q2_drum_visual">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.04" length="0.08" />
      </geometry>
      <material name="right_q2_drum_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="right_q2_drum">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.04" length="0.08" />
      </geometry>
    </collision>
  </link>
  <joint name="right_q2" type="revolute">
    <parent link="right_q1_link" />
    <child link="right_q2_link" />
    <origin xyz="0 0 0" rpy="0 1.5707963268 1.5707963268" />
    <axis xyz="0 0 1" />
    <limit lower="-2.7925268032" upper="0.5235987756" effort="30" velocity="3.9385748607" />
  </joint>
  <link name="right_q3_link">
    <inertial>
      <origin xyz="0 0 -0.126" rpy="0 0 0" />
      <mass value="1.4" />
      <inertia ixx="0.0098554167" ixy="0" ixz="0" iyy="0.0098554167" iyz="0" izz="0.0014175" />
    </inertial>
    <visual name="right_q3_upper_arm_visual">
      <origin xyz="0 0 -0.135" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.045" length="0.26" />
      </geometry>
      <material name="right_q3_upper_arm_material">
        <color rgba="0.62 0.64 0.67 1" />
      </material>
    </visual>
    <collision name="right_q3_upper_arm">
      <origin xyz="0 0 -0.135" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.045" length="0.26" />
      </geometry>
    </collision>
  </link>
  <joint name="right_q3" type="revolute">
    <parent link="right_q2_link" />
    <child link="right_q3_link" />
    <origin xyz="0 -0.28 0" rpy="0 -1.5707963268 1.5707963268" />
    <axis xyz="0 0 1" />
    <limit lower="-1.5707963268" upper="1.5707963268" effort="8" velocity="6.3983770378" />
  </joint>
  <link name="right_q4_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.3" />
      <inertia ixx="0.0002683" ixy="0" ixz="0" iyy="0.0002683" iyz="0" izz="0.0002166" />
    </inertial>
    <visual name="right_q4_drum_visual">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.038" length="0.08" />
      </geometry>
      <material name="right_q4_drum_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="right_q4_drum">
      <origin xyz="0 0 0" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.038" length="0.08" />
      </geometry>
    </collision>
  </link>
  <joint name="right_q4" type="revolute">
    <parent link="right_q3_link" />
    <child link="right_q4_link" />
    <origin xyz="0 0 0" rpy="-1.5707963268 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="0" upper="2.5307274154" effort="8" velocity="6.3983770378" />
  </joint>
  <link name="right_q5_link">
    <inertial>
      <origin xyz="0 0 -0.1215" rpy="0 0 0" />
      <mass value="0.8" />
      <inertia ixx="0.0051488" ixy="0" ixz="0" iyy="0.0051488" iyz="0" izz="0.0005776" />
    </inertial>
    <visual name="right_q5_forearm_visual">
      <origin xyz="0 0 -0.1325" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.038" length="0.251" />
      </geometry>
      <material name="right_q5_forearm_material">
        <color rgba="0.62 0.64 0.67 1" />
      </material>
    </visual>
    <collision name="right_q5_forearm">
      <origin xyz="0 0 -0.1325" rpy="0 0 -1.5707963268" />
      <geometry>
        <cylinder radius="0.038" length="0.251" />
      </geometry>
    </collision>
  </link>
  <joint name="right_q5" type="revolute">
    <parent link="right_q4_link" />
    <child link="right_q5_link" />
    <origin xyz="0 -0.27 0" rpy="0 1.5707963268 -1.5707963268" />
    <axis xyz="0 0 1" />
    <limit lower="-1.5707963268" upper="1.5707963268" effort="2" velocity="4.7438049069" />
  </joint>
  <link name="right_q6_link">
    <inertial>
      <origin xyz="0.035 0 0" rpy="0 0 0" />
      <mass value="0.35" />
      <inertia ixx="0.000214375" ixy="0" ixz="0" iyy="0.0002501042" iyz="0" izz="0.0002501042" />
    </inertial>
    <visual name="right_q6_wrist_visual">
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.032" />
      </geometry>
      <material name="right_q6_wrist_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="right_q6_wrist">
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.032" />
      </geometry>
    </collision>
    <visual name="right_palm_visual">
      <origin xyz="0.0375 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.036" length="0.045" />
      </geometry>
      <material name="right_palm_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="right_palm">
      <origin xyz="0.0375 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.036" length="0.045" />
      </geometry>
    </collision>
    <visual name="right_palm_plate_visual">
      <origin xyz="0.064 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.05" length="0.012" />
      </geometry>
      <material name="right_palm_plate_material">
        <color rgba="0.18 0.19 0.21 1" />
      </material>
    </visual>
    <collision name="right_palm_plate">
      <origin xyz="0.064 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.05" length="0.012" />
      </geometry>
    </collision>
  </link>
  <joint name="right_q6" type="revolute">
    <parent link="right_q5_link" />
    <child link="right_q6_link" />
    <origin xyz="0 0 0" rpy="0 -1.5707963268 -1.5707963268" />
    <axis xyz="0 0 1" />
    <limit lower="-1.2217304764" upper="1.2217304764" effort="2" velocity="4.7438049069" />
  </joint>
  <link name="right_hand" />
  <joint name="right_hand_site" type="fixed">
    <parent link="right_q6_link" />
    <child link="right_hand" />
    <origin xyz="0.145 0 0" rpy="0 0 0" />
  </joint>
  <link name="right_grip_link">
    <inertial>
      <origin xyz="0.0275 0 0" rpy="0 0 0" />
      <mass value="0.02" />
      <inertia ixx="0.00000081" ixy="0" ixz="0" iyy="0.000013905" iyz="0" izz="0.000013905" />
    </inertial>
    <visual name="right_grip_proximal_visual">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
      <material name="right_grip_proximal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="right_grip_proximal">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
    </collision>
    <visual name="right_grip_distal_visual">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
      <material name="right_grip_distal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="right_grip_distal">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
    </collision>
  </link>
  <joint name="right_grip" type="revolute">
    <parent link="right_q6_link" />
    <child link="right_grip_link" />
    <origin xyz="0.07 0.042 0" rpy="3.1415926536 0 0.436332313" />
    <axis xyz="0 0 1" />
    <limit lower="0" upper="1.3962634016" effort="2.6" velocity="13.1946891451" />
  </joint>
  <link name="right_finger2_link">
    <inertial>
      <origin xyz="0.0275 0 0" rpy="0 0 0" />
      <mass value="0.02" />
      <inertia ixx="0.00000081" ixy="0" ixz="0" iyy="0.000013905" iyz="0" izz="0.000013905" />
    </inertial>
    <visual name="right_finger2_proximal_visual">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
      <material name="right_finger2_proximal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="right_finger2_proximal">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
    </collision>
    <visual name="right_finger2_distal_visual">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
      <material name="right_finger2_distal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="right_finger2_distal">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
    </collision>
  </link>
  <joint name="right_finger2" type="revolute">
    <parent link="right_q6_link" />
    <child link="right_finger2_link" />
    <origin xyz="0.07 -0.021 0.036373067" rpy="-1.0035890186 -0.3747051476 -0.2290616907" />
    <axis xyz="0 0 1" />
    <limit lower="0" upper="1.3962634016" effort="2.6" velocity="13.1946891451" />
    <mimic joint="right_grip" multiplier="1" offset="0" />
  </joint>
  <link name="right_finger3_link">
    <inertial>
      <origin xyz="0.0275 0 0" rpy="0 0 0" />
      <mass value="0.02" />
      <inertia ixx="0.00000081" ixy="0" ixz="0" iyy="0.000013905" iyz="0" izz="0.000013905" />
    </inertial>
    <visual name="right_finger3_proximal_visual">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
      <material name="right_finger3_proximal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="right_finger3_proximal">
      <origin xyz="0.0305 0 0" rpy="0 1.5707963268 0" />
      <geometry>
        <cylinder radius="0.009" length="0.067" />
      </geometry>
    </collision>
    <visual name="right_finger3_distal_visual">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
      <material name="right_finger3_distal_material">
        <color rgba="0.92 0.92 0.90 1" />
      </material>
    </visual>
    <collision name="right_finger3_distal">
      <origin xyz="0.0673743687 0.0123743687 0" rpy="0 -1.5707963268 -2.3561944902" />
      <geometry>
        <cylinder radius="0.009" length="0.053" />
      </geometry>
    </collision>
  </link>
  <joint name="right_finger3" type="revolute">
    <parent link="right_q6_link" />
    <child link="right_finger3_link" />
    <origin xyz="0.07 -0.021 -0.036373067" rpy="1.0035890186 0.3747051476 -0.2290616907" />
    <axis xyz="0 0 1" />
    <limit lower="0" upper="1.3962634016" effort="2.6" velocity="13.1946891451" />
    <mimic joint="right_grip" multiplier="1" offset="0" />
  </joint>
</robot>
