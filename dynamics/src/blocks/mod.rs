//! The blocks of the paper's passivity argument (its sec. II-III): the rigid robot, the
//! motors and the joint springs, as `phorce_core` blocks, and the flexible-joint robot and
//! robot–environment contact composed from them.
//!
//! | block | storage | ports (causality) |
//! |---|---|---|
//! | [`RigidBodyBlock`] | `½q̇ᵀM(q)q̇ + V_g(q)` | `joint` (+ `external`): effort-in, `τ` → `q̇` |
//! | [`MotorBlock`] | `½θ̇ᵀBθ̇` | `drive`, `spring`: effort-in, torque → `θ̇` |
//! | [`JointSpringBlock`] | `½φᵀKφ`, `φ = θ − q` | `motor`, `link`: flow-in, `θ̇` → `τ_J`, `q̇` → `−τ_J` |
//!
//! # Causality
//! Inertias (links, rotors) integrate forces: they are effort-in. The joint spring integrates
//! a velocity difference: it is flow-in at both of its ports and returns `±τ_J`, so motor and
//! link connect to it by two negative-feedback bonds, without a 0-junction
//! ([`add_flexible_joint_robot`]). Environments are flow-in (impedances,
//! [`crate::environment::EnvironmentBlock`]); they reach the robot's effort-in joint port
//! through the modulated transformer `J(q)` ([`wire_environment`]). Several torques on the
//! same links enter through the rigid body's second port (`external`), a built-in 1-junction.
//!
//! # Allocation
//! Blocks are immutable descriptions evaluated through `&self` and hold parameters only.
//! What the rigid body needs beyond them (a [`crate::RobotData`], joint vectors, `M(q)` and
//! its factor) is its typed workspace ([`phorce_core::block::Block::workspace`]), which the
//! frame Jacobian's modulation shares ([`phorce_core::diagram::Modulation::modulated_in_part`]:
//! one configuration's placements serve both); the caller (a
//! [`phorce_core::simulation::Simulation`], an audit) creates the diagram's workspace once,
//! which holds it, and passes it to every evaluation, so no evaluation allocates. Evaluated
//! without it (a diagram's plain methods) they compute in temporary workspaces, which
//! allocate on every call.

//! # Example
//! A pendulum pressed against a floor: the environment reaches the robot through `J(q)`.
//!
//! ```
//! use nalgebra::{DVector, Dyn, Matrix3, Vector3};
//! use phorce_core::{block::Block, diagram::DiagramBuilder};
//! use phorce_core::{integrators::ImplicitMidpoint, simulation::Simulation};
//! use phorce_dynamics::blocks::{RigidBodyBlock, frame_pose, wire_environment};
//! use phorce_dynamics::environment::{EnvironmentBlock, Wall};
//! use phorce_dynamics::{ModelBuilder, RobotData, spatial::{Inertia, Se3}};
//!
//! let rod = Inertia::new(1.0, Vector3::new(0.0, 0.0, -0.25), Matrix3::identity() * 0.01);
//! let model = ModelBuilder::new("pendulum")
//!     .link("base", Inertia::zero())
//!     .link("rod", rod)
//!     .revolute("hinge", "base", "rod", Se3::identity(), Vector3::y())
//!     .link("tip", Inertia::zero())
//!     .fixed("tip_joint", "rod", "tip", Se3::new(Matrix3::identity(), Vector3::new(0.0, 0.0, -0.5)))
//!     .build::<Dyn>()
//!     .unwrap();
//! let tip = model.frame_id("tip").unwrap();
//! let mut b = DiagramBuilder::new();
//! let robot = b.add("pendulum", RigidBodyBlock::new(model.clone()));
//! // A wall at x = 0.1 m facing −x: the swinging tip hits it.
//! let wall = Wall::try_new(Vector3::new(0.1, 0.0, 0.0), -Vector3::x(), 1e4, 5.0).unwrap();
//! wire_environment(&mut b, "wall", EnvironmentBlock::new(wall), robot,
//!     RigidBodyBlock::JOINT, &model, tip).unwrap();
//! let diagram = b.build().unwrap();
//!
//! // State: (q, q̇) of the pendulum, then the tip pose of the wall block.
//! let mut x = vec![0.0; 2 + 7];
//! x[1] = -2.0; // swinging towards +x
//! let pose = frame_pose(&model, &mut RobotData::new(&model), &DVector::from_element(1, 0.0), tip).unwrap();
//! EnvironmentBlock::<Wall>::state_from_pose(&pose, &mut x[2..]);
//! let mut sim = Simulation::new(diagram, ImplicitMidpoint::default(), 1e-4, &x).unwrap();
//! sim.run_for(0.3).unwrap();
//! let ledger = sim.ledger();
//! // The wall dissipated energy, and the transformer added none.
//! assert!(ledger.dissipated() > 0.0);
//! // The books close to the integration error (≈ 2e-6 J here: the contact force has kinks
//! // at impact and release, where the midpoint rule is only locally second order).
//! assert!(ledger.residual().abs() < 1e-5);
//! assert!(ledger.supplied().abs() < 1e-12);
//! ```
//!
//! A joint port cannot be wired to a Cartesian one without a transformer:
//!
//! ```compile_fail
//! use nalgebra::Dyn;
//! use phorce_core::diagram::DiagramBuilder;
//! use phorce_dynamics::blocks::RigidBodyBlock;
//! use phorce_dynamics::environment::{EnvironmentBlock, FreeSpace};
//! fn wire(model: phorce_dynamics::RobotModel<Dyn>) {
//!     let mut b = DiagramBuilder::new();
//!     let robot = b.add("robot", RigidBodyBlock::new(model));
//!     let env = b.add("env", EnvironmentBlock::new(FreeSpace));
//!     b.feedback("bad", robot.port(RigidBodyBlock::JOINT), env.port(EnvironmentBlock::<FreeSpace>::PORT));
//! }
//! ```

mod contact;
mod flexible_robot;
mod joint_spring;
mod motor;
mod rigid_body;

pub use contact::{frame_jacobian_in, frame_jacobian_modulation, frame_pose, wire_environment};
pub use flexible_robot::{
    FlexibleJointDiagram, FlexibleJointHandles, add_flexible_joint_robot,
    add_flexible_joint_robot_with_externals,
};
pub use joint_spring::JointSpringBlock;
pub use motor::MotorBlock;
pub use rigid_body::{RigidBodyBlock, link_energies_in};
