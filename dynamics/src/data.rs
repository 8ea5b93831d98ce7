//! The workspace of the algorithms, allocated once per model.

use crate::dims::JointAllocator;
use crate::model::{FrameId, RobotModel};
use crate::spatial::{Force, Inertia, Motion, OriginInertia, Se3};
use nalgebra::{DefaultAllocator, Dim, Matrix6, OMatrix, OVector, U1, U6, Vector3, Vector6};

/// The mutable workspace of the algorithms for one [`RobotModel`]: every intermediate and
/// result buffer, allocated once by [`RobotData::new`]. The algorithms (free functions in
/// [`crate::algorithms`]) write their results here and never allocate.
///
/// # Frames
///
/// Body quantities (`v`, `a`, `f`) are in the body frames; placements are poses in the world
/// frame (the root link's frame).
///
/// # Panics
///
/// A `RobotData` must only be used with the model it was built from; using it with another
/// model panics on an index (or gives garbage if the sizes happen to match).
#[derive(Debug, Clone)]
pub struct RobotData<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    pub(crate) li_m_i: Vec<Se3>,
    pub(crate) o_m_i: Vec<Se3>,
    pub(crate) o_m_f: Vec<Se3>,
    pub(crate) v: Vec<Motion>,
    pub(crate) a: Vec<Motion>,
    pub(crate) f: Vec<Force>,
    pub(crate) tau: OVector<f64, D>,
    pub(crate) g: OVector<f64, D>,
    pub(crate) nle: OVector<f64, D>,
    pub(crate) ddq: OVector<f64, D>,
    pub(crate) mass: OMatrix<f64, D, D>,
    pub(crate) coriolis: OMatrix<f64, D, D>,
    pub(crate) gravity_derivative: OMatrix<f64, D, D>,
    pub(crate) jacobian: OMatrix<f64, U6, D>,
    pub(crate) scratch: OMatrix<f64, D, D>,
    pub(crate) ycrb: Vec<OriginInertia>,
    /// The CRBA's `I^c_k S_k`, each carried into the frame of the body being processed.
    pub(crate) fcrb: Vec<Force>,
    /// ABA's quantities, all in the world frame: the articulated inertias `I^A_i`.
    pub(crate) ia: Vec<Matrix6<f64>>,
    /// ABA's `I^a_i = I^A_i − U_i U_iᵀ/D_i`, added to the parent's (non-root bodies).
    pub(crate) ia_art: Vec<Matrix6<f64>>,
    pub(crate) pa: Vec<Force>,
    pub(crate) u_vec: Vec<Vector6<f64>>,
    pub(crate) d_inv: Vec<f64>,
    pub(crate) u_scalar: Vec<f64>,
    pub(crate) c_bias: Vec<Motion>,
    /// ABA's joint axes `S_i`, body inertias, velocities and accelerations.
    pub(crate) aba_s: Vec<Motion>,
    pub(crate) aba_inertia: Vec<Inertia>,
    pub(crate) aba_v: Vec<Motion>,
    pub(crate) aba_a: Vec<Motion>,
    pub(crate) o_s: Vec<Motion>,
    pub(crate) o_ds: Vec<Motion>,
    pub(crate) o_ycrb: Vec<Matrix6<f64>>,
    pub(crate) o_b: Vec<Matrix6<f64>>,
    pub(crate) subtree_mass: Vec<f64>,
    pub(crate) subtree_moment: Vec<Vector3<f64>>,
}

