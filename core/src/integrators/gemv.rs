//! `y −= A x` for a small dense block `A` stored by columns, and `y −= a ∘ x` elementwise: the
//! kernels of the sparse LU's forward substitution ([`super::sparse_lu`]) and of the IMEX
//! splitting's products with its linear part ([`super::structure`]).
//!
//! # Math
//! Each `y_i` becomes `((y_i − a_{i1} x_1) − a_{i2} x_2) − …`, its terms subtracted one at a
//! time in the order of the columns: the operations of a sweep by columns, and of a row's
//! dot product taken from `y_i` in column order, bit for bit. What is the kernel's own is
//! only the grouping of the rows into tiles of four, two and one, whose accumulators stay in
//! registers across the columns (the register blocking of a level-2 BLAS kernel: Goto & van
//! de Geijn, "Anatomy of high-performance matrix multiplication", *ACM TOMS* 34, 2008), so
//! that a block of a few rows costs a few instructions per column instead of a load, a
//! store and an index per entry.
//!
//! # Allocation
//! None.

/// `y −= A x` with `A` the column-major `y.len() × x.len()` block `a`, each `y_i`'s terms in
/// column order (see the [module docs](self)). With `SKIP`, the columns whose `x_j` is zero
/// are left out: their terms `a_ij · 0` would change at most the sign of a zero `y_i` (or
/// make a NaN of an infinite `a_ij`), as a substitution that skips a zero right-hand side
/// does.
///
/// # Panics
/// When `a.len() != y.len() * x.len()` (a programmer's error: the caller sizes the block).
#[inline]
pub(crate) fn sub_mat_vec<const SKIP: bool>(y: &mut [f64], a: &[f64], x: &[f64]) {
    let r = y.len();
    assert_eq!(a.len(), r * x.len(), "the block is y.len() × x.len()");
    if r == 0 {
        return;
    }
    let mut o = 0;
    while o + 4 <= r {
        tile::<4, SKIP>(&mut y[o..o + 4], a, x, r, o);
        o += 4;
    }
    if o + 2 <= r {
        tile::<2, SKIP>(&mut y[o..o + 2], a, x, r, o);
        o += 2;
    }
    if o < r {
        tile::<1, SKIP>(&mut y[o..o + 1], a, x, r, o);
    }
}

/// Rows `o..o + T` of [`sub_mat_vec`], their `T` accumulators held across the columns.
#[inline(always)]
fn tile<const T: usize, const SKIP: bool>(y: &mut [f64], a: &[f64], x: &[f64], r: usize, o: usize) {
    let mut acc = [0.0; T];
    acc.copy_from_slice(y);
    for (col, &xj) in a.chunks_exact(r).zip(x) {
        if SKIP && xj == 0.0 {
            continue;
        }
        let c = &col[o..o + T];
        for (s, &cij) in acc.iter_mut().zip(c) {
            *s -= cij * xj;
        }
    }
    y.copy_from_slice(&acc);
}

/// `y_k −= a_k x_k` for each `k` (one term per row: a diagonal of a matrix, or one term of
/// rows whose columns shift with the row).
///
/// # Panics
/// When the three lengths differ.
#[inline]
pub(crate) fn sub_elementwise(y: &mut [f64], a: &[f64], x: &[f64]) {
    assert!(
        a.len() == y.len() && x.len() == y.len(),
        "y, a and x have one length"
    );
    for ((yk, ak), xk) in y.iter_mut().zip(a).zip(x) {
        *yk -= ak * xk;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    fn bits(x: &[f64]) -> Vec<u64> {
        x.iter().map(|v| v.to_bits()).collect()
    }

    /// Every tile size and remainder (0 to 11 rows, 0 to 6 columns) gives the column
    /// sweep's `y_i −= a_ij x_j` bit for bit.
    #[test]
    fn the_tiles_are_the_column_sweep_bit_for_bit() {
        let mut rng = SplitMix64::new(3);
        for r in 0..12 {
            for c in 0..7 {
                let a: Vec<f64> = (0..r * c).map(|_| rng.uniform(-2.0, 2.0)).collect();
                let x: Vec<f64> = (0..c).map(|_| rng.uniform(-1.0, 1.0)).collect();
                let y0: Vec<f64> = (0..r).map(|_| rng.uniform(-1.0, 1.0)).collect();
                let mut want = y0.clone();
                for j in 0..c {
                    for i in 0..r {
                        want[i] -= a[j * r + i] * x[j];
                    }
                }
                let mut got = y0.clone();
                sub_mat_vec::<false>(&mut got, &a, &x);
                assert_eq!(bits(&got), bits(&want), "{r} × {c}");
                let mut got = y0;
                sub_mat_vec::<true>(&mut got, &a, &x);
                assert_eq!(bits(&got), bits(&want), "{r} × {c}, skipping zeros");
            }
        }
    }

    /// Skipping a zero `x_j` keeps a zero `y_i`'s sign and an infinite `a_ij` out; without
    /// skipping, the term is taken.
    #[test]
    fn a_zero_column_is_skipped_only_when_asked() {
        let a = [f64::INFINITY, 1.0, 2.0, 3.0];
        let x = [0.0, 1.0];
        let mut y = [-0.0, 5.0];
        sub_mat_vec::<true>(&mut y, &a, &x);
        assert_eq!(y, [-2.0, 2.0]);
        let mut y = [-0.0, 5.0];
        sub_mat_vec::<false>(&mut y, &a, &x);
        assert!(y[0].is_nan(), "∞ · 0 is taken");
        assert_eq!(y[1], 2.0);
    }

    #[test]
    fn elementwise_subtracts_each_product() {
        let mut y = [1.0, 2.0, 3.0];
        sub_elementwise(&mut y, &[1.0, -1.0, 0.5], &[2.0, 3.0, 4.0]);
        assert_eq!(y, [-1.0, 5.0, 1.0]);
    }

    #[test]
    #[should_panic(expected = "the block is y.len() × x.len()")]
    fn a_block_of_the_wrong_size_is_refused() {
        sub_mat_vec::<false>(&mut [0.0; 2], &[1.0; 3], &[1.0; 2]);
    }
}
