//! [`Imex`]'s kick ([`Kick`]): Heun's method (the default) and RK4 both keep the splitting
//! second order, and on a field whose remainder `f_B` is small they give the same accuracy.

mod common;

use common::position_mass_on_spring;

use phorce_core::diagram::Diagram;
use phorce_core::integrators::{Imex, Kick, Rk4};
use phorce_core::simulation::Simulation;

/// The position mass (`μ(p) = 1 + p²`, its declared `B = 1/μ(p)` lagged between formations)
/// on a spring (`k = 400`, in the implicit part) and a damper, driven by `sin 3t`.
fn plant() -> Diagram {
    position_mass_on_spring(400.0, 0.4, |t| (3.0 * t).sin()).0
}

/// At `t = 2 s` from `p = 0.5` against RK4 at `h/64` of the coarsest step (an independent
/// method, its own error some 1e-10 here): with either kick, halving the step divides the
/// error by 3.5 to 4.5 (second order), and the two kicks' errors are within 2 % of each other
/// (measured: Heun's 0.26 % to 0.28 % above RK4's: the splitting's error dominates); the
/// kicks are not the same method (their results differ).
#[test]
fn either_kick_keeps_the_splitting_second_order() {
    let x0 = [0.5, 0.0, 0.01];
    let reference = {
        let mut sim = Simulation::new(plant(), Rk4::default(), 0.01 / 64.0, &x0).unwrap();
        sim.run_for(2.0).unwrap();
        sim.state().to_vec()
    };
    let run = |kick: Kick, h: f64| {
        let mut sim = Simulation::new(plant(), Imex::default().with_kick(kick), h, &x0).unwrap();
        sim.run_for(2.0).unwrap();
        sim.state().to_vec()
    };
    let error = |x: &[f64]| common::max_abs_diff(x, &reference);
    let hs = [0.01, 0.005, 0.0025];
    let mut errors = Vec::new();
    for kick in [Kick::Heun, Kick::Rk4] {
        let e: Vec<f64> = hs.iter().map(|&h| error(&run(kick, h))).collect();
        for w in e.windows(2) {
            let ratio = w[0] / w[1];
            assert!((3.5..4.5).contains(&ratio), "{kick:?}: errors {e:?}");
        }
        errors.push(e);
    }
    println!("Heun {:?}, RK4 {:?}", errors[0], errors[1]);
    for (eh, er) in errors[0].iter().zip(&errors[1]) {
        assert!((eh - er).abs() < 0.02 * er, "Heun {eh:e}, RK4 {er:e}");
    }
    assert_ne!(run(Kick::Heun, 0.005), run(Kick::Rk4, 0.005));
}

/// The kick an integrator was given is the one it reports, and the default is Heun's.
#[test]
fn the_kick_is_the_one_given() {
    assert_eq!(Imex::default().kick(), Kick::Heun);
    assert_eq!(Imex::default().with_kick(Kick::Rk4).kick(), Kick::Rk4);
    assert_eq!(Imex::default().with_kick(Kick::Heun).kick(), Kick::Heun);
}
