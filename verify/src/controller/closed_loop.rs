//! The paper's closed loop as one diagram: flexible-joint robot (links, joint springs,
//! motors), an environment on the end effector, and the unified controller as a
//! [`ControllerBlock`].

use core::ops::Range;
use std::sync::Arc;

use nalgebra::{DefaultAllocator, Dim, OVector, Vector6};
use phorce_control::unified::UnifiedAllocator;
use phorce_control::{ControllerBlock, MotorSide, Reference, UnifiedController};
use phorce_core::diagram::{Diagram, DiagramBuilder};
use phorce_dynamics::blocks::{
    MotorBlock, RigidBodyBlock, add_flexible_joint_robot, frame_pose, wire_environment,
};
use phorce_dynamics::environment::{Environment, EnvironmentBlock};
use phorce_dynamics::{FlexibleJointModel, RobotData};
use proptest::prelude::*;

use super::ControllerCaseRanges;
use crate::error::VerifyError;

/// The closed loop of the paper's Fig. 4 as a [`Diagram`] with two exported signal ports.
///
/// # Math
/// Storage `H = ½q̇ᵀM(q)q̇ + V_g(q) + ½φᵀKφ + ½θ̇ᵀBθ̇ + H_env + S_I + T − U(θ)` (plant,
/// environment and [`ControllerBlock`]); every interconnection is power-conserving (feedback
/// bonds, the transformer `J(q)`), so `Ḣ = −d_springs − d_env − d_controller ≤ 0` for a
/// passive environment and a passive controller.
///
/// # Ports
/// `wrench` (#0, Cartesian, 6) and `wrench_rate` (#1): the controller's measured `F_ext`,
/// `Ḟ_ext` — signals, zero power (see [`ControllerBlock`]). Feed them from the environment's
/// contact in a simulation; an audit draws them at random.
///
/// # Frames
/// State: the blocks in the order `link` (`q`, `q̇`), `spring` (`φ`), `motor` (`θ`, `θ̇`),
/// `env` (the contact frame's pose), `controller`; see [`ClosedLoop::state_into`].
pub struct ClosedLoop<D: Dim> {
    /// The diagram.
    pub diagram: Diagram,
    n: usize,
    env: Range<usize>,
    controller: Range<usize>,
    _dim: core::marker::PhantomData<D>,
}

/// Builds the closed loop of `model`, `controller` (with its constant `reference`; the motors
/// are the plant's) and the environment `env` at the controller's frame.
///
/// # Errors
/// [`VerifyError::Control`] when the controller does not drive a flexible-joint robot with
/// `model`'s number of joints, and the builders' errors.
pub fn flexible_closed_loop<D, E>(
    model: &FlexibleJointModel<D>,
    controller: UnifiedController<D>,
    reference: Reference,
    env: E,
) -> Result<ClosedLoop<D>, VerifyError>
where
    D: Dim,
    E: Environment + 'static,
    DefaultAllocator: UnifiedAllocator<D>,
{
    let n = model.rigid().nv();
    if controller.robot().rigid().nv() != n {
        return Err(VerifyError::WrongSize {
            what: "the controller's robot".into(),
            expected: n,
            found: controller.robot().rigid().nv(),
        });
    }
    let frame = controller.frame();
    let mut b = DiagramBuilder::new();
    let h = add_flexible_joint_robot(&mut b, "", model, true)?;
    let env = wire_environment(
        &mut b,
        "env",
        EnvironmentBlock::new(env),
        h.link,
        RigidBodyBlock::EXTERNAL,
        model.rigid(),
        frame,
    )?;
    let c = b.add(
        "controller",
        ControllerBlock::try_new(controller, reference, MotorSide::External)?,
    );
    b.feedback(
        "drive",
        h.motor.port(MotorBlock::DRIVE),
        c.port(ControllerBlock::JOINT),
    );
    b.export("wrench", c.port(ControllerBlock::WRENCH));
    b.export("wrench_rate", c.port(ControllerBlock::WRENCH_RATE));
    let diagram = b.build()?;
    Ok(ClosedLoop {
        env: diagram.state_range(env),
        controller: diagram.state_range(c),
        diagram,
        n,
        _dim: core::marker::PhantomData,
    })
}

