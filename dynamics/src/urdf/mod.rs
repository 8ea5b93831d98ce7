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
//!
//! Refused, naming the link or joint and the line: a number that is not finite anywhere in
//! a `<link>` or `<joint>` (`nan`, `inf`), a negative mass, and a rotational inertia that is
//! not positive definite or whose principal moments violate the triangle inequality (all six
//! moments zero is allowed, for a massless link); elements nested more than 64 deep (before
//! the XML parser, which recurses per level); more than 1000 links. A file larger than [`MAX_URDF_BYTES`] is
//! refused before it is read.

mod diagnose;

use crate::builder::{JointSpec, JointType, ModelBuilder};
use crate::error::DynamicsError;
use crate::model::RobotModel;
use crate::spatial::{Inertia, Se3};
use nalgebra::{Dim, Matrix3, Vector3};
use std::io::Read as _;
use std::path::Path;

/// The largest URDF file read \[bytes\] (16 MiB; the LWR-III's is 9 KiB, a detailed humanoid
/// a few hundred KiB).
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// The text of the file at `path`, refusing one larger than [`MAX_URDF_BYTES`] before reading
/// (by its size, and by reading at most one byte more for a device or pipe) and one that is
/// not UTF-8.
fn read_limited(path: &Path) -> Result<String, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let meta = file.metadata().map_err(|e| e.to_string())?;
    if meta.is_dir() {
        return Err("is a directory, not a file".into());
    }
    if meta.len() > MAX_URDF_BYTES {
        return Err(format!(
            "the file's {} bytes are more than the {MAX_URDF_BYTES} a URDF may have",
            meta.len()
        ));
    }
    let mut bytes = Vec::new();
    file.take(MAX_URDF_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_URDF_BYTES {
        return Err(format!(
            "more than the {MAX_URDF_BYTES} bytes a URDF may have"
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// Reads a URDF file into a model.
///
/// # Errors
///
/// [`DynamicsError::Urdf`] if the file cannot be read or is not valid URDF, and every error of
/// [`ModelBuilder::build`] (unsupported joint types, unknown links, not a tree, ...).
pub fn load_file<D: Dim>(path: impl AsRef<Path>) -> Result<RobotModel<D>, DynamicsError> {
    let path = path.as_ref();
    let text = read_limited(path).map_err(|message| DynamicsError::Urdf {
        source_name: path.display().to_string(),
        message,
    })?;
    parse_str(&text, &path.display().to_string())
}

/// Parses URDF text into a model; `source_name` is used in error messages.
///
/// # Errors
///
/// As [`load_file`]; also [`DynamicsError::Urdf`] for a number that is not finite or an
/// inertia no rigid body has (see the module docs).
pub fn parse_str<D: Dim>(xml: &str, source_name: &str) -> Result<RobotModel<D>, DynamicsError> {
    parse_builder(xml, source_name)?.build()
}

/// Parses URDF text into the description a model is built from ([`ModelBuilder::build`]),
/// with every check of [`parse_str`] on the text: parse a file once, then build its model in
/// each dimension wanted (`Const<N>` and `Dyn`) without parsing it again.
///
/// # Errors
/// As [`parse_str`], but those of [`ModelBuilder::build`], which come with the build.
pub fn parse_builder(xml: &str, source_name: &str) -> Result<ModelBuilder, DynamicsError> {
    if let Some(why) = diagnose::too_large(xml) {
        return Err(DynamicsError::Urdf {
            source_name: source_name.to_owned(),
            message: why,
        });
    }
    let robot = urdf_rs::read_from_string(xml).map_err(|e| DynamicsError::Urdf {
        source_name: source_name.to_owned(),
        message: match diagnose::diagnose(xml) {
            Some(why) => format!("{why} (parser: {e})"),
            None => e.to_string(),
        },
    })?;
    if let Some(why) = diagnose::physical(xml) {
        return Err(DynamicsError::Urdf {
            source_name: source_name.to_owned(),
            message: why,
        });
    }
    builder_from_robot(&robot)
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
