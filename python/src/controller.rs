//! `phorce.Controller`: the unified controller of phorce-control behind a thin binding.
//!
//! The binding owns a [`UnifiedController`] (an immutable law) and its [`UnifiedState`], and
//! copies each tick's NumPy inputs into buffers allocated once at construction; the Rust tick
//! itself allocates nothing. When the controller becomes a wiring of blocks (issue 14), only
//! [`Controller::build`] and the calls to `tick` here change.

use std::path::PathBuf;

use nalgebra::{
    DMatrix, DVector, Dyn, Isometry3, Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6,
};
use numpy::{PyArray1, PyArray2};
use phorce::runner::setup;
use phorce::scenario::ScenarioFile;
use phorce_control::{
    ContactShapingParams, ControlledRobot, CriticalDampingParams, DampingParams, DampingStatus,
    Measurement, Reference, TickReport, UnifiedController, UnifiedParams, UnifiedState, Variant,
};
use phorce_dynamics::algorithms::forward_kinematics;
use phorce_dynamics::{FlexibleJointModel, RobotData, RobotModel, urdf};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::array::{matrix, read_into, read_into_raw, vector, write_out};
use crate::errors::{bad_input, guard};

/// The scenario named or stored at `what` (a TOML path, a shipped scenario's name or
/// `scenarios/NAME.toml`), loaded by the CLI's own loader (`phorce::cli::load::scenario`), so
/// that its resolution, its messages and its provenance are the CLI's.
pub(crate) fn load_loaded(what: &str) -> PyResult<phorce::cli::load::Loaded> {
    phorce::cli::load::scenario(what, &[]).map_err(bad_input)
}

/// [`load_loaded`]'s scenario file.
pub(crate) fn load_scenario(what: &str) -> PyResult<ScenarioFile> {
    Ok(load_loaded(what)?.file)
}

fn variant_of(name: &str) -> PyResult<Variant> {
    match name {
        "impedance" => Ok(Variant::ImpedanceOnly),
        "force" => Ok(Variant::ForceOnly),
        "unified-no-tank" => Ok(Variant::UnifiedWithoutTank),
        "unified" => Ok(Variant::UnifiedWithTank),
        other => Err(bad_input(format!(
            "unknown variant `{other}` (valid: impedance, force, unified-no-tank, unified)"
        ))),
    }
}

fn diag3(name: &str, v: Option<Vec<f64>>, default: Matrix3<f64>) -> PyResult<Matrix3<f64>> {
    match v {
        None => Ok(default),
        Some(v) if v.len() == 3 => Ok(Matrix3::from_diagonal(&Vector3::new(v[0], v[1], v[2]))),
        Some(v) => Err(bad_input(format!(
            "wrong size for {name}: expected 3 diagonal entries, got {}",
            v.len()
        ))),
    }
}

/// The unified force/impedance controller with energy tank (Schindlbeck & Haddadin, ICRA
/// 2015, eq. (17) with (12)-(16) and the shaping of (21)-(23)), sampled at `rate_hz` with
/// zero-order hold.
///
/// `tick(q, qd, wrench)` returns the motor torque `τ_m` [N·m] to hold for one period. For a
/// rigid robot the law reads the joint state `q`, `q̇`; for a flexible-joint robot it reads
/// the motor state `θ`, `θ̇` (pass `theta=`, `theta_d=`; the link state is then not used by
/// the law, Sec. III-A). `wrench` is `F_ext`, the wrench the environment exerts on the robot
/// at the regulated frame's origin, base frame, force first [N, N·m].
///
/// Bad data on the control path is not an exception: a NaN or Inf in the wrench disables
/// the force part for that tick, in the state the controller holds its last impedance-only
/// torque (see `faults` and `status`); a wrong array shape is a `BadInputError`.
#[pyclass(module = "phorce._native")]
pub struct Controller {
    ctrl: UnifiedController<Dyn>,
    state: UnifiedState<Dyn>,
    reference: Reference,
    reference_set: bool,
    flexible: bool,
    fk_data: RobotData<Dyn>,
    position: DVector<f64>,
    velocity: DVector<f64>,
    link_position: DVector<f64>,
    wrench: Vector6<f64>,
    tau: DVector<f64>,
    last: TickReport,
}

