//! The malformed-input corpus (`tests/corpus/`, see its README): every case exits 2 with a
//! message that names the file and what is wrong, never panics (exit 101 or an abort) and
//! never hangs (each case is killed after [`CASE_LIMIT`], a hang guard, not a timing claim).

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A case still running after this long is a hang: it is killed and the test fails.
const CASE_LIMIT: Duration = Duration::from_secs(5);

fn corpus(dir: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/corpus")
        .join(dir)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("phorce-corpus-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Runs `phorce args`, killed after [`CASE_LIMIT`]; returns (exit code, stdout, stderr).
fn run(args: &[&std::ffi::OsStr]) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_phorce"))
        .args(args)
        .current_dir(std::env::temp_dir())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > CASE_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("phorce {args:?} still running after {CASE_LIMIT:?}: a hang");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut out = String::new();
    let mut err = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (status.code(), out, err)
}

/// The case exits 2 with one `error: ` message containing `file` and `why`.
fn refused(args: &[&std::ffi::OsStr], file: &str, why: &str) {
    let (code, _, err) = run(args);
    assert_eq!(code, Some(2), "{args:?}: {err}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{err}"
    );
    assert!(
        err.contains(file),
        "{args:?}: the message does not name {file}: {err}"
    );
    assert!(err.contains(why), "{args:?}: expected `{why}` in: {err}");
}

fn os(s: &str) -> &std::ffi::OsStr {
    std::ffi::OsStr::new(s)
}

#[test]
fn malformed_scenarios_exit_2_naming_the_file_and_the_fault() {
    let out = tmp("out");
    let cases = [
        ("empty.toml", "missing field `name`"),
        ("syntax.toml", ":2:7: unclosed table"),
        ("nul-bytes.toml", "key with no value"),
        (
            "latin1.toml",
            "is not UTF-8 text (invalid byte 0xe9 at offset 11)",
        ),
        ("utf16.toml", "is not UTF-8 text"),
        ("binary.toml", "is not UTF-8 text"),
        ("long-line.toml", "missing field `robot`"),
        ("deep-array.toml", "recursion"),
        ("deep-table.toml", "recursion"),
        ("cycle-a.toml", "overlays deep"),
        ("missing-base.toml", "no-such-base.toml"),
        ("wrong-type.toml", "expected f64"),
        (
            "physics-step-1e-12.toml",
            "1.000e9 physics steps per controller period",
        ),
        (
            "rate-1e-300.toml",
            "controller.rate_hz must be between 1 and 1e6 Hz",
        ),
        ("rate-nan.toml", "controller.rate_hz must be finite"),
        (
            "run-9e5-s.toml",
            "simulation.record_rate_hz records 1.800e8 rows",
        ),
        (
            "run-9e5-s-steps.toml",
            "1.800e10 physics steps over the 900000 s",
        ),
        ("run-9e3-s-needs-yes.toml", "pass --yes to start it"),
        ("unknown-frame.toml", "unknown frame `no_such_frame`"),
        (
            "stiffness-1e20.toml",
            "would subdivide each controller period",
        ),
    ];
    for (file, why) in cases {
        let path = corpus("toml").join(file);
        // The job-size refusal names the job, not one file: check the file by its figures.
        // paper-sim-a's main run and its two variants (eq12, from-contact), each 9e3 s plus
        // the base's other phases at 50 µs: about 1.8e8 steps each.
        let named = if file.starts_with("run-9e3") {
            "5.401e8 physics steps"
        } else {
            file
        };
        refused(
            &[
                os("run"),
                path.as_os_str(),
                os("--no-plots"),
                os("--out"),
                out.as_os_str(),
            ],
            named,
            why,
        );
    }
}

#[test]
fn malformed_robot_descriptions_exit_2_naming_the_link_and_line() {
    let cases = [
        ("empty.urdf", "the document has no root element"),
        ("not-xml.urdf", "the document has no root element"),
        ("truncated.urdf", "never closed"),
        ("latin1.urdf", "is not UTF-8 text"),
        (
            "deep.urdf",
            "line 1: <a> is 65 levels deep, more than the 64",
        ),
        (
            "nan-joint-origin.urdf",
            "line 35: <origin xyz=\"0 nan 0.1015\"> in <joint name=\"lwr3_joint_1\"> is not finite",
        ),
        (
            "inf-mass.urdf",
            "line 27: <mass value=\"inf\"> in <link name=\"lwr3_link_0\"> is not finite",
        ),
        (
            "negative-ixx.urdf",
            "line 28: <link name=\"lwr3_link_0\"> has an <inertia> that is not positive definite",
        ),
        (
            "not-positive-definite.urdf",
            "line 28: <link name=\"lwr3_link_0\"> has an <inertia> that is not positive definite",
        ),
        (
            "triangle-inequality.urdf",
            "line 28: <link name=\"lwr3_link_0\"> has an <inertia> no rigid body has",
        ),
    ];
    for (file, why) in cases {
        let path = corpus("urdf").join(file);
        refused(&[os("model"), path.as_os_str()], file, why);
    }
    // 20,000 links in a chain: the tree's construction would overflow its stack.
    let mut doc = String::from("<robot name=\"x\"><link name=\"l0\"/>");
    for i in 1..=20_000 {
        doc.push_str(&format!(
            "<link name=\"l{i}\"/><joint name=\"j{i}\" type=\"fixed\"><parent link=\"l{}\"/><child link=\"l{i}\"/></joint>",
            i - 1
        ));
    }
    doc.push_str("</robot>");
    let wide = tmp("chain.urdf");
    std::fs::write(&wide, doc).unwrap();
    refused(
        &[os("model"), wide.as_os_str()],
        "chain.urdf",
        "20001 <link> elements, more than the 1000",
    );
}

#[test]
fn malformed_samples_exit_2_naming_the_file() {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/lwr3.urdf");
    let cases = [
        ("empty.json", "EOF while parsing"),
        ("not-json.json", "expected a JSON array"),
        ("truncated.json", "EOF while parsing"),
        ("object-not-array.json", "expected a sequence"),
        (
            "wrong-size.json",
            "sample 0: wrong size for q: expected nq = 7, got 3",
        ),
        ("nan-literal.json", "expected value at line 1 column 9"),
        ("overflow.json", "number out of range"),
        ("deep.json", "expected a JSON array"),
        ("latin1.json", "is not UTF-8 text"),
        ("utf16.json", "is not UTF-8 text"),
    ];
    for (file, why) in cases {
        let path = corpus("json").join(file);
        refused(
            &[
                os("model"),
                urdf.as_os_str(),
                os("--samples"),
                path.as_os_str(),
            ],
            file,
            why,
        );
    }
}

#[test]
fn files_larger_than_the_limits_are_refused_before_reading() {
    // A 1 GiB sparse file of NUL bytes: refused by its size, without reading it.
    let big = tmp("big.bin");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(1 << 30)
        .unwrap();
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/lwr3.urdf");
    refused(
        &[os("run"), big.as_os_str()],
        "big.bin",
        "larger than the limit of 1048576 bytes (1.0 MiB)",
    );
    refused(
        &[os("model"), big.as_os_str()],
        "big.bin",
        "more than the 16777216 a URDF may have",
    );
    refused(
        &[
            os("model"),
            urdf.as_os_str(),
            os("--samples"),
            big.as_os_str(),
        ],
        "big.bin",
        "larger than the limit of 67108864 bytes (64.0 MiB)",
    );
    std::fs::remove_file(&big).unwrap();
    // A device without a size: at most one byte beyond the limit is read.
    let zero = Path::new("/dev/zero");
    if zero.exists() {
        refused(
            &[os("run"), zero.as_os_str()],
            "/dev/zero",
            "the input is larger than the limit",
        );
        refused(
            &[os("model"), zero.as_os_str()],
            "/dev/zero",
            "more than the 16777216 bytes",
        );
    }
    // A directory where a file is expected.
    let dir = tmp("a-directory");
    std::fs::create_dir_all(&dir).unwrap();
    refused(
        &[os("model"), dir.as_os_str()],
        "a-directory",
        "is a directory",
    );
    refused(
        &[os("run"), dir.as_os_str()],
        "a-directory",
        "is a directory",
    );
}
