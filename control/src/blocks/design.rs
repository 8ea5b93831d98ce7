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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::unified::VelocityMode;
    use crate::{CriticalDampingParams, DampingScratch};
    use nalgebra::{Const, SVector, Vector6};
    use phorce_dynamics::{FixedPointOptions, FlexibleJointModel, urdf};

    fn robots() -> [ControlledRobot<Const<7>>; 2] {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lwr3.urdf");
        let rigid = urdf::load_file::<Const<7>>(path).unwrap();
        let json = include_str!("../../../models/lwr3_flexible.json");
        let flexible = FlexibleJointModel::from_json_str(rigid.clone(), json).unwrap();
        [
            ControlledRobot::Rigid(rigid),
            ControlledRobot::Flexible(flexible),
        ]
    }

    #[test]
    fn a_constant_design_is_its_matrix_from_the_start() {
        let d = Matrix6::from_diagonal(&Vector6::new(40.0, 30.0, 20.0, 3.0, 2.0, 1.0));
        let design = DampingDesign::Constant(ConstantDamping::try_new(d).unwrap());
        assert_eq!(design.initial(), d);
        let critical =
            DampingDesign::Critical(CriticalDamping::try_new(Default::default()).unwrap());
        assert_eq!(critical.initial(), Matrix6::zeros());
        let [robot, _] = robots();
        let mut context = RobotContext::new(&robot);
        let mut scratch = DampingScratch::new(Const::<7>);
        let mut out = Matrix6::repeat(7.0);
        let status = design.design_into(
            &robot,
            &mut context,
            &Matrix6::identity(),
            &mut scratch,
            &mut out,
        );
        assert_eq!((status, out), (DampingStatus::Exact, d));
    }

    #[test]
    fn the_critical_design_squares_to_four_times_the_stiffness_in_the_task_inertia() {
        // The double diagonalisation Λ = QQᵀ, K = QK₀Qᵀ, D = 2ζQK₀^½Qᵀ gives
        // (Λ⁻¹D)² = 4ζ² Λ⁻¹K, checked with Λ⁻¹ = J M⁻¹ Jᵀ from the context's inertia
        // (`M(q̄) + B` for the flexible robot) by nalgebra's LU inverse, a second method. At
        // this pose no eigenvalue of Λ⁻¹ is near the floor (status Exact). Tolerance: products
        // of matrices with entries up to ~1e4 and cond(Λ) ~ 1e2, 1e-9 of the largest entry.
        let k = Matrix6::from_diagonal(&Vector6::new(1500.0, 1200.0, 1000.0, 200.0, 150.0, 100.0));
        let zeta = 0.7;
        let design = DampingDesign::Critical(
            CriticalDamping::try_new(CriticalDampingParams {
                damping_ratio: zeta,
                ..Default::default()
            })
            .unwrap(),
        );
        let theta = SVector::<f64, 7>::from([0.1, 0.4, -0.2, -1.5, 0.3, 1.5, 0.2]);
        let mut designs = Vec::new();
        for robot in robots() {
            let frame = robot.rigid().frame_id("lwr3_ee").unwrap();
            let mut context = RobotContext::new(&robot);
            context
                .update(
                    &robot,
                    frame,
                    VelocityMode::Exact,
                    FixedPointOptions::default(),
                    &theta,
                    &SVector::<f64, 7>::zeros(),
                )
                .unwrap();
            let mut scratch = DampingScratch::new(Const::<7>);
            let mut d = Matrix6::zeros();
            let status = design.design_into(&robot, &mut context, &k, &mut scratch, &mut d);
            assert_eq!(status, DampingStatus::Exact);
            let m_inv = context.inertia(&robot).try_inverse().unwrap();
            let j = *context.jacobian();
            let lambda_inv = j * m_inv * j.transpose();
            let lhs = (lambda_inv * d) * (lambda_inv * d);
            let rhs = lambda_inv * k * (4.0 * zeta * zeta);
            assert!(
                (lhs - rhs).amax() <= 1e-9 * rhs.amax(),
                "(Λ⁻¹D)² = {lhs}, 4ζ²Λ⁻¹K = {rhs}"
            );
            designs.push(d);
        }
        // The rotor inertias B make the flexible robot's design differ from the rigid one's.
        assert!((designs[0] - designs[1]).amax() > 1e-3 * designs[0].amax());
    }
}
