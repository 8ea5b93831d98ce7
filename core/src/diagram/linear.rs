//! The stiff linear part of a diagram: its parts' declared linear parts
//! ([`crate::block::Block::linear_part`]) composed through the diagram's Dirac structure, frozen at a state.
//!
//! # Math
//! Each declaring part `p` gives `δẋ_p = A_p δx_p + B_p δu_p`, `δy_p = C_p δx_p + D_p δu_p`
//! and a storage Hessian `Q_p`; a part that declares nothing contributes `δy_p = 0`,
//! `δẋ_p = 0`. The Dirac structure with its moduli frozen at `(t, x₀)` relates
//! `δu = W δy + E δu_e` (see [`super`]), so the closed loop is again linear:
//! `δẋ = L δx + B_e δu_e`, `δy_e = C_e δx + D_e δu_e`. Its columns are computed by
//! propagating unit vectors through the diagram's own evaluation order (the schedule that
//! resolves feedthrough before it is read), so no algebraic loop is solved and a diagram of
//! diagrams composes (a diagram is a block with a linear part again). `Q = diag(Q_p)`: a
//! power-conserving interconnection of parts passive in `½xᵀQ_p x` is passive in `½xᵀQx`
//! (van der Schaft & Jeltsema 2014, sec. 2.4), which is what the IMEX integrator books in.
//!
//! A unit column whose propagation meets only parts whose declared outputs are constant
//! ([`crate::block::Block::linear_output_is_constant`]: springs, dampers, rotors, and a rigid
//! body, whose `δy = δv` holds at every `q` while its `B = M(q)⁻¹` changes) and no two-port
//! element between declaring parts (a transformer or gyrator, constant or modulated) gives
//! the same propagated inputs at every `(t, x)`; the diagram's workspace keeps them from one
//! composition to the next, together with the column's rows of the parts whose whole linear
//! part is constant ([`crate::block::Block::linear_part_is_constant`]). Only the other
//! parts' `A e + B u` is recomputed for it (the links with `M(q)⁻¹`), and the diagram's
//! moduli are not evaluated when no column needs a propagation. The result is that of a
//! fresh composition bit for bit: each part writes its own rows of a column.
//!
//! # Allocation
//! None: the parts' matrices and the propagated vectors live in the caller's scratch of
//! [`crate::block::Block::linear_scratch_len`] values, the kept columns in the diagram's
//! workspace (allocated with it).

use crate::block::{LinearPart, Workspace, port_values_len};

use super::composite::{Diagram, Element, ElementKind, linear_workspaces, part_ws};
use super::schedule::Step;

/// `y[..rows] += M[.., col] · s` for the column-major `rows × cols` matrix `m`.
#[inline]
fn add_column(y: &mut [f64], m: &[f64], rows: usize, col: usize, s: f64) {
    let c = &m[col * rows..(col + 1) * rows];
    for (yi, mi) in y.iter_mut().zip(c) {
        *yi += mi * s;
    }
}

/// `y += M v` for the column-major `rows × v.len()` matrix `m`, skipping zero entries of `v`.
#[inline]
fn add_mul(y: &mut [f64], m: &[f64], rows: usize, v: &[f64]) {
    for (j, &vj) in v.iter().enumerate() {
        if vj != 0.0 {
            add_column(y, m, rows, j, vj);
        }
    }
}

/// Whether every output that member `m` of `el` reads is zero (see
/// [`super::schedule::reads`]), so that its resolved input is zero.
fn reads_zero(el: &Element, m: usize, y: &[f64]) -> bool {
    let zero = |k: usize| {
        let mem = &el.members[k];
        y[mem.off..mem.off + mem.dim].iter().all(|v| *v == 0.0)
    };
    match &el.kind {
        ElementKind::Feedback { .. } | ElementKind::TwoPort { .. } => zero(1 - m),
        ElementKind::Junction { determining, .. } => {
            if m == *determining {
                (0..el.members.len()).all(|k| k == m || zero(k))
            } else {
                zero(*determining)
            }
        }
    }
}

