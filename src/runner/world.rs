//! The contact environment of a run, built from its `[environment]` table with
//! `phorce_dynamics::environment`: a horizontal [`Wall`] (outward normal `+z`), a [`Table`]
//! whose top covers `x ≤ edge_x` with a rounded edge beyond which contact is lost, either
//! with smooth Coulomb + viscous [`TangentialFriction`], or [`FreeSpace`].
//!
//! # Math
//! See the environment types: one-sided spring-damper normal law
//! `f = max(0, kδ + dδ̇) n`, `S = ½kδ²` (never pulls), friction
//! `f_t = −(μ|f_n| tanh(|v_t|/v_s) + c_v|v_t|) v̂_t`; each satisfies
//! `Ṡ = −wᵀẋ − diss`, `diss ≥ 0`.

use nalgebra::{Vector2, Vector3};
use phorce_dynamics::environment::{
    Environment, FreeSpace, Table, TableParams, TangentialFriction, Wall,
};

use crate::scenario::schema::EnvironmentSpec;

fn with_friction<E: Environment + 'static>(
    e: E,
    spec: &EnvironmentSpec,
) -> Result<Box<dyn Environment>, String> {
    if spec.friction_coulomb > 0.0 || spec.friction_viscous > 0.0 {
        let f = TangentialFriction::try_new(
            e,
            spec.friction_coulomb,
            spec.friction_smoothing,
            spec.friction_viscous,
        )
        .map_err(|e| e.to_string())?;
        Ok(Box::new(f))
    } else {
        Ok(Box::new(e))
    }
}

/// The environment described by a (validated) `[environment]` table.
///
/// # Errors
/// The environment's own validation message (the scenario validation catches these first).
pub fn build(spec: &EnvironmentSpec) -> Result<Box<dyn Environment>, String> {
    match spec.kind.as_str() {
        "wall" => {
            let w = Wall::try_new(
                Vector3::new(0.0, 0.0, spec.height),
                Vector3::z(),
                spec.stiffness,
                spec.damping,
            )
            .map_err(|e| e.to_string())?;
            with_friction(w, spec)
        }
        "table" => {
            let t = Table::try_new(TableParams {
                height: spec.height,
                edge_point: Vector2::new(spec.edge_x.unwrap_or(0.0), 0.0),
                inward: Vector2::new(-1.0, 0.0),
                stiffness: spec.stiffness,
                damping: spec.damping,
                edge_radius: spec.edge_radius.unwrap_or(0.01),
            })
            .map_err(|e| e.to_string())?;
            with_friction(t, spec)
        }
        _ => Ok(Box::new(FreeSpace)),
    }
}
