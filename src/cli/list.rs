//! `phorce list`: the built-in scenarios, with the simulated time of all their runs and the
//! first sentence of their description.

use super::CliError;
use super::scenarios;
use crate::runner::suite;
use crate::say;
use crate::scenario::ScenarioFile;

/// Words after which a period does not end a sentence (`Fig. 7`, `eq. (25)`, `e.g. a`).
const ABBREVIATIONS: &[&str] = &[
    "fig", "figs", "sec", "eq", "eqs", "e.g", "i.e", "cf", "vs", "no", "tab", "approx", "ref",
];

/// The first sentence of `text`: up to the first `.`, `!` or `?` followed by white space and
/// a capital letter (or the end), where the word before a `.` is not an abbreviation.
pub fn first_sentence(text: &str) -> &str {
    let t = text.trim();
    let chars: Vec<(usize, char)> = t.char_indices().collect();
    for (k, &(i, c)) in chars.iter().enumerate() {
        if !matches!(c, '.' | '!' | '?') {
            continue;
        }
        let end = i + c.len_utf8();
        let rest = &t[end..];
        let next = rest.trim_start().chars().next();
        let ends = match next {
            None => true,
            Some(n) => rest.starts_with(char::is_whitespace) && n.is_uppercase(),
        };
        if !ends {
            continue;
        }
        if c == '.' {
            let word = t[..i]
                .rsplit(|ch: char| ch.is_whitespace() || ch == '(')
                .next()
                .unwrap_or("");
            if ABBREVIATIONS.contains(&word.to_lowercase().as_str()) || k == 0 {
                continue;
            }
        }
        return &t[..end];
    }
    t
}

/// `text` wrapped at `width` columns, each line after `indent` spaces.
fn wrap(text: &str, width: usize, indent: usize) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for w in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + w.chars().count() > width {
            out.push_str(&" ".repeat(indent));
            out.push_str(&line);
            out.push('\n');
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(w);
    }
    if !line.is_empty() {
        out.push_str(&" ".repeat(indent));
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// The simulated time of every run of `s` (main run, variants, the matrix's runs) \[s\].
pub fn simulated_time(s: &ScenarioFile) -> f64 {
    suite::specs(s)
        .iter()
        .map(|r| r.duration() + r.settle_with_impedance.unwrap_or(0.0))
        .sum()
}

/// Prints each built-in scenario's name, its runs and their simulated time, and the first
/// sentence of its description.
///
/// # Errors
/// [`CliError::Internal`] if an embedded scenario is invalid (a build defect).
pub fn run() -> Result<(), CliError> {
    say!(
        "built-in scenarios (`phorce run NAME`, `phorce audit NAME`; `phorce reproduce` runs the first six):"
    );
    for (name, text) in scenarios::PAPER.iter().chain(scenarios::EXTRA) {
        let s = ScenarioFile::from_toml_str(text, name)
            .map_err(|e| CliError::Internal(e.to_string()))?;
        let runs = suite::specs(&s).len();
        say!(
            "\n{name}: {runs} run(s), {:.1} s simulated",
            simulated_time(&s)
        );
        super::output::text(&wrap(first_sentence(&s.description), 86, 2));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sentence_does_not_end_at_an_abbreviation_or_a_number() {
        assert_eq!(
            first_sentence("Fig. 7(a): the wall at z = 0.65 m. Then more."),
            "Fig. 7(a): the wall at z = 0.65 m."
        );
        assert_eq!(
            first_sentence("T(0) by eq. (25) is 4.232 J. Next"),
            "T(0) by eq. (25) is 4.232 J."
        );
        assert_eq!(first_sentence("No period at all"), "No period at all");
        assert_eq!(first_sentence("Ends here."), "Ends here.");
    }

    #[test]
    fn every_builtin_first_sentence_is_more_than_an_abbreviation() {
        for (name, text) in scenarios::PAPER.iter().chain(scenarios::EXTRA) {
            let s = ScenarioFile::from_toml_str(text, name).unwrap();
            let f = first_sentence(&s.description);
            assert!(f.len() > 40 && f.ends_with('.'), "{name}: {f}");
        }
    }

    #[test]
    fn a_matrix_scenario_counts_all_its_runs() {
        let (_, text) = scenarios::PAPER
            .iter()
            .find(|(n, _)| *n == "table-ii")
            .unwrap();
        let s = ScenarioFile::from_toml_str(text, "table-ii").unwrap();
        let by_hand: f64 = s
            .matrix
            .as_ref()
            .unwrap()
            .situations
            .iter()
            .map(|x| x.phases.iter().map(|p| p.duration).sum::<f64>())
            .sum::<f64>()
            * s.matrix.as_ref().unwrap().controllers.len() as f64;
        assert!(
            simulated_time(&s) >= by_hand,
            "{} < {by_hand}",
            simulated_time(&s)
        );
        assert!(simulated_time(&s) > s.duration());
    }
}