/// The unit columns of a diagram's linear part (its states' and, for `B` and `D`, its
/// exported inputs') whose propagation met only parts with constant outputs
/// ([`crate::block::Block::linear_output_is_constant`]) and no two-port element between
/// declaring parts: their propagated inputs `u` and outputs `y`, the same at every `(t, x)`,
/// and their rows of the parts whose linear part is constant (their entries that are not
/// `+0.0`), kept in the diagram's workspace from one [`Diagram::linear_into`] to the next.
/// Only the other parts' `A e + B u` is then recomputed for such a column. Slot `j < nx` is
/// state column `j`, slot `nx + k` exported input `k`.
#[derive(Debug)]
pub(crate) struct ColumnCache {
    /// The diagram whose columns these are (its build's id, shared by its clones, whose
    /// blocks are the same): a workspace used with another diagram starts afresh.
    owner: u64,
    nx: usize,
    nv: usize,
    kept: Vec<bool>,
    /// The zero state columns of parts whose linear part is constant (so they stay zero).
    zero: Vec<bool>,
    u: Vec<f64>,
    y: Vec<f64>,
    /// Per kept slot, the range of `entries` that holds its rows of the parts whose
    /// linear part is constant: `(row, value)` for each value that is not `+0.0` (the rest
    /// of the column is `+0.0`, as the caller's zeroed column).
    ranges: Vec<(usize, usize)>,
    entries: Vec<(usize, f64)>,
    /// The diagonal blocks of `Q` of the parts whose linear part is constant (`nx × nx`),
    /// and whether they are kept.
    q: Vec<f64>,
    q_kept: bool,
}

impl ColumnCache {
    /// Room for `nx` state and `ne` exported input columns of `nv` port values and `nx`
    /// states (nothing kept yet).
    pub(crate) fn new(nx: usize, ne: usize, nv: usize) -> Self {
        let slots = nx + ne;
        Self {
            owner: 0,
            nx,
            nv,
            kept: vec![false; slots],
            zero: vec![false; nx],
            u: vec![0.0; slots * nv],
            y: vec![0.0; slots * nv],
            ranges: vec![(0, 0); slots],
            // At most `nx` entries per column, each column kept once: never reallocated.
            entries: Vec::with_capacity(slots * nx),
            q: vec![0.0; nx * nx],
            q_kept: false,
        }
    }

    /// The cache for `diagram`: emptied first when it was another's (or has other sizes).
    fn of(&mut self, diagram: &Diagram) -> Option<&mut Self> {
        if self.nx != diagram.nx
            || self.nv != diagram.nv
            || self.kept.len() != diagram.nx + port_values_len(&diagram.ports)
        {
            return None;
        }
        if self.owner != diagram.id {
            self.kept.fill(false);
            self.zero.fill(false);
            self.entries.clear();
            self.q_kept = false;
            self.owner = diagram.id;
        }
        Some(self)
    }

    /// Writes kept slot `slot`'s rows of the constant parts into its column `dst`; returns
    /// its propagated `(u, y)`.
    fn replay(&self, slot: usize, dst: &mut [f64]) -> (&[f64], &[f64]) {
        let (start, end) = self.ranges[slot];
        for &(row, v) in &self.entries[start..end] {
            dst[row] = v;
        }
        let r = slot * self.nv..(slot + 1) * self.nv;
        (&self.u[r.clone()], &self.y[r])
    }

    /// Keeps slot `slot`, propagated as `(u, y)`, with the rows of its column `dst` of the
    /// parts whose linear part is constant that are not `+0.0`.
    fn keep(&mut self, diagram: &Diagram, slot: usize, (u, y): (&[f64], &[f64]), dst: &[f64]) {
        let r = slot * self.nv..(slot + 1) * self.nv;
        self.u[r.clone()].copy_from_slice(u);
        self.y[r].copy_from_slice(y);
        let start = self.entries.len();
        for (p, _) in diagram
            .parts
            .iter()
            .zip(&diagram.constant_parts)
            .filter(|(_, k)| **k)
        {
            for row in p.x_off..p.x_off + p.nx {
                if dst[row].to_bits() != 0 {
                    self.entries.push((row, dst[row]));
                }
            }
        }
        self.ranges[slot] = (start, self.entries.len());
        self.kept[slot] = true;
    }
}

/// Which parts' rows [`Diagram::write_column`] writes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Rows {
    /// Every declaring part's.
    All,
    /// Those of the parts whose linear part is not constant.
    Varying,
}

/// The buffers of [`Diagram::linear_into`]: the parts' matrices, the moduli, the propagated
/// inputs and outputs.
struct Propagation<'a> {
    mats: &'a [f64],
    mods: &'a mut [f64],
    u: &'a mut [f64],
    y: &'a mut [f64],
}

