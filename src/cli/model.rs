//! `phorce model URDF [--ee FRAME] [--samples FILE]`: summary of a robot model, or its
//! dynamics quantities at given samples as JSON.

use super::CliError;
use nalgebra::{DMatrix, DVector, Dyn};
use phorce_dynamics::{
    DynamicsError, FrameId, FrameKind, JointKind, RobotData, RobotModel,
    algorithms::{self, ReferenceFrame},
    urdf,
};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `phorce model`.
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// The URDF file of the robot.
    pub urdf: PathBuf,
    /// The frame whose pose and Jacobian are reported (a link or fixed-joint frame; default:
    /// the last frame of the description in depth-first order).
    #[arg(long)]
    pub ee: Option<String>,
    /// A JSON array of samples `{"q": [...], "qd": [...], "qdd": [...], "tau": [...]}`.
    #[arg(long)]
    pub samples: Option<PathBuf>,
}

/// Runs `phorce model`.
///
/// Without `--samples`: prints a summary (DOF, joints in coordinate order, frames, total mass).
/// With `--samples FILE`: prints a JSON array with, per sample, `M`, `g`, `c` (= C(q, q̇)q̇),
/// `C`, `tau` (RNEA at q, qd, qdd), `qdd` (ABA at q, qd, tau), `p`, `R` (pose of the frame in
/// the world frame) and `J` (6×n, world-aligned, linear rows first); gravity (0, 0, −9.81).
pub fn run(args: &ModelArgs) -> Result<(), CliError> {
    let model = urdf::load_file::<Dyn>(&args.urdf).map_err(bad)?;
    if model.nv() == 0 && args.samples.is_some() {
        return Err(CliError::BadInput(format!(
            "{}: the robot has no movable joints",
            args.urdf.display()
        )));
    }
    let frame = match &args.ee {
        Some(name) => model
            .frame_id(name)
            .map_err(|e| bad(e).prefixed(&format!("{} (--ee)", args.urdf.display())))?,
        None => model
            .frame_id(&model.frames()[model.frames().len() - 1].name)
            .map_err(bad)?,
    };
    match &args.samples {
        None => {
            super::output::text(&summary(&model, args, frame).map_err(failed)?);
            Ok(())
        }
        Some(path) => {
            let text = crate::scenario::read_text(path, MAX_SAMPLES_BYTES).map_err(|e| {
                CliError::BadInput(format!("cannot read samples {}: {e}", path.display()))
            })?;
            let json = samples_json(&model, frame, &text)
                .map_err(|e| e.prefixed(&path.display().to_string()))?;
            crate::say!("{json}");
            Ok(())
        }
    }
}

/// Evaluates the samples of `text` (a JSON array of `{"q", "qd", "qdd", "tau"}` objects) on
/// `model` at `frame` and returns the pretty-printed JSON output of `phorce model --samples`.
///
/// # Errors
/// [`CliError::BadInput`] for malformed JSON (with line and column) or wrong sample sizes
/// (naming the sample and the field, with expected and found sizes).
pub fn samples_json(
    model: &RobotModel<Dyn>,
    frame: FrameId,
    text: &str,
) -> Result<String, CliError> {
    let samples: Vec<SampleIn> = serde_json::from_str(text).map_err(|e| {
        CliError::BadInput(format!(
            "expected a JSON array of {{\"q\", \"qd\", \"qdd\", \"tau\"}} objects: {e}"
        ))
    })?;
    let out = evaluate(model, frame, &samples)?;
    serde_json::to_string_pretty(&out).map_err(|e| CliError::Internal(e.to_string()))
}

fn bad(e: DynamicsError) -> CliError {
    CliError::BadInput(e.to_string())
}

fn failed(e: std::fmt::Error) -> CliError {
    CliError::Internal(e.to_string())
}

/// The largest samples file read \[bytes\] (64 MiB, about 10⁵ samples of a 7-DOF robot).
pub const MAX_SAMPLES_BYTES: u64 = 64 << 20;

