//! A small sparse LU factorisation with a fixed symbolic structure, on buffers sized once.
//!
//! # Math
//! For a square matrix `A` whose nonzeros lie in a given pattern (the diagonal always
//! included), [`SparseLu::analyse`] chooses once a symmetric elimination order by the
//! Markowitz criterion restricted to diagonal pivots (at each step the remaining state `p`
//! with the least `(r_p − 1)(c_p − 1)`, `r_p`, `c_p` the structural nonzeros of its row and
//! column in the remaining submatrix, kept as pivots go and fill comes rather than
//! recounted, ties to the lowest index; Markowitz 1957; Davis,
//! *Direct Methods for Sparse Linear Systems*, SIAM 2006, sec. 7.1) and records the fill it
//! causes, until the remaining submatrix is full: that trailing block is
//! factored dense, with partial pivoting (Golub & Van Loan, Algorithm 3.4.1). For the states
//! of a mechanical diagram this eliminates first the states whose columns are empty (the
//! kinematic rows `q̇ = v`, whose only entry is the velocity), then the springs and rotors,
//! and leaves a dense block on the link velocities.
//!
//! [`SparseLu::factor_with`] then eliminates over the recorded pattern only, with the
//! static (diagonal) pivots, each accepted when it passes the threshold test of threshold
//! pivoting (`τ = 0.1`, Duff, Erisman & Reid, *Direct Methods for Sparse Matrices*, 2nd ed.
//! 2017, sec. 5.4) in its column (`|a_pp| ≥ τ|a_ip|`, bounded multipliers) *or* in its row
//! (`|a_pp| ≥ τ|a_pj|`, bounded `U/u_pp`): either bounds the growth of one elimination step
//! by `1 + 1/τ`, as partial threshold pivoting does (`|a_ij − a_ip a_pj/a_pp| ≤ |a_ij| +
//! max|a|/τ`; Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed. 2002, sec.
//! 9.3, for the growth factor in the backward error). When a pivot fails both tests (or
//! is zero or not finite), the whole matrix is factored dense with partial pivoting instead,
//! so the result is never less stable than the dense LU. Entries of the pattern that are
//! zero in a particular matrix are kept as stored zeros: the structure does not depend on
//! the values.
//!
//! [`SparseLu::solve`] substitutes forward and backward in three phases planned with the
//! analysis: the sparse pivots' rows outside the dense block as a [`Sweep`] (rows in
//! levels, the rows of a joint-wise structure in groups), the dense block's rows as one
//! product with the pivots' values ([`sub_mat_vec`]) and its factors' solve ([`SmallLu`]
//! up to 8 states, padded to fixed bounds), and the sparse pivots backward as another
//! `Sweep`. Each entry gets the subtractions of a substitution pivot by pivot in the same
//! order, so the solution is that substitution's bit for bit (but for the sign of a zero).
//!
//! # Allocation
//! Buffers are sized by [`SparseLu::with_capacity`]; analysis, factorisation and solves
//! allocate nothing.

use super::gemv::{stride, sub_mat_vec};
use super::lu::{SmallLu, lu_in_place, lu_solve};
use super::sweep::Sweep;

/// The threshold `τ` of the static-pivot test.
const TAU: f64 = 0.1;

