//! The motor inertias of the flexible-joint robot as a block.

use crate::error::DynamicsError;
use core::marker::PhantomData;
use nalgebra::Dim;
use phorce_core::block::{Block, LinearPart, StateKind, Workspace};
use phorce_core::port::{Causality, Joint, PortDef, PortSpec};

/// The motor side `Bθ̈ = τ_m − τ_J` of the flexible-joint robot (the paper's eq. (3)) as a
/// block: `n` independent rotor inertias (diagonal `B`, reflected through the gears).
///
/// # Math
/// State `x = (θ, θ̇)` (`2n` values), storage `H = ½ θ̇ᵀBθ̇` (the motor position `θ` stores
/// nothing; it is carried for controllers that read it), dynamics `θ̇ = θ̇`,
/// `θ̈ = B⁻¹(u_drive + u_spring)`, outputs `y_drive = y_spring = θ̇`, no dissipation:
/// `Ḣ = θ̇ᵀ(u_drive + u_spring)` exactly.
///
/// # Ports
/// - `drive` (#0, [`Joint<D>`]): effort-in — receives the motor torque `τ_m` \[N·m\], returns
///   `θ̇` \[rad/s\].
/// - `spring` (#1): effort-in — receives the torque the joint spring exerts on the rotors,
///   `−τ_J` \[N·m\], returns `θ̇`. Wired by negative feedback to
///   [`super::JointSpringBlock::MOTOR`].
///
/// # Allocation
/// None; no scratch.
#[derive(Clone, Debug)]
pub struct MotorBlock<D: Dim> {
    inertia: Vec<f64>,
    ports: Vec<PortSpec>,
    _dim: PhantomData<D>,
}

impl<D: Dim> MotorBlock<D> {
    /// The motor-torque port.
    pub const DRIVE: PortDef<MotorBlock<D>, Joint<D>> = PortDef::new(0);
    /// The port towards the joint spring.
    pub const SPRING: PortDef<MotorBlock<D>, Joint<D>> = PortDef::new(1);

    /// Motors with the diagonal inertia `b` \[kg·m²\].
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] naming `motor.inertia` when an entry is not finite
    /// and positive.
    pub fn try_new(b: &[f64]) -> Result<Self, DynamicsError> {
        for (index, &value) in b.iter().enumerate() {
            if !(value.is_finite() && value > 0.0) {
                return Err(DynamicsError::InvalidParameter {
                    name: "motor.inertia",
                    index,
                    value,
                    reason: "must be finite and positive",
                });
            }
        }
        let n = b.len();
        Ok(Self {
            inertia: b.to_vec(),
            ports: vec![
                PortSpec::of::<Joint<D>>("drive", n, Causality::EffortIn),
                PortSpec::of::<Joint<D>>("spring", n, Causality::EffortIn),
            ],
            _dim: PhantomData,
        })
    }

    /// The diagonal of `B` \[kg·m²\].
    pub fn inertia(&self) -> &[f64] {
        &self.inertia
    }
}

impl<D: Dim> Block for MotorBlock<D> {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }

    fn state_dim(&self) -> usize {
        2 * self.inertia.len()
    }

    fn storage(&self, x: &[f64]) -> f64 {
        let n = self.inertia.len();
        x[n..]
            .iter()
            .zip(&self.inertia)
            .map(|(w, b)| 0.5 * b * w * w)
            .sum()
    }

    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64], _scratch: &mut [f64]) {
        let n = self.inertia.len();
        y[..n].copy_from_slice(&x[n..]);
        y[n..2 * n].copy_from_slice(&x[n..]);
    }

    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64], _scratch: &mut [f64]) {
        let n = self.inertia.len();
        dx[..n].copy_from_slice(&x[n..]);
        for i in 0..n {
            dx[n + i] = (u[i] + u[n + i]) / self.inertia[i];
        }
    }

    fn dissipation(&self, _t: f64, _x: &[f64], _u: &[f64], _scratch: &mut [f64]) -> f64 {
        0.0
    }

    fn state_kinds(&self, kinds: &mut [StateKind]) {
        let n = self.inertia.len();
        kinds[..n].fill(StateKind::Displacement);
        kinds[n..].fill(StateKind::Momentum);
    }

    /// The whole block is linear: `θ̇ = θ̇` (`A`), `θ̈ = B⁻¹(u_drive + u_spring)` (`B`),
    /// `y = (θ̇, θ̇)` (`C`), storage Hessian `Q = diag(0, B)` (eq. (3)).
    fn has_linear_part(&self) -> bool {
        true
    }

    fn linear_part(
        &self,
        _t: f64,
        _x: &[f64],
        part: LinearPart<'_>,
        _scratch: &mut [f64],
        _ws: &mut Workspace,
    ) {
        let n = self.inertia.len();
        let (nx, nu) = (2 * n, 2 * n);
        for i in 0..n {
            let inv = 1.0 / self.inertia[i];
            part.a[(n + i) * nx + i] = 1.0;
            part.b[i * nx + n + i] = inv;
            part.b[(n + i) * nx + n + i] = inv;
            part.c[(n + i) * nu + i] = 1.0;
            part.c[(n + i) * nu + n + i] = 1.0;
            part.q[(n + i) * nx + n + i] = self.inertia[i];
        }
    }

    /// Constant: the rotor inertias are parameters.
    fn linear_part_is_constant(&self) -> bool {
        true
    }

    /// The rotor angles: `θ̇ = θ̇` is the declared `A`'s row, and reads no input.
    fn exact_linear_rows(&self, rows: &mut [bool]) {
        rows[..self.inertia.len()].fill(true);
    }

    fn state_label(&self, index: usize) -> String {
        let n = self.inertia.len();
        if index < n {
            format!("theta[{index}]")
        } else {
            format!("theta_d[{}]", index - n)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Dyn;

    #[test]
    fn balance_and_ports() {
        let m = MotorBlock::<Dyn>::try_new(&[0.5, 2.0]).unwrap();
        let x = [0.1, 0.2, 3.0, -1.0];
        let u = [1.0, 2.0, -0.5, 4.0];
        let mut dx = [0.0; 4];
        m.derivative(0.0, &x, &u, &mut dx, &mut []);
        assert_eq!(dx, [3.0, -1.0, 1.0, 3.0]);
        let mut y = [0.0; 4];
        m.output(0.0, &x, &u, &mut y, &mut []);
        // Ḣ = θ̇ᵀBθ̈ = yᵀu.
        let h_dot = 0.5 * 3.0 * 1.0 - 2.0 * 3.0;
        let yu: f64 = y.iter().zip(&u).map(|(a, b)| a * b).sum();
        assert!((h_dot - yu).abs() < 1e-15);
        assert_eq!(m.storage(&x), 0.5 * 0.5 * 9.0 + 0.5 * 2.0 * 1.0);
        assert_eq!(m.ports()[1].name, "spring");
        assert_eq!(m.state_label(3), "theta_d[1]");
    }

    #[test]
    fn bad_inertia_is_named() {
        let e = MotorBlock::<Dyn>::try_new(&[0.5, 0.0]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid motor.inertia[1] = 0: must be finite and positive"
        );
    }
}
