//! The recording of a run: one fixed-size row of every signal per recording instant,
//! preallocated for the whole run (no allocation while running).

/// The recorded signals, in column order: the CSV header, each named `block.signal [unit]`
/// after the diagram block it belongs to (`link`, `spring`, `motor`, `environment`, `push`:
/// the plant's blocks, whose storages and dissipations are their ledger rows; `tank`,
/// `impedance`, `shaping`, `controller`: the controller's parts; `sensor`, `setpoint`,
/// `task`, `schedule`, `ee`: the run's signals), with its unit in brackets (`[1]` for a
/// dimensionless ratio).
pub const COLUMNS: [&str; NCOL] = [
    "time [s]",
    "schedule.phase [index]",
    "link.q[1] [rad]",
    "link.q[2] [rad]",
    "link.q[3] [rad]",
    "link.q[4] [rad]",
    "link.q[5] [rad]",
    "link.q[6] [rad]",
    "link.q[7] [rad]",
    "motor.theta[1] [rad]",
    "motor.theta[2] [rad]",
    "motor.theta[3] [rad]",
    "motor.theta[4] [rad]",
    "motor.theta[5] [rad]",
    "motor.theta[6] [rad]",
    "motor.theta[7] [rad]",
    "ee.position.x [m]",
    "ee.position.y [m]",
    "ee.position.z [m]",
    "setpoint.position.x [m]",
    "setpoint.position.y [m]",
    "setpoint.position.z [m]",
    "environment.force.x [N]",
    "environment.force.y [N]",
    "environment.force.z [N]",
    "sensor.force.x [N]",
    "sensor.force.y [N]",
    "sensor.force.z [N]",
    "task.desired_force.x [N]",
    "task.desired_force.y [N]",
    "task.desired_force.z [N]",
    "controller.force_error.x [N]",
    "controller.force_error.y [N]",
    "controller.force_error.z [N]",
    "tank.energy [J]",
    "shaping.rho_t [1]",
    "tank.alpha [1]",
    "tank.beta [1]",
    "tank.gamma [1]",
    "impedance.storage [J]",
    "link.kinetic_energy [J]",
    "link.gravity_potential [J]",
    "spring.storage [J]",
    "motor.storage [J]",
    "environment.storage [J]",
    "spring.dissipated [J]",
    "environment.dissipated [J]",
    "motor.drive.work [J]",
    "controller.port.work [J]",
    "push.work [J]",
    "tank.in [J]",
    "tank.out [J]",
    "environment.in_contact [0/1]",
    "setpoint.work [J]",
];

/// The number of columns.
pub const NCOL: usize = 54;

/// Column indices used by the metrics and the plots.
pub mod col {
    /// Time.
    pub const T: usize = 0;
    /// Phase index.
    pub const PHASE: usize = 1;
    /// First link position.
    pub const Q: usize = 2;
    /// First motor position.
    pub const THETA: usize = 9;
    /// End-effector x (y, z follow).
    pub const X: usize = 16;
    /// Set-point x (y, z follow).
    pub const SETPOINT: usize = 19;
    /// True contact force x (y, z follow).
    pub const F_EXT: usize = 22;
    /// Measured (filtered) force x.
    pub const F_MEAS: usize = 25;
    /// Desired force x.
    pub const F_D: usize = 28;
    /// Force error (measured − desired) x.
    pub const F_ERR: usize = 31;
    /// Tank energy.
    pub const TANK: usize = 34;
    /// ρ_t.
    pub const RHO: usize = 35;
    /// α.
    pub const ALPHA: usize = 36;
    /// β.
    pub const BETA: usize = 37;
    /// γ.
    pub const GAMMA: usize = 38;
    /// S_I.
    pub const S_I: usize = 39;
    /// First plant storage (link kinetic); five storages follow in order.
    pub const STORAGE: usize = 40;
    /// Joint dissipation.
    pub const JOINT_DISS: usize = 45;
    /// Environment dissipation.
    pub const ENV_DISS: usize = 46;
    /// Motor work.
    pub const MOTOR_WORK: usize = 47;
    /// Controller port work (motor work minus the gravity compensation's).
    pub const PORT_WORK: usize = 48;
    /// Push work.
    pub const PUSH_WORK: usize = 49;
    /// Tank inflow.
    pub const TANK_IN: usize = 50;
    /// Tank outflow.
    pub const TANK_OUT: usize = 51;
    /// In contact (0/1).
    pub const CONTACT: usize = 52;
    /// Work of the moving set-point on the impedance spring.
    pub const SETPOINT_WORK: usize = 53;
}

/// One row.
pub type Row = [f64; NCOL];

/// The rows of a run.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    rows: Vec<Row>,
}

impl Recording {
    /// An empty recording with room for `capacity` rows.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            rows: Vec::with_capacity(capacity),
        }
    }

    /// Appends a row (within the preallocated capacity: no allocation).
    pub fn push(&mut self, row: Row) {
        self.rows.push(row);
    }

    /// The rows.
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// One column as a vector (for plots and metrics).
    pub fn column(&self, c: usize) -> Vec<f64> {
        self.rows.iter().map(|r| r[c]).collect()
    }
}
