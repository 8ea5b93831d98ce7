//! The structural nonzeros of the IMEX splitting's linear part (`L`, `Q`), and the plans of
//! its products `y −= L v` ([`RowPlan`]).
//!
//! # Math
//! A [`Structure`] is the union of the nonzeros that the matrices it has seen showed: an
//! entry that is zero at one state stays in it, so the symbolic work done for it (a sparse
//! LU's ordering, a product's plan) does not depend on the values.
//!
//! A [`RowPlan`] groups a set of the structure's rows into runs that one kernel takes whole
//! ([`super::gemv`]): rows with the same columns (the links' velocities, coupled through
//! `M⁻¹`) are a dense block times the gathered entries of `v`; consecutive rows whose columns
//! shift with the row (`q̇ᵢ = vᵢ`, a spring's `φ̇ᵢ = θ̇ᵢ − q̇ᵢ`, a rotor's `ω̇ᵢ`) are a few
//! elementwise products of contiguous slices; the rest are single rows. Every row's terms
//! are subtracted in the order of its columns, so the product is a sweep by columns' bit for
//! bit, whatever the grouping.
//!
//! # Allocation
//! The buffers are sized by [`Structure::new`] and [`RowPlan::with_capacity`] for `n × n`
//! (and the padding of the dense runs);
//! growing, planning, gathering and the products allocate nothing.

use super::gemv::{stride, sub_elementwise, sub_mat_vec};

/// A position in a plan's values that is a dense run's padding (its value is zero).
const PADDING: usize = usize::MAX;

/// The bits of an `f64` but its sign.
const MAGNITUDE: u64 = !(1 << 63);

/// The structural nonzeros of an `n × n` column-major matrix seen so far, in column order
/// and by rows.
#[derive(Clone, Debug, Default)]
pub(crate) struct Structure {
    /// Column-major `n × n`: whether the position is in the structure.
    pub(crate) pattern: Vec<bool>,
    /// Per position, the magnitude bits of an `f64` outside the structure, `0` inside.
    outside: Vec<u64>,
    /// The entries by columns, then rows: their `(i, j)`, their positions `j n + i` and
    /// their values in the last matrix gathered ([`Structure::gather`]).
    nz_ij: Vec<(u32, u32)>,
    nz_pos: Vec<usize>,
    nz_vals: Vec<f64>,
    /// The rows with entries, `(i, start, end)` into the entries by rows below, by
    /// increasing `i`.
    pub(crate) rows: Vec<(usize, usize, usize)>,
    /// The entries by rows, then columns: their columns `j`, positions and gathered values.
    row_cols: Vec<u32>,
    row_pos: Vec<usize>,
    row_vals: Vec<f64>,
    /// The plan of `y −= M v` over all the rows.
    all: RowPlan,
}

impl Structure {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            pattern: vec![false; n * n],
            outside: vec![MAGNITUDE; n * n],
            nz_ij: Vec::with_capacity(n * n),
            nz_pos: Vec::with_capacity(n * n),
            nz_vals: Vec::with_capacity(n * n),
            rows: Vec::with_capacity(n),
            row_cols: Vec::with_capacity(n * n),
            row_pos: Vec::with_capacity(n * n),
            row_vals: Vec::with_capacity(n * n),
            all: RowPlan::with_capacity(n),
        }
    }

    /// Copies the structure's entries of `m` (`n × n`) by rows, by columns and into its
    /// plan, for the products and sums over them until the next gather.
    pub(crate) fn gather(&mut self, m: &[f64]) {
        self.row_vals.clear();
        self.row_vals.extend(self.row_pos.iter().map(|&pos| m[pos]));
        self.nz_vals.clear();
        self.nz_vals.extend(self.nz_pos.iter().map(|&pos| m[pos]));
        self.all.gather(m);
    }

    /// Merges the nonzeros of `m` (`n × n`) into the structure; returns whether it grew.
    pub(crate) fn grow(&mut self, m: &[f64], n: usize) -> bool {
        // The common case first: no nonzero outside the structure (the magnitude bits of the
        // entries outside it are all zero: `±0.0`; a NaN is not zero, as for `!= 0.0`), by
        // an integer sweep that vectorises.
        let mut outside = 0u64;
        for (v, mask) in m.iter().zip(&self.outside) {
            outside |= v.to_bits() & mask;
        }
        if outside == 0 {
            return false;
        }
        let mut grown = false;
        for (v, s) in m.iter().zip(self.pattern.iter_mut()) {
            let nonzero = *v != 0.0;
            grown |= nonzero & !*s;
            *s |= nonzero;
        }
        if grown {
            for (o, s) in self.outside.iter_mut().zip(&self.pattern) {
                *o = if *s { 0 } else { MAGNITUDE };
            }
            self.nz_ij.clear();
            self.nz_pos.clear();
            for (pos, _) in self.pattern.iter().enumerate().filter(|(_, s)| **s) {
                self.nz_ij.push(((pos % n) as u32, (pos / n) as u32));
                self.nz_pos.push(pos);
            }
            self.rows.clear();
            self.row_cols.clear();
            self.row_pos.clear();
            for i in 0..n {
                let start = self.row_pos.len();
                for j in (0..n).filter(|&j| self.pattern[j * n + i]) {
                    self.row_cols.push(j as u32);
                    self.row_pos.push(j * n + i);
                }
                if self.row_pos.len() > start {
                    self.rows.push((i, start, self.row_pos.len()));
                }
            }
            let mut all = core::mem::take(&mut self.all);
            all.plan(self, |_| true);
            self.all = all;
        }
        grown
    }

    /// `y −= M v` over the structure with the gathered `M` ([`RowPlan::sub_mul`]);
    /// `scratch` holds `2n` values.
    pub(crate) fn sub_mul(&self, v: &[f64], y: &mut [f64], scratch: &mut [f64]) {
        self.all.sub_mul(v, y, scratch);
    }

    /// `y = M v` with the gathered `M` in the rows with entries (the others are not
    /// written), each row's terms by increasing column from `0.0`.
    pub(crate) fn mul(&self, v: &[f64], y: &mut [f64]) {
        for &(i, start, end) in &self.rows {
            let mut s = 0.0;
            for (&j, m) in self.row_cols[start..end]
                .iter()
                .zip(&self.row_vals[start..end])
            {
                s += m * v[j as usize];
            }
            y[i] = s;
        }
    }

    /// `xᵀ M x` with the gathered `M`, summed over the entries by columns, then rows, as
    /// `x_i m_ij x_j`.
    pub(crate) fn quadratic(&self, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (&(i, j), m) in self.nz_ij.iter().zip(&self.nz_vals) {
            s += x[i as usize] * m * x[j as usize];
        }
        s
    }

    /// Zeroes the structure's entries of `m`.
    pub(crate) fn clear(&self, m: &mut [f64]) {
        for &pos in &self.nz_pos {
            m[pos] = 0.0;
        }
    }
}

