//! The robot of a scenario (`[robot]`): its URDF, end-effector frame, joint count and joint
//! data, read and checked once when the scenario is loaded, so that a run never reads a file
//! and a bad robot is refused before anything runs (exit code 2), naming the file and the
//! field.
//!
//! # Errors
//! Each refusal is `(field, message)` with the field's path in the scenario
//! (`robot.frame`, `robot.q0_deg`, `robot.flexible.file`, …) and the file in the message:
//! a URDF that does not parse or carries a NaN or a non-positive-definite inertia (the URDF
//! reader's own diagnosis, with its line), a frame it does not have (with the frames it has),
//! a `q0_deg`, stiffness, motor inertia, damping or armature of the wrong length, a value
//! that is not finite or out of range, a joint data file without an entry for a joint.

use std::path::Path;

use nalgebra::{DVector, Dyn};
use phorce_dynamics::blocks::RigidBodyBlock;
use phorce_dynamics::{FlexibleJointModel, RobotModel, urdf};

use super::schema::{Joints, RobotSpec};
use super::validate::Refusal;

/// The shipped LWR-III description (`models/lwr3.urdf`).
pub const LWR3_URDF: &str = include_str!("../../models/lwr3.urdf");
/// Its joint elasticity (`models/lwr3_flexible.json`).
pub const LWR3_FLEXIBLE: &str = include_str!("../../models/lwr3_flexible.json");

/// The largest robot file read \[bytes\] (16 MiB: a URDF with inline meshes is large; the
/// shipped ones are 5-20 KiB).
pub const MAX_ROBOT_FILE_BYTES: u64 = 16 << 20;

/// The flexible-joint data of a robot.
#[derive(Debug, Clone, PartialEq)]
pub enum FlexibleData {
    /// A JSON file's text (`FlexibleJointModel::from_json_str`).
    Json {
        /// The file's name in messages.
        name: String,
        /// Its text.
        text: String,
    },
    /// Values in joint order.
    Inline {
        /// `K` \[N·m/rad\].
        stiffness: Vec<f64>,
        /// `B` \[kg·m²\].
        motor_inertia: Vec<f64>,
        /// `D` \[N·m·s/rad\].
        damping: Option<Vec<f64>>,
    },
}

/// A scenario's robot as read and checked: the URDF text and the joint data.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedRobot {
    /// The URDF's name in messages (its path, or `models/lwr3.urdf (built-in)`).
    pub urdf_name: String,
    /// The URDF text.
    pub urdf: String,
    /// Its description, parsed once ([`urdf::parse_builder`]): each run builds its model
    /// from it in the run's dimension without parsing the text again.
    pub description: phorce_dynamics::ModelBuilder,
    /// The number of joints.
    pub joints: usize,
    /// The flexible-joint data (when the scenario gives or implies it).
    pub flexible: Option<FlexibleData>,
    /// The armature per joint, in joint order \[kg·m²\] (rigid joints).
    pub armature: Option<Vec<f64>>,
}

impl ResolvedRobot {
    /// The rigid-body model in the dimension `D`.
    ///
    /// # Errors
    /// The model builder's message (checked at load, so only for a `D` of another size),
    /// naming the URDF.
    pub fn rigid<D: nalgebra::Dim>(&self) -> Result<RobotModel<D>, String>
    where
        nalgebra::DefaultAllocator: phorce_dynamics::JointAllocator<D>,
    {
        self.description
            .clone()
            .build::<D>()
            .map_err(|e| format!("{}: {e}", self.urdf_name))
    }

