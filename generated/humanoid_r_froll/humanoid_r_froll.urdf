<?xml version="1.0"?>
<!-- humanoid_r_froll: written by codegen/urdf.py from the description, do not edit. -->
<!-- gravity 0 0 -9.81 m/s^2 (world frame); joints in the order of q: tx ty tz rz ry rx q1 q2r q2 q3 q4 q5 q6 q7 q7r q8 q9 q10 q11 q12 q13 q14 q15 q16 q17 q18 -->
<robot name="humanoid_r_froll">
  <link name="world"/>
  <link name="root_x">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="tx" type="prismatic">
    <parent link="world"/>
    <child link="root_x"/>
    <origin xyz="0.13 -0.135 0" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-100.0" upper="100.0" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="root_y">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="ty" type="prismatic">
    <parent link="root_x"/>
    <child link="root_y"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-100.0" upper="100.0" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="root_z">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="tz" type="prismatic">
    <parent link="root_y"/>
    <child link="root_z"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-100.0" upper="100.0" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="root_yaw">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="rz" type="revolute">
    <parent link="root_z"/>
    <child link="root_yaw"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="root_pitch">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="ry" type="revolute">
    <parent link="root_yaw"/>
    <child link="root_pitch"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="toe_s">
    <inertial>
      <origin xyz="0.02 0 0.035" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.00021666666666666668" ixy="0" ixz="0" iyy="0.00010833333333333334" iyz="0" izz="0.00016166666666666668"/>
    </inertial>
  </link>
  <joint name="rx" type="revolute">
    <parent link="root_pitch"/>
    <child link="toe_s"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="foot_s">
    <inertial>
      <origin xyz="-0.09 0 0.035" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0009750000000000002" ixy="0" ixz="0" iyy="0.0027975" iyz="0" izz="0.0030375"/>
    </inertial>
  </link>
  <joint name="q1" type="revolute">
    <parent link="toe_s"/>
    <child link="foot_s"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-0.54" upper="0.5" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="talus_s">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="q2r" type="revolute">
    <parent link="foot_s"/>
    <child link="talus_s"/>
    <origin xyz="-0.13 0 0.07" rpy="0 0 0"/>
    <axis xyz="-1.0 0 0"/>
    <limit lower="-0.35" upper="0.35" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="shank_s">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="3.4"/>
      <inertia ixx="0.047628333333333335" ixy="0" ixz="0" iyy="0.047628333333333335" iyz="0" izz="0.0045899999999999995"/>
    </inertial>
  </link>
  <joint name="q2" type="revolute">
    <parent link="talus_s"/>
    <child link="shank_s"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="thigh_s">
    <inertial>
      <origin xyz="0 0 0.19" rpy="0 0 0"/>
      <mass value="7.3"/>
      <inertia ixx="0.09660333333333333" ixy="0" ixz="0" iyy="0.09660333333333333" iyz="0" izz="0.017519999999999997"/>
    </inertial>
  </link>
  <joint name="q3" type="revolute">
    <parent link="shank_s"/>
    <child link="thigh_s"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="0" upper="2.5" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="waist">
    <inertial>
      <origin xyz="0 0.135 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.013816666666666666" ixy="0" ixz="0" iyy="0.004066666666666667" iyz="0" izz="0.01455"/>
    </inertial>
  </link>
  <joint name="q4" type="revolute">
    <parent link="thigh_s"/>
    <child link="waist"/>
    <origin xyz="0 0 0.38" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="thigh_f">
    <inertial>
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <mass value="7.3"/>
      <inertia ixx="0.09660333333333333" ixy="0" ixz="0" iyy="0.09660333333333333" iyz="0" izz="0.017519999999999997"/>
    </inertial>
  </link>
  <joint name="q5" type="revolute">
    <parent link="waist"/>
    <child link="thigh_f"/>
    <origin xyz="0 0.27 0" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="shank_f">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="3.4"/>
      <inertia ixx="0.047628333333333335" ixy="0" ixz="0" iyy="0.047628333333333335" iyz="0" izz="0.0045899999999999995"/>
    </inertial>
  </link>
  <joint name="q6" type="revolute">
    <parent link="thigh_f"/>
    <child link="shank_f"/>
    <origin xyz="0 0 -0.38" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="0" upper="2.5" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="talus_f">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="q7" type="revolute">
    <parent link="shank_f"/>
    <child link="talus_f"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="foot_f">
    <inertial>
      <origin xyz="0.04 0 -0.035" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0009750000000000002" ixy="0" ixz="0" iyy="0.0027975" iyz="0" izz="0.0030375"/>
    </inertial>
  </link>
  <joint name="q7r" type="revolute">
    <parent link="talus_f"/>
    <child link="foot_f"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-0.35" upper="0.35" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="toe_f">
    <inertial>
      <origin xyz="0.02 0 0.035" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.00021666666666666668" ixy="0" ixz="0" iyy="0.00010833333333333334" iyz="0" izz="0.00016166666666666668"/>
    </inertial>
  </link>
  <joint name="q8" type="revolute">
    <parent link="foot_f"/>
    <child link="toe_f"/>
    <origin xyz="0.13 0 -0.07" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.54" upper="0.5" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="lower_body">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.014733333333333334" ixy="0" ixz="0" iyy="0.007066666666666666" iyz="0" izz="0.01846666666666667"/>
    </inertial>
  </link>
  <joint name="q9" type="revolute">
    <parent link="waist"/>
    <child link="lower_body"/>
    <origin xyz="0 0.135 0" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="middle_body">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.014733333333333334" ixy="0" ixz="0" iyy="0.007066666666666666" iyz="0" izz="0.01846666666666667"/>
    </inertial>
  </link>
  <joint name="q10" type="revolute">
    <parent link="lower_body"/>
    <child link="middle_body"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="upper_body">
    <inertial>
      <origin xyz="0 0 0.205" rpy="0 0 0"/>
      <mass value="21.5"/>
      <inertia ixx="0.4846458333333333" ixy="0" ixz="0" iyy="0.3728458333333333" iyz="0" izz="0.2551333333333334"/>
    </inertial>
  </link>
  <joint name="q11" type="revolute">
    <parent link="middle_body"/>
    <child link="upper_body"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="10.0" friction="0"/>
  </joint>
  <link name="upper_arm_s">
    <inertial>
      <origin xyz="0 0 -0.155" rpy="0 0 0"/>
      <mass value="2.3"/>
      <inertia ixx="0.01964583333333333" ixy="0" ixz="0" iyy="0.01964583333333333" iyz="0" izz="0.002453333333333333"/>
    </inertial>
  </link>
  <joint name="q12" type="revolute">
    <parent link="upper_body"/>
    <child link="upper_arm_s"/>
    <origin xyz="0 -0.19 0.36" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="0.03" friction="0"/>
  </joint>
  <link name="lower_arm_s">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.007291666666666666" ixy="0" ixz="0" iyy="0.007291666666666666" iyz="0" izz="0.0011433333333333334"/>
    </inertial>
  </link>
  <joint name="q13" type="revolute">
    <parent link="upper_arm_s"/>
    <child link="lower_arm_s"/>
    <origin xyz="0 0 -0.31" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="1.0" friction="0"/>
  </joint>
  <link name="hand_s">
    <inertial>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0011099999999999999" ixy="0" ixz="0" iyy="0.0012933333333333334" iyz="0" izz="0.00024333333333333336"/>
    </inertial>
  </link>
  <joint name="q14" type="revolute">
    <parent link="lower_arm_s"/>
    <child link="hand_s"/>
    <origin xyz="0 0 -0.24" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="2.0" friction="0"/>
  </joint>
  <link name="upper_arm_f">
    <inertial>
      <origin xyz="0 0 -0.155" rpy="0 0 0"/>
      <mass value="2.3"/>
      <inertia ixx="0.01964583333333333" ixy="0" ixz="0" iyy="0.01964583333333333" iyz="0" izz="0.002453333333333333"/>
    </inertial>
  </link>
  <joint name="q15" type="revolute">
    <parent link="upper_body"/>
    <child link="upper_arm_f"/>
    <origin xyz="0 0.19 0.36" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="0.03" friction="0"/>
  </joint>
  <link name="lower_arm_f">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.007291666666666666" ixy="0" ixz="0" iyy="0.007291666666666666" iyz="0" izz="0.0011433333333333334"/>
    </inertial>
  </link>
  <joint name="q16" type="revolute">
    <parent link="upper_arm_f"/>
    <child link="lower_arm_f"/>
    <origin xyz="0 0 -0.31" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="1.0" friction="0"/>
  </joint>
  <link name="hand_f">
    <inertial>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0011099999999999999" ixy="0" ixz="0" iyy="0.0012933333333333334" iyz="0" izz="0.00024333333333333336"/>
    </inertial>
  </link>
  <joint name="q17" type="revolute">
    <parent link="lower_arm_f"/>
    <child link="hand_f"/>
    <origin xyz="0 0 -0.24" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="2.0" friction="0"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <mass value="4.5"/>
      <inertia ixx="0.031199999999999995" ixy="0" ixz="0" iyy="0.033749999999999995" iyz="0" izz="0.021750000000000002"/>
    </inertial>
  </link>
  <joint name="q18" type="revolute">
    <parent link="upper_body"/>
    <child link="head"/>
    <origin xyz="0 0 0.41" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
</robot>
