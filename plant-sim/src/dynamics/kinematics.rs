//! Forward kinematics: the pose of every body frame in the base frame. Body `i`'s frame is joint `i`'s
//! frame: `T_i = T_{i−1} · origin_i · Rot(axis_i, q_i)`. The **flange** is the last body's frame origin
//! (for the LWR 4+: link_7, at z = 1.1785 m when q = 0).

use nalgebra::{Matrix3, Vector3};

use super::{check_len, DynamicsData};
use crate::model::{Joint, RobotModel};
use crate::spatial::axis_angle;

/// Rotation of joint `joint`'s frame in the previous body's frame at angle `q` [rad]:
/// `E = origin.rotation · Rot(axis, q)`; the translation is `origin.translation`, independent of `q`.
#[inline]
pub(crate) fn joint_rotation(joint: &Joint, q: f64) -> Matrix3<f64> {
    joint.origin.rotation * axis_angle(&joint.axis, q)
}

/// Fills `data.world_rotation` and `data.world_translation` with every body frame's pose in the base frame.
pub fn forward_kinematics(model: &RobotModel, data: &mut DynamicsData, q: &[f64]) {
    data.check(model);
    check_len("q", q, model.dof());
    let mut rotation = Matrix3::identity();
    let mut translation = Vector3::zeros();
    for (i, joint) in model.joints().iter().enumerate() {
        translation += rotation * joint.origin.translation;
        rotation *= joint_rotation(joint, q[i]);
        data.world_rotation[i] = rotation;
        data.world_translation[i] = translation;
    }
}

/// Position of the flange (the last body frame's origin) in the base frame [m]. Needs no scratch.
pub fn flange_position(model: &RobotModel, q: &[f64]) -> Vector3<f64> {
    check_len("q", q, model.dof());
    let mut rotation = Matrix3::identity();
    let mut translation = Vector3::zeros();
    for (i, joint) in model.joints().iter().enumerate() {
        translation += rotation * joint.origin.translation;
        rotation *= joint_rotation(joint, q[i]);
    }
    translation
}
