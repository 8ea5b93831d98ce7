//! # phorce-dynamics
//!
//! Rigid-body and flexible-joint dynamics of fixed-base robots, Pinocchio-style: an immutable
//! [`RobotModel`] (from URDF with [`urdf::load_file`] or from a [`ModelBuilder`]), a
//! [`RobotData`] workspace allocated once from it, and free-function [`algorithms`] that write
//! into the data and never allocate:
//!
//! | function | computes | reference |
//! |---|---|---|
//! | [`algorithms::forward_kinematics`] | world poses of bodies and frames | Featherstone 2008, sec. 4.1 |
//! | [`algorithms::forward_kinematics_joints`], [`algorithms::update_frame_placements`] | the same in two steps: bodies, then frames | sec. 4.1 |
//! | [`algorithms::update_frame_placement`] | one frame's pose from the body poses (the hot-path variant) | sec. 4.1 |
//! | [`algorithms::frame_jacobian`] | 6×n frame Jacobian, world-aligned or local | sec. 4.2 |
//! | [`algorithms::frame_jacobian_time_variation`] | `J̇q̇` | sec. 5.3 |
//! | [`algorithms::rnea`] | `τ = M q̈ + C q̇ + g` | table 5.1 |
//! | [`algorithms::gravity`], [`algorithms::nonlinear_effects`] | `g(q)`, `C q̇ + g` | table 5.1 |
//! | [`algorithms::crba`] | `M(q)` | table 6.2 |
//! | [`algorithms::crba_from_placements`], [`algorithms::nonlinear_effects_from_placements`] | `M(q)`, `C q̇ + g` from the placements of an earlier pass at `q` (bit-identical; saves the sines and cosines) | |
//! | [`algorithms::coriolis_matrix`] | `C(q, q̇)` with `Ṁ = C + Cᵀ` | Echeandia & Wensing 2021 |
//! | [`algorithms::aba`] | `q̈ = M⁻¹(τ − C q̇ − g)` | table 7.1 |
//! | [`algorithms::kinetic_energy`], [`algorithms::potential_energy`] | `T`, `V` | |
//! | [`algorithms::gravity_derivative`] | `∂g/∂q` | |
//!
//! The flexible-joint robot of the paper's eqs. (2)-(4) is its own model,
//! [`FlexibleJointModel`], with the static equivalent `q̄(θ)` and `∂q̄/∂θ`: by the
//! contraction mapping, by Newton's method, or tracked along a trajectory
//! ([`FlexibleJointModel::static_equivalent_tracking`], a chord step with the previous
//! `∂q̄/∂θ`, then Newton).
//!
//! Passive environments with a Cartesian port (a one-sided wall, a table with a rounded edge,
//! smooth tangential friction, a general spring-damper) are in [`environment`], with an
//! adapter that makes any of them a `phorce_core` block. The robot itself (links, motors, joint
//! springs) as `phorce_core` blocks, and the flexible-joint robot composed from them, are in
//! [`blocks`].
//!
//! # Conventions
//!
//! - Spatial vectors linear part first ([`spatial`]); Jacobians `6×n` with linear rows first.
//! - Gravity `(0, 0, −9.81)` m/s² in the world frame (the root link's frame) unless changed
//!   with [`RobotModel::with_gravity`].
//! - Joint-space types are generic over nalgebra's `D: Dim`: `Const<N>` for stack storage,
//!   `Dyn` for a size known at run time; the bound `DefaultAllocator: JointAllocator<D>`
//!   bundles what the algorithms need.
//! - Joint order: movable joints in depth-first order from the root, children in the order of
//!   the description.
//!
//! # Example
//!
//! ```
//! use nalgebra::{DVector, Dyn};
//! use phorce_dynamics::{RobotData, algorithms, urdf};
//!
//! let xml = r#"<robot name="r">
//!   <link name="base"/>
//!   <link name="arm"><inertial><origin xyz="0 0 0.2"/><mass value="1"/>
//!     <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial></link>
//!   <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
//!     <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
//! </robot>"#;
//! let model = urdf::parse_str::<Dyn>(xml, "example").unwrap();
//! let mut data = RobotData::new(&model);
//! let q = DVector::from_element(1, 0.5);
//! let g = algorithms::gravity(&model, &mut data, &q).unwrap();
//! // V = m g z_c = 9.81 · 0.2 cos q, so g(q) = ∂V/∂q = −9.81 · 0.2 sin q.
//! assert!((g[0] + 9.81 * 0.2 * 0.5_f64.sin()).abs() < 1e-12);
//! ```

pub mod algorithms;
pub mod blocks;
mod builder;
mod data;
mod dims;
pub mod environment;
mod error;
mod flexible;
mod linalg;
mod model;
pub mod spatial;
pub mod urdf;

pub use builder::{JointSpec, JointType, ModelBuilder};
pub use data::RobotData;
pub use dims::JointAllocator;
pub use error::DynamicsError;
pub use flexible::{FixedPointOptions, FixedPointReport, FlexibleJointModel};
pub use linalg::{cholesky_in_place, cholesky_solve_in_place};
pub use model::{Body, Frame, FrameId, FrameKind, Joint, JointKind, RobotModel, STANDARD_GRAVITY};
