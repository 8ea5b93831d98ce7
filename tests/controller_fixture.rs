//! The controller's recorded oracle (issue 14): every paper scenario's controller ticks, recorded
//! once at commit f7a4b46 (before the controller became a composition of blocks), replayed on
//! today's controller. The five runs with a tank were re-recorded for issue 16 (the sampled
//! tank pays what sampling creates), on the controller of main e0c614e, after
//! [`the_f7a4b46_tank_runs_differ_only_by_the_sampling_charge`] had shown that the f7a4b46
//! torques of those runs are reproduced to 2e-16 relative by today's controller with a tank
//! that is not charged for sampling: what moved is the sampling charge and nothing else. The
//! runs without a tank keep their f7a4b46 recording.
//!
//! **Recorder** (`record_controller_fixture`, ignored; run by hand with
//! `cargo test --release --test controller_fixture -- --ignored record`): runs each run of
//! [`RUNS`] through the scenario runner with [`run_observed`] and, for up to [`TICKS`] ticks,
//! rounds every controller input to `f32` (the fixture stays small), ticks a copy of the
//! run's controller on the rounded inputs, and stores the rounded inputs and the copy's torques
//! (`f64`). The oracle is the torque of the controller of that commit on exactly the stored
//! inputs; the replay needs no old code. Both read the scenario files as they were at that
//! commit, kept in `tests/fixtures/controller/scenarios/`.
//!
//! **Format** (`tests/fixtures/controller/<run>.bin`, little-endian): the magic `PHCTRL01`;
//! the run's name and its scenario file's name (each a `u32` length and UTF-8 bytes); the
//! tank's initial energy (`f64`, to rebuild the parameters with `setup::params`); the tick
//! count `n` (`u64`); one flag byte per input column (1: constant, stored once); the
//! [`INPUTS`] input columns (`f32`, `n` values or one); the seven torque columns (`f64`, `n`
//! values each).

use std::path::{Path, PathBuf};

use nalgebra::{Const, Isometry3, Quaternion, Translation3, UnitQuaternion, Vector6};
use phorce::control::blocks::TankBlock;
use phorce::control::{ControlledRobot, Measurement, Reference, UnifiedController, UnifiedState};
use phorce::runner::diagram::V7;
use phorce::runner::suite::specs;
use phorce::runner::{RunSpec, run_observed, setup};
use phorce::scenario::ScenarioFile;
use phorce::tanks::{
    AccelerationBound, DisplacementBound, SampledInput, SampledTank, SampledTankState, TankConfig,
    TickReport,
};
use std::sync::Arc;

/// Ticks recorded per run (the whole run if shorter).
const TICKS: usize = 10_000;
/// Input columns: `θ` (7), `θ̇` (7), `F_ext` (6), the set-point's translation (3) and
/// quaternion (`i, j, k, w`), `F_d` (6), `Ḟ_d` (6).
const INPUTS: usize = 39;
const MAGIC: &[u8; 8] = b"PHCTRL01";

/// The recorded runs: `(scenario file, run name)`. The main run of every paper scenario file,
/// and from Table II's matrix the wall-nominal situation for the two variants the other
/// files do not run (impedance only, force only).
const RUNS: [(&str, &str); 8] = [
    ("paper-sim-a.toml", "paper-sim-a"),
    ("paper-sim-b.toml", "paper-sim-b"),
    ("paper-sim-c.toml", "paper-sim-c"),
    ("contact-loss.toml", "contact-loss"),
    ("polishing.toml", "polishing"),
    ("unified-no-tank.toml", "unified-no-tank"),
    ("table-ii.toml", "table-ii/wall-nominal/impedance"),
    ("table-ii.toml", "table-ii/wall-nominal/force"),
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fixture_path(run: &str) -> PathBuf {
    root()
        .join("tests/fixtures/controller")
        .join(format!("{}.bin", run.replace('/', "--")))
}

/// The scenario file a fixture was recorded with: the copy of `scenarios/<file>` at f7a4b46 kept
/// beside the fixtures (`tests/fixtures/controller/scenarios/`), so that later changes of the
/// shipped scenarios (issue 15 moved Fig. 7 to the detach reading and the measured reserve)
/// do not change the oracle's parameters.
fn scenario(file: &str) -> ScenarioFile {
    ScenarioFile::load(
        &root()
            .join("tests/fixtures/controller/scenarios")
            .join(file),
    )
    .unwrap()
}

fn spec<'a>(s: &'a ScenarioFile, run: &str) -> RunSpec<'a> {
    specs(s)
        .into_iter()
        .find(|r| r.name == run)
        .unwrap_or_else(|| panic!("no run {run} in {}", s.name))
}

