//! The damping design: which `D_x` the damper uses this tick.

use nalgebra::{DefaultAllocator, Dim, Matrix6};

use crate::context::RobotContext;
use crate::unified::{ControlledRobot, UnifiedAllocator};
use crate::{ConstantDamping, CriticalDamping, DampingScratch, DampingStatus};

/// The damping design block: a constant `D_x`, or critical damping designed each tick from the
/// Cartesian inertia at the context's configuration (the double diagonalisation of
/// [`CriticalDamping`], with `M(q̄) + B` for a flexible-joint robot and `M(q) + diag(a)` for
/// rigid drives with armature `a`, read from [`RobotContext::inertia`]).
// A plain parameter: a 6×6 matrix inline is cheaper than a box.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum DampingDesign {
    /// A constant symmetric positive semi-definite `D_x`.
    Constant(ConstantDamping),
    /// Critical damping for the impedance's stiffness.
    Critical(CriticalDamping),
}

impl DampingDesign {
    /// The `D_x` before the first tick (the constant one, else zero).
    pub fn initial(&self) -> Matrix6<f64> {
        match self {
            DampingDesign::Constant(c) => *c.matrix(),
            DampingDesign::Critical(_) => Matrix6::zeros(),
        }
    }

    /// Designs `D_x` for the stiffness `stiffness` at the context's configuration into `d_x`.
    ///
    /// # Allocation
    /// None (the scratch is the caller's).
    pub fn design_into<D: Dim>(
        &self,
        robot: &ControlledRobot<D>,
        context: &mut RobotContext<D>,
        stiffness: &Matrix6<f64>,
        scratch: &mut DampingScratch<D>,
        d_x: &mut Matrix6<f64>,
    ) -> DampingStatus
    where
        DefaultAllocator: UnifiedAllocator<D>,
    {
        match self {
            DampingDesign::Constant(c) => {
                *d_x = *c.matrix();
                DampingStatus::Exact
            }
            DampingDesign::Critical(c) => {
                context.inertia(robot);
                c.design_into(stiffness, &context.jacobian, &context.inertia, scratch, d_x)
            }
        }
    }
}
