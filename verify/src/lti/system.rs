//! A continuous-time linear system `(A, B, C, D)` in faer matrices.

use faer::Mat;
use faer::prelude::Solve;

use crate::error::{VerifyError, check_len};

/// `ẋ = Ax + Bu`, `y = Cx + Du`, dynamic size.
#[derive(Clone, Debug)]
pub struct LinearSystem {
    /// `n×n`.
    pub a: Mat<f64>,
    /// `n×m`.
    pub b: Mat<f64>,
    /// `p×n`.
    pub c: Mat<f64>,
    /// `p×m`.
    pub d: Mat<f64>,
}

impl LinearSystem {
    /// A system from its matrices.
    ///
    /// # Errors
    /// [`VerifyError::NotSquare`] for a non-square `A`, [`VerifyError::WrongSize`] when the
    /// sizes of `B`, `C`, `D` do not fit.
    pub fn new(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, d: Mat<f64>) -> Result<Self, VerifyError> {
        if a.nrows() != a.ncols() {
            return Err(VerifyError::NotSquare {
                what: "A".into(),
                rows: a.nrows(),
                cols: a.ncols(),
            });
        }
        let n = a.nrows();
        check_len("rows of B", n, b.nrows())?;
        check_len("columns of C", n, c.ncols())?;
        check_len("rows of D", c.nrows(), d.nrows())?;
        check_len("columns of D", b.ncols(), d.ncols())?;
        Ok(Self { a, b, c, d })
    }

    /// A system from row-major nested slices (as in the JSON fixtures); an empty `a` with
    /// `n = 0` is a static gain `D`.
    ///
    /// # Errors
    /// As [`new`](Self::new), and [`VerifyError::WrongSize`] for ragged rows.
    pub fn from_rows(
        a: &[Vec<f64>],
        b: &[Vec<f64>],
        c: &[Vec<f64>],
        d: &[Vec<f64>],
    ) -> Result<Self, VerifyError> {
        fn mat(
            name: &str,
            rows: &[Vec<f64>],
            cols_if_empty: usize,
        ) -> Result<Mat<f64>, VerifyError> {
            let ncols = rows.first().map_or(cols_if_empty, |r| r.len());
            for r in rows {
                check_len(&format!("a row of {name}"), ncols, r.len())?;
            }
            Ok(Mat::from_fn(rows.len(), ncols, |i, j| rows[i][j]))
        }
        let m = d.first().map_or(0, |r| r.len());
        Self::new(
            mat("A", a, a.len())?,
            mat("B", b, m)?,
            mat("C", c, a.len())?,
            mat("D", d, m)?,
        )
    }

    /// The state dimension `n`.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// The number of inputs `m`.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }

    /// The number of outputs `p`.
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }

    /// `G(σ + jω)` as `(Re, Im)`, by solving `(sI − A)X = B` in real arithmetic:
    /// `[σI − A, −ωI; ωI, σI − A] [X_r; X_i] = [B; 0]`.
    pub fn frequency_response(&self, sigma: f64, omega: f64) -> (Mat<f64>, Mat<f64>) {
        let (n, m) = (self.states(), self.inputs());
        let mut k = Mat::<f64>::zeros(2 * n, 2 * n);
        for i in 0..n {
            for j in 0..n {
                let v = -self.a[(i, j)];
                k[(i, j)] = v;
                k[(n + i, n + j)] = v;
            }
            k[(i, i)] += sigma;
            k[(n + i, n + i)] += sigma;
            k[(i, n + i)] = -omega;
            k[(n + i, i)] = omega;
        }
        let mut x = Mat::<f64>::zeros(2 * n, m);
        for i in 0..n {
            for j in 0..m {
                x[(i, j)] = self.b[(i, j)];
            }
        }
        if n > 0 {
            k.partial_piv_lu().solve_in_place(&mut x);
        }
        let xr = x.subrows(0, n);
        let xi = x.subrows(n, n);
        let gr = &self.c * xr + &self.d;
        let gi = &self.c * xi;
        (gr, gi)
    }
}