    /// The flexible-joint model on `rigid` (`None` without flexible data).
    ///
    /// # Errors
    /// The model's message (checked at load).
    pub fn flexible<D: nalgebra::Dim>(
        &self,
        rigid: &RobotModel<D>,
    ) -> Result<Option<FlexibleJointModel<D>>, String>
    where
        nalgebra::DefaultAllocator: phorce_dynamics::JointAllocator<D>,
    {
        let Some(data) = &self.flexible else {
            return Ok(None);
        };
        let model = match data {
            FlexibleData::Json { name, text } => {
                FlexibleJointModel::from_json_str(rigid.clone(), text)
                    .map_err(|e| format!("{name}: {e}"))?
            }
            FlexibleData::Inline {
                stiffness,
                motor_inertia,
                damping,
            } => {
                let v = |x: &[f64]| {
                    nalgebra::OVector::<f64, D>::from_iterator_generic(
                        rigid.dim(),
                        nalgebra::U1,
                        x.iter().copied(),
                    )
                };
                let check = |x: &[f64], what: &str| {
                    if x.len() == rigid.nv() {
                        Ok(())
                    } else {
                        Err(format!(
                            "{what} has {} entries, the robot has {} joints",
                            x.len(),
                            rigid.nv()
                        ))
                    }
                };
                check(stiffness, "stiffness")?;
                check(motor_inertia, "motor_inertia")?;
                let m = FlexibleJointModel::try_new(rigid.clone(), v(stiffness), v(motor_inertia))
                    .map_err(|e| e.to_string())?;
                match damping {
                    Some(d) => {
                        check(d, "damping")?;
                        m.with_damping(v(d)).map_err(|e| e.to_string())?
                    }
                    None => m,
                }
            }
        };
        Ok(Some(model))
    }
}

fn read(field: &str, path: &str) -> Result<String, Refusal> {
    super::read_text(Path::new(path), MAX_ROBOT_FILE_BYTES)
        .map_err(|e| (field.to_owned(), format!("cannot read {path}: {e}")))
}

/// One value per joint from a JSON file `{"joints": [{"name": ..., "<key>": ...}]}`, matched
/// by joint name.
fn per_joint_file(
    field: &str,
    path: &str,
    key: &str,
    rigid: &RobotModel<Dyn>,
) -> Result<Vec<f64>, Refusal> {
    let text = read(field, path)?;
    let refuse = |m: String| (field.to_owned(), format!("{path}: {m}"));
    let doc: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| refuse(format!("not JSON: {e}")))?;
    let entries = doc
        .get("joints")
        .and_then(serde_json::Value::as_array)
        .ok_or_else(|| refuse("needs a \"joints\" array of {\"name\", ...} entries".into()))?;
    rigid
        .joint_names()
        .map(|joint| {
            let entry = entries
                .iter()
                .find(|e| e.get("name").and_then(serde_json::Value::as_str) == Some(joint))
                .ok_or_else(|| refuse(format!("no entry for the joint \"{joint}\"")))?;
            entry
                .get(key)
                .and_then(serde_json::Value::as_f64)
                .ok_or_else(|| refuse(format!("the joint \"{joint}\" has no number \"{key}\"")))
        })
        .collect()
}

/// Reads and checks the robot of `spec` (see the module docs).
///
/// # Errors
/// `(field, message)`, see the module docs.
pub(crate) fn resolve(spec: &RobotSpec) -> Result<ResolvedRobot, Refusal> {
    let (urdf_name, text) = match &spec.urdf {
        Some(path) => (path.clone(), read("robot.urdf", path)?),
        None => {
            if spec.model != "lwr3" {
                return Err((
                    "robot.model".into(),
                    format!(
                        "must be lwr3 (the shipped model) or left out with robot.urdf given \
                         (got \"{}\")",
                        spec.model
                    ),
                ));
            }
            (
                "models/lwr3.urdf (built-in)".to_owned(),
                LWR3_URDF.to_owned(),
            )
        }
    };
    let description = urdf::parse_builder(&text, &urdf_name)
        .map_err(|e| ("robot.urdf".to_owned(), e.to_string()))?;
    let rigid = description
        .clone()
        .build::<Dyn>()
        .map_err(|e| ("robot.urdf".to_owned(), format!("{urdf_name}: {e}")))?;
    rigid
        .frame_id(&spec.frame)
        .map_err(|e| ("robot.frame".to_owned(), format!("{urdf_name}: {e}")))?;
    let n = rigid.nv();
    if spec.q0_deg.len() != n {
        return Err((
            "robot.q0_deg".into(),
            format!(
                "must have {n} entries, one per joint of {urdf_name} (got {})",
                spec.q0_deg.len()
            ),
        ));
    }
    let flexible = match (&spec.flexible, spec.urdf.is_some()) {
        (Some(f), _) => Some(flexible_data(f)?),
        (None, false) => Some(FlexibleData::Json {
            name: "models/lwr3_flexible.json (built-in)".into(),
            text: LWR3_FLEXIBLE.into(),
        }),
        (None, true) if spec.joints == Joints::Flexible => {
            return Err((
                "robot.flexible".into(),
                format!(
                    "flexible joints of {urdf_name} need their stiffness and motor inertia: \
                     flexible = {{ file = \"...json\" }} or flexible = {{ stiffness = [...], \
                     motor_inertia = [...], damping = [...] }}"
                ),
            ));
        }
        (None, true) => None,
    };
    let armature = match &spec.armature {
        None => None,
        Some(_) if spec.joints == Joints::Flexible => {
            return Err((
                "robot.armature".into(),
                "applies to rigid joints; flexible joints have their rotor inertia in \
                 robot.flexible (motor_inertia)"
                    .into(),
            ));
        }
        Some(a) => Some(match (&a.file, &a.values) {
            (Some(path), None) => {
                let v = per_joint_file("robot.armature.file", path, "armature", &rigid)?;
                check_armature("robot.armature.file", path, &rigid, &v)?;
                v
            }
            (None, Some(v)) => {
                check_armature("robot.armature.values", &urdf_name, &rigid, v)?;
                v.clone()
            }
            _ => {
                return Err((
                    "robot.armature".into(),
                    "needs exactly one of file = \"...json\" or values = [...]".into(),
                ));
            }
        }),
    };
    let resolved = ResolvedRobot {
        urdf_name,
        urdf: text,
        description,
        joints: n,
        flexible,
        armature,
    };
    if let Err(e) = resolved.flexible(&rigid) {
        let field = match &spec.flexible {
            Some(f) if f.file.is_some() => "robot.flexible.file",
            Some(_) => "robot.flexible",
            None => "robot.model",
        };
        return Err((field.into(), e));
    }
    Ok(resolved)
}

