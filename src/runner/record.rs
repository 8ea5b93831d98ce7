//! The recording of a run: one row of every signal per recording instant, preallocated for
//! the whole run (no allocation while running).
//!
//! # Columns
//! The columns depend on the robot (its number of joints, rigid or flexible) and are named
//! `block.port[.component] [unit]` after the diagram's blocks (the ledger's row names:
//! [`block::LINK`], [`block::SPRING`], [`block::MOTOR`], [`block::ENVIRONMENT`],
//! [`block::PUSH`]) and the controller's parts (`controller`, `tank`, `impedance`,
//! `shaping`, `sensor`, `setpoint`), with the unit in brackets (`tank.energy [J]`); see
//! [`Layout`] for the list. The phase column holds the phase's index into
//! [`Recording::phase_names`]; the CSV ([`crate::report::csv`]) writes the name.

use std::ops::Range;

/// The names of the plant diagram's blocks (the energy ledger's rows) that name columns.
pub mod block {
    /// The links (rigid-body block).
    pub const LINK: &str = "link";
    /// The joint springs and dampers (flexible joints).
    pub const SPRING: &str = "spring";
    /// The rotors (flexible joints).
    pub const MOTOR: &str = "motor";
    /// The contact environment.
    pub const ENVIRONMENT: &str = "environment";
    /// The scheduled pushes.
    pub const PUSH: &str = "push";
}

/// The names of the columns that do not depend on the robot (with their units).
pub mod name {
    /// Time.
    pub const T: &str = "t [s]";
    /// The phase (its index in the recording, its name in the CSV).
    pub const PHASE: &str = "schedule.phase";
    /// The tank's energy `T`.
    pub const TANK: &str = "tank.energy [J]";
    /// The tank's coupling `α` (eq. (15)).
    pub const ALPHA: &str = "tank.alpha [1]";
    /// The normal force error `F_z − F_d,z` (measured, against the task's `f_d`).
    pub const F_ERR_Z: &str = "sensor.force_error.z [N]";
    /// The desired normal force the controller commands.
    pub const F_D_Z: &str = "controller.f_d.z [N]";
}

/// Where each signal sits in a row, and the columns' names (`block.port[.component] [unit]`).
///
/// Joint columns come per joint `i = 1..=n`: `link.q{i} [rad]`, `link.qd{i} [rad/s]`,
/// `motor.theta{i} [rad]` (flexible joints only) and `controller.tau_m{i} [N m]` (the held
/// motor torque). Three-vectors come as `.x .y .z` (world frame): `ee.position` \[m\],
/// `setpoint.position` \[m\], `ee.orientation_error` \[rad\] (the rotation vector of
/// `R_d R(q)ᵀ`, set-point orientation against the end effector's), `ee.external_wrench.f`
/// \[N\] (the true contact force plus the pushes), `sensor.wrench.f` \[N\] (what the sensor
/// reports, low-passed), `controller.f_d` \[N\] (the desired force the controller commands:
/// zero while the force loop is open), `sensor.force_error` \[N\] (measured minus the task's
/// `f_d`, also while the loop is open). Then scalars: `tank.energy`, `shaping.rho`,
/// `tank.alpha`, `tank.beta`, `tank.gamma`, `impedance.storage`, the plant's storages
/// (`link.kinetic`, `link.gravity`, `spring.storage`, `motor.storage` (flexible only),
/// `environment.storage`), its dissipations (`spring.dissipated` (flexible only),
/// `environment.dissipated`), the works (`controller.motor_work = Σ τ_mᵀΔθ`,
/// `controller.port_work` (less gravity compensation), `push.work` (the pushes' and the
/// environment's removal), `setpoint.work`), the tank's flows `tank.in`, `tank.out`, and
/// `environment.in_contact` (0/1).
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    names: Vec<String>,
    /// Number of joints.
    pub joints: usize,
    /// Time.
    pub t: usize,
    /// Phase index.
    pub phase: usize,
    /// Link positions `q` (`joints` columns).
    pub q: usize,
    /// Link velocities `q̇`.
    pub qd: usize,
    /// Motor positions `θ` (flexible joints only).
    pub theta: Option<usize>,
    /// The held motor torque `τ_m`.
    pub tau: usize,
    /// End-effector position x (y, z follow).
    pub x: usize,
    /// Set-point x (y, z follow).
    pub setpoint: usize,
    /// Orientation error (rotation vector) x (y, z follow).
    pub orientation_error: usize,
    /// True external force x (y, z follow).
    pub f_ext: usize,
    /// Measured (filtered) force x.
    pub f_meas: usize,
    /// Commanded desired force x.
    pub f_d: usize,
    /// Force error (measured − task's desired) x.
    pub f_err: usize,
    /// Tank energy.
    pub tank: usize,
    /// `ρ_t`.
    pub rho: usize,
    /// `α`.
    pub alpha: usize,
    /// `β`.
    pub beta: usize,
    /// `γ`.
    pub gamma: usize,
    /// `S_I`.
    pub s_i: usize,
    /// Link kinetic energy.
    pub link_kinetic: usize,
    /// Gravity potential.
    pub gravity: usize,
    /// Joint springs' storage (flexible only).
    pub spring: Option<usize>,
    /// Motors' kinetic energy (flexible only).
    pub motor: Option<usize>,
    /// Environment storage.
    pub environment: usize,
    /// Joint dissipation (flexible only).
    pub joint_dissipation: Option<usize>,
    /// Environment dissipation.
    pub environment_dissipation: usize,
    /// Motor work.
    pub motor_work: usize,
    /// Controller port work (motor work minus the gravity compensation's).
    pub port_work: usize,
    /// Push work.
    pub push_work: usize,
    /// Tank inflow.
    pub tank_in: usize,
    /// Tank outflow.
    pub tank_out: usize,
    /// In contact (0/1).
    pub contact: usize,
    /// Work of the moving set-point on the impedance spring.
    pub setpoint_work: usize,
}

