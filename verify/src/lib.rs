//! # phorce-verify
//!
//! Passivity audits for phorce blocks — ours and yours. Every audit works on any
//! [`phorce_core::block::Block`] (a leaf, a composite [`phorce_core::diagram::Diagram`], a
//! sampled block) or on the matrices a block exposes, and returns a **report** with a
//! [`Verdict`]: a failed audit is an outcome, never an `Err` and never a panic. Errors
//! ([`VerifyError`]) are for wrong inputs only (sizes, parameters).
//!
//! | module | checks | math |
//! |---|---|---|
//! | [`instantaneous`] | `Ḣ(x, u) ≤ yᵀu` (and `Ḣ = yᵀu − d`, `d ≥ 0`) on random states and inputs, shrunk counterexample | Willems 1972 dissipation inequality |
//! | [`trajectory`] | `H(t) − H(0) ≤ ∫ yᵀu dt` along a recorded run, per block and per group; the discrete ZOH balance `S_{k+1} − S_k ≤ E_k` | integral form of the same |
//! | [`discrete`] | `S(x_{k+1}) − S(x_k) ≤ E_k` for a sampled law's updates along random short runs, `E_k = T y_kᵀu_{k+1}` from its own held output | exact ZOH supply |
//! | [`recorder`] | records the energy ledger of a [`phorce_core::simulation::Simulation`] at every step (preallocated) | |
//! | [`lti`] | linearisation by finite differences; positive-realness of `(A, B, C, D)` by a shifted Hamiltonian level-set test with faer; input-feedforward passivity index; a KYP certificate check; the discrete positive-real test of a sampled law and the Colgate–Schenkel condition `b > KT/2 + \|B\|` | Boyd–Balakrishnan–Kabamba 1989, positive-real lemma, Colgate–Schenkel 1997 |
//! | [`controller`] | the unified controller of `phorce-control` as a block (block IV), its sampled tank's per-tick balance, the closed loop robot + springs + motors + controller + environment | paper Sec. III-E, eq. (20) |
//! | [`structural`] | `M(q) ≻ 0`, `Ṁ − 2C` skew, `J = −Jᵀ`, `R ⪰ 0` | |
//! | [`strategies`] | proptest strategies: SPD/PSD/skew matrices, unit quaternions, wrenches and twists, joint states within limits, passive environments, gains | |
//! | [`rate`] | `Ḣ = ∇H·ẋ` by finite differences of the storage, with an error bound | Fornberg 1988, Richardson |
//!
//! # Example: audit a block you wrote
//! See `examples/audit_your_controller.rs` in the repository: a PD-like controller block with
//! a sign error fails the instantaneous audit with a counterexample; the fixed one passes.
//!
//! ```
//! use phorce_core::primitives::Spring;
//! use phorce_verify::instantaneous::InstantaneousAudit;
//! use proptest::prelude::*;
//!
//! let spring = Spring::scalar(100.0);
//! let report = InstantaneousAudit::for_port_hamiltonian(&spring)
//!     .with_balance(true)
//!     .run((prop::collection::vec(-1.0..1.0, 1), prop::collection::vec(-1.0..1.0, 1)))
//!     .unwrap();
//! assert!(report.verdict.is_pass(), "{report}");
//! ```

#![deny(missing_docs)]

pub mod controller;
mod dense;
pub mod discrete;
mod error;
pub mod instantaneous;
pub mod lti;
pub mod rate;
pub mod recorder;
pub mod strategies;
pub mod structural;
pub mod trajectory;
mod verdict;

pub use error::VerifyError;
/// The proptest version the audits and [`strategies`] are built on, re-exported so that a
/// crate writing its own strategies needs no separate (and possibly different) proptest.
pub use proptest;
pub use verdict::{Tolerance, Verdict};
