//! `J_θ` as a modulated transformer between the joint port and the Cartesian port.

use nalgebra::{DefaultAllocator, Dim, OVector, Vector6};

use crate::context::RobotContext;
use crate::unified::UnifiedAllocator;

/// The modulated transformer `J_θ` (eqs. (5), (7), (9)): flows `ẋ = J_θ θ̇` (computed by
/// [`RobotContext::update`]), efforts `τ = J_θᵀ F`. Power-preserving: `τᵀθ̇ = Fᵀẋ`.
///
/// # Ports
/// A [`Joint<D>`](phorce_core::port::Joint) port (`τ`, `θ̇`) and a
/// [`Cartesian`](phorce_core::port::Cartesian) port (`F`, `ẋ`), modulated by the context's
/// configuration.
///
/// # Allocation
/// None.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TaskTransformer;

impl TaskTransformer {
    /// `τ = J_θᵀ F` at the context's configuration, into `tau`.
    pub fn torque_into<D: Dim>(
        &self,
        context: &RobotContext<D>,
        wrench: &Vector6<f64>,
        tau: &mut OVector<f64, D>,
    ) where
        DefaultAllocator: UnifiedAllocator<D>,
    {
        crate::jacobian_transpose_into(context.jacobian(), wrench, tau);
    }
}
