//! The progress display of `run` and `reproduce`, on standard error.
//!
//! On a terminal: one line for the whole job (bar, share done, elapsed wall time, the
//! estimate of what is left, simulated seconds per wall second, runs done) and one short bar
//! per run being computed with its own simulated seconds per wall second (at most one per
//! worker thread, so the display fits a terminal however many runs there are). Anywhere else (a log, a pipe, CI): a plain line every
//! [`PLAIN_EVERY_S`] seconds with the same figures. When the job ends the live display is
//! cleared and one plain closing line stays, so what follows starts on its own line.

use std::io::{IsTerminal as _, Write as _};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Seconds between two plain progress lines when standard error is not a terminal.
pub const PLAIN_EVERY_S: f64 = 5.0;

/// One run to show: its name and simulated duration \[s\].
#[derive(Debug, Clone)]
pub struct Job {
    /// The run's name.
    pub name: String,
    /// Its simulated duration \[s\].
    pub duration: f64,
}

struct State {
    fraction: Vec<f64>,
    /// When each run reported first.
    started: Vec<Option<Instant>>,
    bars: Vec<Option<ProgressBar>>,
    last_plain: Instant,
    /// Where plain lines go (standard error; a buffer in the tests).
    sink: Box<dyn std::io::Write + Send>,
}

/// The display (see the module docs); [`Progress::update`] may be called from any thread.
pub struct Progress {
    jobs: Vec<Job>,
    total_s: f64,
    start: Instant,
    live: Option<(MultiProgress, ProgressBar)>,
    every_s: f64,
    state: Mutex<State>,
}

/// `12.3 s`, `4 min 05 s`, `2 h 03 min`.
pub fn duration_text(s: f64) -> String {
    if !s.is_finite() {
        return "?".into();
    }
    let t = s.max(0.0);
    if t < 60.0 {
        format!("{t:.1} s")
    } else if t < 3600.0 {
        format!("{} min {:02} s", (t / 60.0).floor(), (t % 60.0).floor())
    } else {
        format!(
            "{} h {:02} min",
            (t / 3600.0).floor(),
            ((t % 3600.0) / 60.0).floor()
        )
    }
}

impl Progress {
    /// A display for `jobs`: live when standard error is a terminal, plain lines otherwise.
    pub fn new(jobs: Vec<Job>) -> Self {
        Self::with_terminal(jobs, std::io::stderr().is_terminal())
    }

    /// As [`Progress::new`], live when `terminal`.
    pub fn with_terminal(jobs: Vec<Job>, terminal: bool) -> Self {
        Self::build(jobs, terminal, PLAIN_EVERY_S, Box::new(std::io::stderr()))
    }

