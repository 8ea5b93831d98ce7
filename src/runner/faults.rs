//! Fault injection (issue #8): what a scenario's `[[faults]]` do to the controller's wrench
//! input, to the set-point and to the environment, tick by tick.
//!
//! # Math
//! Over its interval `[start, start + duration)` each fault acts on one signal:
//!
//! - `sensor-dropout`: the wrench the controller sees is `NaN` (`mode = "nan"`: the sensor
//!   or observer reports a failure) or frozen at its last value before `start` (`"stale"`:
//!   a hung driver keeps repeating a sample);
//! - `sensor-spike`: `F_seen = F + w` (an impact or an electrical glitch);
//! - `sensor-noise`: `F_seen = F + σ ⊙ n_k + r (t − start)`, `n_k` standard normal per
//!   component and tick (SplitMix64 and the Box–Muller transform, seeded), `r` a drift rate;
//! - `setpoint-jump`: the set-point position jumps by `Δp` at `start` and stays there;
//! - `contact-loss`: the environment vanishes over the interval and returns at its end.
//!
//! The sensor faults act on what the controller sees, after the sensor's low-pass: a dropout
//! does not poison the filter, and a spike reaches the controller unattenuated (the worst
//! case).
//!
//! # Allocation
//! [`Injector::new`] allocates one state per fault; [`Injector::sensor`] and the other
//! per-tick calls allocate nothing.

use nalgebra::{Vector3, Vector6};

use phorce_core::rng::SplitMix64;

use crate::scenario::schema::FaultSpec;

/// A fault's state: the held sample of a stale dropout, the noise generator.
#[derive(Clone, Copy, Debug)]
struct Slot {
    held: Vector6<f64>,
    rng: SplitMix64,
}

/// How often each kind of fault acted (ticks).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InjectionCounts {
    /// Ticks on which the controller saw `NaN`.
    pub nan_ticks: u64,
    /// Ticks on which it saw a stale value.
    pub stale_ticks: u64,
    /// Ticks with a spike added.
    pub spike_ticks: u64,
    /// Ticks with noise or drift added.
    pub noise_ticks: u64,
    /// Ticks without the environment.
    pub contact_removed_ticks: u64,
}

/// The faults of one run.
#[derive(Clone, Debug)]
pub struct Injector<'a> {
    faults: &'a [FaultSpec],
    slots: Vec<Slot>,
    counts: InjectionCounts,
}

fn active(f: &FaultSpec, t: f64) -> bool {
    t >= f.start && f.duration.is_none_or(|d| t < f.start + d)
}

impl<'a> Injector<'a> {
    /// The injector of `faults` (validated by the scenario loader).
    pub fn new(faults: &'a [FaultSpec]) -> Self {
        let slots = faults
            .iter()
            .map(|f| Slot {
                held: Vector6::zeros(),
                rng: SplitMix64::new(f.seed ^ 0x5eed_0f00_d5ca_1ab1),
            })
            .collect();
        Self {
            faults,
            slots,
            counts: InjectionCounts::default(),
        }
    }

    /// Whether there is anything to inject.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// Applies the sensor faults active at `t` to the wrench the controller sees.
    pub fn sensor(&mut self, t: f64, seen: &mut Vector6<f64>) {
        for (f, slot) in self.faults.iter().zip(self.slots.iter_mut()) {
            let on = active(f, t);
            match f.kind.as_str() {
                "sensor-dropout" if f.mode.as_deref() == Some("stale") => {
                    if on {
                        *seen = slot.held;
                        self.counts.stale_ticks += 1;
                    } else {
                        slot.held = *seen;
                    }
                }
                "sensor-dropout" if on => {
                    *seen = Vector6::from_element(f64::NAN);
                    self.counts.nan_ticks += 1;
                }
                "sensor-spike" if on => {
                    if let Some(w) = &f.wrench {
                        *seen += Vector6::from_column_slice(w);
                        self.counts.spike_ticks += 1;
                    }
                }
                "sensor-noise" if on => {
                    let std = f.noise_std.unwrap_or([0.0; 6]);
                    let rate = f.drift_rate.unwrap_or([0.0; 6]);
                    for i in 0..6 {
                        let n = if std[i] > 0.0 { slot.rng.normal() } else { 0.0 };
                        seen[i] += std[i] * n + rate[i] * (t - f.start);
                    }
                    self.counts.noise_ticks += 1;
                }
                _ => {}
            }
        }
    }

    /// The set-point offset of the jumps that happened by `t` \[m\].
    pub fn setpoint_offset(&self, t: f64) -> Vector3<f64> {
        self.faults
            .iter()
            .filter(|f| f.kind == "setpoint-jump" && active(f, t))
            .filter_map(|f| f.offset.map(Vector3::from))
            .sum()
    }