/// The controller of `spec` with the tank starting at `initial_energy`, as the runner builds it.
fn controller(spec: &RunSpec<'_>, initial_energy: f64) -> UnifiedController<Const<7>> {
    let s = spec.scenario;
    let (rigid, flexible) = setup::lwr3().unwrap();
    let robot = if s.robot.joints == phorce::scenario::schema::Joints::Flexible {
        ControlledRobot::Flexible(flexible)
    } else {
        ControlledRobot::Rigid(rigid)
    };
    let params = setup::params(s, spec.variant, spec.without_shaping, initial_energy);
    UnifiedController::try_new(robot, &s.robot.frame, params).unwrap()
}

/// One tick's inputs, as stored.
struct Inputs([f32; INPUTS]);

impl Inputs {
    fn of(m: &Measurement<'_, Const<7>>, r: &Reference) -> Self {
        let mut v = [0.0f32; INPUTS];
        let q = r.setpoint.rotation.quaternion().coords;
        let t = r.setpoint.translation.vector;
        let all = m
            .position
            .iter()
            .chain(m.velocity.iter())
            .chain(m.wrench.iter())
            .chain(t.iter())
            .chain(q.iter())
            .chain(r.wrench.iter())
            .chain(r.wrench_rate.iter());
        for (slot, x) in v.iter_mut().zip(all) {
            *slot = *x as f32;
        }
        Self(v)
    }

    /// The measurement's vectors and the reference, from the stored (rounded) values.
    fn decode(&self) -> (V7, V7, Vector6<f64>, Reference) {
        let f = |i: usize| f64::from(self.0[i]);
        let position = V7::from_fn(|i, _| f(i));
        let velocity = V7::from_fn(|i, _| f(7 + i));
        let wrench = Vector6::from_fn(|i, _| f(14 + i));
        let translation = Translation3::new(f(20), f(21), f(22));
        let rotation = UnitQuaternion::new_normalize(Quaternion::new(f(26), f(23), f(24), f(25)));
        let reference = Reference {
            setpoint: Isometry3::from_parts(translation, rotation),
            wrench: Vector6::from_fn(|i, _| f(27 + i)),
            wrench_rate: Vector6::from_fn(|i, _| f(33 + i)),
        };
        (position, velocity, wrench, reference)
    }
}

/// A recorded run.
struct Fixture {
    run: String,
    scenario: String,
    initial_energy: f64,
    inputs: Vec<Inputs>,
    torques: Vec<[f64; 7]>,
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, k: usize) -> &'a [u8] {
        let s = &self.bytes[self.at..self.at + k];
        self.at += k;
        s
    }

    fn array<const K: usize>(&mut self) -> [u8; K] {
        self.take(K).try_into().unwrap()
    }

    fn string(&mut self) -> String {
        let len = u32::from_le_bytes(self.array()) as usize;
        String::from_utf8(self.take(len).to_vec()).unwrap()
    }
}

