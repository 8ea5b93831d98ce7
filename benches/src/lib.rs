//! # phorce-benches
//!
//! Criterion benchmarks of phorce's inner loop and dynamics. The benches live in
//! `benches/benches/` (`dynamics`, `control`, `core`); this library holds what they share, so
//! that every fixture is built once, outside the timed closures:
//!
//! - [`SplitMix64`]: a tiny seeded generator, so every run times the same inputs;
//! - [`Robot`]: the two 7-DOF arms benchmarked (KUKA LWR III of `models/`, and the Franka Panda
//!   of Pinocchio's benchmark, copied to `benches/fixtures/`), loaded at `Const<7>` or `Dyn`;
//! - [`Inputs`]: 1024 seeded `(q, q̇, q̈, τ)` samples, cycled through by [`Cycle`] exactly as
//!   the Pinocchio benchmark cycles through its 1024 inputs;
//! - [`tick`]: the compositions that are timed as a whole (the Pinocchio-comparable "impedance
//!   tick", the rigid and flexible Cartesian impedance controller ticks). The plant is the
//!   scenario runner's, `phorce::runner::diagram::PlantDiagram` (a dev-dependency).
//!
//! Names follow `<crate>/<what>/<robot>/<const|dyn>`; see `benches/README.md` for the figures,
//! the machine and the commands.

pub mod tick;

use nalgebra::{DefaultAllocator, Dim, OVector, U1};
use phorce_dynamics::{FlexibleJointModel, JointAllocator, RobotModel, urdf};
use std::path::PathBuf;

/// Number of seeded input samples per robot (a power of two, as in the Pinocchio benchmark).
pub const INPUTS: usize = 1024;

/// Seed of every input set (one generator per robot and purpose, all derived from it).
pub const SEED: u64 = 0x5eed_0f94_07ce;

/// The seeded generator of the fixtures (SplitMix64, shared with the fault injector).
pub use phorce_core::rng::SplitMix64;

/// A cyclic index over [`INPUTS`] samples: one increment and one mask per call, so the cost it
/// adds inside a timed closure is a cycle or two (as in the Pinocchio benchmark's
/// `i & (NIN - 1)`).
#[derive(Debug, Clone, Default)]
pub struct Cycle(usize);

impl Cycle {
    /// The next index in `0..INPUTS`.
    #[inline(always)]
    pub fn next_index(&mut self) -> usize {
        self.0 = (self.0 + 1) & (INPUTS - 1);
        self.0
    }
}

/// The two 7-DOF arms of the benches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Robot {
    /// KUKA LWR III, `models/lwr3.urdf` (end-effector frame `lwr3_ee`), with the flexible-joint
    /// parameters of `models/lwr3_flexible.json`.
    Lwr3,
    /// Franka Emika Panda with the fingers fixed, `benches/fixtures/panda_arm_fingers_fixed.urdf`
    /// (a copy of the Pinocchio benchmark's model; end-effector frame `panda_hand_tcp`).
    Panda,
}

impl Robot {
    /// Both robots, in the order of the tables.
    pub const ALL: [Robot; 2] = [Robot::Lwr3, Robot::Panda];

    /// The robot's name in bench ids.
    pub fn name(self) -> &'static str {
        match self {
            Robot::Lwr3 => "lwr3",
            Robot::Panda => "panda",
        }
    }

    /// The URDF file.
    pub fn urdf_path(self) -> PathBuf {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        match self {
            Robot::Lwr3 => root.join("../models/lwr3.urdf"),
            Robot::Panda => root.join("fixtures/panda_arm_fingers_fixed.urdf"),
        }
    }

    /// The end-effector (impedance) frame.
    pub fn ee_frame(self) -> &'static str {
        match self {
            Robot::Lwr3 => "lwr3_ee",
            Robot::Panda => "panda_hand_tcp",
        }
    }

    /// Loads the model at dimension `D` (`Const<7>` or `Dyn`).
    ///
    /// # Panics
    ///
    /// If the URDF cannot be loaded (a broken fixture is a setup error of the benches).
    pub fn model<D: Dim>(self) -> RobotModel<D>
    where
        DefaultAllocator: JointAllocator<D>,
    {
        let path = self.urdf_path();
        urdf::load_file::<D>(&path)
            .unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display()))
    }

    /// The flexible-joint model: LWR III with `models/lwr3_flexible.json`; the Panda (for which
    /// no elasticity data is shipped) with the same per-joint stiffness, motor inertia and
    /// damping by joint index.
    ///
    /// # Panics
    ///
    /// If the model or the parameters cannot be loaded.
    pub fn flexible_model<D: Dim>(self) -> FlexibleJointModel<D>
    where
        DefaultAllocator: JointAllocator<D>,
    {
        let json_path =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/lwr3_flexible.json");
        let json = std::fs::read_to_string(&json_path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", json_path.display()));
        let lwr3 = FlexibleJointModel::from_json_str(Robot::Lwr3.model::<D>(), &json)
            .unwrap_or_else(|e| panic!("bad {}: {e}", json_path.display()));
        match self {
            Robot::Lwr3 => lwr3,
            Robot::Panda => {
                let damping = lwr3
                    .damping()
                    .cloned()
                    .expect("lwr3_flexible.json has damping");
                FlexibleJointModel::try_new(
                    self.model::<D>(),
                    lwr3.stiffness().clone(),
                    lwr3.motor_inertia().clone(),
                )
                .and_then(|m| m.with_damping(damping))
                .unwrap_or_else(|e| panic!("panda flexible model: {e}"))
            }
        }
    }
}

