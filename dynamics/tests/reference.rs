//! Agreement with Pinocchio (the committed JSON fixtures of `tools/pinocchio_reference.py`) to
//! 1e-9, relative to the value's magnitude or absolute for values below 1.
//!
//! Every `fixtures/*.json` present is checked, through both the `Dyn` and a `Const<N>` model.
//! Joints are matched by name, so Pinocchio's joint order may differ from ours.

use nalgebra::{Const, Dim, Dyn, OVector};
use phorce_dynamics::{
    DynamicsError, JointAllocator, RobotData, RobotModel,
    algorithms::{self, ReferenceFrame},
    urdf,
};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
struct Fixture {
    urdf: String,
    frame: String,
    gravity: [f64; 3],
    joint_names: Vec<String>,
    samples: Vec<Sample>,
}

#[derive(Deserialize)]
struct Sample {
    input: Input,
    expected: Expected,
}

#[derive(Deserialize)]
struct Input {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
}

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct Expected {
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

const TOL: f64 = 1e-9;

fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn fixtures() -> Vec<(String, Fixture)> {
    let mut out = Vec::new();
    let mut entries: Vec<_> = std::fs::read_dir(fixtures_dir())
        .expect("fixtures directory")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    entries.sort();
    for path in entries {
        let text = std::fs::read_to_string(&path).unwrap();
        let fixture: Fixture =
            serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        out.push((
            path.file_stem().unwrap().to_string_lossy().into_owned(),
            fixture,
        ));
    }
    out
}

struct Checker<'a> {
    name: &'a str,
    sample: usize,
    worst: f64,
}

/// Error relative to the value's magnitude, or absolute for values below 1.
fn scaled_error(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs().max(1.0)
}

impl Checker<'_> {
    fn close(&mut self, what: &str, got: f64, want: f64) {
        let err = scaled_error(got, want);
        self.worst = self.worst.max(err);
        assert!(
            err <= TOL,
            "{} sample {}: {what}: got {got:.17e}, Pinocchio {want:.17e} (scaled error {err:.2e})",
            self.name,
            self.sample
        );
    }
}

/// `perm[k]` = our coordinate index of the fixture's joint `k`.
fn permutation<D: Dim>(model: &RobotModel<D>, names: &[String]) -> Vec<usize> {
    assert_eq!(names.len(), model.nv(), "joint count");
    names
        .iter()
        .map(|n| {
            model
                .joint_index(n)
                .unwrap_or_else(|| panic!("fixture joint {n} not in model"))
        })
        .collect()
}

fn to_ours<D: Dim>(model: &RobotModel<D>, perm: &[usize], x: &[f64]) -> OVector<f64, D>
where
    nalgebra::DefaultAllocator: JointAllocator<D>,
{
    let mut v = OVector::<f64, D>::zeros_generic(model.dim(), nalgebra::U1);
    for (k, &i) in perm.iter().enumerate() {
        v[i] = x[k];
    }
    v
}

