//! NumPy arrays in and out: reading into caller-owned buffers with checked shapes and
//! finite values, writing nalgebra vectors and matrices out as `float64` arrays.

use nalgebra::{Dim, Matrix, RawStorage};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::errors::bad_input;

/// A 1-D `float64` NumPy array owned by Python.
pub type Array1<'py> = Bound<'py, PyArray1<f64>>;

/// A 2-D `float64` NumPy array owned by Python.
pub type ArrayOf2<'py> = Bound<'py, PyArray2<f64>>;

/// Copies the 1-D array-like `obj` (a `float64` NumPy array without conversion, anything
/// `numpy.asarray` takes otherwise) into `out`.
///
/// # Errors
/// `BadInputError` naming the argument: not a 1-D array, wrong length (the message of
/// `phorce model --samples`, `wrong size for q: expected nq = 7, got 6`), a NaN or an
/// infinity (with its index).
pub fn read_into(
    obj: &Bound<'_, PyAny>,
    name: &str,
    dimension: &str,
    out: &mut [f64],
) -> PyResult<()> {
    read(obj, name, dimension, out, true)
}

/// As [`read_into`], but NaN and infinities are copied, not refused: for the controller's
/// measurement, whose bad values the controller handles on its documented safe path.
///
/// # Errors
/// `BadInputError` for a wrong shape or length.
pub fn read_into_raw(
    obj: &Bound<'_, PyAny>,
    name: &str,
    dimension: &str,
    out: &mut [f64],
) -> PyResult<()> {
    read(obj, name, dimension, out, false)
}

fn read(
    obj: &Bound<'_, PyAny>,
    name: &str,
    dimension: &str,
    out: &mut [f64],
    finite: bool,
) -> PyResult<()> {
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        if let Ok(s) = a.as_slice() {
            return copy_checked(s.iter().copied(), s.len(), name, dimension, out, finite);
        }
        let v = a.as_array();
        return copy_checked(v.iter().copied(), v.len(), name, dimension, out, finite);
    }
    let py = obj.py();
    let converted = py
        .import("numpy")?
        .call_method1("asarray", (obj, "float64"))
        .map_err(|e| {
            bad_input(format!(
                "{name} must be an array of {} numbers: {e}",
                out.len()
            ))
        })?;
    let shape: Vec<usize> = converted.getattr("shape")?.extract()?;
    if shape.len() != 1 {
        return Err(bad_input(format!(
            "wrong shape for {name}: expected a 1-D array of {}, got shape {:?}",
            if dimension.chars().all(|c| c.is_ascii_digit()) {
                dimension.to_owned()
            } else {
                format!("{dimension} = {}", out.len())
            },
            shape
        )));
    }
    let a = converted.extract::<PyReadonlyArray1<'_, f64>>()?;
    let v = a.as_array();
    copy_checked(v.iter().copied(), v.len(), name, dimension, out, finite)
}

fn copy_checked(
    values: impl Iterator<Item = f64>,
    len: usize,
    name: &str,
    dimension: &str,
    out: &mut [f64],
    finite: bool,
) -> PyResult<()> {
    if len != out.len() {
        // `dimension` names a model dimension (`nq`, `nv`) or is the fixed size itself.
        let expected = if dimension.chars().all(|c| c.is_ascii_digit()) {
            dimension.to_owned()
        } else {
            format!("{dimension} = {}", out.len())
        };
        return Err(bad_input(format!(
            "wrong size for {name}: expected {expected}, got {len}"
        )));
    }
    for (i, (o, x)) in out.iter_mut().zip(values).enumerate() {
        if finite && !x.is_finite() {
            return Err(bad_input(format!("{name}[{i}] is not finite ({x})")));
        }
        *o = x;
    }
    Ok(())
}

/// A 1-D `float64` array with the entries of `v`.
pub fn vector<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A 2-D `float64` array (C order) with the entries of the nalgebra matrix `m`.
pub fn matrix<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(r, c)| m[(r, c)]).into_pyarray(py)
}

/// Writes `v` into the writable 1-D `float64` array `out` of the same length.
///
/// # Errors
/// `BadInputError` for a read-only, non-contiguous or wrongly sized `out`.
pub fn write_out(out: &Bound<'_, PyArray1<f64>>, v: &[f64]) -> PyResult<()> {
    if out.len() != v.len() {
        return Err(bad_input(format!(
            "wrong size for out: expected {}, got {}",
            v.len(),
            out.len()
        )));
    }
    let mut rw = out
        .try_readwrite()
        .map_err(|e| bad_input(format!("out must be a writable float64 array: {e}")))?;
    let s = rw
        .as_slice_mut()
        .map_err(|e| bad_input(format!("out must be contiguous: {e}")))?;
    s.copy_from_slice(v);
    Ok(())
}
