//! The joint springs (and optional joint dampers) of the flexible-joint robot as a block.

use crate::error::DynamicsError;
use core::marker::PhantomData;
use nalgebra::Dim;
use phorce_core::block::{Block, LinearPart, StateKind, Workspace};
use phorce_core::port::{Causality, Joint, PortDef, PortSpec};

/// The joint torque `τ_J = K(θ − q) + D(θ̇ − q̇)` of the flexible-joint robot (the paper's
/// eq. (4), with the optional joint damping) as a block between motor and link.
///
/// # Math
/// State: the deflection `φ = θ − q` (`n` values), storage `H = ½ φᵀKφ` (diagonal `K`),
/// `φ̇ = θ̇ − q̇`, outputs `τ_J` at the motor port and `−τ_J` at the link port, dissipation
/// `(θ̇ − q̇)ᵀD(θ̇ − q̇)`. Power entering: `τ_Jᵀθ̇ − τ_Jᵀq̇ = φᵀKφ̇ + φ̇ᵀDφ̇ = Ḣ + d`.
///
/// Carrying `φ` (instead of reading `θ` and `q` from the motor and link blocks) keeps the
/// block self-contained; `φ − (θ − q)` is a linear invariant of the composed system, which
/// every Runge–Kutta method (the implicit midpoint rule, RK4) preserves exactly, so `φ` stays
/// equal to `θ − q` up to round-off when the three start consistent.
///
/// # Ports
/// - `motor` (#0, [`Joint<D>`]): flow-in — receives `θ̇` \[rad/s\], returns `τ_J` \[N·m\] (the
///   spring pulls the rotors with `−τ_J`, which the negative feedback delivers).
/// - `link` (#1): flow-in — receives `q̇` \[rad/s\], returns `−τ_J` (so the link receives `τ_J`
///   through negative feedback).
///
/// With damping, the outputs depend on the inputs (direct feedthrough); the motor and link
/// blocks have none, so the diagram has no algebraic loop.
///
/// # Allocation
/// None; no scratch.
#[derive(Clone, Debug)]
pub struct JointSpringBlock<D: Dim> {
    stiffness: Vec<f64>,
    damping: Option<Vec<f64>>,
    ports: Vec<PortSpec>,
    _dim: PhantomData<D>,
}

fn check(name: &'static str, v: &[f64], allow_zero: bool) -> Result<(), DynamicsError> {
    for (index, &value) in v.iter().enumerate() {
        if !(value.is_finite() && (value > 0.0 || (allow_zero && value == 0.0))) {
            return Err(DynamicsError::InvalidParameter {
                name,
                index,
                value,
                reason: if allow_zero {
                    "must be finite and non-negative"
                } else {
                    "must be finite and positive"
                },
            });
        }
    }
    Ok(())
}

impl<D: Dim> JointSpringBlock<D> {
    /// The port towards the motors.
    pub const MOTOR: PortDef<JointSpringBlock<D>, Joint<D>> = PortDef::new(0);
    /// The port towards the links.
    pub const LINK: PortDef<JointSpringBlock<D>, Joint<D>> = PortDef::new(1);

    /// Springs with the diagonal stiffness `k` \[N·m/rad\], no damping.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] naming `joint_spring.stiffness` when an entry is
    /// not finite and positive.
    pub fn try_new(k: &[f64]) -> Result<Self, DynamicsError> {
        check("joint_spring.stiffness", k, false)?;
        let n = k.len();
        Ok(Self {
            stiffness: k.to_vec(),
            damping: None,
            ports: vec![
                PortSpec::of::<Joint<D>>("motor", n, Causality::FlowIn),
                PortSpec::of::<Joint<D>>("link", n, Causality::FlowIn),
            ],
            _dim: PhantomData,
        })
    }

    /// Adds the diagonal joint damping `d` \[N·m·s/rad\].
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] naming `joint_spring.damping` when an entry is not
    /// finite and non-negative; [`DynamicsError::WrongSize`] when its length differs from the
    /// stiffness's.
    pub fn with_damping(mut self, d: &[f64]) -> Result<Self, DynamicsError> {
        if d.len() != self.stiffness.len() {
            return Err(DynamicsError::WrongSize {
                argument: "joint_spring.damping",
                dimension: "n",
                expected: self.stiffness.len(),
                found: d.len(),
            });
        }
        check("joint_spring.damping", d, true)?;
        self.damping = Some(d.to_vec());
        Ok(self)
    }

    /// The diagonal of `K`.
    pub fn stiffness(&self) -> &[f64] {
        &self.stiffness
    }

    /// The diagonal of `D`, if any.
    pub fn damping(&self) -> Option<&[f64]> {
        self.damping.as_deref()
    }

    /// `τ_J,i` for deflection `phi` and deflection rate `rate`.
    fn torque(&self, i: usize, phi: f64, rate: f64) -> f64 {
        let d = self.damping.as_ref().map_or(0.0, |d| d[i]);
        self.stiffness[i] * phi + d * rate
    }
}

