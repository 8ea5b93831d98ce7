//! From a validated scenario to the objects of a run: models, controller parameters, the
//! initial state, the task-energy estimates.

use nalgebra::{
    DefaultAllocator, Dim, Isometry3, Matrix3, Matrix6, OVector, Rotation3, UnitQuaternion,
    Vector3, Vector6,
};
use phorce_control::blocks::NullSpaceParams;
use phorce_control::{
    CartesianImpedanceParams, ContactShapingParams, ControlledRobot, CriticalDampingParams,
    DampingParams, ForcePidParams, TankParams, UnifiedParams, Variant, VelocityMode,
};
use phorce_dynamics::algorithms::forward_kinematics;
use phorce_dynamics::{
    FixedPointOptions, FlexibleJointModel, JointAllocator, RobotData, RobotModel, urdf,
};
use phorce_tanks::{ContactStatics, Detach, Release, TaskEnergy};

use super::RunError;
use super::diagram::{Dof, JointState};
use crate::scenario::schema::{EnvironmentSpec, ScenarioFile, TankSpec};

use crate::scenario::robot::{LWR3_FLEXIBLE, LWR3_URDF, ResolvedRobot};
use crate::scenario::schema::Joints;

/// The robot of a run, in the dimension `D`: the links, and either the flexible joints or
/// the rigid joints' armature.
#[derive(Clone, Debug)]
pub struct Robot<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// The links.
    pub rigid: RobotModel<D>,
    /// The flexible-joint model (links, springs, rotors) when the joints are flexible.
    pub flexible: Option<FlexibleJointModel<D>>,
    /// The armature per joint \[kg·m²\] when the joints are rigid and have one.
    pub armature: Option<Vec<f64>>,
}

impl<D: Dim> Robot<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// The flexible-joint model when the joints are flexible.
    pub fn flexible_joints(&self) -> Option<&FlexibleJointModel<D>> {
        self.flexible.as_ref()
    }

    /// The armature when the joints are rigid and have one.
    pub fn rigid_armature(&self) -> Option<&[f64]> {
        self.armature.as_deref()
    }

    /// The robot as the controller sees it, with the plant's inertia: its flexible joints
    /// (links and rotors), or its rigid links with the drives' armature when they have one
    /// ([`ControlledRobot::RigidWithArmature`]: the controller's inertia-based designs use
    /// `M(q) + diag(a)`, the plant's inertia), else the bare links.
    ///
    /// # Errors
    /// [`RunError::Model`] for an armature the controller refuses (wrong length, negative or
    /// not finite; the scenario's loader checks it first).
    pub fn controlled(&self) -> Result<ControlledRobot<D>, RunError> {
        Ok(match (&self.flexible, &self.armature) {
            (Some(f), _) => ControlledRobot::Flexible(f.clone()),
            (None, Some(a)) => ControlledRobot::rigid_with_armature(self.rigid.clone(), a)
                .map_err(|e| RunError::Model(format!("robot.armature: {e}")))?,
            (None, None) => ControlledRobot::Rigid(self.rigid.clone()),
        })
    }
}

/// The robot of `s` as read and checked at load time (read now if `s` was built without
/// loading).
///
/// # Errors
/// [`RunError::Model`] naming the field and the file.
pub fn resolved(s: &ScenarioFile) -> Result<std::sync::Arc<ResolvedRobot>, RunError> {
    match &s.robot.resolved {
        Some(r) => Ok(std::sync::Arc::clone(r)),
        None => crate::scenario::robot::resolve(&s.robot)
            .map(std::sync::Arc::new)
            .map_err(|(field, message)| RunError::Model(format!("{field}: {message}"))),
    }
}

