//! # phorce-control
//!
//! Cartesian impedance (rigid and flexible joint), damping design, PID force tracking, the
//! unified force/impedance law of Schindlbeck & Haddadin (ICRA 2015) and its contact-loss
//! shaping function.
//!
//! This crate is being filled by the control issue; see `../shared/DESIGN.md`.