fn check_model<D: Dim>(
    name: &str,
    fixture: &Fixture,
    model: &RobotModel<D>,
) -> Result<f64, DynamicsError>
where
    nalgebra::DefaultAllocator: JointAllocator<D>,
{
    assert_eq!(model.gravity().as_slice(), &fixture.gravity);
    let perm = permutation(model, &fixture.joint_names);
    let frame = model.frame_id(&fixture.frame)?;
    let mut data = RobotData::new(model);
    let mut worst: f64 = 0.0;
    for (s, sample) in fixture.samples.iter().enumerate() {
        let mut ck = Checker {
            name,
            sample: s,
            worst: 0.0,
        };
        let q = to_ours(model, &perm, &sample.input.q);
        let qd = to_ours(model, &perm, &sample.input.qd);
        let qdd = to_ours(model, &perm, &sample.input.qdd);
        let tau_in = to_ours(model, &perm, &sample.input.tau);
        let e = &sample.expected;
        let vec_check = |ck: &mut Checker<'_>, what: &str, got: &OVector<f64, D>, want: &[f64]| {
            for (k, &i) in perm.iter().enumerate() {
                ck.close(
                    &format!("{what}[{}]", fixture.joint_names[k]),
                    got[i],
                    want[k],
                );
            }
        };
        let mass = algorithms::crba(model, &mut data, &q)?.clone();
        for (a, &i) in perm.iter().enumerate() {
            for (b, &j) in perm.iter().enumerate() {
                ck.close(&format!("M[{a}][{b}]"), mass[(i, j)], e.M[a][b]);
            }
        }
        let cm = algorithms::coriolis_matrix(model, &mut data, &q, &qd)?.clone();
        for (a, &i) in perm.iter().enumerate() {
            for (b, &j) in perm.iter().enumerate() {
                ck.close(&format!("C[{a}][{b}]"), cm[(i, j)], e.C[a][b]);
            }
        }
        let g = algorithms::gravity(model, &mut data, &q)?.clone();
        vec_check(&mut ck, "g", &g, &e.g);
        let nle = algorithms::nonlinear_effects(model, &mut data, &q, &qd)?.clone();
        vec_check(&mut ck, "c", &(nle - &g), &e.c);
        let tau = algorithms::rnea(model, &mut data, &q, &qd, &qdd)?.clone();
        vec_check(&mut ck, "tau", &tau, &e.tau);
        let ddq = algorithms::aba(model, &mut data, &q, &qd, &tau_in)?.clone();
        vec_check(&mut ck, "qdd", &ddq, &e.qdd);
        let jac =
            algorithms::frame_jacobian(model, &mut data, &q, frame, ReferenceFrame::WorldAligned)?
                .clone();
        for r in 0..6 {
            for (k, &i) in perm.iter().enumerate() {
                ck.close(&format!("J[{r}][{k}]"), jac[(r, i)], e.J[r][k]);
            }
        }
        algorithms::forward_kinematics(model, &mut data, &q)?;
        let x = data.frame_placement(frame);
        for r in 0..3 {
            ck.close(&format!("p[{r}]"), x.translation[r], e.p[r]);
            for c in 0..3 {
                ck.close(&format!("R[{r}][{c}]"), x.rotation[(r, c)], e.R[r][c]);
            }
        }
        worst = worst.max(ck.worst);
    }
    Ok(worst)
}

fn urdf_path(fixture: &Fixture) -> PathBuf {
    fixtures_dir().join(&fixture.urdf)
}

fn check_const<const N: usize>(name: &str, fixture: &Fixture) -> f64 {
    let model = urdf::load_file::<Const<N>>(urdf_path(fixture)).unwrap();
    check_model(name, fixture, &model).unwrap()
}

#[test]
fn all_fixtures_agree_with_pinocchio_dyn_and_const() {
    let all = fixtures();
    assert!(
        all.len() >= 2,
        "expected at least two reference fixtures, found {}",
        all.len()
    );
    for (name, fixture) in &all {
        let model = urdf::load_file::<Dyn>(urdf_path(fixture)).unwrap();
        let worst_dyn = check_model(name, fixture, &model).unwrap();
        let worst_const = match model.nv() {
            6 => check_const::<6>(name, fixture),
            7 => check_const::<7>(name, fixture),
            n => panic!("{name}: add a Const<{n}> arm to this test"),
        };
        println!(
            "{name}: {} samples, worst scaled error Dyn {worst_dyn:.2e}, Const {worst_const:.2e}",
            fixture.samples.len()
        );
    }
}

#[test]
fn a_wrong_answer_is_detected() {
    // The comparison must be able to fail: a 1e-7 relative error in M[0][0], or an absolute
    // 2e-9 error on a small value, is over the tolerance.
    let (_, fixture) = fixtures().into_iter().next().unwrap();
    let want = fixture.samples[0].expected.M[0][0];
    assert!(scaled_error(want * (1.0 + 1e-7), want) > TOL);
    assert!(scaled_error(1e-3 + 2e-9, 1e-3) > TOL);
    assert!(scaled_error(1e-3 + 5e-10, 1e-3) <= TOL);
}

#[test]
fn the_lwr3_fixture_was_generated_from_the_shipped_model() {
    let fixture = fixtures_dir().join("urdf/lwr3.urdf");
    if !fixture.exists() {
        return;
    }
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/lwr3.urdf");
    assert_eq!(
        std::fs::read_to_string(shipped).unwrap(),
        std::fs::read_to_string(fixture).unwrap(),
        "models/lwr3.urdf changed: regenerate the fixture (tools/pinocchio_reference.py lwr3)"
    );
}