/// Appends columns and returns the index of the first.
struct Names(Vec<String>);

impl Names {
    fn one(&mut self, n: impl Into<String>) -> usize {
        self.0.push(n.into());
        self.0.len() - 1
    }

    fn joints(&mut self, block: &str, port: &str, unit: &str, n: usize) -> usize {
        let first = self.0.len();
        self.0
            .extend((1..=n).map(|i| format!("{block}.{port}{i} [{unit}]")));
        first
    }

    fn xyz(&mut self, prefix: &str, unit: &str) -> usize {
        let first = self.0.len();
        self.0
            .extend(["x", "y", "z"].map(|c| format!("{prefix}.{c} [{unit}]")));
        first
    }

    fn storage(&mut self, block: &str, what: &str) -> usize {
        self.one(format!("{block}.{what} [J]"))
    }
}

impl Layout {
    /// The columns of a robot with `joints` joints, flexible or rigid.
    pub fn new(joints: usize, flexible: bool) -> Self {
        use block::{ENVIRONMENT, LINK, MOTOR, PUSH, SPRING};
        let mut c = Names(Vec::new());
        let t = c.one(name::T);
        let phase = c.one(name::PHASE);
        let q = c.joints(LINK, "q", "rad", joints);
        let qd = c.joints(LINK, "qd", "rad/s", joints);
        let theta = flexible.then(|| c.joints(MOTOR, "theta", "rad", joints));
        let tau = c.joints("controller", "tau_m", "N m", joints);
        let x = c.xyz("ee.position", "m");
        let setpoint = c.xyz("setpoint.position", "m");
        let orientation_error = c.xyz("ee.orientation_error", "rad");
        let f_ext = c.xyz("ee.external_wrench.f", "N");
        let f_meas = c.xyz("sensor.wrench.f", "N");
        let f_d = c.xyz("controller.f_d", "N");
        let f_err = c.xyz("sensor.force_error", "N");
        debug_assert_eq!(c.0[f_err + 2], name::F_ERR_Z);
        debug_assert_eq!(c.0[f_d + 2], name::F_D_Z);
        let tank = c.one(name::TANK);
        let rho = c.one("shaping.rho [1]");
        let alpha = c.one(name::ALPHA);
        let beta = c.one("tank.beta [1]");
        let gamma = c.one("tank.gamma [1]");
        let s_i = c.storage("impedance", "storage");
        let link_kinetic = c.storage(LINK, "kinetic");
        let gravity = c.storage(LINK, "gravity");
        let spring = flexible.then(|| c.storage(SPRING, "storage"));
        let motor = flexible.then(|| c.storage(MOTOR, "storage"));
        let environment = c.storage(ENVIRONMENT, "storage");
        let joint_dissipation = flexible.then(|| c.storage(SPRING, "dissipated"));
        let environment_dissipation = c.storage(ENVIRONMENT, "dissipated");
        let motor_work = c.storage("controller", "motor_work");
        let port_work = c.storage("controller", "port_work");
        let push_work = c.storage(PUSH, "work");
        let tank_in = c.storage("tank", "in");
        let tank_out = c.storage("tank", "out");
        let contact = c.one(format!("{ENVIRONMENT}.in_contact [1]"));
        let setpoint_work = c.storage("setpoint", "work");
        Self {
            names: c.0,
            joints,
            t,
            phase,
            q,
            qd,
            theta,
            tau,
            x,
            setpoint,
            orientation_error,
            f_ext,
            f_meas,
            f_d,
            f_err,
            tank,
            rho,
            alpha,
            beta,
            gamma,
            s_i,
            link_kinetic,
            gravity,
            spring,
            motor,
            environment,
            joint_dissipation,
            environment_dissipation,
            motor_work,
            port_work,
            push_work,
            tank_in,
            tank_out,
            contact,
            setpoint_work,
        }
    }

