//! Robot models shared by the plant-sim dynamics and plant tests (the process-level helpers are in
//! `common`).
#![allow(dead_code)]

use plant_sim::model::RobotModel;

/// A 5-joint chain with everything the URDF reader must get right: rotated joint origins (rpy), oblique
/// axes, a continuous joint, inertial origins with rpy and full inertia tensors, a fixed base chain
/// (world → base), a fixed joint between two movable joints, and a fixed tool link with mass at the end.
pub const TWISTY_URDF: &str = r#"<?xml version="1.0"?>
<robot name="twisty">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <parent link="world"/><child link="base"/>
    <origin xyz="0.1 -0.2 0.05" rpy="0.1 -0.2 0.3"/>
  </joint>
  <link name="base">
    <inertial><origin xyz="0 0 0.05"/><mass value="3"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.05 0.02 0.3" rpy="0.4 0.1 -0.6"/>
    <axis xyz="0.3 0.5 0.8"/>
    <limit lower="-3" upper="3" effort="150" velocity="2"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.02 -0.03 0.12" rpy="0.3 -0.4 0.5"/>
      <mass value="2.1"/>
      <inertia ixx="0.021" ixy="0.001" ixz="-0.002" iyy="0.018" iyz="0.0015" izz="0.009"/>
    </inertial>
  </link>
  <joint name="l1_extension" type="fixed">
    <parent link="l1"/><child link="l1b"/>
    <origin xyz="0.1 0 0.05" rpy="0.2 0.3 0.1"/>
  </joint>
  <link name="l1b">
    <inertial>
      <origin xyz="0.03 0.01 0.02" rpy="-0.2 0.1 0.7"/>
      <mass value="0.7"/>
      <inertia ixx="0.004" ixy="-0.0004" ixz="0.0002" iyy="0.003" iyz="0.0001" izz="0.002"/>
    </inertial>
  </link>
  <joint name="j2" type="continuous">
    <parent link="l1b"/><child link="l2"/>
    <origin xyz="0 0.04 0.25" rpy="-0.5 0.2 0.9"/>
    <axis xyz="1 0 0"/>
    <limit effort="120" velocity="2.5"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0.15 0.01 -0.02" rpy="0.6 0.2 -0.1"/>
      <mass value="1.8"/>
      <inertia ixx="0.006" ixy="0.0003" ixz="0.0001" iyy="0.02" iyz="-0.0005" izz="0.019"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 0 0" rpy="0 0.3 -0.2"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2" upper="2" effort="80" velocity="3"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.1 -0.02 0.03" rpy="-0.3 0.5 0.2"/>
      <mass value="1.2"/>
      <inertia ixx="0.003" ixy="0.0002" ixz="-0.0001" iyy="0.009" iyz="0.0003" izz="0.008"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0.2 0.01 0.02" rpy="1.2 -0.4 0.3"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="3.5"/>
  </joint>
  <link name="l4">
    <inertial>
      <origin xyz="0.01 0.02 0.05" rpy="0.1 0.2 0.3"/>
      <mass value="0.6"/>
      <inertia ixx="0.0012" ixy="0.0001" ixz="0.00005" iyy="0.0011" iyz="-0.0001" izz="0.0008"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="l4"/><child link="l5"/>
    <origin xyz="0 0 0.08" rpy="-0.7 0.1 0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="20" velocity="4"/>
  </joint>
  <link name="l5">
    <inertial>
      <origin xyz="0.0 0.01 0.02" rpy="0.2 0 0.1"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="l5"/><child link="tool"/>
    <origin xyz="0.02 0 0.1" rpy="0.5 0.5 0.5"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0.01 0.03" rpy="0.3 0.2 0.1"/>
      <mass value="0.5"/>
      <inertia ixx="0.0006" ixy="0.00002" ixz="0" iyy="0.0007" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
</robot>
"#;

pub fn twisty() -> RobotModel {
    RobotModel::from_urdf_str(TWISTY_URDF).unwrap()
}

/// Deterministic pseudo-random numbers in [-1, 1] (a small LCG: the tests need no RNG setup).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    pub fn vec(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| self.next() * scale).collect()
    }
}

/// The LWR 4+ with continuous joints and velocity limits far away (for tests that must not hit limits).
pub fn lwr_without_limits() -> RobotModel {
    let text = plant_sim::model::LWR4PLUS_URDF
        .replace("type=\"revolute\"", "type=\"continuous\"")
        .replace("velocity=\"1.9198621771937625\"", "velocity=\"1000\"")
        .replace("velocity=\"2.234021442552742\"", "velocity=\"1000\"")
        .replace("velocity=\"3.5604716740684323\"", "velocity=\"1000\"")
        .replace("velocity=\"3.2114058236695664\"", "velocity=\"1000\"");
    let model = RobotModel::from_urdf_str(&text).unwrap();
    assert!(model.limits().iter().all(|l| l.upper == f64::MAX && l.velocity == 1000.0));
    model
}