/// [`INPUTS`] seeded samples of joint positions (uniform within the joint limits, `[−π, π]`
/// for unlimited joints), velocities and accelerations (uniform in `[−2, 2]`) and torques
/// (uniform in `[−20, 20]` N·m), the ranges of the Pinocchio benchmark except for the torques
/// (the model does not keep effort limits; ABA's cost does not depend on the values).
#[derive(Debug, Clone)]
pub struct Inputs<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// Joint positions.
    pub q: Vec<OVector<f64, D>>,
    /// Joint velocities.
    pub v: Vec<OVector<f64, D>>,
    /// Joint accelerations.
    pub a: Vec<OVector<f64, D>>,
    /// Joint torques.
    pub tau: Vec<OVector<f64, D>>,
}

impl<D: Dim> Inputs<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// Draws the samples for `model` from `seed`.
    pub fn new(model: &RobotModel<D>, seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed);
        let dim = model.dim();
        let limits: Vec<(f64, f64)> = model
            .bodies()
            .iter()
            .map(|b| {
                let (lo, hi) = (b.joint.lower, b.joint.upper);
                if lo.is_finite() && hi.is_finite() {
                    (lo, hi)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                }
            })
            .collect();
        let mut out = Self {
            q: Vec::with_capacity(INPUTS),
            v: Vec::with_capacity(INPUTS),
            a: Vec::with_capacity(INPUTS),
            tau: Vec::with_capacity(INPUTS),
        };
        for _ in 0..INPUTS {
            let q = OVector::from_iterator_generic(
                dim,
                U1,
                limits.iter().map(|&(lo, hi)| rng.uniform(lo, hi)),
            );
            let v = OVector::from_iterator_generic(
                dim,
                U1,
                limits.iter().map(|_| rng.uniform(-2.0, 2.0)),
            );
            let a = OVector::from_iterator_generic(
                dim,
                U1,
                limits.iter().map(|_| rng.uniform(-2.0, 2.0)),
            );
            let tau = OVector::from_iterator_generic(
                dim,
                U1,
                limits.iter().map(|_| rng.uniform(-20.0, 20.0)),
            );
            out.q.push(q);
            out.v.push(v);
            out.a.push(a);
            out.tau.push(tau);
        }
        out
    }
}

/// A smooth, closed, seeded joint trajectory of [`INPUTS`] samples at 1 kHz, the kind of
/// measurement stream a controller sees tick after tick (warm starts and the tank's booking
/// depend on it; random jumps would not be representative):
/// `θᵢ(t) = cᵢ + 0.1 sin(2π t / T + φᵢ)` rad with `T = 1.024 s` (one period over the samples),
/// `cᵢ` the middle of the joint range (0 if unlimited) and seeded phases `φᵢ`.
#[derive(Debug, Clone)]
pub struct Trajectory<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// Positions.
    pub position: Vec<OVector<f64, D>>,
    /// Velocities (the exact derivative, at most 0.62 rad/s).
    pub velocity: Vec<OVector<f64, D>>,
}

impl<D: Dim> Trajectory<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// The trajectory for `model`, phases from `seed`.
    pub fn new(model: &RobotModel<D>, seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed);
        let centre: Vec<f64> = model
            .bodies()
            .iter()
            .map(|b| {
                let (lo, hi) = (b.joint.lower, b.joint.upper);
                if lo.is_finite() && hi.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    0.0
                }
            })
            .collect();
        let phase: Vec<f64> = centre
            .iter()
            .map(|_| rng.uniform(0.0, std::f64::consts::TAU))
            .collect();
        let w = std::f64::consts::TAU / (INPUTS as f64 * 1e-3);
        let dim = model.dim();
        let at = |k: usize, derivative: bool| {
            let t = k as f64 * 1e-3;
            OVector::from_iterator_generic(
                dim,
                U1,
                centre.iter().zip(&phase).map(|(c, p)| {
                    if derivative {
                        0.1 * w * (w * t + p).cos()
                    } else {
                        c + 0.1 * (w * t + p).sin()
                    }
                }),
            )
        };
        Self {
            position: (0..INPUTS).map(|k| at(k, false)).collect(),
            velocity: (0..INPUTS).map(|k| at(k, true)).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Const, Dyn};

    #[test]
    fn generator_is_seeded_and_in_range() {
        let mut a = SplitMix64::new(7);
        let mut b = SplitMix64::new(7);
        for _ in 0..1000 {
            let x = a.uniform(-1.0, 3.0);
            assert_eq!(x, b.uniform(-1.0, 3.0));
            assert!((-1.0..3.0).contains(&x));
        }
        assert_ne!(SplitMix64::new(8).next_u64(), SplitMix64::new(7).next_u64());
    }

    #[test]
    fn cycle_wraps() {
        let mut c = Cycle::default();
        let seen: Vec<usize> = (0..INPUTS + 2).map(|_| c.next_index()).collect();
        assert_eq!(seen[INPUTS - 2], INPUTS - 1);
        assert_eq!(seen[INPUTS - 1], 0);
        assert!(seen.iter().all(|&i| i < INPUTS));
    }

    #[test]
    fn robots_load_at_both_dimensions_with_the_same_inputs() {
        for robot in Robot::ALL {
            let m7 = robot.model::<Const<7>>();
            let md = robot.model::<Dyn>();
            assert_eq!(md.nv(), 7);
            m7.frame_id(robot.ee_frame()).unwrap();
            let i7 = Inputs::new(&m7, SEED);
            let id = Inputs::new(&md, SEED);
            assert_eq!(i7.q[5].as_slice(), id.q[5].as_slice());
            for (k, b) in m7.bodies().iter().enumerate() {
                if b.joint.lower.is_finite() {
                    assert!(
                        i7.q.iter()
                            .all(|q| q[k] >= b.joint.lower && q[k] <= b.joint.upper)
                    );
                }
            }
            let _ = robot.flexible_model::<Const<7>>();
        }
    }
}
