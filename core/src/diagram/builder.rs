//! The single-use builder that wires a diagram and refuses a wrong one.

use std::collections::HashMap;

use crate::block::{Block, describe_ports};
use crate::dirac::Sign;
use crate::error::CoreError;
use crate::port::{Causality, PortSpace, PortSpec, SpaceKind};

use super::composite::{Diagram, Element, ElementKind, Export, Member, Part};
use super::schedule::build_schedule;
use super::{ExportedPort, Handle, Modulation, Port};

/// A member reference before validation: block, port, the space the caller's type claims.
#[derive(Clone, Copy, Debug)]
struct PortRef {
    block: usize,
    port: usize,
    space: SpaceKind,
}

impl PortRef {
    fn of<S: PortSpace>(p: Port<S>) -> Self {
        Self {
            block: p.block,
            port: p.index,
            space: S::KIND,
        }
    }
}

enum PendingKind {
    Feedback,
    OneJunction(Vec<Sign>),
    ZeroJunction(Vec<Sign>),
    Transformer(Modulation),
    Gyrator(Modulation),
}

struct PendingElement {
    name: String,
    kind: PendingKind,
    members: Vec<PortRef>,
}

/// Builds a [`Diagram`] from blocks and Dirac structures, checking it once.
///
/// Add blocks with [`add`](Self::add), wire their typed ports with
/// [`feedback`](Self::feedback), [`one_junction`](Self::one_junction),
/// [`zero_junction`](Self::zero_junction), [`transformer`](Self::transformer) and
/// [`gyrator`](Self::gyrator), export the ports the diagram shows outside with
/// [`export`](Self::export), then [`build`](Self::build). Wiring ports of different spaces
/// does not compile (see the [module docs](super)); everything else the builder checks at
/// `build`, with an error that names the blocks and ports:
///
/// - duplicate block names ([`CoreError::DuplicateBlock`]);
/// - a port wired to nothing, or twice ([`CoreError::UnwiredPort`],
///   [`CoreError::PortWiredTwice`]);
/// - a typed port that the block does not have ([`CoreError::NoSuchPort`]);
/// - `Dyn` ports of different sizes, a modulus of the wrong size
///   ([`CoreError::DimensionMismatch`]);
/// - causalities that do not fit an element ([`CoreError::CausalityConflict`],
///   [`CoreError::WrongCausality`]);
/// - an algebraic loop through blocks with direct feedthrough ([`CoreError::AlgebraicLoop`]);
/// - an element that fails its numerical power check ([`CoreError::NotPowerConserving`]).
pub struct DiagramBuilder {
    parts: Vec<(String, std::sync::Arc<dyn Block>)>,
    elements: Vec<PendingElement>,
    exports: Vec<(String, PortRef)>,
    errors: Vec<CoreError>,
}