impl Diagram {
    /// Whether any part declares a linear part.
    pub(crate) fn any_linear(&self) -> bool {
        self.linear_offsets.iter().any(Option::is_some)
    }

    /// The scratch [`Self::linear_into`] needs.
    pub(crate) fn linear_len(&self) -> usize {
        let child = self
            .parts
            .iter()
            .filter(|p| p.block.has_linear_part())
            .map(|p| p.block.linear_scratch_len())
            .max()
            .unwrap_or(0);
        self.mod_len + self.linear_mats + 2 * self.nv + child
    }

    /// Writes the closed-loop linear part at `(t, x)` into `out` (zeroed by the caller): `A`
    /// and `Q`, and with `inputs` also `B`, `C` and `D` (without, those are not touched:
    /// the columns of the exported inputs are not propagated).
    ///
    /// A unit state of a part that declares no linear part gives a zero column (the part
    /// contributes `δy = 0`, `δẋ = 0`), and so does one whose columns of its part's `A` and
    /// `C` are zero (a position that only its velocity moves): both are skipped.
    pub(crate) fn linear_into(
        &self,
        t: f64,
        x: &[f64],
        out: LinearPart<'_>,
        scratch: &mut [f64],
        inputs: bool,
        ws: &mut Workspace,
    ) {
        let (mods, rest) = scratch.split_at_mut(self.mod_len);
        let (mut parts_ws, elements_ws, cache) = linear_workspaces(ws);
        let mut cache = cache.and_then(|c| c.of(self));
        let (mats, rest) = rest.split_at_mut(self.linear_mats);
        let (u, rest) = rest.split_at_mut(self.nv);
        let (y, child) = rest.split_at_mut(self.nv);
        // Each declaring part's matrices, at its offset in `mats`: those of the parts whose
        // linear part is not constant, then, unless the workspace keeps all that the
        // constant ones give, theirs.
        let mut none = Workspace::none();
        let mut fill = |constant: bool, mats: &mut [f64]| {
            for (i, (p, off)) in self.parts.iter().zip(&self.linear_offsets).enumerate() {
                if let Some(o) = *off
                    && self.constant_parts[i] == constant
                {
                    let len = LinearPart::len(p.nx, p.nv);
                    mats[o..o + len].fill(0.0);
                    let part = LinearPart::split(&mut mats[o..o + len], p.nx, p.nv);
                    let wp = part_ws(&mut parts_ws, &mut none, i);
                    p.block
                        .linear_part(t, &x[p.x_off..p.x_off + p.nx], part, child, wp);
                }
            }
        };
        fill(false, mats);
        // Whether column `col` (of `home`) is zero: the constant parts' as kept (the
        // workspace knows each of their columns when `complete`), the others' from `mats`.
        let zero =
            |cache: Option<&ColumnCache>, mats: &[f64], home: usize, local: usize| match cache {
                Some(c) if self.constant_parts[home] && c.zero[self.parts[home].x_off + local] => {
                    true
                }
                Some(c) if self.constant_parts[home] && c.kept[self.parts[home].x_off + local] => {
                    false
                }
                _ => self.column_is_zero(mats, home, local),
            };
        let complete = cache.as_deref().is_some_and(|c| {
            c.q_kept
                && self.columns().all(|(home, local, col)| {
                    c.kept[col]
                        || c.zero[col]
                        || (!self.constant_parts[home] && self.column_is_zero(mats, home, local))
                })
                && (!inputs || c.kept[self.nx..].iter().all(|k| *k))
        });
        if !complete {
            fill(true, mats);
        }
        let (nx, ne) = (self.nx, port_values_len(&self.ports));
        // Q = diag(Q_p), the constant parts' blocks as kept when `complete`.
        for (i, (p, off)) in self.parts.iter().zip(&self.linear_offsets).enumerate() {
            if let Some(o) = *off {
                let constant = self.constant_parts[i];
                for c in 0..p.nx {
                    let dst = (p.x_off + c) * nx + p.x_off;
                    let dst = dst..dst + p.nx;
                    match cache.as_deref_mut() {
                        Some(k) if constant && complete => {
                            out.q[dst.clone()].copy_from_slice(&k.q[dst]);
                        }
                        keep => {
                            let q = &mats[o + p.nx * p.nx + 2 * p.nx * p.nv + p.nv * p.nv..]
                                [..p.nx * p.nx];
                            out.q[dst.clone()].copy_from_slice(&q[c * p.nx..(c + 1) * p.nx]);
                            if let Some(k) = keep
                                && constant
                            {
                                k.q[dst].copy_from_slice(&q[c * p.nx..(c + 1) * p.nx]);
                            }
                        }
                    }
                }
            }
        }
        if let Some(c) = cache.as_deref_mut() {
            c.q_kept = true;
        }
        // The moduli, evaluated before the first propagation (none when every column is kept
        // or zero).
        let mut moduli = Some((elements_ws, parts_ws));
        // The outputs of the parts without a linear part stay zero; every member's input is
        // written by its resolution in each column, the exported inputs are set per column.
        u.fill(0.0);
        y.fill(0.0);
        let mut prop = Propagation { mats, mods, u, y };
        for (home, local, col) in self.columns() {
            // A unit state that its part's `A` and `C` do not see changes nothing (the
            // exported inputs are zero in a state column): a zero column.
            if zero(cache.as_deref(), prop.mats, home, local) {
                if let Some(c) = cache.as_deref_mut()
                    && self.constant_parts[home]
                {
                    c.zero[col] = true;
                }
                continue;
            }
            let state = Some((home, local));
            let dst = &mut out.a[col * nx..(col + 1) * nx];
            match cache.as_deref_mut() {
                Some(c) if c.kept[col] => {
                    // The constant parts' rows as kept, the others' from the kept inputs.
                    let (u, y) = c.replay(col, dst);
                    self.write_column(prop.mats, u, state, Rows::Varying, dst);
                    if inputs {
                        self.write_exports(y, &mut out.c[col * ne..(col + 1) * ne]);
                    }
                }
                keep => {
                    if let Some((e, p)) = moduli.take() {
                        self.modulations(t, x, prop.mods, e, p);
                    }
                    let varying = self.propagate(&mut prop, state, None);
                    self.write_column(prop.mats, prop.u, state, Rows::All, dst);
                    if let (Some(c), false) = (keep, varying) {
                        c.keep(self, col, (prop.u, prop.y), dst);
                    }
                    if inputs {
                        self.write_exports(prop.y, &mut out.c[col * ne..(col + 1) * ne]);
                    }
                }
            }
        }
        if inputs {
            // The unit exported inputs (slots `nx + k`), kept as the state columns are.
            for k in 0..ne {
                let dst = &mut out.b[k * nx..(k + 1) * nx];
                let d = &mut out.d[k * ne..(k + 1) * ne];
                match cache.as_deref_mut() {
                    Some(c) if c.kept[nx + k] => {
                        let (u, y) = c.replay(nx + k, dst);
                        self.write_column(prop.mats, u, None, Rows::Varying, dst);
                        self.write_exports(y, d);
                    }
                    keep => {
                        if let Some((e, p)) = moduli.take() {
                            self.modulations(t, x, prop.mods, e, p);
                        }
                        let varying = self.propagate(&mut prop, None, Some(k));
                        self.write_column(prop.mats, prop.u, None, Rows::All, dst);
                        self.write_exports(prop.y, d);
                        if let (Some(c), false) = (keep, varying) {
                            c.keep(self, nx + k, (prop.u, prop.y), dst);
                        }
                    }
                }
            }
        }
    }

