//! The phase schedule: the impedance set-point and the desired wrench as functions of time.
//!
//! # Math
//! Each phase starts from the set-point where the previous one ended, `p₀`, and moves it by
//! one of: a cosine blend to a target `p₀ + (p₁ − p₀)·½(1 − cos πτ)`, `τ = (t − t₀)/T`
//! (zero velocity at both ends); a constant velocity `p₀ + v(t − t₀)`; a circle in the x-y
//! plane through `p₀`, `c + r(cos φ, sin φ, 0)`, `c = p₀ − (r, 0, 0)`, `φ = 2π(t − t₀)/T`; or
//! nothing (hold). While a phase closes the force loop, `F_d = f_d · min(1, (t − t_on)/T_r)`
//! with `t_on` the start of the run of consecutive force phases and `T_r` the ramp time.
//!
//! # Allocation
//! [`Schedule::new`] allocates the phase table once; [`Schedule::at`] allocates nothing.

use nalgebra::{Vector3, Vector6};

use crate::scenario::schema::PhaseSpec;

/// One phase, with the set-point it starts from.
#[derive(Clone, Debug)]
struct Phase {
    name: String,
    start: f64,
    end: f64,
    force: bool,
    force_on_since: f64,
    from: Vector3<f64>,
    motion: Motion,
}

#[derive(Clone, Copy, Debug)]
enum Motion {
    Hold,
    To(Vector3<f64>),
    Velocity(Vector3<f64>),
    Circle { radius: f64, period: f64 },
}

/// The reference at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScheduledReference {
    /// Index of the phase.
    pub phase: usize,
    /// Set-point position \[m\].
    pub setpoint: Vector3<f64>,
    /// Whether the force loop is closed.
    pub force: bool,
    /// The desired wrench `F_d` the controller uses (zero while the loop is open) [N, N·m].
    pub wrench: Vector6<f64>,
    /// Its rate [N/s].
    pub wrench_rate: Vector6<f64>,
}

/// The phase schedule of a run.
#[derive(Clone, Debug)]
pub struct Schedule {
    phases: Vec<Phase>,
    desired: Vector6<f64>,
    ramp: f64,
}

fn motion_at(m: &Motion, from: &Vector3<f64>, dt: f64, duration: f64) -> Vector3<f64> {
    match *m {
        Motion::Hold => *from,
        Motion::To(p1) => {
            let tau = (dt / duration).clamp(0.0, 1.0);
            from + (p1 - from) * (0.5 * (1.0 - (std::f64::consts::PI * tau).cos()))
        }
        Motion::Velocity(v) => from + v * dt,
        Motion::Circle { radius, period } => {
            let phi = std::f64::consts::TAU * dt / period;
            let c = from - Vector3::new(radius, 0.0, 0.0);
            c + Vector3::new(radius * phi.cos(), radius * phi.sin(), 0.0)
        }
    }
}

impl Schedule {
    /// The schedule of `phases` starting from the set-point `start`, with desired force
    /// `desired_force` ramped over `ramp` seconds.
    pub fn new(
        phases: &[PhaseSpec],
        start: Vector3<f64>,
        desired_force: Vector3<f64>,
        ramp: f64,
    ) -> Self {
        let mut out = Vec::with_capacity(phases.len());
        let mut t = 0.0;
        let mut from = start;
        let mut on_since = 0.0;
        let mut prev_force = false;
        for p in phases {
            let motion = if let Some(x) = p.setpoint_to {
                Motion::To(Vector3::from(x))
            } else if let Some(v) = p.setpoint_velocity {
                Motion::Velocity(Vector3::from(v))
            } else if let Some(c) = &p.circle {
                Motion::Circle {
                    radius: c.radius,
                    period: c.period,
                }
            } else {
                Motion::Hold
            };
            if p.force && !prev_force {
                on_since = t;
            }
            prev_force = p.force;
            out.push(Phase {
                name: p.name.clone(),
                start: t,
                end: t + p.duration,
                force: p.force,
                force_on_since: on_since,
                from,
                motion,
            });
            from = motion_at(&motion, &from, p.duration, p.duration);
            t += p.duration;
        }
        let mut desired = Vector6::zeros();
        desired.fixed_rows_mut::<3>(0).copy_from(&desired_force);
        Self {
            phases: out,
            desired,
            ramp,
        }
    }

    /// The total duration \[s\].
    pub fn duration(&self) -> f64 {
        self.phases.last().map_or(0.0, |p| p.end)
    }

    /// The phases' names.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.phases.iter().map(|p| p.name.as_str())
    }

    /// `(start, end, force)` of phase `i`.
    pub fn span(&self, i: usize) -> (f64, f64, bool) {
        let p = &self.phases[i];
        (p.start, p.end, p.force)
    }

    /// The number of phases.
    pub fn len(&self) -> usize {
        self.phases.len()
    }

    /// Whether there are no phases.
    pub fn is_empty(&self) -> bool {
        self.phases.is_empty()
    }

    /// The task's full desired wrench `f_d`.
    pub fn desired(&self) -> Vector6<f64> {
        self.desired
    }

    /// The reference at time `t` (the last phase holds beyond the end).
    pub fn at(&self, t: f64) -> ScheduledReference {
        let i = self
            .phases
            .iter()
            .position(|p| t < p.end)
            .unwrap_or(self.phases.len().saturating_sub(1));
        let p = &self.phases[i];
        let setpoint = motion_at(&p.motion, &p.from, t - p.start, p.end - p.start);
        let (wrench, wrench_rate) = if p.force {
            let since = t - p.force_on_since;
            if self.ramp > 0.0 && since < self.ramp {
                (self.desired * (since / self.ramp), self.desired / self.ramp)
            } else {
                (self.desired, Vector6::zeros())
            }
        } else {
            (Vector6::zeros(), Vector6::zeros())
        };
        ScheduledReference {
            phase: i,
            setpoint,
            force: p.force,
            wrench,
            wrench_rate,
        }
    }
}