/// A sparse LU with a fixed symbolic structure (see the [module docs](self)).
///
/// The values live in one compact array: per sparse pivot its diagonal, its column's and its
/// row's entries, consecutive, then the dense block column-major, so that a factorisation
/// and a solve run over contiguous ranges (a few kilobytes, in order) instead of an `n × n`
/// array at scattered positions.
#[derive(Clone, Debug, Default)]
pub(crate) struct SparseLu {
    n: usize,
    /// Whether [`Self::analyse`] has run for the current pattern.
    analysed: bool,
    /// The structure during analysis, then the filled pattern (column-major `n × n`).
    filled: Vec<bool>,
    /// Per position `j n + i` of the filled pattern, its index in `v` (analysis and the
    /// sparse phase's updates; `u32::MAX` outside the pattern).
    slot: Vec<u32>,
    /// The positions (`j n + i`) of the filled pattern, their index in `v` and whether each
    /// is on the diagonal, for [`Self::factor_with`].
    entries: Vec<(usize, u32, bool)>,
    /// The elimination order of the sparse phase (`order[k]`: the `k`-th pivot).
    order: Vec<usize>,
    /// Per sparse pivot `k`: its state, and the ranges in `v` of its diagonal, its column's
    /// later entries and its row's later entries (contiguous, in that order).
    pivots: Vec<Pivot>,
    /// The sparse pivots (indices into `pivots`, in order) whose column has later entries:
    /// the only ones the forward substitution changes anything for.
    forward: Vec<u32>,
    /// The forward pivots' states, in order.
    fwd_piv: Vec<u32>,
    /// The forward substitution in the rows outside the dense block, by rows (`b_i −= Σ_f
    /// l_if z_f` over the forward pivots `f` in order: the same subtractions in the same
    /// order as pivot by pivot), planned as [`Sweep`] `fwd_sweep`: the rows that receive
    /// any, in elimination order, `(row, end)`, their terms' columns (the pivots' states)
    /// `fwd_cols[end of the one before..end]` and the indices in `v` of their multipliers
    /// `fwd_src`. `fwd_count` and `fwd_at` are the transposition's counters.
    fwd_rows: Vec<(u32, u32)>,
    fwd_cols: Vec<u32>,
    fwd_src: Vec<u32>,
    fwd_count: Vec<u32>,
    fwd_at: Vec<u32>,
    fwd_sweep: Sweep,
    /// Their entries in the dense block's rows, as the `m × forward.len()` block `fwd_dense`
    /// by columns with the row stride of [`sub_mat_vec`] (zero where the pattern has none
    /// and in the padding; column `f`: forward pivot `f`),
    /// copied from `v` at each factorisation by `fwd_map` (`(index in v, index in the
    /// block)`): the forward substitution's updates of the dense rows are one product with
    /// it ([`sub_mat_vec`]).
    fwd_dense: Vec<f64>,
    fwd_map: Vec<(u32, u32)>,
    /// Per state, its index in the dense block (`u32::MAX` for a sparse pivot).
    dense_pos: Vec<u32>,
    /// The backward substitution over the sparse pivots whose row has later entries,
    /// planned as [`Sweep`] `bwd_sweep`: in the backward order, `(state, end)`, the rows'
    /// columns `bwd_cols[end of the one before..end]`, the indices in `v` of their values
    /// `bwd_src` and of their diagonals `bwd_diag`. The pivots with an empty row only divide
    /// by their diagonal: `(state, index in v)` in `scale_src`, those whose diagonal is not
    /// `1.0` (after a factorisation; `x / 1.0 = x` exactly) in `scale` with the diagonal.
    bwd_rows: Vec<(u32, u32)>,
    bwd_cols: Vec<u32>,
    bwd_src: Vec<u32>,
    bwd_diag: Vec<u32>,
    bwd_sweep: Sweep,
    scale_src: Vec<(u32, u32)>,
    scale: Vec<(u32, f64)>,
    /// Per index in `v` before `dense_off`: the other index of the entry (the row `i` of a
    /// column entry `(i, p)`, the column `j` of a row entry `(p, j)`, `p` for a diagonal).
    other: Vec<u32>,
    /// During the analysis, for pivot `k` (state `p`): `col[col_ptr[k]..col_ptr[k + 1]]` the
    /// later rows `i` with a nonzero in its column, with the position `p n + i`;
    /// `row[row_ptr[k]..row_ptr[k + 1]]` the later columns `j` with a nonzero in its row, with
    /// the position `j n + p`.
    col_ptr: Vec<usize>,
    col: Vec<(u32, u32)>,
    row_ptr: Vec<usize>,
    row: Vec<(u32, u32)>,
    /// The states of the trailing dense block.
    dense: Vec<usize>,
    /// Whether `done` (analysis work flags).
    done: Vec<bool>,
    /// During the analysis, the structural nonzeros of each row and column of the
    /// remaining submatrix.
    row_count: Vec<usize>,
    col_count: Vec<usize>,
    /// The values: the sparse entries, then from `dense_off` the dense block (column-major
    /// `m × m`, factored in place).
    v: Vec<f64>,
    dense_off: usize,
    /// The whole matrix when `fallback`, and the permutation of the dense factorisation.
    block: Vec<f64>,
    perm: Vec<usize>,
    work: Vec<f64>,
    fallback: bool,
    /// The dense block's factors padded to a fixed size, when it is small.
    small: Option<SmallLu>,
}