impl Controller {
    fn build(robot: ControlledRobot<Dyn>, frame: &str, params: UnifiedParams) -> PyResult<Self> {
        let flexible = matches!(robot, ControlledRobot::Flexible(_));
        let ctrl = UnifiedController::try_new(robot, frame, params)
            .map_err(|e| bad_input(format!("controller: {e}")))?;
        let state = UnifiedState::new(&ctrl);
        let model = ctrl.robot().rigid();
        let n = model.nv();
        Ok(Self {
            fk_data: RobotData::new(model),
            state,
            reference: Reference::constant(Isometry3::identity(), Vector6::zeros()),
            reference_set: false,
            flexible,
            position: DVector::zeros(n),
            velocity: DVector::zeros(n),
            link_position: DVector::zeros(n),
            wrench: Vector6::zeros(),
            tau: DVector::zeros(n),
            last: TickReport::default(),
            ctrl,
        })
    }

    fn robot_from(
        urdf_path: Option<PathBuf>,
        flexible_json: Option<PathBuf>,
        scenario: Option<&ScenarioFile>,
    ) -> PyResult<ControlledRobot<Dyn>> {
        let rigid: RobotModel<Dyn> = match (&urdf_path, scenario) {
            (Some(p), _) => urdf::load_file::<Dyn>(p).map_err(bad_input)?,
            (None, Some(s)) => {
                // The scenario's own robot (`[robot]`: the LWR-III by default, or its URDF),
                // as the runner builds its controller's: flexible joints, or rigid links with
                // the drives' armature (the controller designs with `M(q) + diag(a)`).
                let robot = setup::robot::<Dyn>(s).map_err(|e| bad_input(e.to_string()))?;
                if flexible_json.is_none() {
                    return robot.controlled().map_err(|e| bad_input(e.to_string()));
                }
                robot.rigid
            }
            (None, None) => setup::lwr3()
                .map_err(|e| bad_input(format!("robot model: {e}")))?
                .0
                .to_dyn(),
        };
        match flexible_json {
            Some(p) => {
                let text = std::fs::read_to_string(&p)
                    .map_err(|e| bad_input(format!("cannot read {}: {e}", p.display())))?;
                let f = FlexibleJointModel::from_json_str(rigid, &text).map_err(bad_input)?;
                Ok(ControlledRobot::Flexible(f))
            }
            None => Ok(ControlledRobot::Rigid(rigid)),
        }
    }

    /// Reads the measurement into the buffers: sizes checked (`BadInputError`), values not
    /// (the controller's safe path handles NaN and Inf).
    fn read_measurement(
        &mut self,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        wrench: &Bound<'_, PyAny>,
        theta: Option<&Bound<'_, PyAny>>,
        theta_d: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        read_into_raw(q, "q", "nq", self.link_position.as_mut_slice())?;
        match (self.flexible, theta, theta_d) {
            (false, None, None) => {
                self.position.copy_from(&self.link_position);
                read_into_raw(qd, "qd", "nv", self.velocity.as_mut_slice())?;
            }
            (true, Some(th), Some(thd)) => {
                read_into_raw(th, "theta", "nv", self.position.as_mut_slice())?;
                read_into_raw(thd, "theta_d", "nv", self.velocity.as_mut_slice())?;
            }
            (flexible, _, _) => return Err(motor_state_mismatch(flexible)),
        }
        read_into_raw(wrench, "wrench", "6", self.wrench.as_mut_slice())
    }

    /// The tick on the buffered measurement, into `self.tau`.
    fn tick_buffers(&mut self) {
        if !self.reference_set {
            // The set-point defaults to the pose at the first measured link position.
            if forward_kinematics(
                self.ctrl.robot().rigid(),
                &mut self.fk_data,
                &self.link_position,
            )
            .is_ok()
                && self.link_position.iter().all(|x| x.is_finite())
            {
                let x = self.fk_data.frame_placement(self.ctrl.frame());
                let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                    x.rotation,
                ));
                self.reference.setpoint = Isometry3::from_parts(x.translation.into(), r);
                self.reference_set = true;
            }
        }
        let m = Measurement {
            position: &self.position,
            velocity: &self.velocity,
            wrench: &self.wrench,
        };
        self.last = self
            .ctrl
            .tick(&mut self.state, &m, &self.reference, &mut self.tau);
    }
}

