//! The built diagram: a block made of blocks.

use std::sync::Arc;

use crate::block::{Block, LinearPart, StateKind, Workspace, port_values_len};
use crate::error::CoreError;
use crate::ledger::{LedgerRow, LedgerRowSpec};
use crate::port::{Causality, PortSpec};

use super::builder::test_values;
use super::schedule::{Schedule, Step};
use super::{Handle, Modulation, ModulationContext};

/// A block inside a diagram, with its place in the diagram's state and port-value vectors.
/// The block is shared between clones of the diagram (blocks are immutable descriptions).
#[derive(Clone)]
pub(crate) struct Part {
    pub name: String,
    pub block: Arc<dyn Block>,
    pub x_off: usize,
    pub nx: usize,
    pub v_off: usize,
    pub nv: usize,
}

/// A port of a part that a Dirac element connects.
#[derive(Clone, Debug)]
pub(crate) struct Member {
    pub part: usize,
    pub port: usize,
    /// Offset of the port's values in the diagram's stacked port values.
    pub off: usize,
    pub dim: usize,
    pub causality: Causality,
}

/// The explicit relation of an element (see [`crate::dirac`]).
#[derive(Clone, Debug)]
pub(crate) enum ElementKind {
    /// Negative feedback; `effort_in` is the member that receives an effort.
    Feedback { effort_in: usize },
    /// A 0- or 1-junction with its determining member and signs.
    Junction { determining: usize, signs: Vec<f64> },
    /// A transformer or gyrator with an `na × nb` modulus stored at `mod_off`.
    TwoPort {
        na: usize,
        nb: usize,
        mod_off: usize,
    },
}

#[derive(Clone)]
pub(crate) struct Element {
    pub name: String,
    pub kind: ElementKind,
    pub members: Vec<Member>,
    pub modulation: Option<Modulation>,
}

/// An exported port.
#[derive(Clone)]
pub(crate) struct Export {
    pub spec: PortSpec,
    pub part: usize,
    pub off: usize,
}

/// Blocks composed through Dirac structures; a [`Block`] itself (composition is closed).
///
/// Built by [`super::DiagramBuilder`]. Its state is the concatenation of its blocks' states
/// in the order they were added; its ports are the exported ports in the order they were
/// exported; its storage and dissipation are the sums of its blocks'.
///
/// # Workspace
/// When some part declares a [`Workspace`] ([`Block::workspace`]) or some modulation does
/// ([`Modulation::modulated_with`], e.g. a frame Jacobian's kinematics buffers), the
/// diagram's workspace holds one per part and one per element, and the `*_in` methods and
/// [`Block::linear_part`] hand each part and each modulating function its own. The plain
/// methods (without a workspace) give each [`Workspace::none`], for which a part or a
/// modulation that needs a workspace documents its fallback (the robot blocks allocate a
/// temporary one per call). When some part declares constant linear outputs
/// ([`Block::linear_output_is_constant`], e.g. a spring or a rigid body) the workspace also
/// keeps the unit columns of the composed linear part that meet only such parts (see
/// `diagram/linear.rs`): a workspace
/// belongs to one diagram and its clones (used with another diagram of the same parts'
/// shapes, it starts its kept columns afresh).
///
/// # Clone
/// A clone shares the blocks (immutable descriptions) and the modulating functions; its state
/// lives wherever the caller keeps it, so two clones simulate independently (each simulation,
/// audit or thread with its own [`Block::workspace`]).
///
/// # Allocation
/// None per evaluation: all buffers live in the caller's scratch of
/// [`Block::scratch_len`] values and the caller's workspace.
#[derive(Clone)]
pub struct Diagram {
    pub(crate) parts: Vec<Part>,
    pub(crate) elements: Vec<Element>,
    pub(crate) exports: Vec<Export>,
    pub(crate) ports: Vec<PortSpec>,
    pub(crate) steps: Vec<Step>,
    feedthrough: bool,
    pub(crate) nx: usize,
    pub(crate) nv: usize,
    pub(crate) mod_len: usize,
    child_len: usize,
    offsets: Vec<(usize, usize)>,
    /// Whether some part or modulation declares a workspace, or some part constant linear
    /// outputs (whose propagated columns the workspace keeps).
    needs_workspace: bool,
    /// Unique per build (shared by clones, whose blocks are the same): the owner of the
    /// linear part's kept columns in a workspace.
    pub(crate) id: u64,
    /// Per part, the offset of its linear part's matrices in the scratch of
    /// [`Diagram::linear_into`] (`None`: it declares none), and their total length.
    pub(crate) linear_offsets: Vec<Option<usize>>,
    pub(crate) linear_mats: usize,
    /// Per part, whether its outputs depend on its inputs (its `D` can be nonzero).
    pub(crate) feedthrough_parts: Vec<bool>,
    /// Per part, whether its declared linear part is constant
    /// ([`Block::linear_part_is_constant`]).
    pub(crate) constant_parts: Vec<bool>,
    /// Per part, whether its declared linear part's outputs are constant
    /// ([`Block::linear_output_is_constant`]).
    pub(crate) constant_outputs: Vec<bool>,
}

