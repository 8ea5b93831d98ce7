//! Property tests of phorce-core: the power balance of port-Hamiltonian blocks, power
//! conservation of every Dirac structure, and storage additivity of composites.

mod common;

use common::LinearPh;
use nalgebra::{Const, DMatrix, Matrix6x3, SMatrix, Vector3, Vector6};
use phorce_core::block::Block;
use phorce_core::diagram::{DiagramBuilder, Modulation};
use phorce_core::dirac::{Feedback, Gyrator, Sign, Transformer};
use phorce_core::port::{Cartesian, Effort, Flow, Joint, Scalar, power};
use phorce_core::primitives::{Damper, Mass, Spring};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_0001),
        ..Config::default()
    }
}

fn matrix(rows: usize, cols: usize) -> impl Strategy<Value = DMatrix<f64>> {
    prop::collection::vec(-2.0..2.0f64, rows * cols)
        .prop_map(move |v| DMatrix::from_vec(rows, cols, v))
}

fn vector(n: usize, scale: f64) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-scale..scale, n)
}

/// A random linear PH block with its state and input.
fn linear_ph() -> impl Strategy<Value = (LinearPh, Vec<f64>, Vec<f64>)> {
    (1usize..6, 1usize..4).prop_flat_map(|(n, m)| {
        (
            matrix(n, n),
            matrix(n, n),
            matrix(n, n),
            matrix(n, m),
            vector(n, 3.0),
            vector(m, 3.0),
        )
            .prop_map(|(a, b, c, g, x, u)| (LinearPh::from_raw(&a, &b, &c, g), x, u))
    })
}

/// `|a − b| ≤ 1e-10 (1 + Σ|terms|)`: the sums involve O(n²) products of O(1..10) numbers,
/// so round-off is far below 1e-10 of their magnitude.
fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-10 * (1.0 + scale)
}

