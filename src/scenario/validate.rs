//! Semantic checks of a scenario file: every refusal names the field by its path.

use super::schema::{DisturbanceSpec, EnvironmentSpec, PhaseSpec, ScenarioFile, TankSpec};

/// A semantic error: the field's path and what is wrong.
pub(crate) type Refusal = (String, String);

/// `v` as a message shows it: plain decimals between 1e-4 and 1e6, otherwise scientific
/// notation (so `1e-300` prints as `1e-300`, not as 300 digits).
pub fn compact(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn finite(field: &str, v: f64) -> Result<f64, Refusal> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err((field.into(), format!("must be finite (got {})", compact(v))))
    }
}

fn positive(field: &str, v: f64) -> Result<f64, Refusal> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err((field.into(), format!("must be > 0 (got {})", compact(v))))
    }
}

fn non_negative(field: &str, v: f64) -> Result<f64, Refusal> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err((field.into(), format!("must be >= 0 (got {})", compact(v))))
    }
}

fn all(
    field: &str,
    vs: &[f64],
    check: fn(&str, f64) -> Result<f64, Refusal>,
) -> Result<(), Refusal> {
    for (i, &v) in vs.iter().enumerate() {
        check(&format!("{field}[{i}]"), v)?;
    }
    Ok(())
}

/// The `[tank]` table (or a variant's): limits, the reading below `T_l`, the release, the
/// reservation's bounds and the initial energy. `T(0) < T_l` only under `detach =
/// "paper-fig4"` (a tank that starts detached, `phorce_tanks::Detach`), `0 < T(0) <= T^u`.
fn tank(f: &str, t: &TankSpec) -> Result<(), Refusal> {
    let lower = positive(&format!("{f}.lower_limit"), t.lower_limit)?;
    let upper = positive(&format!("{f}.upper_limit"), t.upper_limit)?;
    if upper <= lower {
        return Err((
            format!("{f}.upper_limit"),
            format!(
                "must be > {f}.lower_limit = {} (got {})",
                compact(lower),
                compact(upper)
            ),
        ));
    }
    positive(&format!("{f}.max_joint_speed"), t.max_joint_speed)?;
    if let Some(a) = t.max_joint_acceleration {
        positive(&format!("{f}.max_joint_acceleration"), a)?;
    }
    one_of(&format!("{f}.detach"), &t.detach, &["eq12", "paper-fig4"])?;
    one_of(
        &format!("{f}.release"),
        &t.release,
        &["graded", "hard-switch"],
    )?;
    match (t.initial_energy, &t.initial_from_task_energy) {
        (Some(_), Some(_)) => Err((
            format!("{f}.initial_energy"),
            format!("and {f}.initial_from_task_energy are exclusive"),
        )),
        (Some(e), None) => {
            finite(&format!("{f}.initial_energy"), e)?;
            if e > upper || e <= 0.0 {
                return Err((
                    format!("{f}.initial_energy"),
                    format!(
                        "must be in (0, {f}.upper_limit = {}] (got {})",
                        compact(upper),
                        compact(e)
                    ),
                ));
            }
            if e < lower && t.detach != "paper-fig4" {
                return Err((
                    format!("{f}.initial_energy"),
                    format!(
                        "must be >= {f}.lower_limit = {} (got {}): T(0) < T_l is allowed \
                         only with {f}.detach = \"paper-fig4\" (a tank that starts detached)",
                        compact(lower),
                        compact(e)
                    ),
                ));
            }
            Ok(())
        }
        (None, Some(m)) => one_of(
            &format!("{f}.initial_from_task_energy"),
            m,
            &["paper-eq25", "physical"],
        ),
        (None, None) => Err((
            format!("{f}.initial_energy"),
            format!("is required (or {f}.initial_from_task_energy)"),
        )),
    }
}

fn one_of(field: &str, v: &str, allowed: &[&str]) -> Result<(), Refusal> {
    if allowed.contains(&v) {
        Ok(())
    } else {
        Err((
            field.into(),
            format!("must be one of {} (got \"{v}\")", allowed.join(", ")),
        ))
    }
}

/// The controller variants a scenario may name.
pub const VARIANTS: &[&str] = &["impedance", "force", "unified-no-tank", "unified"];

