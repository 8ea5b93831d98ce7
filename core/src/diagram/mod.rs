//! Diagrams: blocks composed through Dirac structures, which are blocks again.
//!
//! # Math
//! With the block outputs `y = (y₁, …, y_N)` and inputs `u`, the Dirac structures of the
//! diagram give `u = W(x) y + E u_e` with `W = −Wᵀ` (see [`crate::dirac`]), and the diagram's
//! exported ports read `y_e = Eᵀ y`. The total power entering the blocks is
//! `yᵀu = yᵀW y + yᵀE u_e = y_eᵀu_e`: the interconnection stores and dissipates nothing, so
//! the diagram's storage is the sum of the blocks' storages and its dissipation the sum of
//! theirs, and `Ḣ = y_eᵀu_e − d` holds for the diagram when it holds for each part.
//! Composition is closed: a [`Diagram`] is a [`crate::block::Block`] and can be a part of a
//! larger diagram.
//!
//! # Example
//! ```
//! use phorce_core::diagram::DiagramBuilder;
//! use phorce_core::primitives::{Mass, Spring};
//!
//! let mut b = DiagramBuilder::new();
//! let mass = b.add("mass", Mass::scalar(2.0));
//! let spring = b.add("spring", Spring::scalar(50.0));
//! b.feedback("contact", mass.port(Mass::PORT), spring.port(Spring::PORT));
//! let d = b.build().unwrap();
//! // The diagram's storage is the sum of its parts'.
//! use phorce_core::block::Block;
//! let x = [1.0, 0.1]; // momentum of the mass, elongation of the spring
//! assert!((d.storage(&x) - (1.0 / 4.0 + 0.5 * 50.0 * 0.01)).abs() < 1e-15);
//! ```
//!
//! Wiring ports of different spaces does not compile:
//!
//! ```compile_fail
//! use phorce_core::diagram::DiagramBuilder;
//! use phorce_core::primitives::{Mass, Spring};
//! use phorce_core::port::{Cartesian, Scalar};
//! let mut b = DiagramBuilder::new();
//! let mass = b.add("mass", Mass::<Cartesian>::new(2.0));
//! let spring = b.add("spring", Spring::<Scalar>::new(50.0));
//! b.feedback("contact", mass.port(Mass::PORT), spring.port(Spring::PORT));
//! ```

mod builder;
mod composite;
mod linear;
mod schedule;

pub use builder::DiagramBuilder;
pub use composite::Diagram;

use core::fmt;
use core::marker::PhantomData;

use nalgebra::DMatrixViewMut;

use crate::block::Workspace;
use crate::port::{PortDef, PortSpace};

/// A handle to a block added to a [`DiagramBuilder`], typed by the block's type.
pub struct Handle<B> {
    pub(crate) index: usize,
    _marker: PhantomData<fn() -> B>,
}

impl<B> Handle<B> {
    pub(crate) fn new(index: usize) -> Self {
        Self {
            index,
            _marker: PhantomData,
        }
    }

    /// The typed port `def` of this block.
    pub fn port<S: PortSpace>(&self, def: PortDef<B, S>) -> Port<S> {
        Port {
            block: self.index,
            index: def.index(),
            _marker: PhantomData,
        }
    }

    /// The block's index in its diagram (the order of `add` calls).
    pub fn index(&self) -> usize {
        self.index
    }
}

impl<B> Clone for Handle<B> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<B> Copy for Handle<B> {}
impl<B> fmt::Debug for Handle<B> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Handle({})", self.index)
    }
}

/// A typed port of a block in a diagram under construction.
pub struct Port<S> {
    pub(crate) block: usize,
    pub(crate) index: usize,
    _marker: PhantomData<fn() -> S>,
}

impl<S> Clone for Port<S> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<S> Copy for Port<S> {}
impl<S> fmt::Debug for Port<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Port(block {}, port {})", self.block, self.index)
    }
}

/// A port the diagram exports: port number `index` of the built [`Diagram`].
pub struct ExportedPort<S> {
    index: usize,
    _marker: PhantomData<fn() -> S>,
}

impl<S> ExportedPort<S> {
    /// The port's index among the diagram's ports.
    pub fn index(&self) -> usize {
        self.index
    }

    /// The typed port definition of this port on the built diagram, for wiring the diagram
    /// into a larger one.
    pub fn def(&self) -> PortDef<Diagram, S> {
        PortDef::new(self.index)
    }
}

impl<S> Clone for ExportedPort<S> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<S> Copy for ExportedPort<S> {}
impl<S> fmt::Debug for ExportedPort<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ExportedPort({})", self.index)
    }
}

/// What a modulated Dirac structure sees when it computes its modulus: the time and the
/// states of the diagram's blocks.
pub struct ModulationContext<'a> {
    /// Time \[s\].
    pub t: f64,
    x: &'a [f64],
    offsets: &'a [(usize, usize)],
}