impl<D: Dim> ClosedLoop<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// The number of joints.
    pub fn joints(&self) -> usize {
        self.n
    }

    /// Writes the state for links `(q, q̇)`, motors `(θ, θ̇)`, the contact frame's `pose`
    /// and the controller's `h_i`, `x_t` (the controller's `θ` is the motors').
    ///
    /// # Panics
    /// When a length does not fit.
    pub fn state_into(
        &self,
        link: (&[f64], &[f64]),
        motor: (&[f64], &[f64]),
        pose: &nalgebra::Isometry3<f64>,
        integral: &Vector6<f64>,
        x_t: f64,
        x: &mut [f64],
    ) {
        let n = self.n;
        let ((q, qd), (th, thd)) = (link, motor);
        x[..n].copy_from_slice(q);
        x[n..2 * n].copy_from_slice(qd);
        for i in 0..n {
            x[2 * n + i] = th[i] - q[i];
        }
        x[3 * n..4 * n].copy_from_slice(th);
        x[4 * n..5 * n].copy_from_slice(thd);
        EnvironmentBlock::<phorce_dynamics::environment::FreeSpace>::state_from_pose(
            pose,
            &mut x[self.env.clone()],
        );
        let c = self.controller.start;
        x[c..c + n].copy_from_slice(th);
        x[c + n..c + n + 6].copy_from_slice(integral.as_slice());
        x[c + n + 6] = x_t;
    }

    /// Random states of the loop within `ranges` (links at `nominal ± position_spread` with
    /// velocities within `±speed`, spring deflections within `±deflection`, motor velocities
    /// within `±speed`, the contact frame at its forward-kinematics pose) and random signals
    /// `F_ext`, `Ḟ_ext`.
    ///
    /// # Errors
    /// [`VerifyError::WrongSize`] for a nominal configuration of the wrong size.
    pub fn cases(
        &self,
        model: &FlexibleJointModel<D>,
        frame: phorce_dynamics::FrameId,
        ranges: &ControllerCaseRanges,
        deflection: f64,
    ) -> Result<impl Strategy<Value = (Vec<f64>, Vec<f64>)> + Clone + use<D>, VerifyError>
    where
        RobotData<D>: Send,
    {
        let n = self.n;
        crate::error::check_len("the nominal configuration", n, ranges.nominal.len())?;
        let rigid = Arc::new(model.rigid().clone());
        let layout = ClosedLoop::<D> {
            diagram: DiagramBuilder::new().build()?,
            n,
            env: self.env.clone(),
            controller: self.controller.clone(),
            _dim: core::marker::PhantomData,
        };
        let nx = phorce_core::block::Block::state_dim(&self.diagram);
        let r = ranges.clone();
        let (lo, hi) = r.tank_energy;
        let v = |n: usize, s: f64| prop::collection::vec(-s..=s, n);
        let layout = Arc::new(layout);
        Ok((
            (v(n, r.position_spread), v(n, r.speed), v(n, deflection)),
            (v(n, r.speed), v(6, r.integral), 0.0..=1.0f64),
            (v(6, r.wrench), v(6, r.wrench_rate)),
        )
            .prop_map(move |((dq, qd, phi), (thd, h_i, a), (w, wr))| {
                let q: Vec<f64> = (0..n).map(|i| r.nominal[i] + dq[i]).collect();
                let th: Vec<f64> = (0..n).map(|i| q[i] + phi[i]).collect();
                let qv = OVector::<f64, D>::from_column_slice_generic(
                    D::from_usize(n),
                    nalgebra::U1,
                    &q,
                );
                // The case generator's own kinematics buffer, one per case (a case allocates
                // its state vectors anyway): no lock shared between the strategy's clones.
                let pose = frame_pose(&rigid, &mut RobotData::new(&rigid), &qv, frame)
                    .unwrap_or(nalgebra::Isometry3::identity());
                let mut x = vec![0.0; nx];
                let x_t = (2.0 * lo * (hi / lo).powf(a)).sqrt();
                layout.state_into(
                    (&q, &qd),
                    (&th, &thd),
                    &pose,
                    &Vector6::from_column_slice(&h_i),
                    x_t,
                    &mut x,
                );
                let mut u = w;
                u.extend_from_slice(&wr);
                (x, u)
            }))
    }
}
