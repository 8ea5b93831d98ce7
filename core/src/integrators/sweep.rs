//! A sparse triangular sweep `b_p ← (b_p − Σ_t u_pt b_{c_t}) / d_p` over a list of rows,
//! planned once in levels and run in groups: the sparse phases of [`super::sparse_lu`]'s
//! forward and backward substitutions.
//!
//! # Math
//! The rows are given in an order in which a sequential sweep is right (each row after the
//! rows whose values it reads). A row reads only rows of lower *level* (Anderson & Saad,
//! "Solving sparse triangular linear systems on parallel computers", *Int. J. High Speed
//! Computing* 1, 1989: the level of a row is one more than the highest level among the rows it
//! reads, zero for values that no row writes), so the rows of one level are independent and
//! the sweep may take them level by level, in any order within a level. Within a level,
//! consecutive rows `p, p + 1, …, p + len − 1` whose columns shift with the row (row `p + k`
//! reads `c_t + k` for each term `t`: the joints of a robot, each row of one joint the same
//! as the others') form a group, run as one loop over its rows with the terms' values and
//! columns at fixed offsets, instead of a loop over rows and their lists of entries. Every row's
//! terms are subtracted in their order and then divided by `d_p`, as the sequential sweep
//! does, so the result is the sequential sweep's bit for bit (a division by `1.0` is exact).
//!
//! # Allocation
//! The buffers are sized by [`Sweep::with_capacity`] for `n` states and `n²` entries;
//! planning and running allocate nothing.

/// A group of rows of one level: the rows `first..first + len` (`len = 1` for a row that
/// groups with none), each with the `terms` columns `cols[k] + row offset`; the values
/// term-major (`len` per term) from `vals`, the diagonals `len` from `diag`, `unit` when
/// they are all `1.0` (no division).
#[derive(Clone, Copy, Debug)]
struct Group {
    first: u32,
    len: u32,
    cols: u32,
    terms: u32,
    vals: u32,
    diag: u32,
    unit: bool,
}

/// A planned sparse triangular sweep (see the [module docs](self)): planned once for a
/// structure ([`Sweep::plan`]), its values set for each matrix ([`Sweep::set_values`]).
#[derive(Clone, Debug, Default)]
pub(crate) struct Sweep {
    groups: Vec<Group>,
    /// The groups' columns (of their first rows).
    cols: Vec<u32>,
    /// The groups' values, term-major, and for each the index of its entry in the plan's
    /// input.
    vals: Vec<f64>,
    val_src: Vec<u32>,
    /// The groups' diagonals, and for each the index of its row in the plan's input.
    diag: Vec<f64>,
    diag_src: Vec<u32>,
    /// Planning: per state its level (0: written by no row), and the rows' order.
    level: Vec<u32>,
    order: Vec<(u32, u32, u32)>,
}

impl Sweep {
    /// Buffers for `n` states.
    pub(crate) fn with_capacity(n: usize) -> Self {
        Self {
            groups: Vec::with_capacity(n),
            cols: Vec::with_capacity(n * n),
            vals: Vec::with_capacity(n * n),
            val_src: Vec::with_capacity(n * n),
            diag: Vec::with_capacity(n),
            diag_src: Vec::with_capacity(n),
            level: vec![0; n],
            order: Vec::with_capacity(n),
        }
    }

    /// Plans the sweep of the rows `rows[r] = (p, end)` (row `r` writes state `p`), row
    /// `r`'s terms reading the columns `cols[end of row r − 1..end]`, in an order in which
    /// the sequential sweep is right. Its values are then set by [`Self::set_values`].
    pub(crate) fn plan(&mut self, rows: &[(u32, u32)], cols: &[u32]) {
        self.groups.clear();
        self.cols.clear();
        self.val_src.clear();
        self.diag_src.clear();
        self.order.clear();
        let start = |r: usize| if r == 0 { 0 } else { rows[r - 1].1 as usize };
        let span = |r: usize| start(r)..rows[r].1 as usize;
        let terms = |r: usize| &cols[span(r)];
        // Levels, in the sequential order.
        for (r, &(p, ..)) in rows.iter().enumerate() {
            let lvl = 1 + terms(r)
                .iter()
                .map(|&c| self.level[c as usize])
                .max()
                .unwrap_or(0);
            self.level[p as usize] = lvl;
            self.order.push((lvl, p, r as u32));
        }
        for &(p, ..) in rows {
            self.level[p as usize] = 0;
        }
        self.order.sort_unstable();
        let mut a = 0;
        while a < self.order.len() {
            let (lvl, p0, r0) = self.order[a];
            let t0 = terms(r0 as usize);
            // The rows that follow in the level with the next states and shifted columns,
            // none of their columns inside the group (a row of the level reads none of it).
            let mut b = a + 1;
            while b < self.order.len() && {
                let (l, p, r) = self.order[b];
                let k = b - a;
                let t = terms(r as usize);
                l == lvl
                    && p as usize == p0 as usize + k
                    && t.len() == t0.len()
                    && t.iter()
                        .zip(t0)
                        .all(|(&c, &c0)| c as usize == c0 as usize + k)
            } {
                b += 1;
            }
            let len = (b - a) as u32;
            let group = Group {
                first: p0,
                len,
                cols: self.cols.len() as u32,
                terms: t0.len() as u32,
                vals: self.val_src.len() as u32,
                diag: self.diag_src.len() as u32,
                unit: true,
            };
            self.cols.extend_from_slice(t0);
            for t in 0..t0.len() {
                for &(.., r) in &self.order[a..b] {
                    self.val_src.push((span(r as usize).start + t) as u32);
                }
            }
            for &(.., r) in &self.order[a..b] {
                self.diag_src.push(r);
            }
            self.groups.push(group);
            a = b;
        }
        self.vals.clear();
        self.vals.resize(self.val_src.len(), 0.0);
        self.diag.clear();
        self.diag.resize(self.diag_src.len(), 1.0);
    }

