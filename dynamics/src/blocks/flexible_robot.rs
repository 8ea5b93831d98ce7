//! The flexible-joint robot composed from link, joint-spring and motor blocks.

use super::{JointSpringBlock, MotorBlock, RigidBodyBlock};
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::flexible::FlexibleJointModel;
use nalgebra::{DefaultAllocator, Dim};
use phorce_core::diagram::{Diagram, DiagramBuilder, ExportedPort, Handle};
use phorce_core::port::Joint;

/// The handles of the three blocks of a flexible-joint robot added to a builder.
#[derive(Debug)]
pub struct FlexibleJointHandles<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// The links (`q`, `q̇`), a [`RigidBodyBlock`].
    pub link: Handle<RigidBodyBlock<D>>,
    /// The joint springs (`φ = θ − q`).
    pub spring: Handle<JointSpringBlock<D>>,
    /// The motors (`θ`, `θ̇`).
    pub motor: Handle<MotorBlock<D>>,
}

/// Adds the flexible-joint robot of the paper's eqs. (2)-(4) to `b` as three blocks named
/// `"{prefix}link"`, `"{prefix}spring"`, `"{prefix}motor"`, wired
///
/// ```text
/// motor.spring ──feedback── spring.motor      (θ̇ → spring, −τ_J → rotors)
/// link.joint   ──feedback── spring.link       (q̇ → spring,  τ_J → links)
/// ```
///
/// (feedback bonds `"{prefix}motor-spring"`, `"{prefix}spring-link"`). Left for the caller
/// to wire or export: the motor's `drive` port ([`MotorBlock::DRIVE`], the motor torque
/// `τ_m`) and, with `external_port`, the link's `external` port
/// ([`RigidBodyBlock::EXTERNAL`], `τ_ext`, e.g. to an environment by
/// [`super::wire_environment`]).
///
/// # Causality
/// Motor and link are inertias (effort-in); the spring sits between them and is flow-in on
/// both sides, so each bond is a plain negative feedback and no junction is needed. Damping in
/// the spring makes it feedthrough, which is harmless: the inertias have none.
///
/// # Errors
/// [`DynamicsError::InvalidParameter`] for a stiffness, damping or motor inertia that is not
/// finite and positive (non-negative for the damping) — normally already refused by
/// [`FlexibleJointModel`].
pub fn add_flexible_joint_robot<D>(
    b: &mut DiagramBuilder,
    prefix: &str,
    model: &FlexibleJointModel<D>,
    external_port: bool,
) -> Result<FlexibleJointHandles<D>, DynamicsError>
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    add_flexible_joint_robot_with_externals(b, prefix, model, usize::from(external_port))
}

/// As [`add_flexible_joint_robot`], with `externals` external ports on the links
/// ([`RigidBodyBlock::with_external_ports`]; reach port `k` with
/// [`RigidBodyBlock::external`]), e.g. one for an environment and one for a push.
///
/// # Errors
/// As [`add_flexible_joint_robot`].
pub fn add_flexible_joint_robot_with_externals<D>(
    b: &mut DiagramBuilder,
    prefix: &str,
    model: &FlexibleJointModel<D>,
    externals: usize,
) -> Result<FlexibleJointHandles<D>, DynamicsError>
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    let mut spring = JointSpringBlock::<D>::try_new(model.stiffness().as_slice())?;
    if let Some(d) = model.damping() {
        spring = spring.with_damping(d.as_slice())?;
    }
    let motor = MotorBlock::<D>::try_new(model.motor_inertia().as_slice())?;
    let link = RigidBodyBlock::new(model.rigid().clone()).with_external_ports(externals);
    let link = b.add(format!("{prefix}link"), link);
    let spring = b.add(format!("{prefix}spring"), spring);
    let motor = b.add(format!("{prefix}motor"), motor);
    b.feedback(
        format!("{prefix}motor-spring"),
        motor.port(MotorBlock::SPRING),
        spring.port(JointSpringBlock::MOTOR),
    );
    b.feedback(
        format!("{prefix}spring-link"),
        link.port(RigidBodyBlock::JOINT),
        spring.port(JointSpringBlock::LINK),
    );
    Ok(FlexibleJointHandles {
        link,
        spring,
        motor,
    })
}

/// The flexible-joint robot as a closed [`Diagram`] with one port, the motor torque.
///
/// # Math
/// Storage `H = ½q̇ᵀM(q)q̇ + V_g(q) + ½φᵀKφ + ½θ̇ᵀBθ̇`, dissipation `φ̇ᵀDφ̇`, and
/// `Ḣ = θ̇ᵀτ_m − φ̇ᵀDφ̇` (Spong 1987; Ott 2008, sec. 2.2).
///
/// # Ports
/// `tau_m` (#0, [`Joint<D>`]): effort-in — receives the motor torques `τ_m`, returns `θ̇`.
///
/// # Frames
/// State layout (the order of the blocks): `(q, q̇)` of the links (`2n`), `φ` of the springs
/// (`n`), `(θ, θ̇)` of the motors (`2n`); see [`FlexibleJointDiagram::state_into`].
pub struct FlexibleJointDiagram<D: Dim> {
    /// The diagram.
    pub diagram: Diagram,
    /// Its motor-torque port.
    pub motor_torque: ExportedPort<Joint<D>>,
    n: usize,
}

impl<D: Dim> core::fmt::Debug for FlexibleJointDiagram<D> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("FlexibleJointDiagram")
            .field("joints", &self.n)
            .field("motor_torque", &self.motor_torque)
            .finish_non_exhaustive()
    }
}

impl<D> FlexibleJointDiagram<D>
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    /// Builds the diagram for `model`.
    ///
    /// # Errors
    /// As [`add_flexible_joint_robot`]; [`DynamicsError::Diagram`] if the core builder
    /// refuses the diagram (a bug).
    pub fn try_new(model: &FlexibleJointModel<D>) -> Result<Self, DynamicsError> {
        let mut b = DiagramBuilder::new();
        let h = add_flexible_joint_robot(&mut b, "", model, false)?;
        let motor_torque = b.export("tau_m", h.motor.port(MotorBlock::DRIVE));
        Ok(Self {
            diagram: b.build()?,
            motor_torque,
            n: model.rigid().nv(),
        })
    }

    /// The number of joints.
    pub fn joints(&self) -> usize {
        self.n
    }

    /// Writes the diagram state for link `(q, q̇)` and motor `(θ, θ̇)`, with the spring
    /// deflection `φ = θ − q` (`x` has `5n` values).
    ///
    /// # Panics
    /// When a length differs from the number of joints (`5n` for `x`).
    pub fn state_into(&self, q: &[f64], qd: &[f64], theta: &[f64], theta_d: &[f64], x: &mut [f64]) {
        let n = self.n;
        assert!(
            q.len() == n
                && qd.len() == n
                && theta.len() == n
                && theta_d.len() == n
                && x.len() == 5 * n,
            "wrong sizes for the flexible-joint state: n = {n}, x must have {} values",
            5 * n
        );
        x[..n].copy_from_slice(q);
        x[n..2 * n].copy_from_slice(qd);
        for i in 0..n {
            x[2 * n + i] = theta[i] - q[i];
        }
        x[3 * n..4 * n].copy_from_slice(theta);
        x[4 * n..].copy_from_slice(theta_d);
    }
}
