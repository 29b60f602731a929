//! Arrays in and out: a point or state is an (n,) array, a batch of them (k, n); results
//! keep the caller's batch shape.

use numpy::ndarray::{Array2, ArrayD, IxDyn};
use numpy::{AllowTypeChange, IntoPyArray, PyArray2, PyArrayLikeDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// An array argument: anything numpy turns into a float array (a list, a tuple, an
/// array of any real dtype).
pub(crate) type ArrayArg<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// The rows of an (n,) or (k, n) argument, and `Some(k)` for a batch.
pub(crate) struct Rows {
    /// The rows, each of length n, in order.
    pub(crate) data: Vec<f64>,
    /// `Some(k)` for a (k, n) argument, `None` for one (n,) row.
    pub(crate) batch: Option<usize>,
}

impl Rows {
    /// Reads `array` as rows of `n` numbers; `name` is the argument named in the error.
    pub(crate) fn read(array: &ArrayArg<'_>, n: usize, name: &str) -> PyResult<Self> {
        let view = array.as_array();
        let batch = match view.shape() {
            [m] if *m == n => None,
            [k, m] if *m == n => Some(*k),
            other => {
                return Err(PyValueError::new_err(format!(
                    "{name}: expected an array of shape ({n},) or (k, {n}), got shape {other:?}"
                )));
            }
        };
        Ok(Self {
            data: view.iter().copied().collect(),
            batch,
        })
    }

    /// The rows as chunks of `n`.
    pub(crate) fn chunks(&self, n: usize) -> std::slice::ChunksExact<'_, f64> {
        self.data.chunks_exact(n)
    }

    /// `data` (one `inner`-shaped block per row) shaped as the batch: `(k, *inner)` for a
    /// batch, `inner` for one row, a float for one row of a scalar.
    pub(crate) fn shaped<'py>(
        &self,
        py: Python<'py>,
        data: Vec<f64>,
        inner: &[usize],
    ) -> PyResult<Bound<'py, PyAny>> {
        if self.batch.is_none() && inner.is_empty() {
            if let [value] = data.as_slice() {
                return Ok(value.into_pyobject(py)?.into_any());
            }
        }
        let shape: Vec<usize> = self
            .batch
            .into_iter()
            .chain(inner.iter().copied())
            .collect();
        let array = ArrayD::from_shape_vec(IxDyn(&shape), data)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(array.into_pyarray(py).into_any())
    }
}

/// `data` as a (k, n) array.
pub(crate) fn matrix(
    py: Python<'_>,
    data: Vec<f64>,
    k: usize,
    n: usize,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let array =
        Array2::from_shape_vec((k, n), data).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// The rows as fixed-size vectors.
pub(crate) fn vectors<const N: usize>(rows: &Rows) -> Vec<nalgebra::SVector<f64, N>> {
    rows.chunks(N)
        .map(nalgebra::SVector::<f64, N>::from_column_slice)
        .collect()
}