/// The robot of `s` in the dimension `D` (`Const<N>` with `N` its number of joints, or
/// `Dyn`).
///
/// # Errors
/// [`RunError::Model`] when the robot's files do not make a robot of dimension `D`, or the
/// joints are flexible without flexible-joint data.
pub fn robot<D: Dim>(s: &ScenarioFile) -> Result<Robot<D>, RunError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let r = resolved(s)?;
    let rigid = r.rigid::<D>().map_err(RunError::Model)?;
    Ok(match s.robot.joints {
        Joints::Flexible => {
            let flexible = r
                .flexible(&rigid)
                .map_err(RunError::Model)?
                .ok_or_else(|| {
                    RunError::Model(format!(
                        "robot.flexible: flexible joints of {} need their stiffness and motor \
                     inertia",
                        r.urdf_name
                    ))
                })?;
            Robot {
                rigid,
                flexible: Some(flexible),
                armature: None,
            }
        }
        Joints::Rigid => Robot {
            rigid,
            flexible: None,
            armature: r.armature.clone(),
        },
    })
}

/// The rigid and flexible LWR-III models.
pub fn lwr3() -> Result<(RobotModel<Dof>, FlexibleJointModel<Dof>), RunError> {
    lwr3_in::<Dof>()
}

/// The rigid and flexible LWR-III models in the dimension `D` (`Const<7>` or `Dyn`).
pub fn lwr3_in<D: Dim>() -> Result<(RobotModel<D>, FlexibleJointModel<D>), RunError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let rigid = urdf::parse_str::<D>(LWR3_URDF, "models/lwr3.urdf")
        .map_err(|e| RunError::Model(e.to_string()))?;
    let flexible = FlexibleJointModel::from_json_str(rigid.clone(), LWR3_FLEXIBLE)
        .map_err(|e| RunError::Model(e.to_string()))?;
    Ok((rigid, flexible))
}

/// The controller variant named in a scenario.
pub fn variant(name: &str) -> Variant {
    match name {
        "impedance" => Variant::ImpedanceOnly,
        "force" => Variant::ForceOnly,
        "unified-no-tank" => Variant::UnifiedWithoutTank,
        _ => Variant::UnifiedWithTank,
    }
}

/// [`initial_state_of`] for the scenario's joints on the model `flexible` (its links alone
/// when the joints are rigid).
///
/// # Errors
/// As [`initial_state_of`].
pub fn initial_state<D: Dim>(
    s: &ScenarioFile,
    flexible: &FlexibleJointModel<D>,
) -> Result<JointState<D>, RunError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let robot = Robot {
        rigid: flexible.rigid().clone(),
        flexible: (s.robot.joints == Joints::Flexible).then(|| flexible.clone()),
        armature: None,
    };
    initial_state_of(s, &robot)
}

/// The initial plant state at rest at `q0`: motors at `θ = ζ(q0) = q0 + K⁻¹g(q0)` (joint
/// springs holding the links against gravity, Sec. III-A).
///
/// # Errors
/// [`RunError::Model`] when `robot.q0_deg` has another number of entries than the robot has
/// joints, or `ζ(q0)` cannot be computed.
pub fn initial_state_of<D: Dim>(
    s: &ScenarioFile,
    robot: &Robot<D>,
) -> Result<JointState<D>, RunError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let n = robot.rigid.nv();
    if s.robot.q0_deg.len() != n {
        return Err(RunError::Model(format!(
            "robot.q0_deg has {} entries, the robot has {n} joints",
            s.robot.q0_deg.len()
        )));
    }
    let dim = D::from_usize(n);
    let mut x = JointState::zeros(dim);
    for (q, d) in x.q.iter_mut().zip(&s.robot.q0_deg) {
        *q = d.to_radians();
    }
    x.theta.copy_from(&x.q);
    if let Some(flexible) = robot.flexible_joints() {
        let mut data = RobotData::new(flexible.rigid());
        flexible
            .zeta_into(&mut data, &x.q, &mut x.theta)
            .map_err(|e| RunError::Model(e.to_string()))?;
    }
    Ok(x)
}

/// The pose of `frame` at `q`.
///
/// # Errors
/// [`RunError::Model`] when the frame does not exist or the kinematics fail.
pub fn pose_at<D: Dim>(
    rigid: &RobotModel<D>,
    frame: &str,
    q: &OVector<f64, D>,
) -> Result<Isometry3<f64>, RunError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let id = rigid
        .frame_id(frame)
        .map_err(|e| RunError::Model(e.to_string()))?;
    let mut data = RobotData::new(rigid);
    forward_kinematics(rigid, &mut data, q).map_err(|e| RunError::Model(e.to_string()))?;
    let x = data.frame_placement(id);
    let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(x.rotation));
    Ok(Isometry3::from_parts(x.translation.into(), r))
}

