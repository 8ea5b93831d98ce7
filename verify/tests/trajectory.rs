//! Trajectory audits of recorded simulations: the exact discrete balance of a sampled block,
//! the recorder's errors.

mod common;

use common::{HandDamper, environment};
use phorce_core::block::Block;
use phorce_core::integrators::{ImplicitMidpoint, Rk4};
use phorce_core::port::{Causality, PortSpec, Scalar};
use phorce_core::sampled::{DiscreteBlock, Sampled};
use phorce_core::simulation::Simulation;
use phorce_verify::recorder::Recorder;
use phorce_verify::trajectory::{
    DEFAULT_DISCRETE_TOLERANCE, DEFAULT_TOLERANCE, audit_discrete, audit_series, discrete_samples,
};
use phorce_verify::{Verdict, VerifyError};

struct Accumulator {
    leak: f64,
    ports: Vec<PortSpec>,
}

impl DiscreteBlock for Accumulator {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, x: &[f64]) -> f64 {
        x[0]
    }
    fn update(&self, _t: f64, x: &mut [f64], u: &[f64], exchanged: f64, y: &mut [f64]) {
        x[0] += exchanged + self.leak;
        y[0] = 0.5 * u[0];
    }
}

fn run(leak: f64) -> Recorder<Sampled<Accumulator>, Rk4> {
    let law = Accumulator {
        leak,
        ports: vec![PortSpec::of::<Scalar>("v", 1, Causality::FlowIn)],
    };
    let s = Sampled::try_new(law, 1e-2).unwrap();
    let x0 = s.initial_state(&[1.0]);
    let sim = Simulation::new(s, Rk4::default(), 1e-3, &x0).unwrap();
    let mut rec = Recorder::new(sim, 501);
    for k in 0..500 {
        let v = (k as f64 * 0.013).sin();
        rec.simulation_mut().set_input(&[v]).unwrap();
        rec.step().unwrap();
    }
    rec
}

#[test]
fn sampled_block_exact_discrete_balance() {
    let rec = run(0.0);
    let series = rec.series("system").unwrap();
    let samples = discrete_samples(&series, 10).unwrap();
    assert_eq!(samples.len(), 51);
    let r = audit_discrete("accumulator", &samples, DEFAULT_DISCRETE_TOLERANCE).unwrap();
    assert!(r.verdict.is_pass(), "{r}");
    // Lossless: the margins are round-off.
    assert!(r.final_margin.abs() < 1e-12, "{r}");

    // 1 µJ created per update is found in every interval.
    let rec = run(1e-6);
    let samples = discrete_samples(&rec.series("system").unwrap(), 10).unwrap();
    let r = audit_discrete("leaky accumulator", &samples, DEFAULT_DISCRETE_TOLERANCE).unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    // Every sample interval holds one update (the first at t = 0, after the initial sample).
    assert_eq!(r.violations, 50, "{r}");
    let w = r.worst.unwrap();
    assert!((w.margin + 1e-6).abs() < 1e-12, "{r}");
    // The continuous-time audit of the same run sees the leak as negative dissipation.
    let c = audit_series(
        &rec.series("system").unwrap(),
        phorce_verify::Tolerance::new(1e-9, 1e-12),
    )
    .unwrap();
    assert_eq!(c.verdict, Verdict::Violation, "{c}");
}

#[test]
fn recorder_errors_name_the_problem() {
    let env = environment(1.0, 10.0, HandDamper::correct(0.1));
    let sim = Simulation::new(env, ImplicitMidpoint::default(), 1e-2, &[0.0, 0.1]).unwrap();
    let mut rec = Recorder::new(sim, 3);
    rec.step().unwrap();
    rec.step().unwrap();
    assert_eq!(rec.step(), Err(VerifyError::RecorderFull { capacity: 3 }));
    assert_eq!(rec.len(), 3);
    let e = rec.series("wall").unwrap_err();
    assert_eq!(
        e.to_string(),
        "no ledger row `wall`; the rows are: mass, spring, damper, contact"
    );
    assert!(rec.group("nothing", &[]).is_err());
    let reports = rec.audit_blocks(DEFAULT_TOLERANCE).unwrap();
    assert_eq!(reports.len(), 4);
    assert!(reports.iter().all(|r| r.verdict.is_pass()));
    assert_eq!(rec.simulation().system().state_dim(), 2);
}