    /// The unit state columns of the declaring parts: `(part, local index, column)`.
    fn columns(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        self.parts
            .iter()
            .enumerate()
            .filter(|(i, _)| self.linear_offsets[*i].is_some())
            .flat_map(|(i, p)| (0..p.nx).map(move |l| (i, l, p.x_off + l)))
    }

    /// Whether column `local` of part `home`'s `A` and `C` in `mats` is zero.
    fn column_is_zero(&self, mats: &[f64], home: usize, local: usize) -> bool {
        let (p, o) = (&self.parts[home], self.linear_offsets[home].unwrap_or(0));
        let (nxp, nvp) = (p.nx, p.nv);
        let a_col = &mats[o + local * nxp..o + (local + 1) * nxp];
        let c_col = &mats[o + nxp * nxp + nxp * nvp + local * nvp..][..nvp];
        a_col.iter().chain(c_col).all(|v| *v == 0.0)
    }

    /// Propagates the unit state `state = (part, local index)` or the unit exported input
    /// `input` through the schedule: the parts' outputs `y` and inputs `u`. Returns whether
    /// the propagation met a matrix that may depend on `(t, x)`: the `C` or `D` of a part
    /// whose linear part is not constant, read with a nonzero value, or a two-port element
    /// that resolved nonzero outputs.
    fn propagate(
        &self,
        b: &mut Propagation<'_>,
        state: Option<(usize, usize)>,
        input: Option<usize>,
    ) -> bool {
        let mut varying = false;
        let mut k = input.unwrap_or(usize::MAX);
        for e in &self.exports {
            b.u[e.off..e.off + e.spec.dim].fill(0.0);
            if k < e.spec.dim {
                b.u[e.off + k] = 1.0;
            }
            k = k.wrapping_sub(e.spec.dim);
        }
        for step in &self.steps {
            match *step {
                Step::Output(pi) => {
                    let Some(o) = self.linear_offsets[pi] else {
                        continue;
                    };
                    let p = &self.parts[pi];
                    let (nxp, nvp) = (p.nx, p.nv);
                    let yp = &mut b.y[p.v_off..p.v_off + nvp];
                    let constant = self.constant_outputs[pi];
                    match state {
                        Some((home, local)) if home == pi => {
                            let c = &b.mats[o + nxp * nxp + nxp * nvp..][..nvp * nxp];
                            yp.copy_from_slice(&c[local * nvp..(local + 1) * nvp]);
                            varying |= !constant;
                        }
                        _ => yp.fill(0.0),
                    }
                    // Without feedthrough `D = 0`, and the inputs may not be resolved yet.
                    if self.feedthrough_parts[pi] {
                        let d = &b.mats[o + nxp * nxp + 2 * nxp * nvp..][..nvp * nvp];
                        let up = &b.u[p.v_off..p.v_off + nvp];
                        varying |= !constant && up.iter().any(|v| *v != 0.0);
                        add_mul(yp, d, nvp, up);
                    }
                }
                Step::Resolve { element, member } => {
                    let el = &self.elements[element];
                    if reads_zero(el, member, b.y) {
                        // A linear relation of zero outputs: a zero input.
                        let mem = &el.members[member];
                        for v in &mut b.u[mem.off..mem.off + mem.dim] {
                            *v = 0.0;
                        }
                    } else {
                        // A two-port's modulus may change; what it resolves into a part
                        // that declares no linear part is never read.
                        varying |= matches!(el.kind, ElementKind::TwoPort { .. })
                            && self.linear_offsets[el.members[member].part].is_some();
                        super::composite::resolve(el, member, b.y, b.u, b.mods);
                    }
                }
            }
        }
        varying
    }