/// The workspace of a [`Diagram`]: one per part, in the order of the parts, and one per
/// element (a modulation's, [`Modulation::modulated_with`]; [`Workspace::none`] for the
/// others), in the order of the elements.
struct DiagramWorkspace {
    parts: Vec<Workspace>,
    elements: Vec<Workspace>,
    /// The propagated unit state columns of the linear part that meet no state-dependent
    /// output ([`Block::linear_output_is_constant`]), kept from one composition to the next.
    pub(crate) columns: super::linear::ColumnCache,
}

/// The workspace of part (or element) `i`: its own in `list`, or `none` when the diagram
/// was given no workspace of its own.
pub(crate) fn part_ws<'w>(
    list: &'w mut Option<&mut [Workspace]>,
    none: &'w mut Workspace,
    i: usize,
) -> &'w mut Workspace {
    match list {
        Some(v) => &mut v[i],
        None => none,
    }
}

/// The parts' workspaces in a diagram's workspace (`None` when `ws` is not one).
pub(crate) fn part_workspaces(ws: &mut Workspace) -> Option<&mut [Workspace]> {
    ws.get_mut::<DiagramWorkspace>()
        .map(|w| w.parts.as_mut_slice())
}

/// The parts' and the elements' workspaces in a diagram's workspace.
fn split_workspaces(ws: &mut Workspace) -> (Option<&mut [Workspace]>, Option<&mut [Workspace]>) {
    match ws.get_mut::<DiagramWorkspace>() {
        Some(w) => (
            Some(w.parts.as_mut_slice()),
            Some(w.elements.as_mut_slice()),
        ),
        None => (None, None),
    }
}

/// The parts' and elements' workspaces and the column cache of a diagram's workspace.
pub(crate) fn linear_workspaces(
    ws: &mut Workspace,
) -> (
    Option<&mut [Workspace]>,
    Option<&mut [Workspace]>,
    Option<&mut super::linear::ColumnCache>,
) {
    match ws.get_mut::<DiagramWorkspace>() {
        Some(w) => (
            Some(w.parts.as_mut_slice()),
            Some(w.elements.as_mut_slice()),
            Some(&mut w.columns),
        ),
        None => (None, None, None),
    }
}

struct Buffers<'a> {
    u: &'a mut [f64],
    y: &'a mut [f64],
    mods: &'a mut [f64],
    child: &'a mut [f64],
}