/// One run of a [`RowPlan`]; the ranges index its `idx` and its values.
#[derive(Clone, Copy, Debug)]
enum Run {
    /// The rows `idx[rows]`, two or more, with the same columns `idx[cols]`; their values
    /// column-major from `vals`, with the row stride [`stride`] (zeros in the padding).
    Dense {
        rows: (u32, u32),
        cols: (u32, u32),
        vals: u32,
    },
    /// The rows `first..first + len`, two or more, row `first + k` with the columns
    /// `idx[cols] + k`; the values by columns of the first row, each the `len` rows' values.
    Shifted {
        first: u32,
        len: u32,
        cols: (u32, u32),
        vals: u32,
    },
    /// One row `i` with the columns `idx[cols]`, its values from `vals`.
    Row { i: u32, cols: (u32, u32), vals: u32 },
}

/// `y −= M v` over chosen rows of a [`Structure`], planned once per structure (see the
/// [module docs](self)).
#[derive(Clone, Debug, Default)]
pub(crate) struct RowPlan {
    runs: Vec<Run>,
    /// The runs' rows and columns.
    idx: Vec<u32>,
    /// The positions (`j n + i`) of the values the runs read, in the order they read them.
    pos: Vec<usize>,
    /// Those values in the last matrix gathered ([`RowPlan::gather`]).
    vals: Vec<f64>,
}

impl RowPlan {
    /// Buffers for the rows of an `n × n` structure.
    pub(crate) fn with_capacity(n: usize) -> Self {
        Self {
            runs: Vec::with_capacity(n),
            idx: Vec::with_capacity(n * n + n),
            // A dense run's padding adds fewer than 8 per column.
            pos: Vec::with_capacity(n * n + 8 * n),
            vals: Vec::with_capacity(n * n + 8 * n),
        }
    }

    /// Plans the rows `i` of `s` with `keep(i)` (the values are gathered by
    /// [`Self::gather`]).
    pub(crate) fn plan(&mut self, s: &Structure, keep: impl Fn(usize) -> bool) {
        self.runs.clear();
        self.idx.clear();
        self.pos.clear();
        self.vals.clear();
        let cols_of = |&(_, a, b): &(usize, usize, usize)| &s.row_cols[a..b];
        let list = &s.rows[..];
        let mut r = 0;
        while r < list.len() {
            if !keep(list[r].0) {
                r += 1;
                continue;
            }
            let (i0, s0, _) = list[r];
            let c0 = cols_of(&list[r]);
            let vals = self.pos.len() as u32;
            // Rows with the same columns.
            let mut d = r + 1;
            while d < list.len() && keep(list[d].0) && cols_of(&list[d]) == c0 {
                d += 1;
            }
            if d - r >= 2 {
                let rows = self.push_idx(list[r..d].iter().map(|&(i, ..)| i as u32));
                let cols = self.push_idx(c0.iter().copied());
                let pad = stride(d - r) - (d - r);
                for t in 0..c0.len() {
                    for &(_, start, _) in &list[r..d] {
                        self.pos.push(s.row_pos[start + t]);
                    }
                    self.pos.extend(core::iter::repeat_n(PADDING, pad));
                }
                self.runs.push(Run::Dense { rows, cols, vals });
                r = d;
                continue;
            }
            // Consecutive rows whose columns shift with the row.
            let mut g = r + 1;
            while g < list.len() && keep(list[g].0) && {
                let k = g - r;
                let c = cols_of(&list[g]);
                list[g].0 == i0 + k
                    && c.len() == c0.len()
                    && c.iter()
                        .zip(c0)
                        .all(|(&c, &c0)| c as usize == c0 as usize + k)
            } {
                g += 1;
            }
            if g - r >= 2 {
                let cols = self.push_idx(c0.iter().copied());
                for t in 0..c0.len() {
                    for &(_, start, _) in &list[r..g] {
                        self.pos.push(s.row_pos[start + t]);
                    }
                }
                self.runs.push(Run::Shifted {
                    first: i0 as u32,
                    len: (g - r) as u32,
                    cols,
                    vals,
                });
                r = g;
                continue;
            }
            let cols = self.push_idx(c0.iter().copied());
            self.pos.extend(&s.row_pos[s0..s0 + c0.len()]);
            self.runs.push(Run::Row {
                i: i0 as u32,
                cols,
                vals,
            });
            r += 1;
        }
    }