impl<'a> ModulationContext<'a> {
    /// The state of the block behind `handle`.
    pub fn state<B>(&self, handle: Handle<B>) -> &'a [f64] {
        let (off, n) = self.offsets[handle.index];
        &self.x[off..off + n]
    }

    /// The whole diagram state.
    pub fn diagram_state(&self) -> &'a [f64] {
        self.x
    }
}

/// A modulating function: writes the modulus (`na × nb`, column-major) for the context,
/// with the caller's workspace of the modulation ([`Modulation::modulated_with`]; a
/// modulation without one is given [`Workspace::none`]).
pub type ModulationFn =
    dyn Fn(&ModulationContext<'_>, &mut Workspace, DMatrixViewMut<'_, f64>) + Send + Sync + 'static;

/// Creates the workspace of a modulating function (see [`Modulation::modulated_with`]).
pub type ModulationWorkspaceFn = dyn Fn() -> Workspace + Send + Sync + 'static;

/// The modulus of a transformer or gyrator: constant, or a function of the diagram state.
/// Cloning shares the function (it is immutable).
#[derive(Clone)]
pub enum Modulation {
    /// A constant matrix, column-major, `na × nb`.
    Constant(Vec<f64>),
    /// A function of the time and the block states.
    Modulated {
        /// The modulating function.
        f: std::sync::Arc<ModulationFn>,
        /// Creates the function's workspace (`None`: it needs none). A diagram's workspace
        /// ([`crate::block::Block::workspace`]) holds one per modulation that has this.
        workspace: Option<std::sync::Arc<ModulationWorkspaceFn>>,
        /// The index of the part whose workspace the function is given instead of one of
        /// its own ([`Modulation::modulated_in_part`]).
        in_part: Option<usize>,
    },
}

impl Modulation {
    /// A constant modulus from a matrix.
    pub fn constant(m: &nalgebra::DMatrix<f64>) -> Self {
        Modulation::Constant(m.as_slice().to_vec())
    }

    /// A modulus computed from the diagram state by `f`.
    pub fn modulated<F>(f: F) -> Self
    where
        F: Fn(&ModulationContext<'_>, DMatrixViewMut<'_, f64>) + Send + Sync + 'static,
    {
        Modulation::Modulated {
            f: std::sync::Arc::new(move |ctx, _ws, out| f(ctx, out)),
            workspace: None,
            in_part: None,
        }
    }

    /// A modulus computed by `f` from the diagram state with a workspace of its own (what
    /// the function needs beyond the state: a robot's kinematics buffers), created once per
    /// diagram workspace by `workspace` and owned by the diagram's caller, so the function
    /// itself holds no lock and no cache.
    ///
    /// `f` must still compute the modulus when it is given a workspace that is not the one
    /// `workspace` makes ([`Workspace::none`]: the diagram was evaluated through its plain
    /// methods, without a workspace), for example in a temporary one, and its documentation
    /// says what that costs.
    pub fn modulated_with<W, F>(workspace: W, f: F) -> Self
    where
        W: Fn() -> Workspace + Send + Sync + 'static,
        F: Fn(&ModulationContext<'_>, &mut Workspace, DMatrixViewMut<'_, f64>)
            + Send
            + Sync
            + 'static,
    {
        Modulation::Modulated {
            f: std::sync::Arc::new(f),
            workspace: Some(std::sync::Arc::new(workspace)),
            in_part: None,
        }
    }

    /// A modulus computed by `f` from the diagram state in the workspace of the part
    /// `part` ([`crate::block::Block::workspace`] of that block, in the diagram's
    /// workspace): what the part computes at a configuration (a robot's placements) then
    /// serves the modulus, and the modulus's work serves the part, as several systems read
    /// one cache entry of a Drake context. The diagram evaluates its moduli before its
    /// parts, so the function has the workspace to itself.
    ///
    /// `part` must be a handle of the builder that wires this modulation; `f` must compute
    /// the modulus with any workspace it is given ([`Workspace::none`] when the diagram is
    /// evaluated without a workspace, or the part declares none), and its documentation
    /// says what that costs.
    pub fn modulated_in_part<B, F>(part: Handle<B>, f: F) -> Self
    where
        F: Fn(&ModulationContext<'_>, &mut Workspace, DMatrixViewMut<'_, f64>)
            + Send
            + Sync
            + 'static,
    {
        Modulation::Modulated {
            f: std::sync::Arc::new(f),
            workspace: None,
            in_part: Some(part.index),
        }
    }

    /// The modulation's workspace ([`Workspace::none`] for one that needs none).
    ///
    /// # Allocation
    /// Allocates the workspace; call it once, outside the hot loop.
    pub fn workspace(&self) -> Workspace {
        match self {
            Modulation::Modulated {
                workspace: Some(w), ..
            } => w(),
            _ => Workspace::none(),
        }
    }
}

impl fmt::Debug for Modulation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Modulation::Constant(v) => write!(f, "Constant({v:?})"),
            Modulation::Modulated { .. } => f.write_str("Modulated(..)"),
        }
    }
}
