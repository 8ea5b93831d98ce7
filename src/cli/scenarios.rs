//! The paper's scenario files, embedded in the binary (the same files as `scenarios/`), so
//! that `phorce` reproduces the paper from any working directory.

/// `(name, TOML text)` of every paper scenario, in reproduction order.
pub const PAPER: &[(&str, &str)] = &[
    (
        "paper-sim-a",
        include_str!("../../scenarios/paper-sim-a.toml"),
    ),
    (
        "paper-sim-b",
        include_str!("../../scenarios/paper-sim-b.toml"),
    ),
    (
        "paper-sim-c",
        include_str!("../../scenarios/paper-sim-c.toml"),
    ),
    ("polishing", include_str!("../../scenarios/polishing.toml")),
    (
        "contact-loss",
        include_str!("../../scenarios/contact-loss.toml"),
    ),
    ("table-ii", include_str!("../../scenarios/table-ii.toml")),
];

/// Further embedded scenarios, not part of the reproduction (e.g. for `phorce audit`).
pub const EXTRA: &[(&str, &str)] = &[(
    "unified-no-tank",
    include_str!("../../scenarios/unified-no-tank.toml"),
)];

/// The embedded scenario `name` (a paper scenario or an extra one).
pub fn find(name: &str) -> Option<&'static str> {
    PAPER
        .iter()
        .chain(EXTRA)
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
}