fn environment(prefix: &str, e: &EnvironmentSpec) -> Result<(), Refusal> {
    one_of(
        &format!("{prefix}.kind"),
        &e.kind,
        &["wall", "table", "free"],
    )?;
    finite(&format!("{prefix}.height"), e.height)?;
    if e.kind != "free" {
        positive(&format!("{prefix}.stiffness"), e.stiffness)?;
    }
    non_negative(&format!("{prefix}.damping"), e.damping)?;
    non_negative(&format!("{prefix}.friction_coulomb"), e.friction_coulomb)?;
    non_negative(&format!("{prefix}.friction_viscous"), e.friction_viscous)?;
    positive(
        &format!("{prefix}.friction_smoothing"),
        e.friction_smoothing,
    )?;
    match (e.kind.as_str(), e.edge_x, e.edge_radius) {
        ("table", Some(x), r) => {
            finite(&format!("{prefix}.edge_x"), x)?;
            positive(&format!("{prefix}.edge_radius"), r.unwrap_or(0.01))?;
        }
        ("table", None, _) => {
            return Err((format!("{prefix}.edge_x"), "is required for a table".into()));
        }
        (_, Some(_), _) => {
            return Err((format!("{prefix}.edge_x"), "is only for a table".into()));
        }
        _ => {}
    }
    Ok(())
}

fn disturbances(prefix: &str, ds: &[DisturbanceSpec]) -> Result<(), Refusal> {
    for (i, d) in ds.iter().enumerate() {
        non_negative(&format!("{prefix}[{i}].start"), d.start)?;
        positive(&format!("{prefix}[{i}].duration"), d.duration)?;
        all(&format!("{prefix}[{i}].force"), &d.force, finite)?;
    }
    Ok(())
}

fn phases(prefix: &str, ps: &[PhaseSpec]) -> Result<(), Refusal> {
    if ps.is_empty() {
        return Err((prefix.into(), "must list at least one phase".into()));
    }
    for (i, p) in ps.iter().enumerate() {
        let f = format!("{prefix}[{i}]");
        positive(&format!("{f}.duration"), p.duration)?;
        let motions = [
            p.setpoint_to.is_some(),
            p.setpoint_velocity.is_some(),
            p.circle.is_some(),
        ];
        if motions.iter().filter(|m| **m).count() > 1 {
            return Err((
                f,
                "may set only one of setpoint_to, setpoint_velocity, circle".into(),
            ));
        }
        if let Some(t) = &p.setpoint_to {
            all(&format!("{f}.setpoint_to"), t, finite)?;
        }
        if let Some(v) = &p.setpoint_velocity {
            all(&format!("{f}.setpoint_velocity"), v, finite)?;
        }
        if let Some(c) = &p.circle {
            positive(&format!("{f}.circle.radius"), c.radius)?;
            positive(&format!("{f}.circle.period"), c.period)?;
        }
    }
    let total: f64 = ps.iter().map(|p| p.duration).sum();
    if !total.is_finite() {
        return Err((
            prefix.into(),
            format!("must add up to a finite duration (got {total})"),
        ));
    }
    Ok(())
}

/// The fault kinds a `[[faults]]` entry may name.
pub const FAULT_KINDS: &[&str] = &[
    "sensor-dropout",
    "sensor-spike",
    "sensor-noise",
    "setpoint-jump",
    "contact-loss",
];

