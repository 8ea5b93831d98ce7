//! The recoverable errors of phorce-core.

use crate::port::{Causality, SpaceKind};

/// An error of phorce-core: a diagram the builder refuses, a size mismatch, or an
/// integration that cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CoreError {
    /// Two blocks of a diagram have the same name.
    #[error("duplicate block name `{name}`: every block of a diagram needs a unique name")]
    DuplicateBlock {
        /// The repeated name.
        name: String,
    },
    /// A block port is wired to nothing (no Dirac structure and no export).
    #[error(
        "port `{block}.{port}` is not wired: connect it or export it (unwired ports of the diagram: {all})"
    )]
    UnwiredPort {
        /// The block.
        block: String,
        /// The port.
        port: String,
        /// Every unwired port, `block.port`, comma-separated.
        all: String,
    },
    /// A block port is wired more than once.
    #[error("port `{block}.{port}` is wired twice: by {first} and by {second}")]
    PortWiredTwice {
        /// The block.
        block: String,
        /// The port.
        port: String,
        /// The first element that uses it.
        first: String,
        /// The second element that uses it.
        second: String,
    },
    /// A typed port reference does not match the block's declared port.
    #[error("block `{block}` has no {space} port number {index} (its ports: {valid})")]
    NoSuchPort {
        /// The block.
        block: String,
        /// The requested index.
        index: usize,
        /// The requested space.
        space: SpaceKind,
        /// The block's ports, described.
        valid: String,
    },
    /// Two wired ports of `Dyn` spaces have different dimensions.
    #[error("size mismatch in {element}: `{a}` has {dim_a} components, `{b}` has {dim_b}")]
    DimensionMismatch {
        /// The Dirac element.
        element: String,
        /// The first port.
        a: String,
        /// Its dimension.
        dim_a: usize,
        /// The second port.
        b: String,
        /// Its dimension.
        dim_b: usize,
    },
    /// The causalities of the ports of a Dirac element do not fit its relation.
    #[error("causality conflict in {element}: {detail}")]
    CausalityConflict {
        /// The Dirac element.
        element: String,
        /// What is wrong, naming the ports.
        detail: String,
    },
    /// A port has a causality the element cannot take.
    #[error("port `{port}` of {element} must be `{expected}`, but is `{found}`")]
    WrongCausality {
        /// The Dirac element.
        element: String,
        /// The port.
        port: String,
        /// The causality the element needs.
        expected: Causality,
        /// The port's causality.
        found: Causality,
    },
    /// The diagram contains an algebraic loop through blocks with direct feedthrough.
    #[error(
        "algebraic loop through {cycle}: break it with a block that has state, or sample one of them"
    )]
    AlgebraicLoop {
        /// The ports on the loop, `block.port -> ...`.
        cycle: String,
    },
    /// A Dirac element failed its numerical power-conservation check.
    #[error("{element} is not power-conserving: residual {residual:e} W on a test point")]
    NotPowerConserving {
        /// The Dirac element.
        element: String,
        /// The power residual found.
        residual: f64,
    },
    /// A vector handed in has the wrong size.
    #[error("wrong size for {what}: expected {expected}, got {found}")]
    PortSizeMismatch {
        /// What was handed in.
        what: String,
        /// The size expected.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// A parameter is out of its valid range.
    #[error("{name} {requirement}, got {value}")]
    InvalidParameter {
        /// The parameter.
        name: String,
        /// The requirement it violates (e.g. "must be > 0").
        requirement: String,
        /// The value given.
        value: f64,
    },
    /// The state became non-finite during integration.
    #[error("non-finite state at t = {time} s: component {index} ({label}) is {value}")]
    NonFiniteState {
        /// The time at which it was detected.
        time: f64,
        /// The component's index in the state vector.
        index: usize,
        /// The component's label (`block[i]`).
        label: String,
        /// The value found.
        value: f64,
    },
    /// The implicit integrator's Newton iteration did not converge.
    #[error(
        "implicit midpoint did not converge at t = {time} s after {iterations} iterations (residual {residual:e}); reduce the step"
    )]
    NoConvergence {
        /// The time of the step.
        time: f64,
        /// Iterations made.
        iterations: usize,
        /// The final residual norm.
        residual: f64,
    },
    /// The matrix of an implicit integrator's solve is singular (implicit midpoint's Newton
    /// matrix, `Imex`'s `I − (h/2)γL`).
    #[error(
        "singular matrix in the {integrator} integrator's implicit solve at t = {time} s (pivot {pivot})"
    )]
    SingularMatrix {
        /// The integrator (`implicit-midpoint`, `imex`).
        integrator: &'static str,
        /// The time of the step.
        time: f64,
        /// The pivot index.
        pivot: usize,
    },
    /// A sampled block's period is not an integer multiple of the physics step.
    #[error(
        "sample period {period} s of `{block}` is not an integer multiple of the step {step} s"
    )]
    SamplePeriodMismatch {
        /// The sampled block.
        block: String,
        /// Its period.
        period: f64,
        /// The physics step.
        step: f64,
    },
}