    /// Whether the environment is there at `t` (no `contact-loss` active); counts the ticks
    /// without it.
    pub fn environment_present(&mut self, t: f64) -> bool {
        let removed = self
            .faults
            .iter()
            .any(|f| f.kind == "contact-loss" && active(f, t));
        if removed {
            self.counts.contact_removed_ticks += 1;
        }
        !removed
    }

    /// How often each kind acted so far.
    pub fn counts(&self) -> InjectionCounts {
        self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(kind: &str) -> FaultSpec {
        FaultSpec {
            kind: kind.into(),
            start: 1.0,
            duration: Some(0.5),
            mode: None,
            wrench: None,
            noise_std: None,
            drift_rate: None,
            seed: 0,
            offset: None,
        }
    }

    #[test]
    fn stale_dropout_holds_the_last_sample_before_start() {
        let f = [FaultSpec {
            mode: Some("stale".into()),
            ..fault("sensor-dropout")
        }];
        let mut inj = Injector::new(&f);
        let mut w = Vector6::from_element(3.0);
        inj.sensor(0.999, &mut w);
        assert_eq!(w, Vector6::from_element(3.0));
        let mut w = Vector6::from_element(7.0);
        inj.sensor(1.2, &mut w);
        assert_eq!(
            w,
            Vector6::from_element(3.0),
            "frozen at the value before start"
        );
        let mut w = Vector6::from_element(7.0);
        inj.sensor(1.5, &mut w);
        assert_eq!(w, Vector6::from_element(7.0), "the interval is half-open");
        assert_eq!(inj.counts().stale_ticks, 1);
    }

    #[test]
    fn nan_dropout_spike_and_jump_act_only_inside_their_interval() {
        let f = [
            FaultSpec {
                mode: Some("nan".into()),
                ..fault("sensor-dropout")
            },
            FaultSpec {
                start: 2.0,
                duration: Some(0.001),
                wrench: Some([0.0, 0.0, 1000.0, 0.0, 0.0, 0.0]),
                ..fault("sensor-spike")
            },
            FaultSpec {
                start: 3.0,
                duration: None,
                offset: Some([0.0, 0.1, 0.0]),
                ..fault("setpoint-jump")
            },
        ];
        let mut inj = Injector::new(&f);
        let mut w = Vector6::zeros();
        inj.sensor(1.1, &mut w);
        assert!(w.iter().all(|v| v.is_nan()));
        let mut w = Vector6::zeros();
        inj.sensor(2.0005, &mut w);
        assert_eq!(w[2], 1000.0);
        let mut w = Vector6::zeros();
        inj.sensor(2.002, &mut w);
        assert_eq!(w, Vector6::zeros());
        assert_eq!(inj.setpoint_offset(2.9), Vector3::zeros());
        assert_eq!(inj.setpoint_offset(100.0), Vector3::new(0.0, 0.1, 0.0));
    }

    #[test]
    fn noise_has_the_requested_moments_and_is_reproducible() {
        let f = [FaultSpec {
            start: 0.0,
            duration: None,
            noise_std: Some([2.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            drift_rate: Some([0.0, 0.5, 0.0, 0.0, 0.0, 0.0]),
            seed: 7,
            ..fault("sensor-noise")
        }];
        let n = 20_000;
        let draw = || {
            let mut inj = Injector::new(&f);
            (0..n)
                .map(|k| {
                    let mut w = Vector6::zeros();
                    inj.sensor(k as f64 * 1e-3, &mut w);
                    w
                })
                .collect::<Vec<_>>()
        };
        let a = draw();
        assert_eq!(a, draw(), "same seed, same noise");
        let mean = a.iter().map(|w| w[0]).sum::<f64>() / n as f64;
        let var = a.iter().map(|w| (w[0] - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard errors: σ/√n = 0.014 for the mean, σ²·√(2/n) = 0.04 for the variance.
        assert!(mean.abs() < 0.06, "mean {mean}");
        assert!((var - 4.0).abs() < 0.2, "variance {var}");
        // The drift is exact: 0.5 N/s after 10 s.
        assert!((a[10_000][1] - 5.0).abs() < 1e-12);
        assert_eq!(a[10_000][2], 0.0);
    }

    #[test]
    fn contact_loss_removes_the_environment_for_its_interval() {
        let f = [fault("contact-loss")];
        let mut inj = Injector::new(&f);
        assert!(inj.environment_present(0.9));
        assert!(!inj.environment_present(1.0));
        assert!(inj.environment_present(1.5));
        assert_eq!(inj.counts().contact_removed_ticks, 1);
    }
}
