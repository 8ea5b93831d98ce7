//! The contact environments of the scenarios: a horizontal wall or table (one-sided
//! spring-damper, optionally with a rounded edge beyond which contact is lost) with smooth
//! Coulomb + viscous tangential friction, or free space.
//!
//! This is a private stand-in with the interface of `phorce_dynamics::environment`
//! (`Contact { wrench, storage, dissipation, in_contact }`, `contact(pose, twist)`), which
//! was being written at the same time; the runner only needs [`Surface::contact`].
//!
//! # Math
//! Penetration `δ ≥ 0` along the outward normal `n`, rate `δ̇ = −nᵀv`; normal force
//! `λ = max(0, kδ + dδ̇)` (never pulls), `S = ½kδ²`, dissipation `λδ̇ − kδδ̇ ≥ 0` (Hunt &
//! Crossley 1975 on why the clip is needed; the balance `Ṡ = −wᵀẋ − diss` holds exactly).
//! Friction on the tangential velocity `v_t = v − (nᵀv)n`:
//! `f_t = −(μ λ tanh(‖v_t‖/v_s) + c ‖v_t‖) v_t/‖v_t‖`, dissipating `−f_tᵀv_t ≥ 0`.
//!
//! # Frames
//! Base frame, linear part first; the wrench is the one ON the robot at the contact frame.

use nalgebra::{Isometry3, Vector3, Vector6};

use crate::scenario::schema::EnvironmentSpec;

/// What the environment does to the robot at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Wrench on the robot (base frame, linear first) [N, N·m].
    pub wrench: Vector6<f64>,
    /// Stored energy [J].
    pub storage: f64,
    /// Dissipated power [W] (≥ 0).
    pub dissipation: f64,
    /// Whether the robot touches the surface.
    pub in_contact: bool,
}

impl Contact {
    /// No contact.
    pub const NONE: Contact = Contact {
        wrench: Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        storage: 0.0,
        dissipation: 0.0,
        in_contact: false,
    };
}

/// A horizontal surface (outward normal +z) at `height`, optionally ending at `edge_x`
/// with a rounded edge, or free space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    active: bool,
    height: f64,
    stiffness: f64,
    damping: f64,
    edge: Option<(f64, f64)>,
    mu: f64,
    viscous: f64,
    smoothing: f64,
}

impl Surface {
    /// The surface described by a (validated) environment table.
    pub fn from_spec(e: &EnvironmentSpec) -> Self {
        Self {
            active: e.kind != "free",
            height: e.height,
            stiffness: e.stiffness,
            damping: e.damping,
            edge: if e.kind == "table" {
                e.edge_x.map(|x| (x, e.edge_radius.unwrap_or(0.01)))
            } else {
                None
            },
            mu: e.friction_coulomb,
            viscous: e.friction_viscous,
            smoothing: e.friction_smoothing,
        }
    }

    /// The surface height [m].
    pub fn height(&self) -> f64 {
        self.height
    }

    /// Whether there is a surface at all.
    pub fn is_active(&self) -> bool {
        self.active
    }

    /// Penetration and outward normal at `p`.
    fn penetration(&self, p: &Vector3<f64>) -> Option<(f64, Vector3<f64>)> {
        if !self.active {
            return None;
        }
        match self.edge {
            Some((x_e, r)) if p.x > x_e - r => {
                let (dx, dz) = (p.x - (x_e - r), p.z - (self.height - r));
                if dz >= 0.0 {
                    let d = (dx * dx + dz * dz).sqrt();
                    (d < r && d > 0.0).then(|| (r - d, Vector3::new(dx / d, 0.0, dz / d)))
                } else {
                    (p.x < x_e).then(|| (x_e - p.x, Vector3::x()))
                }
            }
            _ => {
                let d = self.height - p.z;
                (d > 0.0).then_some((d, Vector3::z()))
            }
        }
    }

    /// The contact at the contact frame's pose and twist (no allocation, no panic; a
    /// non-finite input gives no contact).
    pub fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact {
        let p = pose.translation.vector;
        let v = Vector3::new(twist[0], twist[1], twist[2]);
        let Some((delta, n)) = self.penetration(&p) else {
            return Contact::NONE;
        };
        if !(delta.is_finite() && v.iter().all(|x| x.is_finite())) {
            return Contact::NONE;
        }
        let rate = -n.dot(&v);
        let lambda = (self.stiffness * delta + self.damping * rate).max(0.0);
        let mut f = lambda * n;
        let mut dissipation = ((lambda - self.stiffness * delta) * rate).max(0.0);
        let vt = v - n * n.dot(&v);
        let speed = vt.norm();
        if speed > 0.0 && (self.mu > 0.0 || self.viscous > 0.0) {
            let mag = self.mu * lambda * (speed / self.smoothing).tanh() + self.viscous * speed;
            f -= vt * (mag / speed);
            dissipation += mag * speed;
        }
        Contact {
            wrench: Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0),
            storage: 0.5 * self.stiffness * delta * delta,
            dissipation,
            in_contact: true,
        }
    }
}