    /// `dst = Σ_p (A_p e + B_p u_p)` (the column of `A` or `B`) for the unit state `state` and
    /// the parts' inputs `u` (after [`Self::propagate`]), in the rows of the parts `rows`
    /// selects; `dst` is zero there on entry.
    fn write_column(
        &self,
        mats: &[f64],
        u: &[f64],
        state: Option<(usize, usize)>,
        rows: Rows,
        dst: &mut [f64],
    ) {
        for (pi, (p, off)) in self.parts.iter().zip(&self.linear_offsets).enumerate() {
            let Some(o) = *off else { continue };
            if rows == Rows::Varying && self.constant_parts[pi] {
                continue;
            }
            let (nxp, nvp) = (p.nx, p.nv);
            let d = &mut dst[p.x_off..p.x_off + nxp];
            if let Some((home, local)) = state
                && home == pi
            {
                add_column(d, &mats[o..o + nxp * nxp], nxp, local, 1.0);
            }
            add_mul(
                d,
                &mats[o + nxp * nxp..][..nxp * nvp],
                nxp,
                &u[p.v_off..p.v_off + nvp],
            );
        }
    }

    /// The exported outputs of the parts' outputs `y` (after [`Self::propagate`]: a column
    /// of `C` or `D`).
    fn write_exports(&self, y: &[f64], dst: &mut [f64]) {
        let mut k = 0;
        for e in &self.exports {
            dst[k..k + e.spec.dim].copy_from_slice(&y[e.off..e.off + e.spec.dim]);
            k += e.spec.dim;
        }
    }
}