/// `[[faults]]` and `[safety]`: each fault names a known kind, has exactly the keys its kind
/// reads, and lies within the schedule.
fn faults(s: &ScenarioFile) -> Result<(), Refusal> {
    let end = s.duration();
    for (i, f) in s.faults.iter().enumerate() {
        let p = format!("faults[{i}]");
        one_of(&format!("{p}.kind"), &f.kind, FAULT_KINDS)?;
        let start = non_negative(&format!("{p}.start"), f.start)?;
        if start >= end {
            return Err((
                format!("{p}.start"),
                format!(
                    "must be before the end of the phases at {} s (got {})",
                    compact(end),
                    compact(start)
                ),
            ));
        }
        if let Some(d) = f.duration {
            positive(&format!("{p}.duration"), d)?;
        }
        let keys: [(&str, bool); 6] = [
            ("mode", f.mode.is_some()),
            ("wrench", f.wrench.is_some()),
            ("noise_std", f.noise_std.is_some()),
            ("drift_rate", f.drift_rate.is_some()),
            ("offset", f.offset.is_some()),
            ("seed", f.seed != 0),
        ];
        let reads: &[&str] = match f.kind.as_str() {
            "sensor-dropout" => &["mode"],
            "sensor-spike" => &["wrench"],
            "sensor-noise" => &["noise_std", "drift_rate", "seed"],
            "setpoint-jump" => &["offset"],
            _ => &[],
        };
        for (key, present) in keys {
            if present && !reads.contains(&key) {
                return Err((
                    format!("{p}.{key}"),
                    format!("is not read by kind \"{}\" (remove it)", f.kind),
                ));
            }
        }
        match f.kind.as_str() {
            "sensor-dropout" => match &f.mode {
                Some(m) => one_of(&format!("{p}.mode"), m, &["nan", "stale"])?,
                None => {
                    return Err((
                        format!("{p}.mode"),
                        "is required for kind \"sensor-dropout\" (\"nan\" or \"stale\")".into(),
                    ));
                }
            },
            "sensor-spike" => match &f.wrench {
                Some(w) => all(&format!("{p}.wrench"), w, finite)?,
                None => {
                    return Err((
                        format!("{p}.wrench"),
                        "is required for kind \"sensor-spike\"".into(),
                    ));
                }
            },
            "sensor-noise" => {
                if f.noise_std.is_none() && f.drift_rate.is_none() {
                    return Err((
                        format!("{p}.noise_std"),
                        "or drift_rate is required for kind \"sensor-noise\"".into(),
                    ));
                }
                if let Some(n) = &f.noise_std {
                    all(&format!("{p}.noise_std"), n, non_negative)?;
                }
                if let Some(d) = &f.drift_rate {
                    all(&format!("{p}.drift_rate"), d, finite)?;
                }
            }
            "setpoint-jump" => match &f.offset {
                Some(o) => all(&format!("{p}.offset"), o, finite)?,
                None => {
                    return Err((
                        format!("{p}.offset"),
                        "is required for kind \"setpoint-jump\"".into(),
                    ));
                }
            },
            _ => {}
        }
    }
    if let Some(sf) = &s.safety {
        if sf.fault.is_empty() {
            return Err(("safety.fault".into(), "must not be empty".into()));
        }
        let start = non_negative("safety.start", sf.start)?;
        if start >= end {
            return Err((
                "safety.start".into(),
                format!(
                    "must be before the end of the phases at {} s (got {})",
                    compact(end),
                    compact(start)
                ),
            ));
        }
        positive("safety.bound_m", sf.bound_m)?;
    }
    Ok(())
}

/// The longest simulated run a scenario may ask for \[s\] (about 11.6 days): beyond it the tick
/// counts stop being exact in `f64` arithmetic long before memory runs out.
pub const MAX_DURATION_S: f64 = 1e6;
/// The most rows a run may record (`duration × record_rate_hz`): 10⁷ rows of the runner's
/// 54 columns are 4.3 GB.
pub const MAX_RECORDED_ROWS: f64 = 1e7;

/// The slowest controller rate a scenario may ask for \[Hz\].
pub const MIN_RATE_HZ: f64 = 1.0;
/// The fastest controller rate a scenario may ask for \[Hz\] (the paper's is 1 kHz).
pub const MAX_RATE_HZ: f64 = 1e6;

/// The most physics steps one controller period may take (`period / physics_step`): at the
/// scenarios' 20 per period a run advances ~1 simulated second per wall second on this
/// machine; 10⁴ per period is 500 times slower, and beyond it a run looks hung (a
/// `physics_step = 1e-12` asks for 10⁹ per period).
pub const MAX_SUBSTEPS_PER_PERIOD: f64 = 1e4;
/// The most physics steps one run may take (`duration / physics_step`): about ten hours at
/// the ~36 µs per RK4 step of the flexible LWR-III measured here (`paper-sim-a`, 8·10⁴ steps
/// in 2.9 s on 2 shared cores).
pub const MAX_PHYSICS_STEPS_PER_RUN: f64 = 1e9;

/// A run of `duration` seconds at physics step `h` recorded at `record_hz` must fit the
/// limits above.
fn run_size(prefix: &str, duration: f64, h: f64, record_hz: f64) -> Result<(), Refusal> {
    if duration > MAX_DURATION_S {
        return Err((
            prefix.into(),
            format!(
                "must add up to at most {} s of simulated time (got {} s)",
                compact(MAX_DURATION_S),
                compact(duration)
            ),
        ));
    }
    let rows = duration * record_hz;
    if rows > MAX_RECORDED_ROWS {
        return Err((
            "simulation.record_rate_hz".into(),
            format!(
                "records {rows:.3e} rows over the {} s of {prefix}, more than \
                 {MAX_RECORDED_ROWS:.0e}: lower it",
                compact(duration)
            ),
        ));
    }
    let steps = duration / h;
    if steps > MAX_PHYSICS_STEPS_PER_RUN {
        return Err((
            "simulation.physics_step".into(),
            format!(
                "= {} s takes {steps:.3e} physics steps over the {} s of {prefix}, more than \
                 the {MAX_PHYSICS_STEPS_PER_RUN:.0e} a run may take (about ten hours): use a \
                 larger step (simulation.integrator = \"imex\" is stable at 1e-3 s) or a \
                 shorter schedule",
                compact(h),
                compact(duration)
            ),
        ));
    }
    Ok(())
}

