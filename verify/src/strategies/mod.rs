//! Reusable proptest strategies for audits.
//!
//! Every strategy is an ordinary [`proptest::strategy::Strategy`], so it composes with
//! proptest's combinators and shrinks towards simple values (identity rotations, smallest
//! magnitudes), which keeps counterexamples readable.
//!
//! | strategy | values |
//! |---|---|
//! | [`spd_matrix`], [`psd_matrix`], [`skew_matrix`], [`vector`] | dense matrices and vectors |
//! | [`unit_quaternion`], [`wrench`], [`twist`] | rigid-body quantities |
//! | [`joint_state`] with [`JointLimits`] | `(q, q̇)` within the limits of a robot model |
//! | [`passive_environment`] with [`EnvironmentRanges`] | mass-spring-damper environments built from core primitives |
//! | [`impedance_gains`] with [`GainRanges`] | Cartesian stiffness and damping ratio within validated ranges |
//! | [`stack`] | one state (or input) vector from the parts of a composite, in diagram order |
//! | [`mixed`] | vectors in a box that mix uniform cases with sparse, axis-aligned, extreme-magnitude and boundary ones (the default of [`vector`], [`wrench`], [`twist`] and the controller audits) |

mod environment;
mod gains;
mod matrices;
mod rigid;
mod robot;

pub use environment::{EnvironmentParams, EnvironmentRanges, passive_environment};
pub use gains::{GainRanges, ImpedanceGains, impedance_gains};
pub use matrices::{psd_matrix, skew_matrix, spd_matrix, vector};
pub use rigid::{twist, unit_quaternion, wrench};
pub use robot::{JointLimits, JointState, joint_state};

use proptest::prelude::*;
use proptest::strategy::{BoxedStrategy, Strategy};

use crate::error::VerifyError;

/// Stacks the vectors of several strategies into one, in order: the state of a composite is
/// its parts' states in the order they were added to the diagram, and its input the exported
/// ports' values in export order.
///
/// # Example
/// ```
/// use phorce_verify::proptest::prelude::*;
/// use phorce_verify::proptest::strategy::ValueTree;
/// use phorce_verify::proptest::test_runner::TestRunner;
/// use phorce_verify::strategies::stack;
/// // A robot's (q, v) within ±1 and a tank level in [0.1, 5].
/// let x = stack(vec![
///     prop::collection::vec(-1.0..1.0f64, 14).boxed(),
///     prop::collection::vec(0.1..5.0f64, 1).boxed(),
/// ]);
/// let v = x.new_tree(&mut TestRunner::deterministic()).unwrap().current();
/// assert_eq!(v.len(), 15);
/// ```
pub fn stack(parts: Vec<BoxedStrategy<Vec<f64>>>) -> impl Strategy<Value = Vec<f64>> + Clone {
    parts.prop_map(|vs: Vec<Vec<f64>>| vs.concat())
}

/// Vectors of `n` components in `[−magnitude, magnitude]`, drawn from a mixture that finds
/// thin violations — a property that fails only along one axis, or only at the edge of the
/// box, which uniform cases in `n` dimensions almost never isolate (a Cartesian PD with one
/// slightly negative damping axis among five positive ones passes 20 000 uniform cases):
///
/// | share | cases |
/// |---|---|
/// | 4/10 | uniform in the box |
/// | 2/10 | sparse: one or two nonzero components, uniform |
/// | 1/10 | axis-aligned: one component at `±magnitude`, the rest zero |
/// | 1/10 | extreme magnitudes: each component one of `0`, `±magnitude`, `±10⁻⁶ magnitude`, or uniform |
/// | 2/10 | boundary: each component at `+magnitude`, `−magnitude` or uniform, a third each |
///
/// Every branch shrinks toward zero component by component. `magnitude` must be finite and
/// `≥ 0` (a non-finite one gives the zero vector).
pub fn mixed(n: usize, magnitude: f64) -> impl Strategy<Value = Vec<f64>> + Clone {
    let m = if magnitude.is_finite() && magnitude >= 0.0 {
        magnitude
    } else {
        0.0
    };
    let uniform = move || prop::collection::vec(-m..=m, n);
    let sparse = (0..n.max(1), 0..n.max(1), -m..=m, -m..=m, any::<bool>()).prop_map(
        move |(i, j, a, b, two)| {
            let mut v = vec![0.0; n];
            if n > 0 {
                v[i] = a;
                if two {
                    v[j] = b;
                }
            }
            v
        },
    );
    let axis = (0..n.max(1), any::<bool>()).prop_map(move |(i, negative)| {
        let mut v = vec![0.0; n];
        if n > 0 {
            v[i] = if negative { -m } else { m };
        }
        v
    });
    let extreme = prop::collection::vec(
        prop_oneof![
            Just(0.0),
            Just(m),
            Just(-m),
            Just(1e-6 * m),
            Just(-1e-6 * m),
            -m..=m
        ],
        n,
    );
    let boundary = prop::collection::vec(prop_oneof![Just(m), Just(-m), -m..=m], n);
    prop_oneof![
        4 => uniform(),
        2 => sparse,
        1 => axis,
        1 => extreme,
        2 => boundary,
    ]
}

/// Checks `0 < lo ≤ hi < ∞` (or `0 ≤ lo` when `allow_zero`).
pub(crate) fn check_range(
    name: &str,
    lo: f64,
    hi: f64,
    allow_zero: bool,
) -> Result<(), VerifyError> {
    let ok_lo = if allow_zero { lo >= 0.0 } else { lo > 0.0 };
    if !(lo.is_finite() && hi.is_finite() && ok_lo && lo <= hi) {
        return Err(VerifyError::InvalidParameter {
            name: name.into(),
            requirement: format!(
                "needs finite {} lo <= hi (hi = {hi})",
                if allow_zero { "0 <=" } else { "0 <" }
            ),
            value: lo,
        });
    }
    Ok(())
}

/// A value log-uniform in `[lo, hi]` from `s ∈ [0, 1]` (`lo > 0`).
pub(crate) fn log_uniform(lo: f64, hi: f64, s: f64) -> f64 {
    if lo == hi {
        lo
    } else {
        (lo.ln() + s * (hi.ln() - lo.ln())).exp()
    }
}