/// The two task-energy estimates of Sec. III-G for a contact with `env` (a horizontal
/// surface, `K_W = k n nᵀ`, `n = z`) and the set-point `setpoint`, if they exist.
pub fn task_energies(
    s: &ScenarioFile,
    env: &EnvironmentSpec,
    setpoint: &Vector3<f64>,
) -> Option<(TaskEnergy, TaskEnergy)> {
    if env.kind == "free" {
        return None;
    }
    let kt = &s.controller.translational_stiffness;
    let statics = ContactStatics::try_new(
        Matrix3::from_diagonal(&Vector3::new(kt[0], kt[1], kt[2])),
        Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, env.stiffness),
        *setpoint,
        Vector3::new(0.0, 0.0, env.height),
    )
    .ok()?;
    let f = Vector3::from(s.task.desired_force);
    let paper = TaskEnergy::paper_eq25(&statics, &f).ok()?;
    let physical = TaskEnergy::physical_estimate(&statics, &f).ok()?;
    Some((paper, physical))
}

/// The controller parameters of a scenario for `variant` (shaping on unless
/// `without_shaping`), with the initial tank energy `initial_energy`.
pub fn params(
    s: &ScenarioFile,
    variant: Variant,
    without_shaping: bool,
    initial_energy: f64,
) -> UnifiedParams {
    params_with_tank(s, &s.tank, variant, without_shaping, initial_energy)
}

/// [`params`] with the tank `tank` in place of the scenario's (a variant's `[tank]`).
pub fn params_with_tank(
    s: &ScenarioFile,
    tank: &TankSpec,
    variant: Variant,
    without_shaping: bool,
    initial_energy: f64,
) -> UnifiedParams {
    let c = &s.controller;
    let kt = c.translational_stiffness;
    let kr = c.rotational_stiffness;
    let damping = match (&c.damping_diagonal, c.damping.as_str()) {
        (Some(d), "constant") => {
            DampingParams::Constant(Matrix6::from_diagonal(&Vector6::from(*d)))
        }
        _ => DampingParams::Critical(CriticalDampingParams {
            damping_ratio: c.damping_ratio,
            ..CriticalDampingParams::default()
        }),
    };
    UnifiedParams {
        variant,
        impedance: CartesianImpedanceParams {
            translational_stiffness: Matrix3::from_diagonal(&Vector3::from(kt)),
            rotational_stiffness: Matrix3::from_diagonal(&Vector3::from(kr)),
        },
        damping,
        force: ForcePidParams {
            proportional: Vector6::repeat(c.force.kp),
            derivative: Vector6::repeat(c.force.kd),
            integral: Vector6::repeat(c.force.ki),
            integral_limit: Vector6::repeat(c.force.integral_limit),
            derivative_cutoff_hz: c.force.derivative_cutoff_hz,
            period: 1.0 / c.rate_hz,
        },
        shaping: if without_shaping {
            None
        } else {
            c.shaping.as_ref().map(|sh| ContactShapingParams {
                d_max: sh.d_max,
                phi_max: sh.phi_max,
                ..ContactShapingParams::default()
            })
        },
        tank: TankParams {
            lower_limit: tank.lower_limit,
            upper_limit: tank.upper_limit,
            initial_energy,
            reserve_factor: 2.0,
            max_joint_speed: tank.max_joint_speed,
            max_joint_acceleration: tank.max_joint_acceleration,
            // Validated names (src/scenario/validate.rs); an unknown one is the default.
            detach: Detach::from_name(&tank.detach).unwrap_or_default(),
            release: Release::from_name(&tank.release).unwrap_or_default(),
        },
        velocity: VelocityMode::Exact,
        static_equivalent: FixedPointOptions {
            tolerance: 1e-12,
            max_iterations: 200,
            warm_start: true,
        },
        null_space: c.null_space.as_ref().map(|n| NullSpaceParams {
            stiffness: n.stiffness,
            damping: n.damping,
            ..NullSpaceParams::default()
        }),
    }
}