/// Checks every field of `s`.
pub(crate) fn scenario(s: &ScenarioFile) -> Result<(), Refusal> {
    if s.name.is_empty()
        || !s
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err((
            "name".into(),
            format!(
                "must be non-empty, letters, digits, '-' or '_' (got \"{}\")",
                s.name
            ),
        ));
    }
    // The robot's files (model, frame, joint count, joint data) are checked when they are
    // read (`super::robot`), after these checks.
    all("robot.q0_deg", &s.robot.q0_deg, finite)?;

    let c = &s.controller;
    one_of("controller.variant", &c.variant, VARIANTS)?;
    let rate = positive("controller.rate_hz", c.rate_hz)?;
    if !(MIN_RATE_HZ..=MAX_RATE_HZ).contains(&rate) {
        return Err((
            "controller.rate_hz".into(),
            format!(
                "must be between {} and {} Hz, the rates of sampled robot controllers (got {})",
                compact(MIN_RATE_HZ),
                compact(MAX_RATE_HZ),
                compact(rate)
            ),
        ));
    }
    all(
        "controller.translational_stiffness",
        &c.translational_stiffness,
        positive,
    )?;
    all(
        "controller.rotational_stiffness",
        &c.rotational_stiffness,
        positive,
    )?;
    one_of("controller.damping", &c.damping, &["critical", "constant"])?;
    non_negative("controller.damping_ratio", c.damping_ratio)?;
    match (c.damping.as_str(), &c.damping_diagonal) {
        ("constant", Some(d)) => all("controller.damping_diagonal", d, non_negative)?,
        ("constant", None) => {
            return Err((
                "controller.damping_diagonal".into(),
                "is required when controller.damping = \"constant\"".into(),
            ));
        }
        _ => {}
    }
    non_negative("controller.force.kp", c.force.kp)?;
    non_negative("controller.force.kd", c.force.kd)?;
    non_negative("controller.force.ki", c.force.ki)?;
    positive("controller.force.integral_limit", c.force.integral_limit)?;
    positive(
        "controller.force.derivative_cutoff_hz",
        c.force.derivative_cutoff_hz,
    )?;
    if let Some(ns) = &c.null_space {
        non_negative("controller.null_space.stiffness", ns.stiffness)?;
        non_negative("controller.null_space.damping", ns.damping)?;
    }
    if let Some(sh) = &c.shaping {
        positive("controller.shaping.d_max", sh.d_max)?;
        positive("controller.shaping.phi_max", sh.phi_max)?;
        if sh.phi_max > std::f64::consts::PI {
            return Err((
                "controller.shaping.phi_max".into(),
                format!("must be <= pi (got {})", compact(sh.phi_max)),
            ));
        }
    }

    tank("tank", &s.tank)?;

    environment("environment", &s.environment)?;
    if let Some(f) = s.sensor.lowpass_hz {
        positive("sensor.lowpass_hz", f)?;
    }
    all("task.desired_force", &s.task.desired_force, finite)?;
    non_negative("task.force_ramp", s.task.force_ramp)?;
    if let Some(p) = &s.task.initial_setpoint {
        all("task.initial_setpoint", p, finite)?;
    }

    let h = positive("simulation.physics_step", s.simulation.physics_step)?;
    let period = 1.0 / rate;
    let ratio = period / h;
    // `!is_finite`: a step so small that the count overflows makes the test below `NaN`.
    if ratio.is_finite() && ratio > MAX_SUBSTEPS_PER_PERIOD {
        return Err((
            "simulation.physics_step".into(),
            format!(
                "= {} s takes {ratio:.3e} physics steps per controller period (1/controller.rate_hz \
                 = {} s), more than the {MAX_SUBSTEPS_PER_PERIOD:.0e} allowed: the run would \
                 look hung; use a step of at least {} s",
                compact(h),
                compact(period),
                compact(period / MAX_SUBSTEPS_PER_PERIOD)
            ),
        ));
    }
    if !ratio.is_finite() || (ratio - ratio.round()).abs() > 1e-9 * ratio || ratio.round() < 1.0 {
        return Err((
            "simulation.physics_step".into(),
            format!(
                "must divide the controller period 1/controller.rate_hz = {} s (got {})",
                compact(period),
                compact(h)
            ),
        ));
    }
    let rec = positive("simulation.record_rate_hz", s.simulation.record_rate_hz)?;
    let every = rate / rec;
    if !every.is_finite() || (every - every.round()).abs() > 1e-9 * every || every.round() < 1.0 {
        return Err((
            "simulation.record_rate_hz".into(),
            format!(
                "must divide controller.rate_hz = {} (got {})",
                compact(rate),
                compact(rec)
            ),
        ));
    }
    one_of(
        "simulation.step_policy",
        &s.simulation.step_policy,
        &["subdivide", "refuse"],
    )?;
    phases("phases", &s.phases)?;
    run_size("phases", s.duration(), h, rec)?;
    faults(s)?;
    disturbances("disturbances", &s.disturbances)?;
    for (i, v) in s.variants.iter().enumerate() {
        if v.name.is_empty() || v.name.contains('/') {
            return Err((
                format!("variants[{i}].name"),
                "must be non-empty without '/'".into(),
            ));
        }
        if let Some(t) = v.settle_with_impedance {
            positive(&format!("variants[{i}].settle_with_impedance"), t)?;
        }
        if let Some(m) = &v.initial_from_task_energy {
            one_of(
                &format!("variants[{i}].initial_from_task_energy"),
                m,
                &["paper-eq25", "physical"],
            )?;
        }
        if let Some(t) = &v.tank {
            tank(&format!("variants[{i}].tank"), t)?;
        }
    }
    if let Some(m) = &s.matrix {
        if m.controllers.is_empty() {
            return Err(("matrix.controllers".into(), "must not be empty".into()));
        }
        for (i, v) in m.controllers.iter().enumerate() {
            one_of(&format!("matrix.controllers[{i}]"), v, VARIANTS)?;
        }
        for (i, sit) in m.situations.iter().enumerate() {
            let f = format!("matrix.situations[{i}]");
            environment(&format!("{f}.environment"), &sit.environment)?;
            phases(&format!("{f}.phases"), &sit.phases)?;
            let d: f64 = sit.phases.iter().map(|p| p.duration).sum();
            run_size(&format!("{f}.phases"), d, h, rec)?;
            disturbances(&format!("{f}.disturbances"), &sit.disturbances)?;
            if let Some(p) = &sit.initial_setpoint {
                all(&format!("{f}.initial_setpoint"), p, finite)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::scenario::ScenarioFile;

    const B: &str = include_str!("../../scenarios/paper-sim-b.toml");

    fn load(text: &str) -> Result<ScenarioFile, String> {
        ScenarioFile::from_toml_str(text, "b.toml").map_err(|e| e.to_string())
    }

    #[test]
    fn a_start_below_the_lower_limit_needs_the_detach_reading() {
        // paper-sim-b as shipped: T(0) = 1e-3 J < T_l = 1 J under detach = "paper-fig4".
        assert!(load(B).is_ok());
        let eq12 = B.replace("detach = \"paper-fig4\"", "detach = \"eq12\"");
        let err = load(&eq12).unwrap_err();
        assert!(err.contains("tank.initial_energy"), "{err}");
        assert!(
            err.contains("T(0) < T_l is allowed only with tank.detach"),
            "{err}"
        );
        // The default reading is eq12: removing the line refuses the same.
        let default = B.replace("detach = \"paper-fig4\"", "");
        assert!(load(&default).unwrap_err().contains("paper-fig4"));
        // A variant's [tank] is held to the same rule, with its own field name.
        let v = B.replace(
            "lower_limit = 1.0, upper_limit = 20.0, max_joint_acceleration = 1000.0, initial_energy = 1.0 }\n\n[[variants]]",
            "lower_limit = 1.0, upper_limit = 20.0, initial_energy = 0.5 }\n\n[[variants]]",
        );
        assert_ne!(v, B);
        let err = load(&v).unwrap_err();
        assert!(err.contains("variants[0].tank.initial_energy"), "{err}");
        // Unknown names and a zero T(0) are refused under either reading.
        let bad = B.replace("detach = \"paper-fig4\"", "detach = \"fig4\"");
        assert!(load(&bad).unwrap_err().contains("tank.detach"));
        let zero = B.replace("initial_energy = 1e-3 ", "initial_energy = 0.0 ");
        assert_ne!(zero, B);
        assert!(load(&zero).unwrap_err().contains("(0, tank.upper_limit"));
        let rel = B.replace("[tank]\n", "[tank]\nrelease = \"soft\"\n");
        assert!(load(&rel).unwrap_err().contains("tank.release"));
    }
}
