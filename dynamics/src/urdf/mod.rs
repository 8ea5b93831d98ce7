//! Loading a [`RobotModel`] from URDF (parsed with `urdf-rs`).
//!
//! Supported: `revolute`, `continuous` (a revolute joint without limits), `prismatic` and
//! `fixed` joints with any axis direction, `<origin xyz rpy>` on joints and inertials, inertial
//! frames offset and rotated from the link frame, branching trees. Fixed joints are merged into
//! their parent body for the dynamics (inertia combined) and keep their frames. `floating`,
//! `planar` and `spherical` joints are refused with an error naming the joint. `<mimic>` is
//! ignored (the mimic joint is an independent coordinate). Top-level elements other than
//! `<link>`, `<joint>` and `<material>` (e.g. `<ros2_control>`, `<transmission>`, `<gazebo>`,
//! which may contain their own `<joint>` tags) are skipped.

mod diagnose;

use crate::builder::{JointSpec, JointType, ModelBuilder};
use crate::error::DynamicsError;
use crate::model::RobotModel;
use crate::spatial::{Inertia, Se3};
use nalgebra::{Dim, Matrix3, Vector3};
use std::path::Path;

/// Reads a URDF file into a model.
///
/// # Errors
///
/// [`DynamicsError::Urdf`] if the file cannot be read or is not valid URDF, and every error of
/// [`ModelBuilder::build`] (unsupported joint types, unknown links, not a tree, ...).
pub fn load_file<D: Dim>(path: impl AsRef<Path>) -> Result<RobotModel<D>, DynamicsError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| DynamicsError::Urdf {
        source_name: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_str(&text, &path.display().to_string())
}

/// Parses URDF text into a model; `source_name` is used in error messages.
///
/// # Errors
///
/// As [`load_file`].
pub fn parse_str<D: Dim>(xml: &str, source_name: &str) -> Result<RobotModel<D>, DynamicsError> {
    let robot = urdf_rs::read_from_string(xml).map_err(|e| DynamicsError::Urdf {
        source_name: source_name.to_owned(),
        message: match diagnose::diagnose(xml) {
            Some(why) => format!("{why} (parser: {e})"),
            None => e.to_string(),
        },
    })?;
    builder_from_robot(&robot)?.build()
}

fn builder_from_robot(robot: &urdf_rs::Robot) -> Result<ModelBuilder, DynamicsError> {
    let mut b = ModelBuilder::new(robot.name.clone());
    for link in &robot.links {
        let inertial = &link.inertial;
        let origin = Se3::from_xyz_rpy(inertial.origin.xyz.0, inertial.origin.rpy.0);
        let i = &inertial.inertia;
        let local = Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        let r = origin.rotation;
        let inertia = Inertia::new(
            inertial.mass.value,
            origin.translation,
            r * local * r.transpose(),
        );
        b = b.link(link.name.clone(), inertia);
    }
    for joint in &robot.joints {
        use urdf_rs::JointType as U;
        let joint_type = match joint.joint_type {
            U::Revolute | U::Continuous => JointType::Revolute,
            U::Prismatic => JointType::Prismatic,
            U::Fixed => JointType::Fixed,
            ref other => {
                return Err(DynamicsError::UnsupportedJoint {
                    joint: joint.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        };
        let (lower, upper) = match joint.joint_type {
            U::Revolute | U::Prismatic => (joint.limit.lower, joint.limit.upper),
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        };
        b = b.joint(JointSpec {
            name: joint.name.clone(),
            joint_type,
            parent: joint.parent.link.clone(),
            child: joint.child.link.clone(),
            origin: Se3::from_xyz_rpy(joint.origin.xyz.0, joint.origin.rpy.0),
            axis: Vector3::from(joint.axis.xyz.0),
            lower,
            upper,
        });
    }
    Ok(b)
}