    /// Sets the values of the planned sweep: `value(e)` of the plan's entry `e` (index into
    /// its `cols`), `diag(r)` of its row `r`.
    pub(crate) fn set_values(&mut self, value: impl Fn(usize) -> f64, diag: impl Fn(usize) -> f64) {
        for (v, &e) in self.vals.iter_mut().zip(&self.val_src) {
            *v = value(e as usize);
        }
        for (d, &r) in self.diag.iter_mut().zip(&self.diag_src) {
            *d = diag(r as usize);
        }
        for g in &mut self.groups {
            let (a, len) = (g.diag as usize, g.len as usize);
            g.unit = self.diag[a..a + len].iter().all(|&d| d == 1.0);
        }
    }

    /// Runs the sweep on `b`.
    pub(crate) fn run(&self, b: &mut [f64]) {
        for g in &self.groups {
            let (first, len, terms) = (g.first as usize, g.len as usize, g.terms as usize);
            let cols = &self.cols[g.cols as usize..g.cols as usize + terms];
            let vals = &self.vals[g.vals as usize..g.vals as usize + terms * len];
            // Row by row, each row's terms in order (one and two terms, the common cases,
            // without the loop over terms).
            match *cols {
                [] => {}
                [c0] => {
                    let c0 = c0 as usize;
                    for (k, a0) in vals.iter().enumerate() {
                        b[first + k] -= a0 * b[c0 + k];
                    }
                }
                [c0, c1] => {
                    let (c0, c1) = (c0 as usize, c1 as usize);
                    let (a0, a1) = vals.split_at(len);
                    for (k, (a0, a1)) in a0.iter().zip(a1).enumerate() {
                        let s = b[first + k] - a0 * b[c0 + k];
                        b[first + k] = s - a1 * b[c1 + k];
                    }
                }
                _ => {
                    for k in 0..len {
                        let mut s = b[first + k];
                        for (t, &c) in cols.iter().enumerate() {
                            s -= vals[t * len + k] * b[c as usize + k];
                        }
                        b[first + k] = s;
                    }
                }
            }
            if !g.unit {
                let d = &self.diag[g.diag as usize..g.diag as usize + len];
                for (y, d) in b[first..first + len].iter_mut().zip(d) {
                    *y /= d;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// A sweep's rows `(p, end, d)` and entries `(column, value)`.
    type Rows = (Vec<(u32, u32, f64)>, Vec<(u32, f64)>);

    /// The sequential sweep, row by row.
    fn sequential(rows: &[(u32, u32, f64)], entries: &[(u32, f64)], b: &mut [f64]) {
        let mut start = 0;
        for &(p, end, d) in rows {
            let mut s = b[p as usize];
            for &(c, u) in &entries[start..end as usize] {
                s -= u * b[c as usize];
            }
            b[p as usize] = s / d;
            start = end as usize;
        }
    }

    /// The sweep of `rows` (`(p, end, d)`) and `entries` (`(column, value)`), planned and
    /// valued.
    fn planned(n: usize, rows: &[(u32, u32, f64)], entries: &[(u32, f64)]) -> Sweep {
        let mut s = Sweep::with_capacity(n);
        let structure: Vec<(u32, u32)> = rows.iter().map(|&(p, end, _)| (p, end)).collect();
        let cols: Vec<u32> = entries.iter().map(|&(c, _)| c).collect();
        s.plan(&structure, &cols);
        s.set_values(|e| entries[e].1, |r| rows[r].2);
        s
    }

    fn bits(x: &[f64]) -> Vec<u64> {
        x.iter().map(|v| v.to_bits()).collect()
    }

    /// The backward substitution of a flexible-joint robot's LU (joints `nj`, states
    /// `q, v, φ, θ, ω` of `nj` each, `v` the dense block): `ω_k` reads `v_k`, `φ_k` reads
    /// `v_k` and `ω_k`, `θ_k` reads `ω_k`, `q_k` reads `v_k`, in the order the LU eliminates
    /// them backwards (`ω, φ` alternating by joint, then `θ`, then `q`, from the last joint).
    fn robot_rows(rng: &mut SplitMix64, nj: usize) -> Rows {
        let (q, v, phi, th, w) = (0, nj, 2 * nj, 3 * nj, 4 * nj);
        let (mut rows, mut entries) = (Vec::new(), Vec::new());
        let mut push = |p: usize, cols: &[usize], d: f64, rng: &mut SplitMix64| {
            for &c in cols {
                entries.push((c as u32, rng.uniform(-2.0, 2.0)));
            }
            rows.push((p as u32, entries.len() as u32, d));
        };
        for k in (0..nj).rev() {
            let d = rng.uniform(1.0, 3.0);
            push(w + k, &[v + k], d, rng);
            let d = rng.uniform(1.0, 3.0);
            push(phi + k, &[v + k, w + k], d, rng);
        }
        for k in (0..nj).rev() {
            push(th + k, &[w + k], 1.0, rng);
        }
        for k in (0..nj).rev() {
            push(q + k, &[v + k], 1.0, rng);
        }
        (rows, entries)
    }

    /// A robot's backward substitution runs in four groups of `nj` rows, and gives the
    /// sequential sweep's values bit for bit.
    #[test]
    fn a_robot_s_rows_run_in_groups_as_the_sequential_sweep() {
        let mut rng = SplitMix64::new(5);
        for nj in [1, 2, 3, 7] {
            let n = 5 * nj;
            let (rows, entries) = robot_rows(&mut rng, nj);
            let s = planned(n, &rows, &entries);
            if nj >= 2 {
                assert_eq!(s.groups.len(), 4, "nj = {nj}: {:?}", s.groups);
                assert!(s.groups.iter().all(|g| g.len as usize == nj));
            }
            let b0: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let mut want = b0.clone();
            sequential(&rows, &entries, &mut want);
            let mut got = b0;
            s.run(&mut got);
            assert_eq!(bits(&got), bits(&want), "nj = {nj}");
        }
    }

    /// A group of four rows with one to four shifted terms (the loops for one and two
    /// terms and the general one) gives the sequential sweep bit for bit.
    #[test]
    fn groups_of_any_number_of_terms_run_as_the_sequential_sweep() {
        let mut rng = SplitMix64::new(37);
        let (n, len) = (24, 4);
        for terms in 1..=4 {
            let (mut rows, mut entries) = (Vec::new(), Vec::new());
            for k in 0..len {
                for t in 0..terms {
                    entries.push(((5 * (t + 1) + k) as u32, rng.uniform(-2.0, 2.0)));
                }
                rows.push((k as u32, entries.len() as u32, rng.uniform(1.0, 2.0)));
            }
            let s = planned(n, &rows, &entries);
            assert_eq!(s.groups.len(), 1, "{terms} terms: {:?}", s.groups);
            let b0: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let mut want = b0.clone();
            sequential(&rows, &entries, &mut want);
            let mut got = b0;
            s.run(&mut got);
            assert_eq!(bits(&got), bits(&want), "{terms} terms");
        }
    }

    /// Random lower-triangular sweeps (each row reads earlier rows or states no row writes):
    /// the levels keep every row after what it reads, the groups compute what the rows do.
    #[test]
    fn random_sweeps_agree_with_the_sequential_one_bit_for_bit() {
        let mut rng = SplitMix64::new(17);
        for trial in 0..300 {
            let n = 2 + trial % 12;
            // The rows: a random subset of the states in a random order; a row reads states
            // earlier in that order or outside it.
            let mut states: Vec<usize> = (0..n).collect();
            for i in (1..n).rev() {
                let j = (rng.unit() * (i + 1) as f64) as usize % (i + 1);
                states.swap(i, j);
            }
            let count = 1 + trial % n;
            let (rows_s, rest) = states.split_at(count);
            let (mut rows, mut entries) = (Vec::new(), Vec::new());
            for (r, &p) in rows_s.iter().enumerate() {
                let mut cols: Vec<usize> = rows_s[..r]
                    .iter()
                    .chain(rest)
                    .copied()
                    .filter(|_| rng.unit() < 0.4)
                    .collect();
                cols.sort_unstable();
                for c in cols {
                    entries.push((c as u32, rng.uniform(-2.0, 2.0)));
                }
                let d = if rng.unit() < 0.5 {
                    1.0
                } else {
                    rng.uniform(0.5, 2.0)
                };
                rows.push((p as u32, entries.len() as u32, d));
            }
            let s = planned(n, &rows, &entries);
            let b0: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let mut want = b0.clone();
            sequential(&rows, &entries, &mut want);
            let mut got = b0;
            s.run(&mut got);
            assert_eq!(bits(&got), bits(&want), "trial {trial}");
        }
    }
}