fn put_str(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

impl Fixture {
    fn encode(&self) -> Vec<u8> {
        let n = self.inputs.len();
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        put_str(&mut out, &self.run);
        put_str(&mut out, &self.scenario);
        out.extend_from_slice(&self.initial_energy.to_le_bytes());
        out.extend_from_slice(&(n as u64).to_le_bytes());
        let constant: Vec<bool> = (0..INPUTS)
            .map(|c| {
                self.inputs
                    .iter()
                    .all(|i| i.0[c].to_bits() == self.inputs[0].0[c].to_bits())
            })
            .collect();
        out.extend(constant.iter().map(|&c| u8::from(c)));
        for c in 0..INPUTS {
            let take = if constant[c] { 1 } else { n };
            for i in &self.inputs[..take] {
                out.extend_from_slice(&i.0[c].to_le_bytes());
            }
        }
        for j in 0..7 {
            for t in &self.torques {
                out.extend_from_slice(&t[j].to_le_bytes());
            }
        }
        out
    }

    fn decode(bytes: &[u8]) -> Self {
        let mut r = Reader { bytes, at: 0 };
        assert_eq!(r.take(8), MAGIC, "not a controller fixture");
        let run = r.string();
        let scenario = r.string();
        let initial_energy = f64::from_le_bytes(r.array());
        let n = u64::from_le_bytes(r.array()) as usize;
        let constant: Vec<bool> = r.take(INPUTS).iter().map(|&b| b == 1).collect();
        let mut inputs: Vec<Inputs> = (0..n).map(|_| Inputs([0.0; INPUTS])).collect();
        for c in 0..INPUTS {
            if constant[c] {
                let v = f32::from_le_bytes(r.array());
                inputs.iter_mut().for_each(|i| i.0[c] = v);
            } else {
                for i in &mut inputs {
                    i.0[c] = f32::from_le_bytes(r.array());
                }
            }
        }
        let mut torques = vec![[0.0; 7]; n];
        for j in 0..7 {
            for t in &mut torques {
                t[j] = f64::from_le_bytes(r.array());
            }
        }
        let (at, bytes) = (r.at, r.bytes);
        assert_eq!(at, bytes.len(), "trailing bytes in the fixture of {run}");
        Self {
            run,
            scenario,
            initial_energy,
            inputs,
            torques,
        }
    }
}

/// Ticks `c` on the fixture's inputs, calling `check(k, τ)` after each tick.
fn replay(c: &UnifiedController<Const<7>>, inputs: &[Inputs], mut check: impl FnMut(usize, &V7)) {
    let mut state = UnifiedState::new(c);
    let mut tau = V7::zeros();
    for (k, i) in inputs.iter().enumerate() {
        let (position, velocity, wrench, reference) = i.decode();
        let m = Measurement {
            position: &position,
            velocity: &velocity,
            wrench: &wrench,
        };
        c.tick(&mut state, &m, &reference, &mut tau);
        check(k, &tau);
    }
}

#[test]
#[ignore = "writes the fixture; run by hand at the commit whose controller is the oracle"]
fn record_controller_fixture() {
    for (file, run) in RUNS {
        let s = scenario(file);
        let spec = spec(&s, run);
        let mut inputs = Vec::with_capacity(TICKS);
        let mut energy = None;
        run_observed(&spec, &mut |_| {}, &mut |c, m, r, _| {
            if inputs.len() < TICKS {
                energy.get_or_insert(c.params().tank.initial_energy);
                inputs.push(Inputs::of(m, r));
            }
        })
        .unwrap();
        let initial_energy = energy.unwrap();
        let c = controller(&spec, initial_energy);
        let mut torques = Vec::with_capacity(inputs.len());
        replay(&c, &inputs, |_, tau| {
            torques.push(core::array::from_fn(|j| tau[j]));
        });
        let fixture = Fixture {
            run: run.into(),
            scenario: file.into(),
            initial_energy,
            inputs,
            torques,
        };
        let path = fixture_path(run);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, fixture.encode()).unwrap();
        println!(
            "{run}: {} ticks -> {}",
            fixture.torques.len(),
            path.display()
        );
    }
}

/// The relative tolerance of the replay: the composed controller does the recorded
/// controller's arithmetic in another order (a few roundings of `~1e-16` each, amplified by
/// the Newton solve's condition and the damping design's eigen-decomposition at most a few
/// hundred times), measured against the largest torque of the tick.
const REL_TOL: f64 = 1e-12;

/// Replays one recorded run (`true` once compared).
fn check_fixture(path: &Path) -> bool {
    let f = Fixture::decode(&std::fs::read(path).unwrap());
    let s = scenario(&f.scenario);
    let spec = spec(&s, &f.run);
    let c = controller(&spec, f.initial_energy);
    assert_eq!(c.params().tank.initial_energy, f.initial_energy);
    let mut worst = 0.0f64;
    replay(&c, &f.inputs, |k, tau| {
        let want = V7::from(f.torques[k]);
        let scale = want.amax().max(1e-300);
        let err = (tau - want).amax() / scale;
        worst = worst.max(err);
        assert!(
            err <= REL_TOL,
            "{} tick {k}: torque {tau:?} against the recorded {want:?} (relative {err:e})",
            f.run
        );
    });
    println!(
        "{}: {} ticks, worst relative error {worst:e}",
        f.run,
        f.inputs.len()
    );
    true
}

