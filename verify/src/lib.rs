//! # phorce-verify
//!
//! Passivity audits: instantaneous (proptest), trajectory and LTI.
//!
//! This crate is being filled by the verification issue; see `../shared/DESIGN.md`.