/// A sparse pivot: its state and its entries' ranges in [`SparseLu`]'s values.
#[derive(Clone, Copy, Debug, Default)]
struct Pivot {
    p: u32,
    diag: u32,
    col: (u32, u32),
    row: (u32, u32),
}

impl Pivot {
    fn col(&self) -> core::ops::Range<usize> {
        self.col.0 as usize..self.col.1 as usize
    }
    fn row(&self) -> core::ops::Range<usize> {
        self.row.0 as usize..self.row.1 as usize
    }
}

impl SparseLu {
    /// Buffers for matrices of dimension up to `n`.
    pub(crate) fn with_capacity(n: usize) -> Self {
        Self {
            n,
            analysed: false,
            filled: vec![false; n * n],
            slot: vec![u32::MAX; n * n],
            entries: Vec::with_capacity(n * n),
            order: Vec::with_capacity(n),
            pivots: Vec::with_capacity(n),
            other: Vec::with_capacity(n * n),
            forward: Vec::with_capacity(n),
            fwd_piv: Vec::with_capacity(n),
            fwd_rows: Vec::with_capacity(n),
            fwd_cols: Vec::with_capacity(n * n),
            fwd_src: Vec::with_capacity(n * n),
            fwd_count: vec![0; n],
            fwd_at: vec![0; n],
            fwd_sweep: Sweep::with_capacity(n),
            fwd_dense: Vec::with_capacity(n * n + 8 * n),
            fwd_map: Vec::with_capacity(n * n),
            dense_pos: vec![u32::MAX; n],
            bwd_rows: Vec::with_capacity(n),
            bwd_cols: Vec::with_capacity(n * n),
            bwd_src: Vec::with_capacity(n * n),
            bwd_diag: Vec::with_capacity(n),
            bwd_sweep: Sweep::with_capacity(n),
            scale_src: Vec::with_capacity(n),
            scale: Vec::with_capacity(n),
            col_ptr: Vec::with_capacity(n + 1),
            col: Vec::with_capacity(n * n),
            row_ptr: Vec::with_capacity(n + 1),
            row: Vec::with_capacity(n * n),
            dense: Vec::with_capacity(n),
            done: vec![false; n],
            row_count: vec![0; n],
            col_count: vec![0; n],
            v: vec![0.0; n * n],
            dense_off: 0,
            block: vec![0.0; n * n],
            perm: vec![0; n],
            work: vec![0.0; 3 * n],
            fallback: false,
            small: None,
        }
    }

    /// Whether a pattern has been analysed.
    pub(crate) fn is_analysed(&self) -> bool {
        self.analysed
    }

