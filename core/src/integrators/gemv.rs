//! `y −= A x` for a small dense block `A` stored by columns, and `y −= a ∘ x` elementwise: the
//! kernels of the sparse LU's forward substitution ([`super::sparse_lu`]) and of the IMEX
//! splitting's products with its linear part ([`super::structure`]).
//!
//! # Math
//! Each `y_i` becomes `((y_i − a_{i1} x_1) − a_{i2} x_2) − …`, its terms subtracted one at a
//! time in the order of the columns: the operations of a sweep by columns, and of a row's
//! dot product taken from `y_i` in column order, bit for bit. What is the kernel's own is
//! only the grouping of the rows into tiles of four or eight, whose accumulators stay in
//! registers across the columns (the register blocking of a level-2 BLAS kernel: Goto & van
//! de Geijn, "Anatomy of high-performance matrix multiplication", *ACM TOMS* 34, 2008), so
//! that a block of a few rows costs a few instructions per column instead of a load, a
//! store and an index per entry. The block is stored with its rows padded to whole tiles
//! (zeros), so that each tile is one fixed-size loop; the padding's rows are computed and
//! dropped.
//!
//! # Allocation
//! None.

/// The row stride of a block of `rows` rows for [`sub_mat_vec`]: the rows padded to one
/// tile of four, or to tiles of eight (the padding's entries are zero).
pub(crate) fn stride(rows: usize) -> usize {
    if rows <= 4 { 4 } else { rows.div_ceil(8) * 8 }
}

/// `y −= A x` with `A` the `y.len() × x.len()` block `a` stored by columns with the row
/// stride [`stride`]`(y.len())` (zero in the padding), each `y_i`'s terms in column order
/// (see the [module docs](self)). With `SKIP`, the columns whose `x_j` is zero are left
/// out: their terms `a_ij · 0` would change at most the sign of a zero `y_i` (or make a NaN
/// of an infinite `a_ij`), as a substitution that skips a zero right-hand side does.
///
/// # Panics
/// When `a.len() != stride(y.len()) * x.len()` (a programmer's error: the caller sizes the
/// block).
#[inline]
pub(crate) fn sub_mat_vec<const SKIP: bool>(y: &mut [f64], a: &[f64], x: &[f64]) {
    let s = stride(y.len());
    assert_eq!(
        a.len(),
        s * x.len(),
        "the block is stride(y.len()) × x.len()"
    );
    if y.is_empty() {
        return;
    }
    if s == 4 {
        tile::<4, SKIP>(y, a, x, s, 0);
        return;
    }
    for (t, y) in y.chunks_mut(8).enumerate() {
        tile::<8, SKIP>(y, a, x, s, 8 * t);
    }
}

/// The rows `o..o + y.len()` (`y.len() ≤ T`) of [`sub_mat_vec`] in one tile of `T` rows (the
/// padding's among them), their accumulators held across the columns.
#[inline(always)]
fn tile<const T: usize, const SKIP: bool>(y: &mut [f64], a: &[f64], x: &[f64], s: usize, o: usize) {
    let mut acc = [0.0; T];
    acc[..y.len()].copy_from_slice(y);
    for (col, &xj) in a.chunks_exact(s).zip(x) {
        if SKIP && xj == 0.0 {
            continue;
        }
        let c = &col[o..o + T];
        for (s, &cij) in acc.iter_mut().zip(c) {
            *s -= cij * xj;
        }
    }
    let n = y.len();
    y.copy_from_slice(&acc[..n]);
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

    /// The block of `a` (`r × c`, column-major, unpadded) in the padded layout.
    fn padded(a: &[f64], r: usize, c: usize) -> Vec<f64> {
        let s = stride(r);
        let mut p = vec![0.0; s * c];
        for j in 0..c {
            p[j * s..j * s + r].copy_from_slice(&a[j * r..(j + 1) * r]);
        }
        p
    }

    /// Every tile and remainder (0 to 19 rows, 0 to 6 columns) gives the column sweep's
    /// `y_i −= a_ij x_j` bit for bit.
    #[test]
    fn the_tiles_are_the_column_sweep_bit_for_bit() {
        let mut rng = SplitMix64::new(3);
        for r in 0..20 {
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
                let p = padded(&a, r, c);
                let mut got = y0.clone();
                sub_mat_vec::<false>(&mut got, &p, &x);
                assert_eq!(bits(&got), bits(&want), "{r} × {c}");
                let mut got = y0;
                sub_mat_vec::<true>(&mut got, &p, &x);
                assert_eq!(bits(&got), bits(&want), "{r} × {c}, skipping zeros");
            }
        }
    }

    /// Skipping a zero `x_j` keeps a zero `y_i`'s sign and an infinite `a_ij` out; without
    /// skipping, the term is taken.
    #[test]
    fn a_zero_column_is_skipped_only_when_asked() {
        let a = padded(&[f64::INFINITY, 1.0, 2.0, 3.0], 2, 2);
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
    #[should_panic(expected = "the block is stride(y.len()) × x.len()")]
    fn a_block_of_the_wrong_size_is_refused() {
        sub_mat_vec::<false>(&mut [0.0; 2], &[1.0; 4], &[1.0; 2]);
    }
}
