//! The (modulated) transformer: `f_a = T f_b`, `e_b = −Tᵀ e_a`.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, OMatrix};

use crate::port::{Effort, Flow, PortSpace};

/// A modulated transformer between port `a` (space `A`) and port `b` (space `B`).
///
/// # Math
/// `f_a = T(x) f_b` and `e_b = −T(x)ᵀ e_a`, so `e_aᵀf_a + e_bᵀf_b = e_aᵀT f_b − e_aᵀT f_b = 0`.
/// With `T = J(q)` the manipulator Jacobian, `a` the Cartesian port of an environment or an
/// impedance law and `b` the robot's joint port, this is `ẋ = J(q) q̇` and `τ = −J(q)ᵀ F` (the
/// block at `a` exerts `−F` on the robot when `F` is the wrench that enters it).
///
/// # Ports
/// `a`: flow-in (receives `f_a`, returns `e_a`); `b`: effort-in (receives `e_b`, returns
/// `f_b`).
///
/// # Example
/// ```
/// use nalgebra::{Matrix6x2, Vector2, Vector6};
/// use phorce_core::dirac::Transformer;
/// use phorce_core::port::{power, Cartesian, Effort, Flow, Joint};
/// use nalgebra::Const;
/// let jac = Matrix6x2::from_fn(|i, j| (i + 2 * j) as f64 * 0.1);
/// let wrench = Effort::<Cartesian>::new(Vector6::repeat(1.0));
/// let qd = Flow::<Joint<Const<2>>>::new(Vector2::new(0.3, -0.2));
/// let (twist, tau) = Transformer::apply(&jac, &wrench, &qd);
/// assert!((power(&wrench, &twist) + power(&tau, &qd)).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, Default)]
pub struct Transformer;

impl Transformer {
    /// Given the effort returned by `a` and the flow returned by `b`: the flow `f_a = T f_b`
    /// that `a` receives and the effort `e_b = −Tᵀ e_a` that `b` receives.
    ///
    /// # Allocation
    /// None for fixed-size spaces.
    pub fn apply<A: PortSpace, B: PortSpace>(
        t: &OMatrix<f64, A::Dim, B::Dim>,
        effort_a: &Effort<A>,
        flow_b: &Flow<B>,
    ) -> (Flow<A>, Effort<B>)
    where
        DefaultAllocator: Allocator<A::Dim> + Allocator<B::Dim> + Allocator<A::Dim, B::Dim>,
    {
        let fa = t * flow_b.as_vector();
        let eb = -(t.tr_mul(effort_a.as_vector()));
        (Flow::new(fa), Effort::new(eb))
    }
}

/// Resolves `u_a = T y_b`, `u_b = −Tᵀ y_a` for a column-major `T` of size `na × nb`.
pub(crate) fn resolve_two_port(
    t: &[f64],
    na: usize,
    nb: usize,
    member: usize,
    y_a: &[f64],
    y_b: &[f64],
    u: &mut [f64],
) {
    // Column by column over the column-major modulus (no index arithmetic, no bounds checks
    // in the inner loops); each sum adds its terms in the same order as the textbook loop.
    let t = &t[..na * nb];
    if na == 6 {
        // A Cartesian port (a frame Jacobian's `T`): columns of a length known at compile
        // time, whose loops unroll; the same operations in the same order.
        return resolve_columns::<6>(t, nb, member, y_a, y_b, u);
    }
    if member == 0 {
        let u = &mut u[..na];
        u.fill(0.0);
        for (col, yb) in t.chunks_exact(na).zip(&y_b[..nb]) {
            for (ui, tij) in u.iter_mut().zip(col) {
                *ui += tij * yb;
            }
        }
    } else {
        for (uj, col) in u[..nb].iter_mut().zip(t.chunks_exact(na)) {
            *uj = -col
                .iter()
                .zip(&y_a[..na])
                .fold(0.0, |acc, (tij, ya)| acc + tij * ya);
        }
    }
}

/// [`resolve_two_port`] for `na = N`.
fn resolve_columns<const N: usize>(
    t: &[f64],
    nb: usize,
    member: usize,
    y_a: &[f64],
    y_b: &[f64],
    u: &mut [f64],
) {
    let (cols, _) = t.as_chunks::<N>();
    if member == 0 {
        let mut acc = [0.0; N];
        for (col, yb) in cols.iter().zip(&y_b[..nb]) {
            for (a, tij) in acc.iter_mut().zip(col) {
                *a += tij * yb;
            }
        }
        u[..N].copy_from_slice(&acc);
    } else {
        let (ya, _) = y_a.as_chunks::<N>();
        let ya = &ya[0];
        for (uj, col) in u[..nb].iter_mut().zip(cols) {
            let mut s = 0.0;
            for (tij, y) in col.iter().zip(ya) {
                s += tij * y;
            }
            *uj = -s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use nalgebra::{DMatrix, DVector};

    /// `u_a = T y_b` and `u_b = −Tᵀ y_a` against nalgebra's products of the same column-major
    /// `T`, for a Cartesian `a` (`na = 6`, the compile-time columns) and other sizes (the
    /// general loops), with entries of both signs: the same sums to round-off (1e-15
    /// relative to the terms' magnitudes).
    #[test]
    fn a_two_port_resolves_to_t_y_b_and_minus_t_transpose_y_a() {
        let mut rng = SplitMix64::new(11);
        for (na, nb) in [(6, 7), (6, 1), (2, 7), (3, 3), (1, 6)] {
            let t: Vec<f64> = (0..na * nb).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let y_a: Vec<f64> = (0..na).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let y_b: Vec<f64> = (0..nb).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let tm = DMatrix::from_column_slice(na, nb, &t);
            let want_a = &tm * DVector::from_column_slice(&y_b);
            let want_b = -(tm.transpose() * DVector::from_column_slice(&y_a));
            // NaN: every value of u must be written.
            let mut u_a = vec![f64::NAN; na];
            resolve_two_port(&t, na, nb, 0, &y_a, &y_b, &mut u_a);
            let mut u_b = vec![f64::NAN; nb];
            resolve_two_port(&t, na, nb, 1, &y_a, &y_b, &mut u_b);
            for (got, want) in u_a
                .iter()
                .zip(want_a.iter())
                .chain(u_b.iter().zip(want_b.iter()))
            {
                assert!(
                    (got - want).abs() <= 1e-15 * (nb.max(na) as f64) * 2.0,
                    "na = {na}, nb = {nb}: {got} vs {want}"
                );
            }
        }
    }
}