    /// The symbolic analysis of `pattern` (column-major `n × n`, `true` where the matrices
    /// to factor may be nonzero; the diagonal is always taken as structural).
    pub(crate) fn analyse(&mut self, pattern: &[bool]) {
        let n = self.n;
        debug_assert_eq!(pattern.len(), n * n, "pattern is n × n");
        assert!(
            u32::try_from(n * n).is_ok(),
            "a sparse LU of dimension {n} needs more than 32-bit indices"
        );
        self.filled.copy_from_slice(&pattern[..n * n]);
        for i in 0..n {
            self.filled[i * n + i] = true;
        }
        self.done.fill(false);
        self.order.clear();
        self.col_ptr.clear();
        self.row_ptr.clear();
        self.col.clear();
        self.row.clear();
        self.dense.clear();
        self.col_ptr.push(0);
        self.row_ptr.push(0);
        // During the ordering, `col` and `row` hold the other index and the position
        // `j n + i` (as `u32`); both are turned into indices in `v` below.
        // The structural nonzeros of each row and column of the remaining submatrix and in
        // all of it, kept as pivots are eliminated and fill appears.
        for p in 0..n {
            self.row_count[p] = (0..n).filter(|&k| self.filled[k * n + p]).count();
            self.col_count[p] = (0..n).filter(|&k| self.filled[p * n + k]).count();
        }
        let mut nnz: usize = self.row_count[..n].iter().sum();
        let mut remaining = n;
        while remaining > 0 {
            // The Markowitz-cheapest pivot.
            let (mut best, mut best_cost) = (usize::MAX, usize::MAX);
            for p in (0..n).filter(|&p| !self.done[p]) {
                let cost = (self.row_count[p] - 1) * (self.col_count[p] - 1);
                if cost < best_cost {
                    (best, best_cost) = (p, cost);
                }
            }
            if remaining > 1 && nnz == remaining * remaining {
                break;
            }
            let p = best;
            self.done[p] = true;
            remaining -= 1;
            self.order.push(p);
            nnz -= 1;
            for k in (0..n).filter(|&k| !self.done[k]) {
                if self.filled[p * n + k] {
                    self.col.push((k as u32, (p * n + k) as u32));
                    self.row_count[k] -= 1;
                    nnz -= 1;
                }
                if self.filled[k * n + p] {
                    self.row.push((k as u32, (k * n + p) as u32));
                    self.col_count[k] -= 1;
                    nnz -= 1;
                }
            }
            let (c0, r0) = (
                self.col_ptr[self.col_ptr.len() - 1],
                self.row_ptr[self.row_ptr.len() - 1],
            );
            // The fill: every later row of the column meets every later column of the row.
            for &(j, _) in &self.row[r0..] {
                for &(i, _) in &self.col[c0..] {
                    let at = j as usize * n + i as usize;
                    if !self.filled[at] {
                        self.filled[at] = true;
                        self.row_count[i as usize] += 1;
                        self.col_count[j as usize] += 1;
                        nnz += 1;
                    }
                }
            }
            self.col_ptr.push(self.col.len());
            self.row_ptr.push(self.row.len());
        }
        for p in (0..n).filter(|&p| !self.done[p]) {
            self.dense.push(p);
        }
        // The dense block is stored full, column-major after the sparse entries.
        for &j in &self.dense {
            for &i in &self.dense {
                self.filled[j * n + i] = true;
            }
        }
        // Each position outside the dense block is a sparse pivot's diagonal, or an entry of
        // the column or row of whichever of its two states is eliminated first (fill reaches
        // only states not yet eliminated): each pivot's entries get consecutive indices in
        // `v`, its diagonal, its column's, its row's; the dense block the rest.
        self.slot.fill(u32::MAX);
        self.other.clear();
        self.pivots.clear();
        let mut next = 0u32;
        for (k, &p) in self.order.iter().enumerate() {
            let diag = next;
            self.slot[p * n + p] = diag;
            self.other.push(p as u32);
            next += 1;
            let c0 = next;
            for &(i, pos) in &self.col[self.col_ptr[k]..self.col_ptr[k + 1]] {
                self.slot[pos as usize] = next;
                self.other.push(i);
                next += 1;
            }
            let r0 = next;
            for &(j, pos) in &self.row[self.row_ptr[k]..self.row_ptr[k + 1]] {
                self.slot[pos as usize] = next;
                self.other.push(j);
                next += 1;
            }
            self.pivots.push(Pivot {
                p: p as u32,
                diag,
                col: (c0, r0),
                row: (r0, next),
            });
        }
        self.dense_off = next as usize;
        self.forward.clear();
        self.forward.extend(
            (0..self.pivots.len() as u32).filter(|&k| !self.pivots[k as usize].col().is_empty()),
        );
        let m = self.dense.len();
        for (c, &j) in self.dense.iter().enumerate() {
            for (r, &i) in self.dense.iter().enumerate() {
                self.slot[j * n + i] = (self.dense_off + c * m + r) as u32;
            }
        }
        // The forward pivots' columns, split into their sparse rows and the dense block's.
        self.dense_pos.fill(u32::MAX);
        for (r, &i) in self.dense.iter().enumerate() {
            self.dense_pos[i] = r as u32;
        }
        self.fwd_map.clear();
        self.fwd_piv.clear();
        self.fwd_count.fill(0);
        for (f, &k) in self.forward.iter().enumerate() {
            let pv = self.pivots[k as usize];
            for c in pv.col() {
                let i = self.other[c];
                match self.dense_pos[i as usize] {
                    u32::MAX => self.fwd_count[i as usize] += 1,
                    r => self.fwd_map.push((c as u32, (f * stride(m)) as u32 + r)),
                }
            }
            self.fwd_piv.push(pv.p);
        }
        // By rows, in elimination order (a row's terms come from pivots eliminated before
        // it), each row's terms in the pivots' order.
        self.fwd_rows.clear();
        let mut end = 0;
        for &p in &self.order {
            let count = self.fwd_count[p];
            if count > 0 {
                self.fwd_at[p] = end;
                end += count;
                self.fwd_rows.push((p as u32, end));
            }
        }
        self.fwd_cols.clear();
        self.fwd_cols.resize(end as usize, 0);
        self.fwd_src.clear();
        self.fwd_src.resize(end as usize, 0);
        for &k in &self.forward {
            let pv = self.pivots[k as usize];
            for c in pv.col() {
                let i = self.other[c] as usize;
                if self.dense_pos[i] == u32::MAX {
                    let at = self.fwd_at[i] as usize;
                    (self.fwd_cols[at], self.fwd_src[at]) = (pv.p, c as u32);
                    self.fwd_at[i] += 1;
                }
            }
        }
        self.fwd_sweep.plan(&self.fwd_rows, &self.fwd_cols);
        // The backward substitution, from the last pivot.
        self.bwd_rows.clear();
        self.bwd_cols.clear();
        self.bwd_src.clear();
        self.bwd_diag.clear();
        self.scale_src.clear();
        for pv in self.pivots.iter().rev() {
            if pv.row().is_empty() {
                self.scale_src.push((pv.p, pv.diag));
            } else {
                for r in pv.row() {
                    self.bwd_cols.push(self.other[r]);
                    self.bwd_src.push(r as u32);
                }
                self.bwd_rows.push((pv.p, self.bwd_cols.len() as u32));
                self.bwd_diag.push(pv.diag);
            }
        }
        self.bwd_sweep.plan(&self.bwd_rows, &self.bwd_cols);
        self.fwd_dense.clear();
        self.fwd_dense.resize(stride(m) * self.forward.len(), 0.0);
        self.entries.clear();
        for pos in 0..n * n {
            if self.filled[pos] {
                debug_assert!(self.slot[pos] != u32::MAX, "position {pos} has a value");
                self.entries.push((pos, self.slot[pos], pos % (n + 1) == 0));
            }
        }
        self.analysed = true;
    }