fn flexible_data(f: &super::schema::FlexibleSpec) -> Result<FlexibleData, Refusal> {
    match (&f.file, &f.stiffness, &f.motor_inertia) {
        (Some(path), None, None) if f.damping.is_none() => Ok(FlexibleData::Json {
            name: path.clone(),
            text: read("robot.flexible.file", path)?,
        }),
        (None, Some(k), Some(b)) => Ok(FlexibleData::Inline {
            stiffness: k.clone(),
            motor_inertia: b.clone(),
            damping: f.damping.clone(),
        }),
        _ => Err((
            "robot.flexible".into(),
            "needs either file = \"...json\" or stiffness = [...] and motor_inertia = [...] \
             (damping optional), not both"
                .into(),
        )),
    }
}

/// The armature `a` must fit the rigid-body block (one finite value ≥ 0 per joint).
fn check_armature(
    field: &str,
    source: &str,
    rigid: &RobotModel<Dyn>,
    a: &[f64],
) -> Result<(), Refusal> {
    RigidBodyBlock::new(rigid.clone())
        .with_armature(a)
        .map(|_| ())
        .map_err(|e| (field.to_owned(), format!("{source}: {e}")))
}

/// The armature as a vector (for tests and reports).
pub fn armature_vector(r: &ResolvedRobot) -> Option<DVector<f64>> {
    r.armature.as_deref().map(DVector::from_column_slice)
}

/// `path` as seen from the working directory, for a path written in a file in `dir`.
pub(crate) fn rebased(dir: &Path, path: &str) -> String {
    if dir.as_os_str().is_empty() || Path::new(path).is_absolute() {
        path.to_owned()
    } else {
        dir.join(path).display().to_string()
    }
}

/// Rewrites the robot's file paths in the TOML table of a file in `dir` (see [`rebased`]).
pub(crate) fn rebase_table(table: &mut toml::Table, dir: &Path) {
    let Some(toml::Value::Table(robot)) = table.get_mut("robot") else {
        return;
    };
    if let Some(toml::Value::String(p)) = robot.get_mut("urdf") {
        *p = rebased(dir, p);
    }
    for key in ["flexible", "armature"] {
        if let Some(toml::Value::Table(t)) = robot.get_mut(key)
            && let Some(toml::Value::String(p)) = t.get_mut("file")
        {
            *p = rebased(dir, p);
        }
    }
}

/// Rewrites the robot's file paths of a scenario read from a file in `dir`.
pub(crate) fn rebase_spec(spec: &mut RobotSpec, dir: &Path) {
    if let Some(p) = &mut spec.urdf {
        *p = rebased(dir, p);
    }
    if let Some(p) = spec.flexible.as_mut().and_then(|f| f.file.as_mut()) {
        *p = rebased(dir, p);
    }
    if let Some(p) = spec.armature.as_mut().and_then(|a| a.file.as_mut()) {
        *p = rebased(dir, p);
    }
}