/// The next [`Diagram`]'s id (0 is never given: a fresh column cache owns nothing).
static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl Diagram {
    pub(crate) fn assemble(
        parts: Vec<Part>,
        elements: Vec<Element>,
        exports: Vec<Export>,
        schedule: Schedule,
        mod_len: usize,
    ) -> Self {
        let nx = parts.iter().map(|p| p.nx).sum();
        let nv = parts.iter().map(|p| p.nv).sum();
        let child_len = parts
            .iter()
            .map(|p| port_values_len(p.block.ports()) + p.block.scratch_len())
            .max()
            .unwrap_or(0);
        let offsets = parts.iter().map(|p| (p.x_off, p.nx)).collect();
        let constant_outputs: Vec<bool> = parts
            .iter()
            .map(|p| {
                p.block.has_linear_part()
                    && (p.block.linear_part_is_constant() || p.block.linear_output_is_constant())
            })
            .collect();
        let needs_workspace = parts.iter().any(|p| !p.block.workspace().is_none())
            || elements.iter().any(|el| {
                matches!(
                    el.modulation,
                    Some(Modulation::Modulated {
                        workspace: Some(_),
                        ..
                    })
                )
            })
            // The kept columns of the linear part live in the workspace.
            || constant_outputs.iter().any(|c| *c);
        let ports = exports.iter().map(|e| e.spec.clone()).collect();
        let mut linear_mats = 0;
        let linear_offsets = parts
            .iter()
            .map(|p| {
                p.block.has_linear_part().then(|| {
                    let off = linear_mats;
                    linear_mats += LinearPart::len(p.nx, p.nv);
                    off
                })
            })
            .collect();
        let feedthrough_parts = parts.iter().map(|p| p.block.has_feedthrough()).collect();
        let constant_parts = parts
            .iter()
            .map(|p| p.block.has_linear_part() && p.block.linear_part_is_constant())
            .collect();
        Self {
            parts,
            elements,
            exports,
            ports,
            steps: schedule.steps,
            feedthrough: schedule.feedthrough,
            nx,
            nv,
            mod_len,
            child_len,
            offsets,
            needs_workspace,
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            linear_offsets,
            linear_mats,
            feedthrough_parts,
            constant_parts,
            constant_outputs,
        }
    }

    /// The names of the blocks, in the order they were added.
    pub fn block_names(&self) -> impl Iterator<Item = &str> {
        self.parts.iter().map(|p| p.name.as_str())
    }

    /// The block behind `handle`.
    pub fn block<B>(&self, handle: Handle<B>) -> &dyn Block {
        self.parts[handle.index].block.as_ref()
    }

    /// The workspace of the block behind `handle` within `ws`, this diagram's workspace
    /// ([`Block::workspace`], e.g. a [`crate::simulation::Simulation`]'s through
    /// `system_with_workspace`): evaluating the block through its `*_in` methods there shares
    /// what the diagram's own evaluations keep in it, as Drake's subsystem context (a robot's
    /// placements and Jacobians at one configuration). `None` when `ws` is not a diagram's
    /// workspace with this many parts.
    pub fn part_workspace<'w, B>(
        &self,
        handle: Handle<B>,
        ws: &'w mut Workspace,
    ) -> Option<&'w mut Workspace> {
        part_workspaces(ws)
            .filter(|parts| parts.len() == self.parts.len())
            .map(|parts| &mut parts[handle.index])
    }

    /// The range of the diagram state that holds the state of the block behind `handle`.
    pub fn state_range<B>(&self, handle: Handle<B>) -> core::ops::Range<usize> {
        let p = &self.parts[handle.index];
        p.x_off..p.x_off + p.nx
    }

    /// Books every part's ledger rows at `(t, x, u_e)` (and, with `dx`, writes the derivative)
    /// from one evaluation of the interconnection: each part books from the outputs the
    /// evaluation resolved ([`Block::observe_outputs`]), so no output is computed twice
    /// (see [`Block::derivative_observed`]). Returns the number of rows written.
    fn observe_parts(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        mut dx: Option<&mut [f64]>,
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [LedgerRow],
        first: usize,
        ws: &mut Workspace,
    ) -> usize {
        let mut b = self.buffers(scratch);
        self.evaluate(t, x, u, &mut b, ws);
        let (mut parts_ws, mut none) = (part_workspaces(ws), Workspace::none());
        let mut count = 0;
        for (i, p) in self.parts.iter().enumerate() {
            let wp = part_ws(&mut parts_ws, &mut none, i);
            let (xp, up) = (&x[p.x_off..p.x_off + p.nx], &b.u[p.v_off..p.v_off + p.nv]);
            if let Some(dx) = dx.as_deref_mut() {
                p.block
                    .derivative_in(t, xp, up, &mut dx[p.x_off..p.x_off + p.nx], b.child, wp);
            }
            count += p.block.observe_outputs_in(
                t,
                xp,
                up,
                &b.y[p.v_off..p.v_off + p.nv],
                weight,
                b.child,
                rows,
                first + count,
                wp,
            );
        }
        count
    }

    fn buffers<'a>(&self, scratch: &'a mut [f64]) -> Buffers<'a> {
        let (u, rest) = scratch.split_at_mut(self.nv);
        let (y, rest) = rest.split_at_mut(self.nv);
        let (mods, rest) = rest.split_at_mut(self.mod_len);
        let child = &mut rest[..self.child_len];
        Buffers { u, y, mods, child }
    }

    /// Computes the moduli of the modulated Dirac elements at `(t, x)` into `mods`, each
    /// modulating function with its workspace in `elements` (the elements' workspaces of the
    /// diagram's workspace; `None`: each is given [`Workspace::none`]).
    pub(crate) fn modulations(
        &self,
        t: f64,
        x: &[f64],
        mods: &mut [f64],
        mut elements: Option<&mut [Workspace]>,
        mut parts: Option<&mut [Workspace]>,
    ) {
        let ctx = ModulationContext {
            t,
            x,
            offsets: &self.offsets,
        };
        let mut none = Workspace::none();
        for (ei, el) in self.elements.iter().enumerate() {
            if let (ElementKind::TwoPort { na, nb, mod_off }, Some(m)) = (&el.kind, &el.modulation)
            {
                let dst = &mut mods[*mod_off..*mod_off + na * nb];
                match m {
                    Modulation::Constant(v) => dst.copy_from_slice(v),
                    Modulation::Modulated { f, in_part, .. } => f(
                        &ctx,
                        match in_part {
                            Some(pi) => part_ws(&mut parts, &mut none, *pi),
                            None => part_ws(&mut elements, &mut none, ei),
                        },
                        nalgebra::DMatrixViewMut::from_slice(dst, *na, *nb),
                    ),
                }
            }
        }
    }

    /// Computes every block input and output for `(t, x, u_e)`.
    fn evaluate(&self, t: f64, x: &[f64], u_e: &[f64], b: &mut Buffers<'_>, ws: &mut Workspace) {
        let mut ext = 0;
        for e in &self.exports {
            let n = e.spec.dim;
            b.u[e.off..e.off + n].copy_from_slice(&u_e[ext..ext + n]);
            ext += n;
        }
        let (mut parts_ws, elements_ws) = split_workspaces(ws);
        self.modulations(t, x, b.mods, elements_ws, parts_ws.as_deref_mut());
        let mut none = Workspace::none();
        for step in &self.steps {
            match *step {
                Step::Output(pi) => {
                    let p = &self.parts[pi];
                    p.block.output_in(
                        t,
                        &x[p.x_off..p.x_off + p.nx],
                        &b.u[p.v_off..p.v_off + p.nv],
                        &mut b.y[p.v_off..p.v_off + p.nv],
                        b.child,
                        part_ws(&mut parts_ws, &mut none, pi),
                    );
                }
                Step::Resolve { element, member } => {
                    resolve(&self.elements[element], member, b.y, b.u, b.mods);
                }
            }
        }
    }

    /// Checks each element's power conservation on pseudo-random port values and moduli.
    pub(crate) fn check_power_conservation(&self) -> Result<(), CoreError> {
        let mut y = vec![0.0; self.nv];
        let mut u = vec![0.0; self.nv];
        let mut mods = vec![0.0; self.mod_len];
        for (ei, el) in self.elements.iter().enumerate() {
            for trial in 0..4u64 {
                test_values(1000 * ei as u64 + trial, &mut y);
                test_values(7 + 1000 * ei as u64 + trial, &mut mods);
                u.fill(0.0);
                for m in 0..el.members.len() {
                    resolve(el, m, &y, &mut u, &mods);
                }
                let (mut p, mut scale) = (0.0, 0.0);
                for mem in &el.members {
                    for k in mem.off..mem.off + mem.dim {
                        p += u[k] * y[k];
                        scale += (u[k] * y[k]).abs();
                    }
                }
                if p.abs() > 1e-12 * scale.max(1.0) {
                    return Err(CoreError::NotPowerConserving {
                        element: format!("`{}`", el.name),
                        residual: p,
                    });
                }
            }
        }
        Ok(())
    }

    /// The power the interconnection creates at `(t, x, u_e)`: the power entering all the
    /// blocks minus the power entering the diagram through its exported ports \[W\]. Zero up to
    /// round-off for a correct diagram; `scratch` as for [`Block::output`].
    pub fn interconnection_power(
        &self,
        t: f64,
        x: &[f64],
        u_e: &[f64],
        scratch: &mut [f64],
    ) -> f64 {
        let mut b = self.buffers(scratch);
        self.evaluate(t, x, u_e, &mut b, &mut Workspace::none());
        let internal: f64 = b.u.iter().zip(b.y.iter()).map(|(a, c)| a * c).sum();
        let mut external = 0.0;
        for e in &self.exports {
            for k in e.off..e.off + e.spec.dim {
                external += b.u[k] * b.y[k];
            }
        }
        internal - external
    }
}