fn summary(
    model: &RobotModel<Dyn>,
    args: &ModelArgs,
    frame: FrameId,
) -> Result<String, std::fmt::Error> {
    let mut s = String::new();
    writeln!(s, "robot: {} ({})", model.name(), args.urdf.display())?;
    writeln!(
        s,
        "degrees of freedom: {} (nq = {}, nv = {})",
        model.nv(),
        model.nq(),
        model.nv()
    )?;
    writeln!(
        s,
        "joints, in coordinate order (depth-first from the root, children in document order):"
    )?;
    for (i, body) in model.bodies().iter().enumerate() {
        let j = &body.joint;
        let kind = match j.kind {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        };
        let parent = match body.parent {
            Some(p) => model.bodies()[p].link.as_str(),
            None => model.frames()[0].name.as_str(),
        };
        let limits = if j.lower.is_finite() || j.upper.is_finite() {
            format!("limits [{}, {}]", j.lower, j.upper)
        } else {
            "no limits".to_owned()
        };
        writeln!(
            s,
            "  {i:>2}  {:<24} {kind:<9} axis ({:.4}, {:.4}, {:.4})  {parent} -> {}  {limits}",
            j.name, j.axis.x, j.axis.y, j.axis.z, body.link
        )?;
    }
    writeln!(s, "frames ({}):", model.frames().len())?;
    for f in model.frames() {
        let kind = match f.kind {
            FrameKind::Link => "link",
            FrameKind::FixedJoint => "fixed joint",
            FrameKind::Joint => "joint",
        };
        let on = match f.body {
            Some(b) => format!("on body of {}", model.bodies()[b].joint.name),
            None => "on the fixed base".to_owned(),
        };
        writeln!(s, "  {:<28} {kind:<11} {on}", f.name)?;
    }
    writeln!(
        s,
        "total mass: {:.4} kg (moving bodies; links fixed to the base are not counted)",
        model.total_mass()
    )?;
    let mut data = RobotData::new(model);
    let q = DVector::zeros(model.nq());
    if algorithms::forward_kinematics(model, &mut data, &q).is_ok() {
        let p = data.frame_placement(frame).translation;
        writeln!(
            s,
            "frame {} at q = 0: p = ({:.4}, {:.4}, {:.4}) m",
            model.frames()[frame.index()].name,
            p.x,
            p.y,
            p.z
        )?;
    }
    Ok(s)
}

#[derive(Debug, Deserialize)]
struct SampleIn {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
}

#[derive(Debug, Serialize)]
#[allow(non_snake_case)]
struct SampleOut {
    M: Vec<Vec<f64>>,
    g: Vec<f64>,
    c: Vec<f64>,
    C: Vec<Vec<f64>>,
    tau: Vec<f64>,
    qdd: Vec<f64>,
    p: Vec<f64>,
    R: Vec<Vec<f64>>,
    J: Vec<Vec<f64>>,
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

fn evaluate(
    model: &RobotModel<Dyn>,
    frame: FrameId,
    samples: &[SampleIn],
) -> Result<Vec<SampleOut>, CliError> {
    let mut data = RobotData::new(model);
    let mut out = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        let at = |e: DynamicsError| CliError::BadInput(format!("sample {k}: {e}"));
        let q = DVector::from_column_slice(&s.q);
        let qd = DVector::from_column_slice(&s.qd);
        let qdd = DVector::from_column_slice(&s.qdd);
        let tau_in = DVector::from_column_slice(&s.tau);
        // Check every size up front so that the error names the first wrong field.
        let check = |name: &'static str, found: usize| {
            if found == model.nv() {
                Ok(())
            } else {
                Err(at(DynamicsError::WrongSize {
                    argument: name,
                    dimension: if name == "q" { "nq" } else { "nv" },
                    expected: model.nv(),
                    found,
                }))
            }
        };
        check("q", q.len())?;
        check("qd", qd.len())?;
        check("qdd", qdd.len())?;
        check("tau", tau_in.len())?;
        let mass = algorithms::crba(model, &mut data, &q).map_err(at)?.clone();
        let coriolis = algorithms::coriolis_matrix(model, &mut data, &q, &qd)
            .map_err(at)?
            .clone();
        let g = algorithms::gravity(model, &mut data, &q)
            .map_err(at)?
            .clone();
        let nle = algorithms::nonlinear_effects(model, &mut data, &q, &qd)
            .map_err(at)?
            .clone();
        let tau = algorithms::rnea(model, &mut data, &q, &qd, &qdd)
            .map_err(at)?
            .clone();
        let ddq = algorithms::aba(model, &mut data, &q, &qd, &tau_in)
            .map_err(at)?
            .clone();
        let jac =
            algorithms::frame_jacobian(model, &mut data, &q, frame, ReferenceFrame::WorldAligned)
                .map_err(at)?
                .clone();
        let x = *data.frame_placement(frame);
        let jac_rows = (0..6)
            .map(|r| jac.row(r).iter().copied().collect())
            .collect();
        out.push(SampleOut {
            M: rows(&mass),
            g: g.iter().copied().collect(),
            c: (nle - &g).iter().copied().collect(),
            C: rows(&coriolis),
            tau: tau.iter().copied().collect(),
            qdd: ddq.iter().copied().collect(),
            p: x.translation.iter().copied().collect(),
            R: (0..3)
                .map(|r| (0..3).map(|c| x.rotation[(r, c)]).collect())
                .collect(),
            J: jac_rows,
        });
    }
    Ok(out)
}