proptest! {
    #![proptest_config(config(256))]

    /// `Ḣ = yᵀu − ∇HᵀR∇H` for random skew `J`, PSD `R`, SPD `Q`, states and inputs.
    #[test]
    fn port_hamiltonian_power_balance((ph, x, u) in linear_ph()) {
        let mut scratch = vec![0.0; ph.scratch_len()];
        let n = x.len();
        let mut dx = vec![0.0; n];
        let mut y = vec![0.0; u.len()];
        ph.derivative(0.0, &x, &u, &mut dx, &mut scratch);
        ph.output(0.0, &x, &u, &mut y, &mut scratch);
        let d = ph.dissipation(0.0, &x, &u, &mut scratch);
        let grad = &ph.q * nalgebra::DVector::from_column_slice(&x);
        let hdot: f64 = grad.iter().zip(&dx).map(|(a, b)| a * b).sum();
        let supplied: f64 = y.iter().zip(&u).map(|(a, b)| a * b).sum();
        prop_assert!(d >= -1e-12, "dissipation {d} < 0");
        prop_assert!(close(hdot, supplied - d, hdot.abs() + supplied.abs() + d.abs()),
            "Ḣ = {hdot}, yᵀu − d = {}", supplied - d);
    }

    /// The typed Dirac relations conserve power.
    #[test]
    fn typed_dirac_structures_conserve_power(
        t in matrix(6, 3), w in vector(6, 10.0), v in vector(3, 10.0), om in vector(6, 5.0),
        f in vector(6, 3.0), xt in -3.0..3.0f64,
    ) {
        let t = Matrix6x3::from_column_slice(t.as_slice());
        let wrench = Effort::<Cartesian>::new(Vector6::from_column_slice(&w));
        let qd = Flow::<Joint<Const<3>>>::new(Vector3::from_column_slice(&v));
        let (twist, tau) = Transformer::apply(&t, &wrench, &qd);
        let p = power(&wrench, &twist) + power(&tau, &qd);
        prop_assert!(close(p, 0.0, power(&wrench, &twist).abs()));

        let omega = SMatrix::<f64, 6, 1>::from_column_slice(&om);
        let fa = Flow::<Cartesian>::new(Vector6::from_column_slice(&f));
        let fb = Flow::<Scalar>::scalar(xt);
        let (ea, eb) = Gyrator::efforts(&omega, &fa, &fb);
        let p = power(&ea, &fa) + power(&eb, &fb);
        prop_assert!(close(p, 0.0, power(&ea, &fa).abs()));

        let (e_a, f_b) = Feedback::resolve(&fa, &wrench);
        let p = power(&e_a, &fa) + power(&wrench, &f_b);
        prop_assert!(close(p, 0.0, power(&e_a, &fa).abs()));
    }

    /// Junction diagrams with random signs conserve power, and their storage is the sum of
    /// their parts'.
    #[test]
    fn junction_diagrams_conserve_power_and_add_storage(
        masses in prop::collection::vec((0.1..5.0f64, any::<bool>()), 1..4),
        springs in prop::collection::vec((0.1..100.0f64, any::<bool>()), 1..4),
        c in 0.0..3.0f64,
        x in vector(12, 2.0),
        zero in any::<bool>(),
    ) {
        let mut b = DiagramBuilder::new();
        let sign = |s: bool| if s { Sign::Plus } else { Sign::Minus };
        // A 1-junction needs one mass (setting the flow), a 0-junction one spring (setting the
        // effort); the other members hang off further junctions through single bonds.
        let mut members = Vec::new();
        let mut handles_m = Vec::new();
        let mut handles_s = Vec::new();
        let damper = b.add("damper", Damper::scalar(c));
        if !zero {
            let m0 = b.add("m0", Mass::scalar(masses[0].0));
            handles_m.push(m0);
            members.push((Sign::Plus, m0.port(Mass::PORT)));
            for (i, (k, s)) in springs.iter().enumerate() {
                let h = b.add(format!("k{i}"), Spring::scalar(*k));
                handles_s.push(h);
                members.push((sign(*s), h.port(Spring::PORT)));
            }
            members.push((Sign::Minus, damper.port(Damper::PORT)));
            b.one_junction_signed("j", &members);
            // The other masses each sit in feedback with a spring of their own.
            for (i, (m, _)) in masses.iter().enumerate().skip(1) {
                let hm = b.add(format!("m{i}"), Mass::scalar(*m));
                let hk = b.add(format!("km{i}"), Spring::scalar(10.0));
                handles_m.push(hm);
                handles_s.push(hk);
                b.feedback(format!("bond{i}"), hm.port(Mass::PORT), hk.port(Spring::PORT));
            }
        } else {
            let k0 = b.add("k0", Spring::scalar(springs[0].0));
            handles_s.push(k0);
            members.push((Sign::Plus, k0.port(Spring::PORT)));
            for (i, (m, s)) in masses.iter().enumerate() {
                let h = b.add(format!("m{i}"), Mass::scalar(*m));
                handles_m.push(h);
                members.push((sign(*s), h.port(Mass::PORT)));
            }
            b.zero_junction_signed("j", &members);
            // The damper needs a flow: give it its own mass.
            let md = b.add("md", Mass::scalar(1.0));
            handles_m.push(md);
            b.feedback("damped", md.port(Mass::PORT), damper.port(Damper::PORT));
        }
        let d = b.build().unwrap();
        let nx = d.state_dim();
        let x = &x[..nx];
        let mut scratch = vec![0.0; d.scratch_len()];
        let p = d.interconnection_power(0.0, x, &[], &mut scratch);
        prop_assert!(p.abs() < 1e-10, "interconnection power {p}");
        let mut parts = 0.0;
        for h in &handles_m {
            parts += d.block(*h).storage(&x[d.state_range(*h)]);
        }
        for h in &handles_s {
            parts += d.block(*h).storage(&x[d.state_range(*h)]);
        }
        prop_assert!(close(d.storage(x), parts, parts.abs()));
        // And the composite's own power balance: Ḣ = −d (no exported ports).
        let mut dx = vec![0.0; nx];
        d.derivative(0.0, x, &[], &mut dx, &mut scratch);
        let mut hdot = 0.0;
        for h in handles_m.iter() {
            // The gradient by central differences: exact for quadratic storage up to
            // round-off of the difference quotient (~1e-13 / 2e-3 relative).
            let r = d.state_range(*h);
            let blk = d.block(*h);
            for (k, i) in r.clone().enumerate() {
                let mut xp = x[r.clone()].to_vec();
                let mut xm = xp.clone();
                xp[k] += 1e-3;
                xm[k] -= 1e-3;
                hdot += (blk.storage(&xp) - blk.storage(&xm)) / 2e-3 * dx[i];
            }
        }
        for h in handles_s.iter() {
            let r = d.state_range(*h);
            let blk = d.block(*h);
            for (k, i) in r.clone().enumerate() {
                let mut xp = x[r.clone()].to_vec();
                let mut xm = xp.clone();
                xp[k] += 1e-3;
                xm[k] -= 1e-3;
                hdot += (blk.storage(&xp) - blk.storage(&xm)) / 2e-3 * dx[i];
            }
        }
        let diss = d.dissipation(0.0, x, &[], &mut scratch);
        prop_assert!(diss >= 0.0);
        prop_assert!((hdot + diss).abs() < 1e-7 * (1.0 + diss + hdot.abs()), "Ḣ = {hdot}, −d = {}", -diss);
    }

    /// A modulated transformer between spaces (a joint inertia and a Cartesian spring through
    /// a state-dependent "Jacobian") conserves power; the exported port's power balances.
    #[test]
    fn modulated_transformer_diagram_conserves_power(
        m in matrix(3, 3), k in 1.0..500.0f64, x in vector(9, 1.0), fe in vector(3, 5.0),
    ) {
        let mut b = DiagramBuilder::new();
        let inertia_m = &m * m.transpose() + DMatrix::identity(3, 3);
        let robot = b.add("robot", phorce_core::primitives::Inertia::<Joint>::new(&inertia_m));
        let env = b.add("env", Spring::<Cartesian>::new(k));
        let drive = b.add("drive", Mass::<Joint>::with_dim(2.0, 3));
        // T(x) depends on the drive's momentum: a made-up but smooth modulation.
        let jac = Modulation::modulated(move |ctx, mut t| {
            let p = ctx.state(drive);
            for i in 0..6 {
                for j in 0..3 {
                    t[(i, j)] = ((i + 1) as f64 * 0.3 + (j as f64) * p[j]).sin();
                }
            }
        });
        b.transformer("jacobian", env.port(Spring::PORT), robot.port(phorce_core::primitives::Inertia::PORT), jac);
        let ext = b.export("drive", drive.port(Mass::PORT));
        let d = b.build().unwrap();
        prop_assert_eq!(ext.index(), 0);
        let nx = d.state_dim();
        prop_assert_eq!(nx, 12);
        let mut xs = x.clone();
        xs.extend_from_slice(&[0.1, -0.2, 0.3]);
        let mut scratch = vec![0.0; d.scratch_len()];
        let p = d.interconnection_power(0.0, &xs, &fe, &mut scratch);
        prop_assert!(p.abs() < 1e-9, "interconnection power {p}");
    }
}