impl<D: Dim> Block for JointSpringBlock<D> {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }

    fn state_dim(&self) -> usize {
        self.stiffness.len()
    }

    fn has_feedthrough(&self) -> bool {
        self.damping.is_some()
    }

    fn storage(&self, x: &[f64]) -> f64 {
        x.iter()
            .zip(&self.stiffness)
            .map(|(p, k)| 0.5 * k * p * p)
            .sum()
    }

    fn output(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64], _scratch: &mut [f64]) {
        let n = self.stiffness.len();
        for i in 0..n {
            let tau = self.torque(i, x[i], u[i] - u[n + i]);
            y[i] = tau;
            y[n + i] = -tau;
        }
    }

    fn derivative(&self, _t: f64, _x: &[f64], u: &[f64], dx: &mut [f64], _scratch: &mut [f64]) {
        let n = self.stiffness.len();
        for i in 0..n {
            dx[i] = u[i] - u[n + i];
        }
    }

    fn dissipation(&self, _t: f64, _x: &[f64], u: &[f64], _scratch: &mut [f64]) -> f64 {
        let n = self.stiffness.len();
        match &self.damping {
            None => 0.0,
            Some(d) => (0..n)
                .map(|i| {
                    let r = u[i] - u[n + i];
                    d[i] * r * r
                })
                .sum(),
        }
    }

    fn state_kinds(&self, kinds: &mut [StateKind]) {
        kinds.fill(StateKind::Displacement);
    }

    /// The whole block is linear: `φ̇ = θ̇ − q̇` (`B = [I, −I]`), `τ_J = Kφ + D(θ̇ − q̇)` at
    /// the motor port and `−τ_J` at the link port (`C = [K; −K]`,
    /// `D = [[D, −D], [−D, D]]`), storage Hessian `Q = K`: the stiff part of the
    /// flexible-joint robot (eq. (4)) that an IMEX integrator takes implicitly.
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
        let n = self.stiffness.len();
        let nu = 2 * n;
        for i in 0..n {
            let (k, d) = (
                self.stiffness[i],
                self.damping.as_ref().map_or(0.0, |d| d[i]),
            );
            // B (n × 2n): column i (θ̇ᵢ) and n + i (q̇ᵢ).
            part.b[i * n + i] = 1.0;
            part.b[(n + i) * n + i] = -1.0;
            // C (2n × n): column i.
            part.c[i * nu + i] = k;
            part.c[i * nu + n + i] = -k;
            // D (2n × 2n).
            part.d[i * nu + i] = d;
            part.d[i * nu + n + i] = -d;
            part.d[(n + i) * nu + i] = -d;
            part.d[(n + i) * nu + n + i] = d;
            part.q[i * n + i] = k;
        }
    }

    /// Constant: the stiffness and damping are parameters.
    fn linear_part_is_constant(&self) -> bool {
        true
    }

    fn state_label(&self, index: usize) -> String {
        format!("phi[{index}]")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Dyn;

    #[test]
    fn balance_with_damping() {
        let k = JointSpringBlock::<Dyn>::try_new(&[100.0, 50.0])
            .unwrap()
            .with_damping(&[2.0, 0.0])
            .unwrap();
        assert!(k.has_feedthrough());
        let x = [0.01, -0.02];
        let u = [1.0, 0.5, 0.2, 0.7]; // θ̇ then q̇
        let mut y = [0.0; 4];
        k.output(0.0, &x, &u, &mut y, &mut []);
        assert_eq!(
            y,
            [100.0 * 0.01 + 2.0 * 0.8, 50.0 * -0.02, -(1.0 + 1.6), 1.0]
        );
        let mut dx = [0.0; 2];
        k.derivative(0.0, &x, &u, &mut dx, &mut []);
        let h_dot = 100.0 * 0.01 * dx[0] + 50.0 * -0.02 * dx[1];
        let yu: f64 = y.iter().zip(&u).map(|(a, b)| a * b).sum();
        let d = k.dissipation(0.0, &x, &u, &mut []);
        assert!((d - 2.0 * 0.64).abs() < 1e-15);
        assert!((h_dot - (yu - d)).abs() < 1e-14);
    }

    #[test]
    fn bad_parameters_are_named() {
        let e = JointSpringBlock::<Dyn>::try_new(&[1.0, f64::NAN]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid joint_spring.stiffness[1] = NaN: must be finite and positive"
        );
        let e = JointSpringBlock::<Dyn>::try_new(&[1.0])
            .unwrap()
            .with_damping(&[1.0, 2.0])
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "wrong size for joint_spring.damping: expected n = 1, got 2"
        );
        let e = JointSpringBlock::<Dyn>::try_new(&[1.0])
            .unwrap()
            .with_damping(&[-1.0])
            .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("invalid joint_spring.damping[0] = -1")
        );
    }
}