/// The tank of `c` (its limits, bound, reserve factor, release and measured reserve, as
/// `UnifiedController::try_new` builds it) swapped for one that is never charged for
/// sampling: the sampled tank as it was before issue 16 made it pay what sampling creates.
#[derive(Debug)]
struct NoSamplingCharge(SampledTank<Const<7>>);

impl NoSamplingCharge {
    fn of(c: &UnifiedController<Const<7>>) -> Self {
        let t = c.params().tank;
        let bound =
            DisplacementBound::from_flow_limits(V7::repeat(t.max_joint_speed), c.period()).unwrap();
        let mut tank = SampledTank::try_new(*c.tank_config(), bound, t.reserve_factor)
            .unwrap()
            .with_release(t.release);
        if let Some(a) = t.max_joint_acceleration {
            tank = tank
                .with_measured_reserve(
                    AccelerationBound::try_new(V7::repeat(a), c.period()).unwrap(),
                )
                .unwrap();
        }
        Self(tank)
    }
}

impl TankBlock<Const<7>> for NoSamplingCharge {
    fn name(&self) -> &'static str {
        "no-sampling-charge"
    }

    fn config(&self) -> &TankConfig {
        self.0.config()
    }

    fn initial_state(&self) -> SampledTankState<Const<7>> {
        self.0.initial_state()
    }

    fn tick(
        &self,
        state: &mut SampledTankState<Const<7>>,
        input: &SampledInput<'_, Const<7>>,
        flow: Option<&V7>,
    ) -> TickReport {
        let input = SampledInput {
            sampling: 0.0,
            ..*input
        };
        match flow {
            Some(f) => self.0.tick_with_flow(state, &input, f),
            None => self.0.tick(state, &input),
        }
    }
}

/// How the tank runs' oracle was checked before it was re-recorded (issue 16): the f7a4b46
/// recording of a tank run, replayed on today's controller with its tank swapped for
/// [`NoSamplingCharge`], must match to [`REL_TOL`]; then everything that moved in those runs
/// is the sampling charge. Reads the old recording from `PHORCE_F7A4B46_FIXTURES` (a
/// directory of the `.bin` files as committed in b75f8f5, e.g. `git show
/// b75f8f5:tests/fixtures/controller/paper-sim-a.bin`); ignored, run by hand. Measured
/// (issue 16): worst relative errors 3.3e-19 (paper-sim-a, -b), 5.2e-18 (-c), 1.8e-16
/// (contact-loss), 1.7e-16 (polishing).
#[test]
#[ignore = "needs the f7a4b46 recordings (PHORCE_F7A4B46_FIXTURES); run by hand before re-recording"]
fn the_f7a4b46_tank_runs_differ_only_by_the_sampling_charge() {
    let dir = PathBuf::from(std::env::var_os("PHORCE_F7A4B46_FIXTURES").unwrap());
    for (_, run) in RUNS {
        let path = dir.join(format!("{}.bin", run.replace('/', "--")));
        let f = Fixture::decode(&std::fs::read(&path).unwrap());
        let s = scenario(&f.scenario);
        let spec = spec(&s, &f.run);
        if !spec.variant.has_tank() {
            continue;
        }
        let c = controller(&spec, f.initial_energy);
        let c = {
            let t = NoSamplingCharge::of(&c);
            c.with_tank(Arc::new(t)).unwrap()
        };
        let mut worst = 0.0f64;
        replay(&c, &f.inputs, |k, tau| {
            let want = V7::from(f.torques[k]);
            let err = (tau - want).amax() / want.amax().max(1e-300);
            worst = worst.max(err);
            assert!(err <= REL_TOL, "{} tick {k}: relative {err:e}", f.run);
        });
        println!(
            "{}: {} ticks without the sampling charge, worst relative error {worst:e}",
            f.run,
            f.inputs.len()
        );
    }
}

#[test]
fn the_controller_reproduces_the_recorded_torques_of_every_paper_scenario() {
    let compared = RUNS
        .iter()
        .filter(|(_, run)| check_fixture(&fixture_path(run)))
        .count();
    assert_eq!(compared, RUNS.len(), "runs replayed");
}