impl Default for DiagramBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl DiagramBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self {
            parts: Vec::new(),
            elements: Vec::new(),
            exports: Vec::new(),
            errors: Vec::new(),
        }
    }

    /// Adds a block under a unique `name`; returns its typed handle.
    pub fn add<B: Block + 'static>(&mut self, name: impl Into<String>, block: B) -> Handle<B> {
        let name = name.into();
        if self.parts.iter().any(|(n, _)| *n == name) {
            self.errors
                .push(CoreError::DuplicateBlock { name: name.clone() });
        }
        self.parts.push((name, std::sync::Arc::new(block)));
        Handle::new(self.parts.len() - 1)
    }

    /// Negative feedback ([`crate::dirac::Feedback`]) between two ports of one space: one
    /// effort-in, one flow-in.
    pub fn feedback<S: PortSpace>(&mut self, name: impl Into<String>, a: Port<S>, b: Port<S>) {
        self.push(
            name,
            PendingKind::Feedback,
            vec![PortRef::of(a), PortRef::of(b)],
        );
    }

    /// A 1-junction ([`crate::dirac::OneJunction`]) of ports sharing one flow, all with sign
    /// `+`: exactly one of them must be effort-in.
    pub fn one_junction<S: PortSpace>(&mut self, name: impl Into<String>, ports: &[Port<S>]) {
        let signed: Vec<_> = ports.iter().map(|p| (Sign::Plus, *p)).collect();
        self.one_junction_signed(name, &signed);
    }

    /// A 1-junction with a sign per port.
    pub fn one_junction_signed<S: PortSpace>(
        &mut self,
        name: impl Into<String>,
        ports: &[(Sign, Port<S>)],
    ) {
        let signs = ports.iter().map(|(s, _)| *s).collect();
        let members = ports.iter().map(|(_, p)| PortRef::of(*p)).collect();
        self.push(name, PendingKind::OneJunction(signs), members);
    }

    /// A 0-junction ([`crate::dirac::ZeroJunction`]) of ports sharing one effort, all with
    /// sign `+`: exactly one of them must be flow-in.
    pub fn zero_junction<S: PortSpace>(&mut self, name: impl Into<String>, ports: &[Port<S>]) {
        let signed: Vec<_> = ports.iter().map(|p| (Sign::Plus, *p)).collect();
        self.zero_junction_signed(name, &signed);
    }

    /// A 0-junction with a sign per port.
    pub fn zero_junction_signed<S: PortSpace>(
        &mut self,
        name: impl Into<String>,
        ports: &[(Sign, Port<S>)],
    ) {
        let signs = ports.iter().map(|(s, _)| *s).collect();
        let members = ports.iter().map(|(_, p)| PortRef::of(*p)).collect();
        self.push(name, PendingKind::ZeroJunction(signs), members);
    }

    /// A (modulated) transformer ([`crate::dirac::Transformer`]): `f_a = T f_b`,
    /// `e_b = −Tᵀ e_a`; `a` flow-in, `b` effort-in; `T` is `dim a × dim b`. The spaces may
    /// differ: this is the explicit crossing of spaces.
    pub fn transformer<A: PortSpace, B: PortSpace>(
        &mut self,
        name: impl Into<String>,
        a: Port<A>,
        b: Port<B>,
        modulus: Modulation,
    ) {
        self.push(
            name,
            PendingKind::Transformer(modulus),
            vec![PortRef::of(a), PortRef::of(b)],
        );
    }

    /// A (modulated) gyrator ([`crate::dirac::Gyrator`]): `e_a = Ω f_b`, `e_b = −Ωᵀ f_a`;
    /// `a` and `b` effort-in; `Ω` is `dim a × dim b`.
    pub fn gyrator<A: PortSpace, B: PortSpace>(
        &mut self,
        name: impl Into<String>,
        a: Port<A>,
        b: Port<B>,
        modulus: Modulation,
    ) {
        self.push(
            name,
            PendingKind::Gyrator(modulus),
            vec![PortRef::of(a), PortRef::of(b)],
        );
    }

    /// Exports a block port as a port of the diagram, under `name`.
    pub fn export<S: PortSpace>(&mut self, name: impl Into<String>, p: Port<S>) -> ExportedPort<S> {
        self.exports.push((name.into(), PortRef::of(p)));
        ExportedPort {
            index: self.exports.len() - 1,
            _marker: core::marker::PhantomData,
        }
    }

    fn push(&mut self, name: impl Into<String>, kind: PendingKind, members: Vec<PortRef>) {
        self.elements.push(PendingElement {
            name: name.into(),
            kind,
            members,
        });
    }

    fn port_name(&self, r: PortRef) -> String {
        let (bn, b) = &self.parts[r.block];
        match b.ports().get(r.port) {
            Some(p) => format!("{bn}.{}", p.name),
            None => format!("{bn}.#{}", r.port),
        }
    }

    /// Checks the diagram and builds it.
    ///
    /// # Errors
    /// See the [type docs](Self) for every refusal.
    pub fn build(self) -> Result<Diagram, CoreError> {
        if let Some(e) = self.errors.first() {
            return Err(e.clone());
        }
        // Every referenced port must exist with the claimed space.
        let all_refs = self
            .elements
            .iter()
            .flat_map(|e| e.members.iter().copied())
            .chain(self.exports.iter().map(|(_, r)| *r));
        for r in all_refs {
            let (bn, b) = &self.parts[r.block];
            let ok = b.ports().get(r.port).is_some_and(|p| p.space == r.space);
            if !ok {
                return Err(CoreError::NoSuchPort {
                    block: bn.clone(),
                    index: r.port,
                    space: r.space,
                    valid: describe_ports(b.ports()),
                });
            }
        }
        // Every port wired exactly once.
        let mut used: HashMap<(usize, usize), String> = HashMap::new();
        let users = self
            .elements
            .iter()
            .flat_map(|e| e.members.iter().map(move |m| (*m, e.name.clone())))
            .chain(
                self.exports
                    .iter()
                    .map(|(n, r)| (*r, format!("export `{n}`"))),
            );
        for (r, who) in users {
            if let Some(first) = used.get(&(r.block, r.port)) {
                let port = self.parts[r.block].1.ports()[r.port].name.clone();
                return Err(CoreError::PortWiredTwice {
                    block: self.parts[r.block].0.clone(),
                    port,
                    first: first.clone(),
                    second: who,
                });
            }
            used.insert((r.block, r.port), who);
        }
        let mut unwired = Vec::new();
        for (bi, (bn, b)) in self.parts.iter().enumerate() {
            for (pi, p) in b.ports().iter().enumerate() {
                if !used.contains_key(&(bi, pi)) {
                    unwired.push((bn.clone(), p.name.clone()));
                }
            }
        }
        if let Some((block, port)) = unwired.first().cloned() {
            let all = unwired
                .iter()
                .map(|(b, p)| format!("{b}.{p}"))
                .collect::<Vec<_>>()
                .join(", ");
            return Err(CoreError::UnwiredPort { block, port, all });
        }

        // Lay out states and port values: (x_off, nx, v_off, nv, port offsets) per block.
        let mut layout = Vec::with_capacity(self.parts.len());
        let (mut x_off, mut v_off) = (0, 0);
        for (_, block) in &self.parts {
            let nx = block.state_dim();
            let mut port_offsets = Vec::with_capacity(block.ports().len());
            let mut off = v_off;
            for p in block.ports() {
                port_offsets.push(off);
                off += p.dim;
            }
            layout.push((x_off, nx, v_off, off - v_off, port_offsets));
            x_off += nx;
            v_off = off;
        }

        let spec = |r: PortRef| -> &PortSpec { &self.parts[r.block].1.ports()[r.port] };
        let mut elements = Vec::with_capacity(self.elements.len());
        let mut mod_len = 0;
        for e in &self.elements {
            let element = format!("`{}`", e.name);
            let members: Vec<Member> = e
                .members
                .iter()
                .map(|r| Member {
                    part: r.block,
                    port: r.port,
                    off: layout[r.block].4[r.port],
                    dim: spec(*r).dim,
                    causality: spec(*r).causality,
                })
                .collect();
            let same_dims = |element: &str| -> Result<(), CoreError> {
                for (k, r) in e.members.iter().enumerate().skip(1) {
                    if spec(*r).dim != spec(e.members[0]).dim {
                        return Err(CoreError::DimensionMismatch {
                            element: element.to_string(),
                            a: self.port_name(e.members[0]),
                            dim_a: spec(e.members[0]).dim,
                            b: self.port_name(e.members[k]),
                            dim_b: spec(*r).dim,
                        });
                    }
                }
                Ok(())
            };
            let want = |element: &str, k: usize, c: Causality| -> Result<(), CoreError> {
                let found = spec(e.members[k]).causality;
                if found != c {
                    return Err(CoreError::WrongCausality {
                        element: element.to_string(),
                        port: self.port_name(e.members[k]),
                        expected: c,
                        found,
                    });
                }
                Ok(())
            };
            let kind = match &e.kind {
                PendingKind::Feedback => {
                    let element = format!("feedback {element}");
                    same_dims(&element)?;
                    let (c0, c1) = (members[0].causality, members[1].causality);
                    if c0 == c1 {
                        return Err(CoreError::CausalityConflict {
                            element,
                            detail: format!(
                                "`{}` and `{}` are both `{c0}`; feedback needs one effort-in and one flow-in port",
                                self.port_name(e.members[0]),
                                self.port_name(e.members[1])
                            ),
                        });
                    }
                    ElementKind::Feedback {
                        effort_in: if c0 == Causality::EffortIn { 0 } else { 1 },
                    }
                }
                PendingKind::OneJunction(signs) | PendingKind::ZeroJunction(signs) => {
                    let one = matches!(e.kind, PendingKind::OneJunction(_));
                    let (label, setter, what) = if one {
                        ("1-junction", Causality::EffortIn, "flow")
                    } else {
                        ("0-junction", Causality::FlowIn, "effort")
                    };
                    let element = format!("{label} {element}");
                    if members.len() < 2 {
                        return Err(CoreError::CausalityConflict {
                            element,
                            detail: "a junction needs at least two ports".into(),
                        });
                    }
                    same_dims(&element)?;
                    let setters: Vec<usize> = (0..members.len())
                        .filter(|&k| members[k].causality == setter)
                        .collect();
                    if setters.len() != 1 {
                        let names = setters
                            .iter()
                            .map(|&k| format!("`{}`", self.port_name(e.members[k])))
                            .collect::<Vec<_>>()
                            .join(", ");
                        let detail = if setters.is_empty() {
                            format!(
                                "no port sets the common {what}: exactly one must be `{setter}`"
                            )
                        } else {
                            format!(
                                "{names} all set the common {what}: exactly one port may be `{setter}`"
                            )
                        };
                        return Err(CoreError::CausalityConflict { element, detail });
                    }
                    ElementKind::Junction {
                        determining: setters[0],
                        signs: signs.iter().map(|s| s.value()).collect(),
                    }
                }
                PendingKind::Transformer(m) | PendingKind::Gyrator(m) => {
                    let gyrator = matches!(e.kind, PendingKind::Gyrator(_));
                    let label = if gyrator { "gyrator" } else { "transformer" };
                    let element_named = format!("{label} {element}");
                    if gyrator {
                        want(&element_named, 0, Causality::EffortIn)?;
                    } else {
                        want(&element_named, 0, Causality::FlowIn)?;
                    }
                    want(&element_named, 1, Causality::EffortIn)?;
                    let (na, nb) = (members[0].dim, members[1].dim);
                    if let Modulation::Constant(v) = m
                        && v.len() != na * nb
                    {
                        return Err(CoreError::DimensionMismatch {
                            element: format!("modulus of {element_named}"),
                            a: format!("the {na}×{nb} matrix needed"),
                            dim_a: na * nb,
                            b: "the matrix given".into(),
                            dim_b: v.len(),
                        });
                    }
                    let off = mod_len;
                    mod_len += na * nb;
                    ElementKind::TwoPort {
                        na,
                        nb,
                        mod_off: off,
                    }
                }
            };
            elements.push(Element {
                name: e.name.clone(),
                kind,
                members,
                modulation: None,
            });
        }

        let exports: Vec<Export> = self
            .exports
            .iter()
            .map(|(name, r)| {
                let s = spec(*r);
                Export {
                    spec: PortSpec::new(name.clone(), s.space, s.dim, s.causality),
                    part: r.block,
                    off: layout[r.block].4[r.port],
                }
            })
            .collect();

        // Move the modulations and the blocks in.
        let nparts = self.parts.len();
        for (el, pe) in elements.iter_mut().zip(self.elements) {
            if let PendingKind::Transformer(m) | PendingKind::Gyrator(m) = pe.kind {
                // A modulation computed in a part's workspace names a part of this diagram.
                if let Modulation::Modulated {
                    in_part: Some(i), ..
                } = &m
                    && *i >= nparts
                {
                    return Err(CoreError::InvalidParameter {
                        name: format!("the modulation of `{}`'s part", el.name),
                        requirement: format!(
                            "must be one of this diagram's {nparts} blocks (a handle of its builder)"
                        ),
                        value: *i as f64,
                    });
                }
                el.modulation = Some(m);
            }
        }
        let parts: Vec<Part> = self
            .parts
            .into_iter()
            .zip(layout)
            .map(|((name, block), (x_off, nx, v_off, nv, _))| Part {
                name,
                block,
                x_off,
                nx,
                v_off,
                nv,
            })
            .collect();

        let schedule = build_schedule(&parts, &elements, &exports)?;
        let diagram = Diagram::assemble(parts, elements, exports, schedule, mod_len);
        diagram.check_power_conservation()?;
        Ok(diagram)
    }
}

/// A deterministic pseudo-random sequence in [−1, 1) for the numerical power checks.
pub(crate) fn test_values(seed: u64, out: &mut [f64]) {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(1);
    for v in out {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        *v = (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
    }
}
