//! Criterion settings shared by the bench binaries.

use criterion::Criterion;
use std::time::Duration;

/// Short warm-up and measurement windows: the timed pieces take 10 ns to 100 µs, so 1 s of
/// warm-up and 2 s of 50 samples give tight estimates, and a whole binary runs in minutes on
/// a shared machine. Command-line options (`--measurement-time`, `--sample-size`, ...)
/// override these.
pub fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
        .sample_size(50)
        .noise_threshold(0.03)
        .configure_from_args()
}