/// Resolves the input of member `m` of `el` from the outputs `y`.
pub(crate) fn resolve(el: &Element, m: usize, y: &[f64], u: &mut [f64], mods: &[f64]) {
    let mem = &el.members[m];
    match &el.kind {
        ElementKind::Feedback { effort_in } => {
            let other = &el.members[1 - m];
            let sign = if m == *effort_in { -1.0 } else { 1.0 };
            let n = mem.dim;
            for (a, yo) in u[mem.off..mem.off + n]
                .iter_mut()
                .zip(&y[other.off..other.off + n])
            {
                *a = sign * yo;
            }
        }
        ElementKind::Junction { determining, signs } => {
            let d = *determining;
            let md = &el.members[d];
            let n = mem.dim;
            let um = &mut u[mem.off..mem.off + n];
            if m == d {
                // Each entry's sum over the other members in their order, from 0.0, then
                // scaled: member by member over the port's values (loops that vectorise).
                um.fill(0.0);
                for (i, oi) in el.members.iter().enumerate() {
                    if i != d {
                        let si = signs[i];
                        for (a, yi) in um.iter_mut().zip(&y[oi.off..oi.off + n]) {
                            *a += si * yi;
                        }
                    }
                }
                let sd = -signs[d];
                for a in um.iter_mut() {
                    *a *= sd;
                }
            } else {
                let s = signs[m] * signs[d];
                for (a, yd) in um.iter_mut().zip(&y[md.off..md.off + n]) {
                    *a = s * yd;
                }
            }
        }
        ElementKind::TwoPort { na, nb, mod_off } => {
            let (a, bm) = (&el.members[0], &el.members[1]);
            let t = &mods[*mod_off..*mod_off + na * nb];
            crate::dirac::resolve_two_port(
                t,
                *na,
                *nb,
                m,
                &y[a.off..a.off + na],
                &y[bm.off..bm.off + nb],
                &mut u[mem.off..mem.off + mem.dim],
            );
        }
    }
}