    fn build(
        jobs: Vec<Job>,
        terminal: bool,
        every_s: f64,
        sink: Box<dyn std::io::Write + Send>,
    ) -> Self {
        let total_s = jobs.iter().map(|j| j.duration).sum();
        let live = terminal.then(|| {
            let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
            let total = multi.add(ProgressBar::new(1000));
            total.set_style(
                ProgressStyle::with_template("{prefix} [{bar:20}] {percent:>3}%  {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            total.set_prefix("all");
            total.enable_steady_tick(Duration::from_millis(500));
            (multi, total)
        });
        let n = jobs.len();
        let p = Self {
            jobs,
            total_s,
            start: Instant::now(),
            live,
            every_s,
            state: Mutex::new(State {
                fraction: vec![0.0; n],
                started: vec![None; n],
                bars: (0..n).map(|_| None).collect(),
                last_plain: Instant::now(),
                sink,
            }),
        };
        if let Ok(st) = p.state.lock() {
            p.show_total(&st);
        }
        p
    }

    /// The figures of the whole job: simulated seconds done, elapsed wall seconds, the rate,
    /// the estimate of the wall time left, runs done.
    fn figures(&self, st: &State) -> (f64, f64, f64, f64, usize) {
        let done: f64 = st
            .fraction
            .iter()
            .zip(&self.jobs)
            .map(|(f, j)| f * j.duration)
            .sum();
        let elapsed = self.start.elapsed().as_secs_f64();
        let rate = if elapsed > 0.0 { done / elapsed } else { 0.0 };
        let left = if rate > 0.0 {
            (self.total_s - done) / rate
        } else {
            f64::NAN
        };
        let runs_done = st.fraction.iter().filter(|f| **f >= 1.0).count();
        (done, elapsed, rate, left, runs_done)
    }

    /// The whole job's figures in one line: long for the plain lines of a log, short enough
    /// for the live display to fit 100 columns.
    fn summary_text(&self, st: &State, short: bool) -> String {
        let (done, elapsed, rate, left, runs_done) = self.figures(st);
        if short {
            format!(
                "{} elapsed, ~{} left · {done:.1}/{:.1} s sim · {rate:.2} s/s · {runs_done}/{} runs",
                duration_text(elapsed),
                duration_text(left),
                self.total_s,
                self.jobs.len()
            )
        } else {
            format!(
                "{} elapsed, ~{} left; {done:.2} of {:.2} s simulated ({rate:.2} s per s); \
                 {runs_done}/{} runs done",
                duration_text(elapsed),
                duration_text(left),
                self.total_s,
                self.jobs.len()
            )
        }
    }

    fn show_total(&self, st: &State) {
        if let Some((_, total)) = &self.live {
            let (done, ..) = self.figures(st);
            let f = if self.total_s > 0.0 {
                done / self.total_s
            } else {
                0.0
            };
            total.set_position((f * 1000.0) as u64);
            total.set_message(self.summary_text(st, true));
        }
    }

    /// Run `i` has done `fraction` of its schedule.
    pub fn update(&self, i: usize, fraction: f64) {
        let Ok(mut st) = self.state.lock() else {
            return;
        };
        if i >= st.fraction.len() {
            return;
        }
        st.fraction[i] = fraction.clamp(0.0, 1.0);
        let started = *st.started[i].get_or_insert_with(Instant::now);
        let run_s = started.elapsed().as_secs_f64();
        let run_rate = if run_s > 0.0 {
            fraction * self.jobs[i].duration / run_s
        } else {
            0.0
        };
        match &self.live {
            Some((multi, _)) => {
                if fraction >= 1.0 {
                    if let Some(b) = st.bars[i].take() {
                        b.finish_and_clear();
                        multi.remove(&b);
                    }
                } else {
                    if st.bars[i].is_none() {
                        let b = multi.add(ProgressBar::new(1000));
                        b.set_style(
                            ProgressStyle::with_template(
                                "  {prefix:<34} [{bar:20}] {percent:>3}%  {msg}",
                            )
                            .unwrap_or_else(|_| ProgressStyle::default_bar())
                            .progress_chars("=> "),
                        );
                        b.set_prefix(self.jobs[i].name.clone());
                        st.bars[i] = Some(b);
                    }
                    if let Some(b) = &st.bars[i] {
                        b.set_position((fraction * 1000.0) as u64);
                        b.set_message(format!(
                            "{:.2}/{:.2} s sim · {run_rate:.2} s/s",
                            fraction * self.jobs[i].duration,
                            self.jobs[i].duration
                        ));
                    }
                }
                self.show_total(&st);
            }
            None => {
                if st.last_plain.elapsed().as_secs_f64() >= self.every_s {
                    st.last_plain = Instant::now();
                    let running: Vec<String> = st
                        .fraction
                        .iter()
                        .zip(&self.jobs)
                        .zip(&st.started)
                        .filter(|((f, _), _)| **f > 0.0 && **f < 1.0)
                        .map(|((f, j), t0)| {
                            let t = t0.map_or(0.0, |t| t.elapsed().as_secs_f64());
                            let rate = if t > 0.0 { f * j.duration / t } else { 0.0 };
                            format!("{} {:.0}% ({rate:.2} s per s)", j.name, f * 100.0)
                        })
                        .collect();
                    let line = format!(
                        "progress: {}{}",
                        self.summary_text(&st, false),
                        if running.is_empty() {
                            String::new()
                        } else {
                            format!("; running {}", running.join(", "))
                        }
                    );
                    let _ = writeln!(st.sink, "{line}");
                }
            }
        }
    }

    /// Clears the live display and, when the job `succeeded`, leaves one closing line.
    pub fn finish(self, succeeded: bool) {
        let Ok(mut st) = self.state.lock() else {
            return;
        };
        if let Some((multi, total)) = &self.live {
            for b in st.bars.iter_mut().filter_map(Option::take) {
                b.finish_and_clear();
            }
            total.finish_and_clear();
            let _ = multi.clear();
        }
        if !succeeded {
            return;
        }
        let elapsed = self.start.elapsed().as_secs_f64();
        let _ = writeln!(
            st.sink,
            "finished {} run(s): {:.2} s simulated in {} ({:.2} s per s)",
            self.jobs.len(),
            self.total_s,
            duration_text(elapsed),
            if elapsed > 0.0 {
                self.total_s / elapsed
            } else {
                0.0
            }
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_read_as_a_person_would_say_them() {
        assert_eq!(duration_text(3.21), "3.2 s");
        assert_eq!(duration_text(245.0), "4 min 05 s");
        assert_eq!(duration_text(7385.0), "2 h 03 min");
        assert_eq!(duration_text(f64::NAN), "?");
    }

    /// A buffer the test reads after the display wrote into it.
    #[derive(Clone, Default)]
    struct Shared(std::sync::Arc<Mutex<Vec<u8>>>);

    impl std::io::Write for Shared {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn without_a_terminal_plain_lines_carry_the_figures_and_a_closing_line() {
        let buf = Shared::default();
        let jobs = vec![
            Job {
                name: "a".into(),
                duration: 2.0,
            },
            Job {
                name: "b".into(),
                duration: 2.0,
            },
        ];
        // Every update prints (interval 0): the line's content is what is tested.
        let p = Progress::build(jobs, false, 0.0, Box::new(buf.clone()));
        p.update(0, 1.0);
        p.update(1, 0.25);
        p.finish(true);
        let text = String::from_utf8(buf.0.lock().unwrap().clone()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{text}");
        assert!(
            lines[1].starts_with("progress: ") && lines[1].contains(" elapsed, ~"),
            "{text}"
        );
        assert!(
            lines[1].contains("2.50 of 4.00 s simulated") && lines[1].contains("1/2 runs done"),
            "{text}"
        );
        assert!(lines[1].contains("; running b 25% ("), "{text}");
        assert!(
            lines[2].starts_with("finished 2 run(s): 4.00 s simulated in "),
            "{text}"
        );
    }

    #[test]
    fn a_failed_job_leaves_no_closing_line() {
        let buf = Shared::default();
        let p = Progress::build(
            vec![Job {
                name: "a".into(),
                duration: 1.0,
            }],
            false,
            1e9,
            Box::new(buf.clone()),
        );
        p.update(0, 0.5);
        p.finish(false);
        assert!(buf.0.lock().unwrap().is_empty());
    }

    #[test]
    fn the_figures_weigh_each_run_by_its_simulated_time() {
        let p = Progress::with_terminal(
            vec![
                Job {
                    name: "a".into(),
                    duration: 1.0,
                },
                Job {
                    name: "b".into(),
                    duration: 3.0,
                },
            ],
            false,
        );
        p.update(0, 1.0);
        p.update(1, 0.5);
        let st = p.state.lock().unwrap();
        let (done, _, _, _, runs_done) = p.figures(&st);
        assert_eq!(done, 2.5);
        assert_eq!(runs_done, 1);
    }
}