    /// Factorises the matrix whose entry at position `pos = j n + i` (column-major) is
    /// `value(pos, i == j)`, read at the filled pattern's positions only (the matrix's
    /// nonzeros must lie in the analysed pattern). Returns the index of a zero pivot of the
    /// dense factorisation when the matrix is singular.
    pub(crate) fn factor_with(&mut self, value: impl Fn(usize, bool) -> f64) -> Result<(), usize> {
        let n = self.n;
        debug_assert!(self.analysed, "analyse before factor");
        for &(pos, slot, diagonal) in &self.entries {
            self.v[slot as usize] = value(pos, diagonal);
        }
        self.fallback = false;
        if !self.eliminate_sparse() {
            // A static pivot failed its test: the dense LU of the whole matrix.
            self.fallback = true;
            self.block.fill(0.0);
            for &(pos, _, diagonal) in &self.entries {
                self.block[pos] = value(pos, diagonal);
            }
            return lu_in_place(&mut self.block[..n * n], n, &mut self.perm[..n]);
        }
        let v = &self.v;
        for &(c, f) in &self.fwd_map {
            self.fwd_dense[f as usize] = v[c as usize];
        }
        let (fwd, bwd, diag) = (&self.fwd_src, &self.bwd_src, &self.bwd_diag);
        self.fwd_sweep.set_values(|e| v[fwd[e] as usize], |_| 1.0);
        self.bwd_sweep
            .set_values(|e| v[bwd[e] as usize], |r| v[diag[r] as usize]);
        self.scale.clear();
        self.scale.extend(
            self.scale_src
                .iter()
                .map(|&(p, d)| (p, v[d as usize]))
                .filter(|&(_, d)| d != 1.0),
        );
        let m = self.dense.len();
        let off = self.dense_off;
        lu_in_place(&mut self.v[off..off + m * m], m, &mut self.perm[..m])?;
        self.small = SmallLu::of(&self.v[off..off + m * m], m, &self.perm[..m]);
        Ok(())
    }

