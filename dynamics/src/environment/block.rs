//! Any [`Environment`] as a `phorce_core` block with a Cartesian port.

use super::Environment;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3, Vector6};
use phorce_core::block::{Block, StateKind};
use phorce_core::port::{Cartesian, Causality, PortDef, PortSpec};

/// An [`Environment`] as a block of `phorce_core`: it receives the contact frame's twist and
/// returns the wrench the robot exerts on the environment.
///
/// # Math
/// State `x = (p, Q)`: the contact frame's position `p` (3) and orientation as a unit
/// quaternion `Q = (w, x, y, z)` (4, scalar first), integrated from the twist `u = (v, ω)`:
///
/// ```text
/// ṗ = v,    Q̇ = ½ (0, ω) ⊗ Q      (ω in the base frame),
/// y = −w(X, u)                     (the wrench the robot exerts on the environment),
/// H(x) = S(X),   d(x, u) = diss(X, u),
/// ```
///
/// with `X = (p, Q/|Q|)` and `w`, `S`, `diss` from [`Environment::contact`]. Then
/// `yᵀu = −wᵀẋ` is the power entering the environment and the block's balance
/// `Ḣ = yᵀu − d` is the environment's own. The quaternion is normalised whenever it is read,
/// so integrator drift of `|Q|` does not change `H` (`Q̇ ⊥ Q`, so the exact flow keeps
/// `|Q| = 1`).
///
/// # Ports
/// `contact` (#0, [`Cartesian`]): flow-in — receives the contact frame's twist `(v, ω)` \[m/s,
/// rad/s\], returns the wrench `(f, m)` the robot exerts on the environment \[N, N·m\], base frame.
///
/// The output depends on the input through damping and friction, so the block reports direct
/// feedthrough. Wire it to the robot through a transformer with the frame Jacobian: the robot
/// is effort-in, so `v = J(q)q̇` reaches the environment and `τ = −Jᵀy = Jᵀw` the robot.
///
/// # Allocation
/// None after construction; no scratch.
#[derive(Clone, Debug)]
pub struct EnvironmentBlock<E: Environment> {
    env: E,
    ports: Vec<PortSpec>,
}

/// The state dimension of an [`EnvironmentBlock`]: position (3) and quaternion (4).
pub const ENVIRONMENT_STATE_DIM: usize = 7;

impl<E: Environment> EnvironmentBlock<E> {
    /// The block's only port.
    pub const PORT: PortDef<EnvironmentBlock<E>, Cartesian> = PortDef::new(0);

    /// Wraps `env`.
    pub fn new(env: E) -> Self {
        Self {
            env,
            ports: vec![PortSpec::of::<Cartesian>("contact", 6, Causality::FlowIn)],
        }
    }

    /// The wrapped environment.
    pub fn environment(&self) -> &E {
        &self.env
    }

    /// Writes the state `(p, w, x, y, z)` of `pose` into `x` (7 values).
    ///
    /// # Panics
    /// When `x` has fewer than 7 values.
    pub fn state_from_pose(pose: &Isometry3<f64>, x: &mut [f64]) {
        let p = pose.translation.vector;
        let q = pose.rotation.quaternion();
        x[..7].copy_from_slice(&[p.x, p.y, p.z, q.w, q.i, q.j, q.k]);
    }

    /// The pose of the state `x` (the quaternion normalised; the identity rotation if it is
    /// zero or not finite, so reading never panics).
    ///
    /// # Panics
    /// When `x` has fewer than 7 values.
    pub fn pose_from_state(x: &[f64]) -> Isometry3<f64> {
        let q = Quaternion::new(x[3], x[4], x[5], x[6]);
        let n = q.norm();
        let rot = if n.is_finite() && n > 0.0 {
            UnitQuaternion::new_unchecked(q / n)
        } else {
            UnitQuaternion::identity()
        };
        Isometry3::from_parts(Translation3::new(x[0], x[1], x[2]), rot)
    }
}

fn twist(u: &[f64]) -> Vector6<f64> {
    Vector6::from_column_slice(&u[..6])
}

