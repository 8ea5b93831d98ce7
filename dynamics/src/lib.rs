//! # phorce-dynamics
//!
//! Kinematic trees (URDF), spatial algebra, forward kinematics, Jacobians, RNEA, CRBA, the
//! Coriolis matrix, ABA, rigid and flexible-joint robot blocks and passive environments.
//!
//! This crate is being filled by the dynamics issue; see `../shared/DESIGN.md`.
