//! Structured fuzzing of the sample files of `phorce model --samples`: mutated and truncated
//! versions of a valid file give a typed error or a valid evaluation — never a panic, never a
//! hang (issue 8, item 4). Bounded case count for CI; `PROPTEST_CASES` raises it.

use nalgebra::Dyn;
use phorce::cli::CliError;
use phorce::cli::model::samples_json;
use phorce::dynamics::urdf;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

const LWR3: &str = include_str!("../models/lwr3.urdf");

/// A valid file: three samples of the 7-DOF lwr3.
fn valid() -> String {
    let s = |k: f64| {
        let v = |a: f64| {
            (0..7)
                .map(|i| format!("{:.3}", a + 0.1 * i as f64 * k))
                .collect::<Vec<_>>()
                .join(", ")
        };
        format!(
            "  {{\"q\": [{}], \"qd\": [{}], \"qdd\": [{}], \"tau\": [{}]}}",
            v(0.1),
            v(-0.2),
            v(0.5),
            v(3.0)
        )
    };
    format!("[\n{},\n{},\n{}\n]\n", s(1.0), s(-1.0), s(0.5))
}

#[derive(Clone, Debug)]
enum Mutation {
    Truncate(f64),
    Byte(f64, u8),
    DropComma(f64),
    Insert(f64, &'static str),
}

const INSERTS: [&str; 9] = ["1e999", "-", "null", "\"q\"", "[", "]", "{}", ",", "NaN"];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0.0..1.0f64).prop_map(Mutation::Truncate),
        (0.0..1.0f64, any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
        (0.0..1.0f64).prop_map(Mutation::DropComma),
        (0.0..1.0f64, prop::sample::select(&INSERTS[..])).prop_map(|(p, s)| Mutation::Insert(p, s)),
    ]
}

fn apply(doc: &str, m: &Mutation) -> String {
    let at = |p: f64| ((doc.len() as f64 * p) as usize).min(doc.len() - 1);
    match *m {
        Mutation::Truncate(p) => doc[..at(p)].to_string(),
        Mutation::Byte(p, b) => {
            let mut bytes = doc.as_bytes().to_vec();
            bytes[at(p)] = b;
            String::from_utf8_lossy(&bytes).into_owned()
        }
        Mutation::DropComma(p) => {
            let commas: Vec<usize> = doc.match_indices(',').map(|(i, _)| i).collect();
            let i = commas[((commas.len() as f64 * p) as usize).min(commas.len() - 1)];
            format!("{}{}", &doc[..i], &doc[i + 1..])
        }
        Mutation::Insert(p, s) => {
            let i = at(p);
            format!("{}{}{}", &doc[..i], s, &doc[i..])
        }
    }
}

proptest! {
    #![proptest_config(Config {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(192),
        rng_seed: RngSeed::Fixed(0x05a3_b1e5),
        failure_persistence: None,
        ..Config::default()
    })]

    #[test]
    fn mutated_sample_files_never_panic(ms in prop::collection::vec(mutation(), 1..3)) {
        let model = urdf::parse_str::<Dyn>(LWR3, "lwr3.urdf").unwrap();
        let frame = model.frame_id("lwr3_ee").unwrap();
        let doc = ms.iter().fold(valid(), |d, m| apply(&d, m));
        match samples_json(&model, frame, &doc) {
            Ok(json) => prop_assert!(json.starts_with('[')),
            Err(CliError::BadInput(msg)) => prop_assert!(!msg.is_empty()),
            Err(other) => prop_assert!(false, "not a bad-input error: {other}"),
        }
    }
}

#[test]
fn the_valid_file_evaluates_and_a_cut_one_is_refused_with_its_position() {
    let model = urdf::parse_str::<Dyn>(LWR3, "lwr3.urdf").unwrap();
    let frame = model.frame_id("lwr3_ee").unwrap();
    let json = samples_json(&model, frame, &valid()).unwrap();
    assert_eq!(json.matches("\"M\"").count(), 3);
    let cut = apply(&valid(), &Mutation::Truncate(0.5));
    let Err(CliError::BadInput(msg)) = samples_json(&model, frame, &cut) else {
        panic!("a truncated file must be refused");
    };
    assert!(msg.contains("line") && msg.contains("column"), "{msg}");
}
