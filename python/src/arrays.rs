//! numpy arrays in and out: strict checks on the way in (dtype, dimension, contiguity, length),
//! each failure an `InputError` naming the argument.

use crate::InputError;
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2, PyArrayDescrMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// The numpy dtype name of an array, for messages.
fn dtype_name(a: &Bound<'_, PyUntypedArray>) -> String {
    a.dtype()
        .str()
        .map(|s| s.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// The array behind `obj` after the checks every input array gets: a numpy array of `ndim`
/// dimensions, C-contiguous, of dtype `T`.
fn checked<'py, T: numpy::Element>(
    name: &str,
    obj: &Bound<'py, PyAny>,
    ndim: usize,
    want: &str,
) -> PyResult<Bound<'py, PyUntypedArray>> {
    let Ok(a) = obj.cast::<PyUntypedArray>() else {
        return Err(InputError::new_err(format!(
            "{name}: expected a numpy array of {want}, got {}",
            obj.get_type()
                .name()
                .map(|s| s.to_string())
                .unwrap_or_else(|_| "?".into())
        )));
    };
    if a.ndim() != ndim {
        return Err(InputError::new_err(format!(
            "{name}: expected a {ndim}-dimensional array, got {} dimensions (shape {:?})",
            a.ndim(),
            a.shape()
        )));
    }
    if !a.dtype().is_equiv_to(&numpy::dtype::<T>(obj.py())) {
        return Err(InputError::new_err(format!(
            "{name}: dtype {} is not {want} (convert with np.asarray({name}, dtype=...))",
            dtype_name(a)
        )));
    }
    if !a.is_c_contiguous() {
        return Err(InputError::new_err(format!(
            "{name}: the array is not contiguous (a strided view); pass np.ascontiguousarray({name})"
        )));
    }
    Ok(a.clone())
}

/// A 1-D float64 array as a vector.
pub fn f64_vec(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let a = checked::<f64>(name, obj, 1, "float64")?;
    let a = a.cast::<PyArray1<f64>>()?;
    Ok(a.readonly().as_slice()?.to_vec())
}

/// A 2-D float64 array with `cols` columns, as rows.
pub fn f64_rows(name: &str, obj: &Bound<'_, PyAny>, cols: &[usize]) -> PyResult<Vec<Vec<f64>>> {
    let a = checked::<f64>(name, obj, 2, "float64")?;
    let shape = a.shape().to_vec();
    if !cols.contains(&shape[1]) {
        return Err(InputError::new_err(format!(
            "{name}: expected shape (m, {}), got {:?}",
            cols.iter()
                .map(|c| c.to_string())
                .collect::<Vec<_>>()
                .join(" or "),
            shape
        )));
    }
    let a = a.cast::<PyArray2<f64>>()?;
    let ro = a.readonly();
    let s = ro.as_slice()?;
    Ok(s.chunks(shape[1]).map(|c| c.to_vec()).collect())
}

/// A 1-D integer array (int64 or int32) as i64.
pub fn i64_vec(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<i64>> {
    if let Ok(a) = checked::<i64>(name, obj, 1, "int64") {
        let a = a.cast::<PyArray1<i64>>()?;
        return Ok(a.readonly().as_slice()?.to_vec());
    }
    let a = checked::<i32>(name, obj, 1, "int64 or int32")?;
    let a = a.cast::<PyArray1<i32>>()?;
    Ok(a.readonly().as_slice()?.iter().map(|&v| v as i64).collect())
}

/// A 2-D integer array (int64 or int32) with two columns, as pairs.
pub fn i64_pairs(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<[i64; 2]>> {
    let flat: Vec<i64> = if let Ok(a) = checked::<i64>(name, obj, 2, "int64") {
        let a = a.cast::<PyArray2<i64>>()?;
        if a.shape()[1] != 2 {
            return Err(InputError::new_err(format!(
                "{name}: expected shape (m, 2), got {:?}",
                a.shape()
            )));
        }
        a.readonly().as_slice()?.to_vec()
    } else {
        let a = checked::<i32>(name, obj, 2, "int64 or int32")?;
        let a = a.cast::<PyArray2<i32>>()?;
        if a.shape()[1] != 2 {
            return Err(InputError::new_err(format!(
                "{name}: expected shape (m, 2), got {:?}",
                a.shape()
            )));
        }
        a.readonly().as_slice()?.iter().map(|&v| v as i64).collect()
    };
    Ok(flat.chunks(2).map(|c| [c[0], c[1]]).collect())
}

/// A 1-D bool array.
pub fn bool_vec(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<bool>> {
    let a = checked::<bool>(name, obj, 1, "bool")?;
    let a = a.cast::<PyArray1<bool>>()?;
    Ok(a.readonly().as_slice()?.to_vec())
}

/// A vector as a new 1-D numpy array.
pub fn out1<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> Bound<'py, PyArray1<T>> {
    v.into_pyarray(py)
}

/// Rows of two as a new (m, 2) numpy array.
pub fn out2<'py>(py: Python<'py>, v: &[[f64; 2]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    flat.into_pyarray(py).reshape([v.len(), 2])
}
