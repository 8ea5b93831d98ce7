//! The `imex` step of the runner's plant diagram (core's `Imex` on `PlantDiagram`) allocates
//! nothing (its own test binary: the counting allocator is this binary's global allocator).

use nalgebra::Vector3;
use phorce::runner::diagram::PlantDiagram;
use phorce::runner::setup;
use phorce::scenario::ScenarioFile;
use phorce::scenario::schema::Integrator;
use phorce_core::testing::{CountingAllocator, allocations};
use phorce_dynamics::environment::Wall;

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn the_imex_step_allocates_nothing() {
    let (rigid, flexible) = setup::lwr3().unwrap();
    let text = include_str!("../scenarios/paper-sim-a.toml");
    let s = ScenarioFile::from_toml_str(text, "paper-sim-a.toml").unwrap();
    let x = setup::initial_state(&s, &flexible).unwrap();
    let frame = rigid.frame_id("lwr3_ee").unwrap();
    let tau = flexible.stiffness().component_mul(&(x.theta - x.q));
    // A wall the end effector is pressed into, so that the contact path runs.
    let wall = Wall::try_new(Vector3::new(0.0, 0.0, 0.75), Vector3::z(), 250.0, 10.0).unwrap();
    let mut plant = PlantDiagram::with_integrator(
        rigid,
        Some(&flexible),
        frame,
        Box::new(wall),
        true,
        &x,
        1e-3,
        Integrator::Imex,
    )
    .unwrap();
    assert!(plant.view().contact.in_contact);
    let push = Vector3::new(0.0, 1.0, 0.0);
    plant.step(&tau, &push).unwrap();
    let n = allocations(|| {
        for _ in 0..100 {
            plant.step(&tau, &push).unwrap();
        }
        let _ = plant.energy();
    });
    assert!(plant.joints().is_finite());
    assert_eq!(n, 0, "{n} allocations in 100 imex steps");
}