impl Block for Diagram {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }

    fn state_dim(&self) -> usize {
        self.nx
    }

    fn scratch_len(&self) -> usize {
        2 * self.nv + self.mod_len + self.child_len
    }

    fn has_feedthrough(&self) -> bool {
        self.feedthrough
    }

    fn storage(&self, x: &[f64]) -> f64 {
        self.storage_in(x, &mut Workspace::none())
    }

    fn output(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64], scratch: &mut [f64]) {
        self.output_in(t, x, u, y, scratch, &mut Workspace::none());
    }

    fn derivative(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64], scratch: &mut [f64]) {
        self.derivative_in(t, x, u, dx, scratch, &mut Workspace::none());
    }

    fn dissipation(&self, t: f64, x: &[f64], u: &[f64], scratch: &mut [f64]) -> f64 {
        self.dissipation_in(t, x, u, scratch, &mut Workspace::none())
    }

    fn has_linear_part(&self) -> bool {
        self.any_linear()
    }

    fn linear_scratch_len(&self) -> usize {
        self.linear_len()
    }

    fn linear_part(
        &self,
        t: f64,
        x: &[f64],
        part: LinearPart<'_>,
        scratch: &mut [f64],
        ws: &mut Workspace,
    ) {
        self.linear_into(t, x, part, scratch, true, ws);
    }

    fn linear_state_part(
        &self,
        t: f64,
        x: &[f64],
        part: LinearPart<'_>,
        scratch: &mut [f64],
        ws: &mut Workspace,
    ) {
        self.linear_into(t, x, part, scratch, false, ws);
    }

    fn linear_rows(&self, flags: &mut [bool]) -> usize {
        let mut n = 0;
        for p in &self.parts {
            n += p.block.linear_rows(&mut flags[n..]);
        }
        n
    }

    /// Constant when every declaring part is and no element is a two-port (a transformer or
    /// gyrator: its modulus may depend on the state; a constant one is counted too).
    fn linear_part_is_constant(&self) -> bool {
        self.parts
            .iter()
            .all(|p| !p.block.has_linear_part() || p.block.linear_part_is_constant())
            && self
                .elements
                .iter()
                .all(|el| !matches!(el.kind, ElementKind::TwoPort { .. }))
    }

    fn exact_linear_rows(&self, rows: &mut [bool]) {
        // A part's exact row reads no input, so the interconnection leaves it exact.
        for p in &self.parts {
            if p.block.has_linear_part() {
                p.block
                    .exact_linear_rows(&mut rows[p.x_off..p.x_off + p.nx]);
            }
        }
    }

    fn state_kinds(&self, kinds: &mut [StateKind]) {
        for p in &self.parts {
            p.block.state_kinds(&mut kinds[p.x_off..p.x_off + p.nx]);
        }
    }

    fn sample(&self, step: u64, h: f64, x: &mut [f64], u: &[f64], scratch: &mut [f64]) {
        self.sample_in(step, h, x, u, scratch, &mut Workspace::none());
    }

    fn storages(&self, x: &[f64], out: &mut [f64]) -> usize {
        self.storages_in(x, out, &mut Workspace::none())
    }

    fn sample_periods(&self, periods: &mut Vec<(String, f64)>) {
        for p in &self.parts {
            let start = periods.len();
            p.block.sample_periods(periods);
            for (name, _) in &mut periods[start..] {
                *name = if name.is_empty() {
                    p.name.clone()
                } else {
                    format!("{}/{}", p.name, name)
                };
            }
        }
    }

    fn state_label(&self, index: usize) -> String {
        for p in &self.parts {
            if (p.x_off..p.x_off + p.nx).contains(&index) {
                return format!("{}.{}", p.name, p.block.state_label(index - p.x_off));
            }
        }
        format!("x[{index}]")
    }

    fn ledger_rows(&self, prefix: &str, rows: &mut Vec<LedgerRowSpec>) {
        for p in &self.parts {
            let name = if prefix.is_empty() {
                p.name.clone()
            } else {
                format!("{prefix}/{}", p.name)
            };
            p.block.ledger_rows(&name, rows);
        }
    }

    fn observe(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [LedgerRow],
        first: usize,
    ) -> usize {
        self.observe_parts(
            t,
            x,
            u,
            None,
            weight,
            scratch,
            rows,
            first,
            &mut Workspace::none(),
        )
    }

    fn derivative_observed(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [LedgerRow],
        first: usize,
    ) -> usize {
        let ws = &mut Workspace::none();
        self.observe_parts(t, x, u, Some(dx), weight, scratch, rows, first, ws)
    }

    fn observe_outputs(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        _y: &[f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [LedgerRow],
        first: usize,
    ) -> usize {
        // A nested diagram books per part: it needs its parts' outputs, not its exports'.
        self.observe(t, x, u, weight, scratch, rows, first)
    }

    /// One workspace per part and per element, and the kept columns of the linear part, when
    /// some part or modulation declares a workspace or some part a constant linear part
    /// ([`Workspace::none`] otherwise).
    fn workspace(&self) -> Workspace {
        if !self.needs_workspace {
            return Workspace::none();
        }
        Workspace::new(DiagramWorkspace {
            parts: self.parts.iter().map(|p| p.block.workspace()).collect(),
            elements: self
                .elements
                .iter()
                .map(|el| {
                    el.modulation
                        .as_ref()
                        .map_or_else(Workspace::none, Modulation::workspace)
                })
                .collect(),
            columns: super::linear::ColumnCache::new(
                self.nx,
                port_values_len(&self.ports),
                self.nv,
            ),
        })
    }

    fn storage_in(&self, x: &[f64], ws: &mut Workspace) -> f64 {
        let (mut parts_ws, mut none) = (part_workspaces(ws), Workspace::none());
        let mut sum = 0.0;
        for (i, p) in self.parts.iter().enumerate() {
            let wp = part_ws(&mut parts_ws, &mut none, i);
            sum += p.block.storage_in(&x[p.x_off..p.x_off + p.nx], wp);
        }
        sum
    }

    fn output_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        y: &mut [f64],
        scratch: &mut [f64],
        ws: &mut Workspace,
    ) {
        let mut b = self.buffers(scratch);
        self.evaluate(t, x, u, &mut b, ws);
        let mut ext = 0;
        for e in &self.exports {
            let n = e.spec.dim;
            y[ext..ext + n].copy_from_slice(&b.y[e.off..e.off + n]);
            ext += n;
        }
    }

    fn derivative_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        scratch: &mut [f64],
        ws: &mut Workspace,
    ) {
        let mut b = self.buffers(scratch);
        self.evaluate(t, x, u, &mut b, ws);
        let (mut parts_ws, mut none) = (part_workspaces(ws), Workspace::none());
        for (i, p) in self.parts.iter().enumerate() {
            p.block.derivative_in(
                t,
                &x[p.x_off..p.x_off + p.nx],
                &b.u[p.v_off..p.v_off + p.nv],
                &mut dx[p.x_off..p.x_off + p.nx],
                b.child,
                part_ws(&mut parts_ws, &mut none, i),
            );
        }
    }

    fn dissipation_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        scratch: &mut [f64],
        ws: &mut Workspace,
    ) -> f64 {
        let mut b = self.buffers(scratch);
        self.evaluate(t, x, u, &mut b, ws);
        let (mut parts_ws, mut none) = (part_workspaces(ws), Workspace::none());
        let mut d = 0.0;
        for (i, p) in self.parts.iter().enumerate() {
            d += p.block.dissipation_in(
                t,
                &x[p.x_off..p.x_off + p.nx],
                &b.u[p.v_off..p.v_off + p.nv],
                b.child,
                part_ws(&mut parts_ws, &mut none, i),
            );
        }
        d
    }

    fn sample_in(
        &self,
        step: u64,
        h: f64,
        x: &mut [f64],
        u: &[f64],
        scratch: &mut [f64],
        ws: &mut Workspace,
    ) {
        let mut b = self.buffers(scratch);
        let t = step as f64 * h;
        self.evaluate(t, x, u, &mut b, ws);
        let (mut parts_ws, mut none) = (part_workspaces(ws), Workspace::none());
        for (i, p) in self.parts.iter().enumerate() {
            p.block.sample_in(
                step,
                h,
                &mut x[p.x_off..p.x_off + p.nx],
                &b.u[p.v_off..p.v_off + p.nv],
                b.child,
                part_ws(&mut parts_ws, &mut none, i),
            );
        }
    }

    fn storages_in(&self, x: &[f64], out: &mut [f64], ws: &mut Workspace) -> usize {
        let (mut parts_ws, mut none) = (part_workspaces(ws), Workspace::none());
        let mut n = 0;
        for (i, p) in self.parts.iter().enumerate() {
            let wp = part_ws(&mut parts_ws, &mut none, i);
            n += p
                .block
                .storages_in(&x[p.x_off..p.x_off + p.nx], &mut out[n..], wp);
        }
        n
    }

    fn observe_outputs_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        _y: &[f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [LedgerRow],
        first: usize,
        ws: &mut Workspace,
    ) -> usize {
        // As `observe_outputs`: a nested diagram books per part.
        self.observe_parts(t, x, u, None, weight, scratch, rows, first, ws)
    }

    fn observe_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [LedgerRow],
        first: usize,
        ws: &mut Workspace,
    ) -> usize {
        self.observe_parts(t, x, u, None, weight, scratch, rows, first, ws)
    }

    fn derivative_observed_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [LedgerRow],
        first: usize,
        ws: &mut Workspace,
    ) -> usize {
        self.observe_parts(t, x, u, Some(dx), weight, scratch, rows, first, ws)
    }
}
