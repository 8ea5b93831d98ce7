//! # phorce-benches
//!
//! Criterion benchmarks of the inner loop and the dynamics live in `benches/benches/`; this
//! library holds their shared fixtures. See `benches/README.md` for the figures.
