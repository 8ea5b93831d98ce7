//! The recording of a run: one fixed-size row of every signal per recording instant,
//! preallocated for the whole run (no allocation while running).

/// The recorded signals, in column order (CSV header). Units: s, rad, m, N, J, W.
pub const COLUMNS: [&str; NCOL] = [
    "t",
    "phase",
    "q1",
    "q2",
    "q3",
    "q4",
    "q5",
    "q6",
    "q7",
    "theta1",
    "theta2",
    "theta3",
    "theta4",
    "theta5",
    "theta6",
    "theta7",
    "x",
    "y",
    "z",
    "setpoint_x",
    "setpoint_y",
    "setpoint_z",
    "f_ext_x",
    "f_ext_y",
    "f_ext_z",
    "f_meas_x",
    "f_meas_y",
    "f_meas_z",
    "f_d_x",
    "f_d_y",
    "f_d_z",
    "force_error_x",
    "force_error_y",
    "force_error_z",
    "tank_energy",
    "rho_t",
    "alpha",
    "beta",
    "gamma",
    "impedance_storage",
    "link_kinetic",
    "gravity_potential",
    "joint_spring",
    "motor_kinetic",
    "environment_storage",
    "joint_dissipation",
    "environment_dissipation",
    "motor_work",
    "controller_port_work",
    "push_work",
    "tank_in",
    "tank_out",
    "in_contact",
    "setpoint_work",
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
