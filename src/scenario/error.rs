//! The errors of loading a scenario file.

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// The file is not valid TOML, or does not match the schema (unknown key, wrong type).
    #[error("{source_name}:{line}:{column}: {message}")]
    Syntax {
        /// The file (or `<string>`).
        source_name: String,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// What the parser said.
        message: String,
    },
    /// An overlay (a file with `base = "..."`) does not fit its base: after merging, the
    /// document does not match the schema, or the chain of bases is too deep.
    #[error("{source_name} (overlay on {base}): {message}")]
    Overlay {
        /// The overlay file.
        source_name: String,
        /// Its base file.
        base: String,
        /// What is wrong.
        message: String,
    },
    /// A `--set section.key=value` of the command line names no key of the schema, or gives
    /// it a value of the wrong type.
    #[error("{source_name}: {message}")]
    Set {
        /// The file and the settings, e.g. `a.toml with --set tank.lower_limit=x`.
        source_name: String,
        /// What the schema said.
        message: String,
    },
    /// A `--set` argument is not of the form `section.key=value`.
    #[error("--set {argument}: {message}")]
    SetSyntax {
        /// The argument as given.
        argument: String,
        /// What is wrong.
        message: String,
    },
    /// A value is out of range or inconsistent; `field` is its path in the file.
    #[error("{source_name}: {field} {message}")]
    Invalid {
        /// The file (or `<string>`).
        source_name: String,
        /// The path of the offending field, e.g. `tank.lower_limit`.
        field: String,
        /// What is wrong, e.g. `must be > 0 (got -1)`.
        message: String,
    },
}

/// 1-based line and column of the byte `offset` in `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..text.floor_char_boundary(offset)];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::line_column;

    #[test]
    fn line_and_column_are_one_based() {
        let t = "a = 1\nbb = [\n";
        assert_eq!(line_column(t, 0), (1, 1));
        assert_eq!(line_column(t, 6), (2, 1));
        assert_eq!(line_column(t, 8), (2, 3));
    }
}