impl<D: Dim> RobotData<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// Allocates the workspace for `model` (the only allocation the algorithms need).
    pub fn new(model: &RobotModel<D>) -> Self {
        let nb = model.bodies.len();
        let dim = model.dim;
        Self {
            li_m_i: vec![Se3::identity(); nb],
            o_m_i: vec![Se3::identity(); nb],
            o_m_f: model.frames.iter().map(|f| f.placement).collect(),
            v: vec![Motion::zero(); nb],
            a: vec![Motion::zero(); nb],
            f: vec![Force::zero(); nb],
            tau: OVector::zeros_generic(dim, U1),
            g: OVector::zeros_generic(dim, U1),
            nle: OVector::zeros_generic(dim, U1),
            ddq: OVector::zeros_generic(dim, U1),
            mass: OMatrix::zeros_generic(dim, dim),
            coriolis: OMatrix::zeros_generic(dim, dim),
            gravity_derivative: OMatrix::zeros_generic(dim, dim),
            jacobian: OMatrix::zeros_generic(U6, dim),
            scratch: OMatrix::zeros_generic(dim, dim),
            ycrb: vec![OriginInertia::default(); nb],
            fcrb: vec![Force::zero(); nb],
            ia: vec![Matrix6::zeros(); nb],
            ia_art: vec![Matrix6::zeros(); nb],
            pa: vec![Force::zero(); nb],
            u_vec: vec![Vector6::zeros(); nb],
            d_inv: vec![0.0; nb],
            u_scalar: vec![0.0; nb],
            c_bias: vec![Motion::zero(); nb],
            aba_s: vec![Motion::zero(); nb],
            aba_inertia: model.bodies.iter().map(|b| b.inertia).collect(),
            aba_v: vec![Motion::zero(); nb],
            aba_a: vec![Motion::zero(); nb],
            o_s: vec![Motion::zero(); nb],
            o_ds: vec![Motion::zero(); nb],
            o_ycrb: vec![Matrix6::zeros(); nb],
            o_b: vec![Matrix6::zeros(); nb],
            subtree_mass: vec![0.0; nb],
            subtree_moment: vec![Vector3::zeros(); nb],
        }
    }

    /// Whether this data has the sizes of `model`'s (bodies, frames, joints), so the
    /// algorithms can run on it.
    pub(crate) fn fits(&self, model: &RobotModel<D>) -> bool {
        self.li_m_i.len() == model.bodies.len()
            && self.o_m_f.len() == model.frames.len()
            && self.tau.len() == model.nv()
    }

    /// Joint torques of the last [`crate::algorithms::rnea`].
    pub fn tau(&self) -> &OVector<f64, D> {
        &self.tau
    }

    /// Gravity torques `g(q)` of the last [`crate::algorithms::gravity`].
    pub fn gravity_torques(&self) -> &OVector<f64, D> {
        &self.g
    }

    /// Nonlinear effects `C(q, v)v + g(q)` of the last [`crate::algorithms::nonlinear_effects`].
    pub fn nonlinear_effects(&self) -> &OVector<f64, D> {
        &self.nle
    }

    /// Joint accelerations of the last [`crate::algorithms::aba`].
    pub fn ddq(&self) -> &OVector<f64, D> {
        &self.ddq
    }

    /// Mass matrix `M(q)` of the last [`crate::algorithms::crba`] (both triangles filled).
    pub fn mass_matrix(&self) -> &OMatrix<f64, D, D> {
        &self.mass
    }

    /// Coriolis matrix `C(q, v)` of the last [`crate::algorithms::coriolis_matrix`].
    pub fn coriolis_matrix(&self) -> &OMatrix<f64, D, D> {
        &self.coriolis
    }

    /// `∂g/∂q` of the last [`crate::algorithms::gravity_derivative`] (symmetric).
    pub fn gravity_derivative(&self) -> &OMatrix<f64, D, D> {
        &self.gravity_derivative
    }

    /// The frame Jacobian of the last [`crate::algorithms::frame_jacobian`].
    pub fn jacobian(&self) -> &OMatrix<f64, U6, D> {
        &self.jacobian
    }

    /// World pose of a frame after forward kinematics.
    ///
    /// # Panics
    ///
    /// If `frame` belongs to another model with more frames.
    pub fn frame_placement(&self, frame: FrameId) -> &Se3 {
        &self.o_m_f[frame.0]
    }

    /// World pose of body `i` after forward kinematics.
    ///
    /// # Panics
    ///
    /// If `i >= nb`.
    pub fn body_placement(&self, i: usize) -> &Se3 {
        &self.o_m_i[i]
    }

    /// Spatial velocity of body `i` in its own frame after a velocity pass
    /// ([`crate::algorithms::forward_kinematics_velocity`], RNEA, energies; ABA works in
    /// the world frame and leaves it).
    ///
    /// # Panics
    ///
    /// If `i >= nb`.
    pub fn body_velocity(&self, i: usize) -> &Motion {
        &self.v[i]
    }
}
