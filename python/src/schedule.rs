//! `phorce.Schedule`: the runner's phase schedule (set-point and desired wrench over time),
//! for a loop that Python closes around another simulator (MuJoCo).

use nalgebra::Vector3;
use numpy::PyArray1;
use phorce::runner::schedule::Schedule as RustSchedule;
use phorce::scenario::schema::PhaseSpec;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::array::{read_into, vector};
use crate::controller::load_scenario;
use crate::errors::{bad_input, guard};

/// The phase schedule of phorce's runner (`src/runner/schedule.rs`): each phase moves the
/// impedance set-point from where the previous one ended (a cosine blend to `setpoint_to`, a
/// constant `setpoint_velocity`, a `circle` in the x-y plane through the start, or a hold),
/// and a phase with `force` closes the force loop with `F_d` ramped over `force_ramp` s.
#[pyclass(module = "phorce._native")]
pub struct Schedule {
    inner: RustSchedule,
}

#[pymethods]
impl Schedule {
    /// A schedule of `phases` (a list of dicts with the keys of a scenario's `[[phases]]`:
    /// `name`, `duration`, `force`, `setpoint_to`, `setpoint_velocity`, `circle` =
    /// `{"radius", "period"}`) starting at the set-point `start` (3,), with the desired
    /// wrench `F_ext = desired_force` (3,) [N] in the force phases.
    #[new]
    #[pyo3(signature = (phases, start, desired_force, force_ramp=0.0))]
    fn new(
        py: Python<'_>,
        phases: &Bound<'_, PyAny>,
        start: &Bound<'_, PyAny>,
        desired_force: &Bound<'_, PyAny>,
        force_ramp: f64,
    ) -> PyResult<Self> {
        guard(|| {
            let text: String = py
                .import("json")?
                .call_method1("dumps", (phases,))
                .map_err(|e| bad_input(format!("phases must be a list of dicts: {e}")))?
                .extract()?;
            let specs: Vec<PhaseSpec> =
                serde_json::from_str(&text).map_err(|e| bad_input(format!("phases: {e}")))?;
            for p in &specs {
                if !(p.duration.is_finite() && p.duration > 0.0) {
                    return Err(bad_input(format!(
                        "phase `{}`: duration must be > 0 (got {})",
                        p.name, p.duration
                    )));
                }
            }
            Self::build(&specs, start, desired_force, force_ramp)
        })
    }

    /// The schedule of a scenario (file or shipped name), starting at `start` (3,).
    #[staticmethod]
    fn from_scenario(scenario: &str, start: &Bound<'_, PyAny>) -> PyResult<Self> {
        guard(|| {
            let s = load_scenario(scenario)?;
            let f = pyo3::types::PyList::new(start.py(), s.task.desired_force)?;
            Self::build(&s.phases, start, f.as_any(), s.task.force_ramp)
        })
    }

    /// The total duration [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// The phase names, in order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names().map(str::to_owned).collect()
    }

    /// `(start, end, force)` of phase `i`.
    fn span(&self, i: usize) -> PyResult<(f64, f64, bool)> {
        if i >= self.inner.len() {
            return Err(bad_input(format!(
                "phase index {i} out of range (the schedule has {} phases)",
                self.inner.len()
            )));
        }
        Ok(self.inner.span(i))
    }

    /// The reference at time `t` [s]: `phase` (index), `setpoint` (3,), `force` (whether the
    /// force loop is closed), `wrench` `F_d` (6,) and `wrench_rate` (6,).
    fn at<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyDict>> {
        let r = self.inner.at(t);
        let d = PyDict::new(py);
        d.set_item("phase", r.phase)?;
        d.set_item("setpoint", vector(py, r.setpoint.as_slice()))?;
        d.set_item("force", r.force)?;
        d.set_item("wrench", vector(py, r.wrench.as_slice()))?;
        d.set_item("wrench_rate", vector(py, r.wrench_rate.as_slice()))?;
        Ok(d)
    }

    /// The set-point (3,) at time `t` [s].
    fn setpoint<'py>(&self, py: Python<'py>, t: f64) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.inner.at(t).setpoint.as_slice())
    }
}

impl Schedule {
    fn build(
        specs: &[PhaseSpec],
        start: &Bound<'_, PyAny>,
        desired_force: &Bound<'_, PyAny>,
        force_ramp: f64,
    ) -> PyResult<Self> {
        if specs.is_empty() {
            return Err(bad_input("a schedule needs at least one phase"));
        }
        let mut p0 = [0.0; 3];
        read_into(start, "start", "3", &mut p0)?;
        let mut f = [0.0; 3];
        read_into(desired_force, "desired_force", "3", &mut f)?;
        if !(force_ramp.is_finite() && force_ramp >= 0.0) {
            return Err(bad_input(format!(
                "force_ramp must be >= 0 (got {force_ramp})"
            )));
        }
        Ok(Self {
            inner: RustSchedule::new(specs, Vector3::from(p0), Vector3::from(f), force_ramp),
        })
    }
}
