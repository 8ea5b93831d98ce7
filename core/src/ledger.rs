//! Energy bookkeeping along a run: per block and per port.
//!
//! # Math
//! For every block, the ledger integrates the supplied energy `∫ yₚᵀuₚ dt` of each port `p`
//! and the dissipated energy `∫ d dt` (plus the energy dissipated by discrete events), with
//! the quadrature weights of the integrator in use, and records the storage at the start and
//! now. For a correct block the residual
//!
//! ```text
//! H(t) − H(0) + E_dissipated − Σₚ E_supplied,p
//! ```
//!
//! is the integration error of the run (to round-off for the energy-consistent integrator on
//! quadratic storage, see [`crate::integrators::ImplicitMidpoint`]).
//!
//! # Allocation
//! Rows are allocated once when the ledger is made; booking never allocates.

use crate::port::PortSpec;

/// The static description of one ledger row (a leaf block).
#[derive(Clone, Debug, PartialEq)]
pub struct LedgerRowSpec {
    /// The block's path in the diagram (`outer/inner`).
    pub name: String,
    /// The block's ports.
    pub ports: Vec<PortSpec>,
}

/// The running energy account of one block.
#[derive(Clone, Debug, PartialEq)]
pub struct LedgerRow {
    /// The block's path in the diagram.
    pub name: String,
    /// Its port names, in order.
    pub port_names: Vec<String>,
    /// Energy supplied to the block through each port so far \[J\].
    pub supplied: Vec<f64>,
    /// Energy dissipated by the block so far \[J\].
    pub dissipated: f64,
    /// Storage at the start of the run \[J\].
    pub storage_initial: f64,
    /// Storage now \[J\].
    pub storage: f64,
}

impl LedgerRow {
    /// The total energy supplied through all ports \[J\].
    pub fn supplied_total(&self) -> f64 {
        self.supplied.iter().sum()
    }

    /// `H(t) − H(0) + E_dissipated − E_supplied` \[J\]: zero for exact bookkeeping.
    pub fn residual(&self) -> f64 {
        self.storage - self.storage_initial + self.dissipated - self.supplied_total()
    }
}

/// The energy ledger of a run: one row per leaf block.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergyLedger {
    rows: Vec<LedgerRow>,
}

impl EnergyLedger {
    /// An empty ledger with the rows of the given specs.
    pub fn new(specs: &[LedgerRowSpec]) -> Self {
        Self {
            rows: specs
                .iter()
                .map(|s| LedgerRow {
                    name: s.name.clone(),
                    port_names: s.ports.iter().map(|p| p.name.clone()).collect(),
                    supplied: vec![0.0; s.ports.len()],
                    dissipated: 0.0,
                    storage_initial: 0.0,
                    storage: 0.0,
                })
                .collect(),
        }
    }

    /// The rows.
    pub fn rows(&self) -> &[LedgerRow] {
        &self.rows
    }

    /// The rows, mutably (integrators book into them).
    pub fn rows_mut(&mut self) -> &mut [LedgerRow] {
        &mut self.rows
    }

    /// The row of the block named `name`.
    pub fn row(&self, name: &str) -> Option<&LedgerRow> {
        self.rows.iter().find(|r| r.name == name)
    }

    /// Total storage now \[J\].
    pub fn storage(&self) -> f64 {
        self.rows.iter().map(|r| r.storage).sum()
    }

    /// Total storage at the start \[J\].
    pub fn storage_initial(&self) -> f64 {
        self.rows.iter().map(|r| r.storage_initial).sum()
    }

    /// Total dissipated energy \[J\].
    pub fn dissipated(&self) -> f64 {
        self.rows.iter().map(|r| r.dissipated).sum()
    }

    /// Total energy supplied through all ports of all blocks \[J\]. Inside a diagram the
    /// internal port energies cancel in pairs (the Dirac structures are lossless), so this is
    /// the energy supplied from outside the diagram up to integration error.
    pub fn supplied(&self) -> f64 {
        self.rows.iter().map(|r| r.supplied_total()).sum()
    }

    /// Total residual `ΔH + E_d − E_s` \[J\].
    pub fn residual(&self) -> f64 {
        self.rows.iter().map(|r| r.residual()).sum()
    }

    /// Clears the energies and sets the initial storages to the current ones.
    pub fn restart(&mut self) {
        for r in &mut self.rows {
            r.supplied.fill(0.0);
            r.dissipated = 0.0;
            r.storage_initial = r.storage;
        }
    }
}