    /// The sparse phase with static pivots; `false` when a pivot fails its test.
    fn eliminate_sparse(&mut self) -> bool {
        let n = self.n;
        let v = &mut self.v;
        for pv in &self.pivots {
            let (cols, rows) = (pv.col(), pv.row());
            let d = v[pv.diag as usize];
            let col_max = v[cols.clone()].iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let row_max = v[rows.clone()].iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let ad = d.abs();
            if !(ad.is_finite() && ad > 0.0 && (ad >= TAU * col_max || ad >= TAU * row_max)) {
                return false;
            }
            for x in &mut v[cols.clone()] {
                *x /= d;
            }
            for r in rows {
                let f = v[r];
                if f != 0.0 {
                    let j = self.other[r] as usize;
                    let target = &self.slot[j * n..(j + 1) * n];
                    for c in cols.clone() {
                        let t = target[self.other[c] as usize] as usize;
                        v[t] -= v[c] * f;
                    }
                }
            }
        }
        true
    }

    /// Solves `A z = b` in place in `b` with the last factors of [`Self::factor_with`].
    pub(crate) fn solve(&mut self, b: &mut [f64]) {
        let n = self.n;
        if self.fallback {
            let (w, _) = self.work.split_at_mut(n);
            lu_solve(&self.block[..n * n], n, &self.perm[..n], b, w);
            return;
        }
        let v = &self.v;
        // Forward: the sparse pivots' multipliers times their values `z`, in the rows outside
        // the dense block by the planned sweep (each row's terms in the pivots' order), then
        // in the dense block's rows as one product with the `z`s (skipped when zero): each
        // entry gets the subtractions of a sweep pivot by pivot, in its order (a pivot's
        // `z` never reads a dense row), but that a zero `z`'s terms are taken in the sparse
        // rows (which changes at most the sign of a zero).
        let m = self.dense.len();
        let nf = self.forward.len();
        let (rhs, rest) = self.work.split_at_mut(m);
        let (zf, rest) = rest.split_at_mut(nf);
        self.fwd_sweep.run(b);
        for (z, &p) in zf.iter_mut().zip(&self.fwd_piv) {
            *z = b[p as usize];
        }
        // The dense block.
        if m > 0 {
            for (r, &i) in rhs.iter_mut().zip(&self.dense) {
                *r = b[i];
            }
            sub_mat_vec::<true>(rhs, &self.fwd_dense, zf);
            match &self.small {
                Some(small) => small.solve(rhs),
                None => {
                    let off = self.dense_off;
                    lu_solve(
                        &v[off..off + m * m],
                        m,
                        &self.perm[..m],
                        rhs,
                        &mut rest[..m],
                    );
                }
            }
            for (r, &i) in self.dense.iter().enumerate() {
                b[i] = rhs[r];
            }
        }
        // Backward over the sparse pivots: those with an empty row read nothing (and come
        // first), the others by the planned sweep.
        for &(p, d) in &self.scale {
            b[p as usize] /= d;
        }
        self.bwd_sweep.run(b);
    }
}

#[cfg(test)]
mod tests;
