//! Kinetic and potential energy.

use super::kinematics::{placements, velocities};
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::RobotModel;
use nalgebra::{DefaultAllocator, Dim, Storage, Vector};

/// Kinetic energy `T = Σ ½ v_iᵀ I_i v_i` (J), which equals `½ q̇ᵀ M(q) q̇`.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] for `q` or `v`.
///
/// # Allocation
///
/// None.
pub fn kinetic_energy<D, SQ, SV>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
    v: &Vector<f64, D, SV>,
) -> Result<f64, DynamicsError>
where
    D: Dim,
    SQ: Storage<f64, D>,
    SV: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    model.check("v", "nv", v.nrows())?;
    placements(model, data, q);
    Ok(kinetic_energy_from_placements(model, data, v))
}

/// [`kinetic_energy`] with the placements of its `q` already in `data` (a kinematics pass
/// at `q` just before: [`super::forward_kinematics`], a Jacobian's, a CRBA's): bit for bit
/// the same value, without the pass. Writes the body velocities.
///
/// # Panics
/// When `v` has not `nv` rows (checked by [`kinetic_energy`]; here a programmer's error).
///
/// # Allocation
///
/// None.
pub fn kinetic_energy_from_placements<D, SV>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    v: &Vector<f64, D, SV>,
) -> f64
where
    D: Dim,
    SV: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    velocities(model, data, v);
    model
        .bodies
        .iter()
        .zip(&data.v)
        .map(|(b, v)| b.inertia.kinetic_energy(v))
        .sum()
}

/// Gravitational potential energy `V = −Σ m_i g·c_i` (J), zero when every centre of mass is at
/// the world origin's height (for gravity along −z). Its gradient is
/// [`super::gravity`]'s `g(q)`.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] for `q`.
///
/// # Allocation
///
/// None.
pub fn potential_energy<D, SQ>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
) -> Result<f64, DynamicsError>
where
    D: Dim,
    SQ: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    placements(model, data, q);
    Ok(potential_energy_from_placements(model, data))
}

/// [`potential_energy`] with the placements of its `q` already in `data` (see
/// [`kinetic_energy_from_placements`]): bit for bit the same value, without the pass.
///
/// # Allocation
///
/// None.
pub fn potential_energy_from_placements<D>(model: &RobotModel<D>, data: &RobotData<D>) -> f64
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    model
        .bodies
        .iter()
        .zip(&data.o_m_i)
        .map(|(b, x)| -b.inertia.mass * model.gravity.dot(&x.transform_point(&b.inertia.com)))
        .sum()
}