impl<E: Environment> Block for EnvironmentBlock<E> {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }

    fn state_dim(&self) -> usize {
        ENVIRONMENT_STATE_DIM
    }

    fn has_feedthrough(&self) -> bool {
        true
    }

    fn storage(&self, x: &[f64]) -> f64 {
        self.env
            .contact(&Self::pose_from_state(x), &Vector6::zeros())
            .storage
    }

    fn output(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64], _scratch: &mut [f64]) {
        let c = self.env.contact(&Self::pose_from_state(x), &twist(u));
        for (yi, wi) in y[..6].iter_mut().zip(c.wrench.iter()) {
            *yi = -wi;
        }
    }

    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64], _scratch: &mut [f64]) {
        dx[..3].copy_from_slice(&u[..3]);
        let w = Vector3::new(u[3], u[4], u[5]);
        let q = Quaternion::new(x[3], x[4], x[5], x[6]);
        let dq = Quaternion::from_parts(0.0, w) * q * 0.5;
        dx[3..7].copy_from_slice(&[dq.w, dq.i, dq.j, dq.k]);
    }

    fn dissipation(&self, _t: f64, x: &[f64], u: &[f64], _scratch: &mut [f64]) -> f64 {
        self.env
            .contact(&Self::pose_from_state(x), &twist(u))
            .dissipation
    }

    fn state_kinds(&self, kinds: &mut [StateKind]) {
        kinds.fill(StateKind::Displacement);
    }

    fn state_label(&self, index: usize) -> String {
        ["p.x", "p.y", "p.z", "q.w", "q.x", "q.y", "q.z"]
            .get(index)
            .map_or_else(|| format!("x[{index}]"), |s| (*s).to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::arb_motion;
    use super::super::{SpringDamper, TangentialFriction, Wall};
    use super::*;
    use proptest::prelude::*;

    fn block() -> EnvironmentBlock<TangentialFriction<Wall>> {
        let floor = Wall::try_new(Vector3::zeros(), Vector3::z(), 1e4, 20.0).unwrap();
        EnvironmentBlock::new(TangentialFriction::try_new(floor, 0.5, 1e-3, 1.0).unwrap())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, rng_seed: proptest::test_runner::RngSeed::Fixed(0xb10c), ..ProptestConfig::default() })]

        /// Ḣ = ∇H·ẋ (central differences along the block's own derivative) equals yᵀu − d.
        #[test]
        fn block_power_balance((pose, tw) in arb_motion(Vector3::zeros(), 0.01)) {
            let spring = SpringDamper::isotropic(Isometry3::translation(0.0, 0.0, 0.01), 200.0, 4.0, 2.0, 0.1).unwrap();
            let b = EnvironmentBlock::new(super::super::EnvironmentSum::new().with(spring).with(*block().environment()));
            let mut x = [0.0; 7];
            EnvironmentBlock::<Wall>::state_from_pose(&pose, &mut x);
            let u = tw.as_slice();
            let mut dx = [0.0; 7];
            b.derivative(0.0, &x, u, &mut dx, &mut []);
            let h = 1e-7;
            let xp: Vec<f64> = x.iter().zip(&dx).map(|(a, d)| a + h * d).collect();
            let xm: Vec<f64> = x.iter().zip(&dx).map(|(a, d)| a - h * d).collect();
            let fd = (b.storage(&xp) - b.storage(&xm)) / (2.0 * h);
            let mut y = [0.0; 6];
            b.output(0.0, &x, u, &mut y, &mut []);
            let yu: f64 = y.iter().zip(u).map(|(a, b)| a * b).sum();
            let d = b.dissipation(0.0, &x, u, &mut []);
            prop_assert!(d >= 0.0);
            // |Ḧ| ≤ (1e4 + 200 + 32)(|v| + |ω| + 0.02)² along the (curved) flow; see testing.rs.
            let s = tw.norm() + 0.02;
            let tol = 0.5 * 1.1e4 * s * s * h + 1e-8;
            prop_assert!((fd - (yu - d)).abs() <= tol, "Ḣ = {fd}, yᵀu − d = {}", yu - d);
        }
    }

    #[test]
    fn output_is_the_reaction_and_pose_round_trips() {
        let b = block();
        let pose = Isometry3::translation(0.0, 0.0, -1e-3);
        let mut x = [0.0; 7];
        EnvironmentBlock::<Wall>::state_from_pose(&pose, &mut x);
        assert_eq!(EnvironmentBlock::<Wall>::pose_from_state(&x), pose);
        let mut y = [0.0; 6];
        b.output(0.0, &x, &[0.0; 6], &mut y, &mut []);
        assert!(
            (y[2] + 10.0).abs() < 1e-12,
            "the robot pushes down on the floor: {y:?}"
        );
        assert_eq!(b.ports()[0].causality, Causality::FlowIn);
        assert_eq!(b.state_label(3), "q.w");
        // A zero quaternion reads as the identity, never a panic.
        let p = EnvironmentBlock::<Wall>::pose_from_state(&[0.0; 7]);
        assert_eq!(p.rotation, UnitQuaternion::identity());
    }
}