/// The error for a motor state given to a rigid robot's controller, or missing for a
/// flexible one's.
fn motor_state_mismatch(flexible: bool) -> PyErr {
    if flexible {
        bad_input("a flexible-joint controller reads the motor state: pass theta= and theta_d=")
    } else {
        bad_input(
            "theta and theta_d are for a flexible-joint robot; this controller drives a rigid \
             robot (it reads q and qd)",
        )
    }
}

fn status_name(s: phorce_tanks::TankStatus) -> &'static str {
    use phorce_tanks::TankStatus as T;
    match s {
        T::Nominal => "nominal",
        T::Full => "full",
        T::Limited => "limited",
        T::Depleted => "depleted",
        T::Overdrawn => "overdrawn",
        T::Fault => "fault",
        _ => "other",
    }
}

fn fault_name(f: phorce_control::Fault) -> &'static str {
    use phorce_control::Fault as F;
    match f {
        F::NonFiniteMeasurement => "non-finite measurement",
        F::NonFiniteReference => "non-finite reference",
        F::NonFiniteState => "non-finite state",
        F::NonFiniteKinematics => "non-finite kinematics",
        F::NonFiniteOutput => "non-finite output",
        _ => "other",
    }
}

#[pymethods]
impl Controller {
    /// A controller for the robot of `urdf` (rigid, or flexible-joint with the joint
    /// elasticity of `flexible`, a JSON file as `models/lwr3_flexible.json`) regulating
    /// `ee_frame`. Every gain not given keeps phorce's default (Table I's simulation column,
    /// critical damping, `ρ` on): see `phorce.Controller.defaults()`.
    ///
    /// Raises `BadInputError` for a bad file, an unknown frame or variant, or gains the
    /// controller refuses (with the controller's message).
    #[new]
    #[pyo3(signature = (
        urdf, ee_frame, *, flexible=None, variant="unified", rate_hz=1000.0,
        translational_stiffness=None, rotational_stiffness=None, damping_ratio=None,
        damping_diagonal=None, kp=None, kd=None, ki=None, integral_limit=None,
        derivative_cutoff_hz=None, shaping=true, d_max=None, phi_max=None,
        tank_lower=None, tank_upper=None, tank_initial=None, max_joint_speed=None
    ))]
    fn new(
        urdf: PathBuf,
        ee_frame: &str,
        flexible: Option<PathBuf>,
        variant: &str,
        rate_hz: f64,
        translational_stiffness: Option<Vec<f64>>,
        rotational_stiffness: Option<Vec<f64>>,
        damping_ratio: Option<f64>,
        damping_diagonal: Option<Vec<f64>>,
        kp: Option<f64>,
        kd: Option<f64>,
        ki: Option<f64>,
        integral_limit: Option<f64>,
        derivative_cutoff_hz: Option<f64>,
        shaping: bool,
        d_max: Option<f64>,
        phi_max: Option<f64>,
        tank_lower: Option<f64>,
        tank_upper: Option<f64>,
        tank_initial: Option<f64>,
        max_joint_speed: Option<f64>,
    ) -> PyResult<Self> {
        guard(|| {
            let mut p = UnifiedParams {
                variant: variant_of(variant)?,
                ..UnifiedParams::default()
            };
            p.impedance.translational_stiffness = diag3(
                "translational_stiffness",
                translational_stiffness,
                p.impedance.translational_stiffness,
            )?;
            p.impedance.rotational_stiffness = diag3(
                "rotational_stiffness",
                rotational_stiffness,
                p.impedance.rotational_stiffness,
            )?;
            p.damping = match damping_diagonal {
                Some(d) if d.len() == 6 => {
                    DampingParams::Constant(Matrix6::from_diagonal(&Vector6::from_column_slice(&d)))
                }
                Some(d) => {
                    return Err(bad_input(format!(
                        "wrong size for damping_diagonal: expected 6 entries, got {}",
                        d.len()
                    )));
                }
                None => DampingParams::Critical(CriticalDampingParams {
                    damping_ratio: damping_ratio
                        .unwrap_or(CriticalDampingParams::default().damping_ratio),
                    ..CriticalDampingParams::default()
                }),
            };
            let f = &mut p.force;
            if let Some(v) = kp {
                f.proportional = Vector6::repeat(v);
            }
            if let Some(v) = kd {
                f.derivative = Vector6::repeat(v);
            }
            if let Some(v) = ki {
                f.integral = Vector6::repeat(v);
            }
            if let Some(v) = integral_limit {
                f.integral_limit = Vector6::repeat(v);
            }
            if let Some(v) = derivative_cutoff_hz {
                f.derivative_cutoff_hz = v;
            }
            if !(rate_hz.is_finite() && rate_hz > 0.0) {
                return Err(bad_input(format!("rate_hz must be > 0 (got {rate_hz})")));
            }
            f.period = 1.0 / rate_hz;
            p.shaping = if shaping {
                let d = ContactShapingParams::default();
                Some(ContactShapingParams {
                    d_max: d_max.unwrap_or(d.d_max),
                    phi_max: phi_max.unwrap_or(d.phi_max),
                    ..d
                })
            } else {
                None
            };
            let t = &mut p.tank;
            t.lower_limit = tank_lower.unwrap_or(t.lower_limit);
            t.upper_limit = tank_upper.unwrap_or(t.upper_limit);
            t.initial_energy = tank_initial.unwrap_or(t.initial_energy);
            t.max_joint_speed = max_joint_speed.unwrap_or(t.max_joint_speed);
            let robot = Self::robot_from(Some(urdf), flexible, None)?;
            Self::build(robot, ee_frame, p)
        })
    }

    /// The controller of a scenario (`scenario`: a TOML file or the name of an embedded
    /// scenario, see `phorce.scenarios()`), with its gains, rate and tank exactly as the
    /// runner builds them; `variant` overrides the scenario's. With `urdf` (and `ee_frame`) the
    /// gains drive another robot (rigid, or flexible with `flexible`); without, the scenario's
    /// own robot (its `[robot]`: the LWR-III unless it names a URDF, rigid or flexible as it
    /// says, the controller of a rigid robot with the drives' armature, as the runner builds
    /// it). The initial tank energy is the scenario's `tank.initial_energy`, or
    /// `T_l + E_T` when the scenario derives it from the task energy (Sec. III-G, from the
    /// scenario's set-point), else `T_l`.
    #[staticmethod]
    #[pyo3(signature = (scenario, *, urdf=None, ee_frame=None, flexible=None, variant=None))]
    fn from_scenario(
        scenario: &str,
        urdf: Option<PathBuf>,
        ee_frame: Option<&str>,
        flexible: Option<PathBuf>,
        variant: Option<&str>,
    ) -> PyResult<Self> {
        guard(|| {
            let s = load_scenario(scenario)?;
            let v = variant_of(variant.unwrap_or(&s.controller.variant))?;
            let initial = match (&s.tank.initial_energy, &s.tank.initial_from_task_energy) {
                (Some(e), _) => *e,
                (None, Some(m)) => {
                    // The set-point defaults to the start pose of the scenario's own robot.
                    let robot = setup::robot::<Dyn>(&s).map_err(|e| bad_input(e.to_string()))?;
                    let q0 = setup::initial_state_of(&s, &robot)
                        .map_err(|e| bad_input(e.to_string()))?
                        .q;
                    let p0 = setup::pose_at(&robot.rigid, &s.robot.frame, &q0)
                        .map_err(bad_input)?
                        .translation
                        .vector;
                    let sp = s.task.initial_setpoint.map_or(p0, Vector3::from);
                    let (paper, physical) = setup::task_energies(&s, &s.environment, &sp)
                        .ok_or_else(|| {
                            bad_input("tank.initial_from_task_energy needs a contact environment")
                        })?;
                    let e = if m == "paper-eq25" { paper } else { physical };
                    s.tank.lower_limit + e.energy()
                }
                (None, None) => s.tank.lower_limit,
            };
            let params = setup::params(&s, v, false, initial);
            let frame = ee_frame.unwrap_or(&s.robot.frame).to_owned();
            let robot = Self::robot_from(urdf, flexible, Some(&s))?;
            Self::build(robot, &frame, params)
        })
    }

    /// One controller tick: the motor torque `τ_m` (nv,) to hold for one period, from the
    /// measured joint state `q`, `qd` (and, for a flexible-joint robot, the motor state
    /// `theta`, `theta_d`) and the measured wrench `F_ext` (6,). With `out` (a writable
    /// float64 array of nv) the torque is written there and `out` is returned.
    #[pyo3(signature = (q, qd, wrench, *, theta=None, theta_d=None, out=None))]
    fn tick<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        wrench: &Bound<'py, PyAny>,
        theta: Option<&Bound<'py, PyAny>>,
        theta_d: Option<&Bound<'py, PyAny>>,
        out: Option<Bound<'py, PyArray1<f64>>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guard(|| {
            self.read_measurement(q, qd, wrench, theta, theta_d)?;
            self.tick_buffers();
            match out {
                Some(o) => {
                    write_out(&o, self.tau.as_slice())?;
                    Ok(o)
                }
                None => Ok(vector(py, self.tau.as_slice())),
            }
        })
    }

    /// Ticks once per row of `q`, `qd`, `wrench` ((T, nv), (T, nv), (T, 6); `theta`,
    /// `theta_d` for a flexible robot) in one call, entirely in Rust, with the current
    /// reference: the torques (T, nv). The same ticks as `tick` row by row (for replaying
    /// logged data, or to measure the Python call's overhead).
    #[pyo3(signature = (q, qd, wrench, *, theta=None, theta_d=None))]
    fn replay<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        wrench: &Bound<'py, PyAny>,
        theta: Option<&Bound<'py, PyAny>>,
        theta_d: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let n = self.tau.len();
            let rows =
                |obj: &Bound<'py, PyAny>, name: &str, width: usize| -> PyResult<DMatrix<f64>> {
                    let shape: Vec<usize> = py
                        .import("numpy")?
                        .call_method1("shape", (obj,))?
                        .extract()?;
                    if shape.len() != 2 || shape[1] != width {
                        return Err(bad_input(format!(
                            "wrong shape for {name}: expected (T, {width}), got {shape:?}"
                        )));
                    }
                    let flat = py.import("numpy")?.call_method1("ravel", (obj,))?;
                    let mut m = DMatrix::zeros(width, shape[0]);
                    let size = (width * shape[0]).to_string();
                    read_into_raw(&flat, name, &size, m.as_mut_slice())?;
                    Ok(m)
                };
            let qm = rows(q, "q", n)?;
            let qdm = rows(qd, "qd", n)?;
            let wm = rows(wrench, "wrench", 6)?;
            let steps = qm.ncols();
            if qdm.ncols() != steps || wm.ncols() != steps {
                return Err(bad_input(format!(
                    "q, qd and wrench must have as many rows: {steps}, {}, {}",
                    qdm.ncols(),
                    wm.ncols()
                )));
            }
            let motor = match (self.flexible, theta, theta_d) {
                (true, Some(a), Some(b)) => Some((rows(a, "theta", n)?, rows(b, "theta_d", n)?)),
                (false, None, None) => None,
                (flexible, _, _) => return Err(motor_state_mismatch(flexible)),
            };
            let mut out = DMatrix::zeros(steps, n);
            for k in 0..steps {
                self.link_position.copy_from(&qm.column(k));
                match &motor {
                    Some((th, thd)) => {
                        self.position.copy_from(&th.column(k));
                        self.velocity.copy_from(&thd.column(k));
                    }
                    None => {
                        self.position.copy_from(&qm.column(k));
                        self.velocity.copy_from(&qdm.column(k));
                    }
                }
                self.wrench.copy_from(&wm.column(k));
                self.tick_buffers();
                for (j, t) in self.tau.iter().enumerate() {
                    out[(k, j)] = *t;
                }
            }
            Ok(matrix(py, &out))
        })
    }

    /// Sets the reference: the impedance set-point position [m] (3,) and rotation (3, 3)
    /// (base frame), the desired wrench `F_d` (6,) (the desired value of `F_ext`) and its rate
    /// (6,). Arguments left out keep their values. Before the first call the set-point is the
    /// pose at the first tick's `q`, and `F_d = Ḟ_d = 0`.
    #[pyo3(signature = (position=None, rotation=None, wrench=None, wrench_rate=None))]
    fn set_reference(
        &mut self,
        position: Option<&Bound<'_, PyAny>>,
        rotation: Option<&Bound<'_, PyAny>>,
        wrench: Option<&Bound<'_, PyAny>>,
        wrench_rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        guard(|| {
            let mut r = self.reference;
            if let Some(p) = position {
                let mut v = [0.0; 3];
                read_into(p, "position", "3", &mut v)?;
                r.setpoint.translation = Vector3::from(v).into();
            }
            if let Some(rot) = rotation {
                let py = rot.py();
                let flat = py.import("numpy")?.call_method1("ravel", (rot,))?;
                let mut v = [0.0; 9];
                read_into(&flat, "rotation", "9", &mut v)?;
                let m = Matrix3::from_row_slice(&v);
                let err = (m.transpose() * m - Matrix3::identity()).norm();
                if err > 1e-6 || m.determinant() < 0.0 {
                    return Err(bad_input(format!(
                        "rotation must be a rotation matrix (‖RᵀR − I‖ = {err:.2e}, det = {:.4})",
                        m.determinant()
                    )));
                }
                r.setpoint.rotation =
                    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&m));
            }
            if let Some(w) = wrench {
                read_into(w, "wrench", "6", r.wrench.as_mut_slice())?;
            }
            if let Some(w) = wrench_rate {
                read_into(w, "wrench_rate", "6", r.wrench_rate.as_mut_slice())?;
            }
            if position.is_some() || rotation.is_some() {
                if !self.reference_set && (position.is_none() || rotation.is_none()) {
                    return Err(bad_input(
                        "the first set_reference with a set-point needs both position and rotation \
                         (or tick once first: the set-point then starts at the measured pose)",
                    ));
                }
                self.reference_set = true;
            }
            self.reference = r;
            Ok(())
        })
    }

    /// Back to the state before the first tick (PID integral, tank at its initial energy,
    /// counters); the reference is kept.
    fn reset(&mut self) {
        self.state = UnifiedState::new(&self.ctrl);
        self.last = TickReport::default();
    }

    /// The tank energy `T` [J] after the last tick (`nan` for a variant without tank).
    #[getter]
    fn tank_energy(&self) -> f64 {
        self.state.tank().map_or(f64::NAN, |t| t.energy())
    }

    /// The number of degrees of freedom.
    #[getter]
    fn nv(&self) -> usize {
        self.tau.len()
    }

    /// The controller period `h` [s].
    #[getter]
    fn period(&self) -> f64 {
        self.ctrl.period()
    }

    /// The variant (`impedance`, `force`, `unified-no-tank`, `unified`).
    #[getter]
    fn variant(&self) -> &'static str {
        self.ctrl.variant().name()
    }

    /// Whether the controller drives a flexible-joint robot (it reads `theta`, `theta_d`).
    #[getter]
    fn flexible(&self) -> bool {
        self.flexible
    }

    /// Ticks so far.
    #[getter]
    fn ticks(&self) -> u64 {
        self.state.ticks()
    }

    /// The damping `D_x` (6, 6) of the last tick.
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, self.state.damping())
    }

    /// What the last tick did: the pose (`position`, `rotation`) and `twist` of the regulated
    /// frame, `force_error` (`F_ext − F_d`), `impedance_storage` [J], `tank_energy` [J],
    /// `tank_status` (`nominal`, `full`, `limited`, `depleted`, `overdrawn`, `fault`, or
    /// `None` without tank), `tank_scale`, `alpha`, `beta`, `gamma`, `rho_t`, `rho_r`,
    /// `damping` (`exact`, `regularised`, `not-positive-definite`), the static-equivalent
    /// iterations and the `fault` handled (or `None`).
    #[getter]
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.last;
        let d = PyDict::new(py);
        d.set_item("position", vector(py, r.pose.translation.vector.as_slice()))?;
        d.set_item(
            "rotation",
            matrix(py, r.pose.rotation.to_rotation_matrix().matrix()),
        )?;
        d.set_item("twist", vector(py, r.twist.as_slice()))?;
        d.set_item("force_error", vector(py, r.force_error.as_slice()))?;
        d.set_item("impedance_storage", r.impedance_storage)?;
        d.set_item("tank_energy", r.tank_energy)?;
        d.set_item("tank_status", r.tank_status.map(status_name))?;
        d.set_item("tank_scale", r.tank_scale)?;
        d.set_item("alpha", r.alpha)?;
        d.set_item("beta", r.beta)?;
        d.set_item("gamma", r.gamma)?;
        d.set_item("rho_t", r.rho.0)?;
        d.set_item("rho_r", r.rho.1)?;
        d.set_item(
            "damping",
            match r.damping {
                DampingStatus::Exact => "exact",
                DampingStatus::Regularised { .. } => "regularised",
                _ => "not-positive-definite",
            },
        )?;
        d.set_item(
            "static_equivalent_iterations",
            r.static_equivalent_iterations,
        )?;
        d.set_item("fault", r.fault.map(fault_name))?;
        Ok(d)
    }

    /// The tank's books (its ledger) [J and tick counts]: `initial_energy`, `energy`,
    /// `from_dissipation`, `returned_by_force_part`, `to_force_part`, `charged_on_fault`,
    /// `refused_at_upper`, `withheld_at_lower`, `injected_by_dissipation`, `overdraft`,
    /// `total_in`, `total_out`, `balance` (the ledger's `T(0) + in − out − refused` less
    /// `T`: zero to round-off), `derivative_work` (the part of `to_force_part −
    /// returned_by_force_part` done by the PID's derivative term, which the sampled tick
    /// routes through the tank), and the counts `ticks`, `depleted_ticks`, `limited_ticks`,
    /// `full_ticks`, `bound_violations`, `faults`. `None` for a variant without tank.
    #[getter]
    fn books<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(t) = self.state.tank() else {
            return Ok(None);
        };
        let l = t.ledger();
        let t0 = self.ctrl.tank_config().initial_energy();
        let d = PyDict::new(py);
        d.set_item("initial_energy", t0)?;
        d.set_item("energy", t.energy())?;
        d.set_item("from_dissipation", l.from_dissipation.value())?;
        d.set_item("returned_by_force_part", l.returned_by_force_part.value())?;
        d.set_item("to_force_part", l.to_force_part.value())?;
        d.set_item("charged_on_fault", l.charged_on_fault.value())?;
        d.set_item("refused_at_upper", l.refused_at_upper.value())?;
        d.set_item("withheld_at_lower", l.withheld_at_lower.value())?;
        d.set_item("injected_by_dissipation", l.injected_by_dissipation.value())?;
        d.set_item("overdraft", l.overdraft.value())?;
        d.set_item("total_in", l.total_in())?;
        d.set_item("total_out", l.total_out())?;
        d.set_item("balance", l.balance(t0) - t.energy())?;
        d.set_item("derivative_work", self.state.derivative_work())?;
        d.set_item("ticks", l.ticks)?;
        d.set_item("depleted_ticks", l.depleted_ticks)?;
        d.set_item("limited_ticks", l.limited_ticks)?;
        d.set_item("full_ticks", l.full_ticks)?;
        d.set_item("bound_violations", l.bound_violations)?;
        d.set_item("faults", l.faults)?;
        Ok(Some(d))
    }

    /// Bad-data events handled so far, per kind: `measurement`, `reference`, `state`,
    /// `kinematics`, `output`.
    #[getter]
    fn faults<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = self.state.faults();
        let d = PyDict::new(py);
        d.set_item("measurement", f.measurement)?;
        d.set_item("reference", f.reference)?;
        d.set_item("state", f.state)?;
        d.set_item("kinematics", f.kinematics)?;
        d.set_item("output", f.output)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(variant={:?}, nv={}, rate_hz={}, flexible={})",
            self.ctrl.variant().name(),
            self.tau.len(),
            1.0 / self.ctrl.period(),
            self.flexible
        )
    }
}
