//! # phorce-core
//!
//! Ports, port-Hamiltonian blocks, Dirac structures, composition, integrators and energy
//! bookkeeping. Knows nothing of robots.
