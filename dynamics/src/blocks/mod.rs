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
//! Blocks are evaluated through `&self`; the robot blocks keep their preallocated
//! [`crate::RobotData`] in a [`std::sync::Mutex`] (an uncontended lock does not allocate), so
//! no evaluation allocates after construction. The alternative — passing the data through
//! core's `scratch` slice — would need `RobotData` to be a flat `[f64]`, which it is not.

mod contact;
mod flexible_robot;
mod joint_spring;
mod motor;
mod rigid_body;

pub use contact::{frame_jacobian_modulation, frame_pose, wire_environment};
pub use flexible_robot::{FlexibleJointDiagram, FlexibleJointHandles, add_flexible_joint_robot};
pub use joint_spring::JointSpringBlock;
pub use motor::MotorBlock;
pub use rigid_body::RigidBodyBlock;