    /// The column names, in order (the CSV header).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The number of columns.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether there are no columns (never: time and phase are always there).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The index of the column named `name` (the full header, unit included).
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The columns of the plant's storages (link kinetic, gravity, spring, motor,
    /// environment: those the robot has).
    pub fn storages(&self) -> impl Iterator<Item = usize> + '_ {
        [
            Some(self.link_kinetic),
            Some(self.gravity),
            self.spring,
            self.motor,
            Some(self.environment),
        ]
        .into_iter()
        .flatten()
    }

    /// The joint columns starting at `first` (`q`, `qd`, `tau`).
    pub fn joint_range(&self, first: usize) -> Range<usize> {
        first..first + self.joints
    }
}

/// The rows of a run, row-major in one buffer.
#[derive(Clone, Debug)]
pub struct Recording {
    layout: Layout,
    phase_names: Vec<String>,
    data: Vec<f64>,
}

impl Recording {
    /// An empty recording of `layout`'s columns with room for `capacity` rows; the phase
    /// column indexes `phase_names`.
    pub fn with_capacity(layout: Layout, phase_names: Vec<String>, capacity: usize) -> Self {
        Self {
            data: Vec::with_capacity(capacity * layout.len()),
            layout,
            phase_names,
        }
    }

    /// The columns.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The phase names (the phase column holds indices into them).
    pub fn phase_names(&self) -> &[String] {
        &self.phase_names
    }

    /// Appends a row (within the preallocated capacity: no allocation).
    ///
    /// # Panics
    /// When `row` does not have one value per column.
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(
            row.len(),
            self.layout.len(),
            "wrong size for a recording row: expected {} columns, got {}",
            self.layout.len(),
            row.len()
        );
        self.data.extend_from_slice(row);
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.data.len() / self.layout.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The rows, in order.
    pub fn rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.data.chunks_exact(self.layout.len())
    }

    /// The last row.
    pub fn last(&self) -> Option<&[f64]> {
        self.rows().last()
    }

    /// Consecutive pairs of rows.
    pub fn pairs(&self) -> impl Iterator<Item = (&[f64], &[f64])> {
        self.rows().zip(self.rows().skip(1))
    }

    /// One column as a vector (for plots and metrics).
    pub fn column(&self, c: usize) -> Vec<f64> {
        self.rows().map(|r| r[c]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_named_per_joint_and_unique() {
        let l = Layout::new(6, false);
        assert_eq!(l.names()[l.q], "link.q1 [rad]");
        assert_eq!(l.names()[l.q + 5], "link.q6 [rad]");
        assert_eq!(l.names()[l.tau + 5], "controller.tau_m6 [N m]");
        assert!(l.theta.is_none() && l.spring.is_none());
        // t, phase; q, q̇, τ_m of 6 joints; 7 three-vectors; 17 scalars (rigid: no spring
        // or motor storage, no joint dissipation).
        assert_eq!(l.len(), 2 + 18 + 21 + 17);
        let f = Layout::new(7, true);
        assert_eq!(f.names()[f.theta.unwrap() + 6], "motor.theta7 [rad]");
        assert_eq!(f.names()[f.tank], "tank.energy [J]");
        assert_eq!(f.names()[f.spring.unwrap()], "spring.storage [J]");
        assert_eq!(f.index("ee.position.x [m]"), Some(f.x));
        assert_eq!(f.storages().count(), 5);
        let mut seen = std::collections::HashSet::new();
        assert!(f.names().iter().all(|n| seen.insert(n.clone())));
    }

    #[test]
    fn rows_round_trip() {
        let l = Layout::new(2, false);
        let n = l.len();
        let mut r = Recording::with_capacity(l, vec!["a".into()], 2);
        let row: Vec<f64> = (0..n).map(|i| i as f64).collect();
        r.push(&row);
        r.push(&row);
        assert_eq!(r.len(), 2);
        assert_eq!(r.last().unwrap()[n - 1], (n - 1) as f64);
        assert_eq!(r.column(1), vec![1.0, 1.0]);
        assert_eq!(r.pairs().count(), 1);
    }
}
