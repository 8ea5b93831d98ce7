//! LTI audits: linearise a block about an equilibrium and test the positive-realness of the
//! linear system with faer (dynamic sizes).
//!
//! - [`linearise`]: `(A, B, C, D)` of any [`phorce_core::block::Block`] by central differences,
//!   and [`storage_hessian`] for the quadratic storage of the linearisation.
//! - [`positive_real`]: a frequency-domain test (shifted Hamiltonian level sets) that returns a
//!   verdict, a witness frequency for a violation, and the input-feedforward passivity index.
//! - [`discrete_positive_real`], [`colgate_schenkel`]: sampled linear laws — the discrete
//!   positive-real test on `(A_d, B_d, C_d, D_d)` (Cayley transform, then [`positive_real`])
//!   and the Colgate–Schenkel condition `b > KT/2 + |B|` of a sampled spring–damper.
//! - [`kyp_certificate`]: checks a given storage matrix `P` against the KYP inequality — for a
//!   block, `P = ∇²H` at the equilibrium is the natural candidate.
//!
//! # Math
//! A square linear system `G(s) = C(sI − A)⁻¹B + D` is **positive real** (passive with a
//! quadratic storage, by the positive-real / KYP lemma; Anderson & Vongpanitlerd, *Network
//! Analysis and Synthesis*, 1973, thm. 5.2.1; Khalil, *Nonlinear Systems*, 3rd ed., lemma
//! 6.2) when `G` is analytic in `Re s > 0` and `Re G(s) := ½(G(s) + G(s)*) ⪰ 0` there. Its
//! **input-feedforward passivity index** is `ν = ½ inf_ω λ_min(G(jω) + G(jω)*)`: the largest
//! `ν` for which `G − νI` is still positive real (Khalil, def. 6.3 and ex. 6.5); `ν > 0`
//! means strictly input passive, `ν < 0` is the feedforward `|ν|` needed to passivate `G`.
//! See [`positive_real`] for how it is computed and certified, and for the assumptions.

mod kyp;
mod linearise;
mod positive_real;
pub mod sampled;
mod system;

pub use kyp::{KypReport, kyp_certificate};
pub use linearise::{Linearisation, linearise, storage_hessian};
pub use positive_real::{LtiViolation, PositiveRealOptions, PositiveRealReport, positive_real};
pub use sampled::{
    SampledWallReport, cayley_to_continuous, colgate_schenkel, discrete_positive_real,
    sampled_spring_damper,
};
pub use system::LinearSystem;
