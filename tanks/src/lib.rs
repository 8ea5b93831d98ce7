//! # phorce-tanks
//!
//! Energy tanks (continuous and sampled), the tank's power-preserving coupling and task-energy
//! estimation (Schindlbeck & Haddadin, ICRA 2015, eqs. (12)-(16), (18), (24)-(25)).
//!
//! This crate is being filled by the control issue; see `../shared/DESIGN.md`.
