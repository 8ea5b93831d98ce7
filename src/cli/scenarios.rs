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

/// The embedded scenario `name`.
pub fn find(name: &str) -> Option<&'static str> {
    PAPER.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
