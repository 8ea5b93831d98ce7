//! The crate's error type.

/// An error of `phorce-dynamics`: bad model description, bad argument sizes, unknown names,
/// numerical failures with the data needed to diagnose them.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// An argument has the wrong length.
    #[error("wrong size for {argument}: expected {dimension} = {expected}, got {found}")]
    WrongSize {
        /// The argument's name (`q`, `v`, `a`, `tau`, ...).
        argument: &'static str,
        /// The model dimension it must have (`nq` or `nv`).
        dimension: &'static str,
        /// The expected length.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// A model was built for a compile-time dimension `Const<N>` that differs from the
    /// number of degrees of freedom of the description.
    #[error(
        "model dimension mismatch: the type has {type_dim} degrees of freedom, the robot has {robot_dofs}"
    )]
    DimensionMismatch {
        /// `N` of `Const<N>`.
        type_dim: usize,
        /// Degrees of freedom of the robot description.
        robot_dofs: usize,
    },
    /// No frame has this name.
    #[error("unknown frame `{name}`; valid frames: {}", valid.join(", "))]
    UnknownFrame {
        /// The name asked for.
        name: String,
        /// All frame names of the model.
        valid: Vec<String>,
    },
    /// A frame id does not belong to this model.
    #[error("invalid frame id {id}: the model has {count} frames")]
    InvalidFrameId {
        /// The id.
        id: usize,
        /// Number of frames of the model.
        count: usize,
    },
    /// A URDF file could not be read or parsed.
    #[error("cannot read URDF {source_name}: {message}")]
    Urdf {
        /// The file (or `<string>`).
        source_name: String,
        /// What went wrong, from the parser.
        message: String,
    },
    /// A joint has a type this crate does not support.
    #[error(
        "unsupported joint type `{kind}` of <joint name=\"{joint}\"> (supported: revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJoint {
        /// The joint's name.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A joint refers to a link that does not exist.
    #[error("<joint name=\"{joint}\"> refers to unknown {role} link `{link}`")]
    UnknownLink {
        /// The joint's name.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link's name.
        link: String,
    },
    /// Two elements of the same kind share a name.
    #[error("duplicate {element} name `{name}`")]
    DuplicateName {
        /// `link` or `joint`.
        element: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A link is the child of two joints.
    #[error("<link name=\"{link}\"> is the child of two joints: `{first}` and `{second}`")]
    MultipleParents {
        /// The link.
        link: String,
        /// First joint.
        first: String,
        /// Second joint.
        second: String,
    },
    /// The kinematic graph is not a single tree.
    #[error("the robot is not a kinematic tree: {reason}")]
    NotATree {
        /// Why (no root, several roots, cycle).
        reason: String,
    },
    /// A joint axis is zero or not finite.
    #[error(
        "<joint name=\"{joint}\"> has an invalid axis {axis:?}: it must be finite and non-zero"
    )]
    InvalidAxis {
        /// The joint.
        joint: String,
        /// The axis given.
        axis: [f64; 3],
    },
    /// A link's inertial parameters are not physical.
    #[error("<link name=\"{link}\"> has invalid inertial parameters: {reason}")]
    InvalidInertia {
        /// The link.
        link: String,
        /// What is wrong.
        reason: String,
    },
    /// A physical parameter (stiffness, motor inertia, damping, tolerance) is invalid.
    #[error("invalid {name}[{index}] = {value}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its index (0 for a scalar).
        index: usize,
        /// The value given.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// The fixed-point iteration `q ← θ − K⁻¹g(q)` does not contract (paper, sec. III-A).
    #[error(
        "static equivalent q̄(θ) not found: the fixed-point iteration does not contract (step ratio {ratio:.3} at iteration {iterations}, step {step:.3e}); the joints are too soft for the gravity load"
    )]
    NotContracting {
        /// Iteration at which the step stopped shrinking.
        iterations: usize,
        /// Ratio of the last two step sizes (≥ 1 means no contraction).
        ratio: f64,
        /// Size (max norm) of the last step, rad.
        step: f64,
    },
    /// The fixed-point iteration did not converge within its iteration budget.
    #[error(
        "static equivalent q̄(θ) did not converge in {iterations} iterations (last step {step:.3e} rad)"
    )]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Size (max norm) of the last step, rad.
        step: f64,
    },
    /// A matrix that must be positive definite is not (Cholesky pivot not positive).
    #[error("matrix is not positive definite: pivot {index} is {pivot:e}")]
    NotPositiveDefinite {
        /// The pivot index.
        index: usize,
        /// Its value.
        pivot: f64,
    },
    /// The flexible-joint parameter file is malformed or does not match the model.
    #[error("bad flexible-joint parameters: {message}")]
    FlexibleParameters {
        /// What is wrong.
        message: String,
    },
    /// The core diagram builder or simulation refused something.
    #[error("diagram: {0}")]
    Diagram(#[from] phorce_core::CoreError),
}
