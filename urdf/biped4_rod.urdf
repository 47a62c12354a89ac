<?xml version='1.0' encoding='UTF-8'?>
<robot name="biped4_rod">
  <link name="stance_foot"/>
  <link name="stance_shank">
    <inertial>
      <origin xyz="0.0 0.0 0.25" rpy="0.0 -0.0 0.0"/>
      <mass value="0.4"/>
      <inertia ixx="0.006750000000000002" ixy="0.0" ixz="0.0" iyy="0.006750000000000002" iyz="0.0" izz="6.750000000000001e-05"/>
    </inertial>
    <visual name="stance_shank_rod">
      <geometry>
        <cylinder radius="0.02" length="0.45"/>
      </geometry>
      <origin xyz="0.0 0.0 0.225" rpy="0.0 -0.0 0.0"/>
      <material name="stance">
        <color rgba="0.2 0.4 0.8 1.0"/>
      </material>
    </visual>
    <visual name="stance_shank_joint">
      <geometry>
        <sphere radius="0.035"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="stance">
        <color rgba="0.2 0.4 0.8 1.0"/>
      </material>
    </visual>
  </link>
  <link name="stance_thigh">
    <inertial>
      <origin xyz="0.0 0.0 0.3" rpy="0.0 -0.0 0.0"/>
      <mass value="0.8"/>
      <inertia ixx="0.013500000000000003" ixy="0.0" ixz="0.0" iyy="0.013500000000000003" iyz="0.0" izz="0.00013500000000000003"/>
    </inertial>
    <visual name="stance_thigh_rod">
      <geometry>
        <cylinder radius="0.02" length="0.45"/>
      </geometry>
      <origin xyz="0.0 0.0 0.225" rpy="0.0 -0.0 0.0"/>
      <material name="stance">
        <color rgba="0.2 0.4 0.8 1.0"/>
      </material>
    </visual>
    <visual name="stance_thigh_joint">
      <geometry>
        <sphere radius="0.035"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="stance">
        <color rgba="0.2 0.4 0.8 1.0"/>
      </material>
    </visual>
  </link>
  <link name="swing_thigh">
    <inertial>
      <origin xyz="0.0 0.0 0.15" rpy="0.0 -0.0 0.0"/>
      <mass value="0.8"/>
      <inertia ixx="0.013500000000000003" ixy="0.0" ixz="0.0" iyy="0.013500000000000003" iyz="0.0" izz="0.00013500000000000003"/>
    </inertial>
    <visual name="swing_thigh_rod">
      <geometry>
        <cylinder radius="0.02" length="0.45"/>
      </geometry>
      <origin xyz="0.0 0.0 0.225" rpy="0.0 -0.0 0.0"/>
      <material name="swing">
        <color rgba="0.85 0.35 0.2 1.0"/>
      </material>
    </visual>
    <visual name="swing_thigh_joint">
      <geometry>
        <sphere radius="0.035"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="swing">
        <color rgba="0.85 0.35 0.2 1.0"/>
      </material>
    </visual>
  </link>
  <link name="swing_shank">
    <inertial>
      <origin xyz="0.0 0.0 0.2" rpy="0.0 -0.0 0.0"/>
      <mass value="0.4"/>
      <inertia ixx="0.006750000000000002" ixy="0.0" ixz="0.0" iyy="0.006750000000000002" iyz="0.0" izz="6.750000000000001e-05"/>
    </inertial>
    <visual name="swing_shank_rod">
      <geometry>
        <cylinder radius="0.02" length="0.45"/>
      </geometry>
      <origin xyz="0.0 0.0 0.225" rpy="0.0 -0.0 0.0"/>
      <material name="swing">
        <color rgba="0.85 0.35 0.2 1.0"/>
      </material>
    </visual>
    <visual name="swing_shank_joint">
      <geometry>
        <sphere radius="0.035"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="swing">
        <color rgba="0.85 0.35 0.2 1.0"/>
      </material>
    </visual>
  </link>
  <link name="swing_toe">
    <visual name="swing_toe_ball">
      <geometry>
        <sphere radius="0.035"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="swing">
        <color rgba="0.85 0.35 0.2 1.0"/>
      </material>
    </visual>
  </link>
  <joint name="stance_ankle" type="revolute">
    <parent link="stance_foot"/>
    <child link="stance_shank"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="1000.0" velocity="100.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="stance_knee" type="revolute">
    <parent link="stance_shank"/>
    <child link="stance_thigh"/>
    <origin xyz="0.0 0.0 0.45" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="1000.0" velocity="100.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="hip" type="revolute">
    <parent link="stance_thigh"/>
    <child link="swing_thigh"/>
    <origin xyz="0.0 0.0 0.45" rpy="3.141592653589793 -0.0 3.141592653589793"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="1000.0" velocity="100.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="swing_knee" type="revolute">
    <parent link="swing_thigh"/>
    <child link="swing_shank"/>
    <origin xyz="0.0 0.0 0.45" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="1000.0" velocity="100.0" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="swing_toe_joint" type="fixed">
    <parent link="swing_shank"/>
    <child link="swing_toe"/>
    <origin xyz="0.0 0.0 0.45" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="stance">
    <color rgba="0.2 0.4 0.8 1.0"/>
  </material>
  <material name="swing">
    <color rgba="0.85 0.35 0.2 1.0"/>
  </material>
</robot>
