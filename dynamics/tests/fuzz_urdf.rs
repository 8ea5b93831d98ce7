//! Structured fuzzing of the URDF loader: mutated and truncated versions of real URDFs give a
//! typed error or a valid model — never a panic, never a hang (issue 8, item 4). The number
//! of cases is bounded to keep CI fast; `PROPTEST_CASES` raises it for a longer local run.

use std::time::{Duration, Instant};

use nalgebra::{DVector, Dyn};
use phorce_dynamics::{RobotData, algorithms, urdf};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

const LWR3: &str = include_str!("../../models/lwr3.urdf");
const BRANCHING: &str = include_str!("fixtures/urdf/branching.urdf");
const PANDA: &str = include_str!("fixtures/urdf/panda_arm_fingers_fixed.urdf");

/// One edit of a document.
#[derive(Clone, Debug)]
enum Mutation {
    /// Cut the document at a relative position.
    Truncate(f64),
    /// Replace the byte at a relative position.
    Byte(f64, u8),
    /// Delete a line.
    DeleteLine(f64),
    /// Repeat a line.
    DuplicateLine(f64),
    /// Replace the n-th number with a hostile value.
    Number(f64, &'static str),
    /// Swap two lines.
    SwapLines(f64, f64),
}

const HOSTILE: [&str; 10] = [
    "NaN", "inf", "-inf", "-1", "0", "1e308", "-1e-320", "", "abc", "1 2 3 4",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0.0..1.0f64).prop_map(Mutation::Truncate),
        (0.0..1.0f64, any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
        (0.0..1.0f64).prop_map(Mutation::DeleteLine),
        (0.0..1.0f64).prop_map(Mutation::DuplicateLine),
        (0.0..1.0f64, prop::sample::select(&HOSTILE[..])).prop_map(|(p, v)| Mutation::Number(p, v)),
        (0.0..1.0f64, 0.0..1.0f64).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
    ]
}

fn at(len: usize, p: f64) -> usize {
    ((len as f64 * p) as usize).min(len.saturating_sub(1))
}

fn apply(doc: &str, m: &Mutation) -> String {
    let lines: Vec<&str> = doc.lines().collect();
    match *m {
        Mutation::Truncate(p) => {
            let mut cut = at(doc.len(), p);
            while !doc.is_char_boundary(cut) {
                cut -= 1;
            }
            doc[..cut].to_string()
        }
        Mutation::Byte(p, b) => {
            let mut bytes = doc.as_bytes().to_vec();
            let i = at(bytes.len(), p);
            bytes[i] = b;
            String::from_utf8_lossy(&bytes).into_owned()
        }
        Mutation::DeleteLine(p) => {
            let k = at(lines.len(), p);
            lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| *l)
                .collect::<Vec<_>>()
                .join("\n")
        }
        Mutation::DuplicateLine(p) => {
            let k = at(lines.len(), p);
            let mut out = lines.clone();
            out.insert(k, lines[k]);
            out.join("\n")
        }
        Mutation::SwapLines(a, b) => {
            let (i, j) = (at(lines.len(), a), at(lines.len(), b));
            let mut out = lines.clone();
            out.swap(i, j);
            out.join("\n")
        }
        Mutation::Number(p, v) => {
            // Find the numbers (maximal runs of [-+.0-9eE] starting with a digit or sign).
            let b = doc.as_bytes();
            let mut spans = Vec::new();
            let mut i = 0;
            while i < b.len() {
                if b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
                    let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
                    let mut e = i;
                    while e < b.len() && (b[e].is_ascii_digit() || b"+-.eE".contains(&b[e])) {
                        e += 1;
                    }
                    spans.push((s, e));
                    i = e;
                } else {
                    i += 1;
                }
            }
            if spans.is_empty() {
                return doc.to_string();
            }
            let (s, e) = spans[at(spans.len(), p)];
            format!("{}{}{}", &doc[..s], v, &doc[e..])
        }
    }
}

/// Parses the mutated document; a model that loads must also be usable.
fn check(doc: &str) -> Result<(), TestCaseError> {
    let start = Instant::now();
    match urdf::parse_str::<Dyn>(doc, "fuzzed.urdf") {
        Err(e) => {
            // A typed error with a message.
            prop_assert!(!e.to_string().is_empty());
        }
        Ok(model) => {
            let mut data = RobotData::new(&model);
            let n = model.nv();
            let q = DVector::from_element(n, 0.1);
            let v = DVector::from_element(n, 0.2);
            // Algorithms on a model that validated must not panic (they may give any finite
            // or non-finite numbers for physically odd but accepted parameters).
            algorithms::rnea(&model, &mut data, &q, &v, &v).unwrap();
            algorithms::crba(&model, &mut data, &q).unwrap();
            algorithms::forward_kinematics(&model, &mut data, &q).unwrap();
        }
    }
    // A hang guard, not a performance claim: parsing a 20 kB file takes milliseconds.
    prop_assert!(
        start.elapsed() < Duration::from_secs(10),
        "parse took {:?}",
        start.elapsed()
    );
    Ok(())
}

fn config() -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(128);
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0xf022_0001),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_lwr3_urdf_never_panics(ms in prop::collection::vec(mutation(), 1..4)) {
        let doc = ms.iter().fold(LWR3.to_string(), |d, m| apply(&d, m));
        check(&doc)?;
    }

    #[test]
    fn mutated_branching_urdf_never_panics(ms in prop::collection::vec(mutation(), 1..4)) {
        let doc = ms.iter().fold(BRANCHING.to_string(), |d, m| apply(&d, m));
        check(&doc)?;
    }

    #[test]
    fn mutated_panda_urdf_never_panics(m in mutation()) {
        check(&apply(PANDA, &m))?;
    }
}

#[test]
fn the_mutations_do_change_the_documents() {
    // Guard against a fuzzer that silently fuzzes nothing.
    let m = Mutation::Number(0.5, "NaN");
    assert_ne!(apply(LWR3, &m), LWR3);
    assert!(apply(LWR3, &Mutation::Truncate(0.5)).len() < LWR3.len());
    let e = urdf::parse_str::<Dyn>(&apply(LWR3, &Mutation::Truncate(0.5)), "cut.urdf");
    assert!(e.is_err());
}