    fn push_idx(&mut self, it: impl Iterator<Item = u32>) -> (u32, u32) {
        let a = self.idx.len() as u32;
        self.idx.extend(it);
        (a, self.idx.len() as u32)
    }

    /// Copies the plan's entries of `m` (`n × n`).
    pub(crate) fn gather(&mut self, m: &[f64]) {
        self.vals.clear();
        self.vals.extend(
            self.pos
                .iter()
                .map(|&pos| if pos == PADDING { 0.0 } else { m[pos] }),
        );
    }

    /// `y −= M v` over the planned rows with the gathered `M`, each row's terms in the order
    /// of its columns (see the [module docs](self)); `scratch` holds `2n` values.
    pub(crate) fn sub_mul(&self, v: &[f64], y: &mut [f64], scratch: &mut [f64]) {
        let range = |(a, b): (u32, u32)| &self.idx[a as usize..b as usize];
        for run in &self.runs {
            match *run {
                Run::Dense { rows, cols, vals } => {
                    let (rows, cols) = (range(rows), range(cols));
                    let (yr, rest) = scratch.split_at_mut(rows.len());
                    let g = &mut rest[..cols.len()];
                    for (gk, &j) in g.iter_mut().zip(cols) {
                        *gk = v[j as usize];
                    }
                    for (yk, &i) in yr.iter_mut().zip(rows) {
                        *yk = y[i as usize];
                    }
                    let a =
                        &self.vals[vals as usize..vals as usize + stride(rows.len()) * cols.len()];
                    sub_mat_vec::<false>(yr, a, g);
                    for (yk, &i) in yr.iter().zip(rows) {
                        y[i as usize] = *yk;
                    }
                }
                Run::Shifted {
                    first,
                    len,
                    cols,
                    vals,
                } => {
                    let (first, len) = (first as usize, len as usize);
                    let cols = range(cols);
                    let a = &self.vals[vals as usize..vals as usize + cols.len() * len];
                    sub_shifted(&mut y[first..first + len], cols, a, v);
                }
                Run::Row { i, cols, vals } => {
                    let cols = range(cols);
                    let a = &self.vals[vals as usize..vals as usize + cols.len()];
                    let mut s = y[i as usize];
                    for (&j, p) in cols.iter().zip(a) {
                        s -= p * v[j as usize];
                    }
                    y[i as usize] = s;
                }
            }
        }
    }
}

/// `y_k −= Σ_t a_t[k] v[c_t + k]` over the terms `t` (columns `cols`, values `a` term-major,
/// `y.len()` per term), each row's terms in order: one pass over the rows for up to three
/// terms (the rows of a robot's joints have one to three), a pass per term beyond.
fn sub_shifted(y: &mut [f64], cols: &[u32], a: &[f64], v: &[f64]) {
    let len = y.len();
    let x = |t: usize| &v[cols[t] as usize..cols[t] as usize + len];
    let a = |t: usize| &a[t * len..(t + 1) * len];
    match cols.len() {
        1 => sub_elementwise(y, a(0), x(0)),
        2 => {
            for ((y, (a0, a1)), (x0, x1)) in y
                .iter_mut()
                .zip(a(0).iter().zip(a(1)))
                .zip(x(0).iter().zip(x(1)))
            {
                *y = (*y - a0 * x0) - a1 * x1;
            }
        }
        3 => {
            for ((y, (a0, (a1, a2))), (x0, (x1, x2))) in y
                .iter_mut()
                .zip(a(0).iter().zip(a(1).iter().zip(a(2))))
                .zip(x(0).iter().zip(x(1).iter().zip(x(2))))
            {
                *y = ((*y - a0 * x0) - a1 * x1) - a2 * x2;
            }
        }
        terms => {
            for t in 0..terms {
                sub_elementwise(y, a(t), x(t));
            }
        }
    }
}

#[cfg(test)]
mod tests;
