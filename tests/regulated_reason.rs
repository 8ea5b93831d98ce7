//! The regulated reason's account of the tank's empty ticks: those while the force part is
//! switched on withheld it; those before the force loop closes (the first ticks of a run that
//! starts at `T(0) = T_l`) withheld nothing, and the reason says which.

use std::path::PathBuf;

use phorce::report::scenario::regulation_reason;
use phorce::runner::{RunSpec, run};
use phorce::scenario::ScenarioFile;

fn load(name: &str) -> ScenarioFile {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    ScenarioFile::load(&root.join(format!("scenarios/{name}.toml"))).unwrap()
}

/// Polishing (Fig. 9): `T(0) = T_l`, the force loop open in phases 1 and 2. Every empty tick
/// is at the start, before the approach's damping has charged the tank, so none is in force
/// control, and the reason must not say the tank rationed the force part.
#[test]
fn empty_ticks_before_force_control_withheld_nothing() {
    let mut s = load("polishing");
    for (p, d) in s.phases.iter_mut().zip([0.05, 0.05, 0.1, 0.05]) {
        p.duration = d;
    }
    assert!(!s.phases[0].force && !s.phases[1].force && s.phases[2].force);
    assert_eq!(s.tank.initial_energy, Some(s.tank.lower_limit));
    let out = run(&RunSpec::main(&s), &mut |_| {}).unwrap();
    let t = out.metrics.tank.as_ref().unwrap();
    assert!(t.depleted_ticks > 0, "{t:?}");
    assert_eq!(t.depleted_in_force_control_ticks, 0, "{t:?}");
    let why = regulation_reason(&s, &out.metrics).unwrap();
    assert!(
        why.contains(&format!(
            "the tank was at its lower limit on {} ticks outside force control (T(0) = T_l), \
             with the force part off (nothing withheld)",
            t.depleted_ticks
        )),
        "{why}"
    );
    assert!(!why.contains("withholding the force part"), "{why}");
}

/// Fig. 7(a): force control from `t = 0` with `T(0) = T_l`: the empty ticks at the start are
/// in force control, and they withheld the force part.
#[test]
fn empty_ticks_in_force_control_withheld_the_force_part() {
    let mut s = load("paper-sim-a");
    s.phases[0].duration = 0.05;
    assert!(s.phases[0].force);
    let out = run(&RunSpec::main(&s), &mut |_| {}).unwrap();
    let t = out.metrics.tank.as_ref().unwrap();
    assert!(t.depleted_ticks > 0, "{t:?}");
    assert_eq!(t.depleted_in_force_control_ticks, t.depleted_ticks, "{t:?}");
    let why = regulation_reason(&s, &out.metrics).unwrap();
    assert!(
        why.contains(&format!(
            "the tank was at its lower limit on {} ticks of force control, withholding the \
             force part",
            t.depleted_ticks
        )),
        "{why}"
    );
    assert!(!why.contains("outside force control"), "{why}");
}
