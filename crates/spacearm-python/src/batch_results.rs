//! The numpy results of the batch calls: `EllipsoidBatch` (`ime_batch`, `dme_batch`,
//! `mfe_batch`) and `FreeFlyingBatch` (`free_flying_batch`), stacked arrays over k postures made
//! from the Rust outputs without copying, and the row layout of a free-flying batch.

use numpy::{PyArray1, PyArrayDyn};
use pyo3::prelude::*;
use spacearm::capability::{EllipsoidBatch as RustEllipsoidBatch, TaskAxes};
use spacearm::dynamics::FreeFlying as RustFreeFlying;

use crate::batch::{self, Records};
use crate::convert::write_row_major;
use crate::ellipsoid::Kind;

/// Output fields of a free-flying batch (n joints): J*, H*, R_h, K, M_c, CoM, hand point, mass.
pub(crate) fn ff_widths(n: usize) -> [usize; 8] {
    [6 * n, n * n, 36, 36, 36, 3, 3, 1]
}

/// Writes one posture's free-flying quantities into its rows of the [`ff_widths`] fields.
pub(crate) fn write_free_flying(ff: &RustFreeFlying, out: &mut [&mut [f64]; 8]) {
    let [j_star, h_star, r_h, k, m_c, com, hand, mass] = out;
    write_row_major(&ff.j_star, j_star);
    write_row_major(&ff.h_star, h_star);
    write_row_major(&ff.r_h, r_h);
    write_row_major(&ff.k, k);
    write_row_major(&ff.m_c, m_c);
    com.copy_from_slice(ff.com.as_slice());
    hand.copy_from_slice(ff.hand_point.as_slice());
    mass[0] = ff.total_mass;
}

/// `ime_batch` / `dme_batch` / `mfe_batch` results: stacked arrays over k postures (M task axes).
#[pyclass(frozen, module = "spacearm._spacearm", name = "EllipsoidBatch")]
pub struct EllipsoidBatch {
    /// (k, M) centers.
    #[pyo3(get)]
    center: Py<PyArrayDyn<f64>>,
    /// (k, M) semi-axes, descending per row.
    #[pyo3(get)]
    radii: Py<PyArrayDyn<f64>>,
    /// (k, M, M) principal directions (columns).
    #[pyo3(get)]
    axes: Py<PyArrayDyn<f64>>,
    /// (k,) the index attached to each set (Eq. 13's w for the IME).
    #[pyo3(get)]
    index: Py<PyArrayDyn<f64>>,
    /// (k,) r² of each set.
    #[pyo3(get)]
    residual_sq: Py<PyArrayDyn<f64>>,
    /// (k,) bool, the set is empty.
    #[pyo3(get)]
    empty: Py<PyArray1<bool>>,
    /// (k,) `length_along(direction)` when a direction was given, else None.
    #[pyo3(get)]
    length: Option<Py<PyArrayDyn<f64>>>,
    /// (k,) bool, the posture was computed (False only with on_error="nan").
    #[pyo3(get)]
    valid: Py<PyArray1<bool>>,
    /// `"ime"`, `"dme"` or `"mfe"`.
    #[pyo3(get)]
    kind: &'static str,
    /// The task axes.
    #[pyo3(get)]
    task_axes: Vec<&'static str>,
}

impl EllipsoidBatch {
    /// The stacked Rust results as numpy arrays (the float arrays without copying).
    pub(crate) fn from_rust(py: Python<'_>, out: RustEllipsoidBatch, kind: Kind, axes: TaskAxes) -> PyResult<Self> {
        let (k, m) = (out.postures(), out.dim);
        Ok(EllipsoidBatch {
            center: batch::take(py, k, &[m], out.center)?.unbind(),
            radii: batch::take(py, k, &[m], out.semi_axes)?.unbind(),
            axes: batch::take(py, k, &[m, m], out.axes)?.unbind(),
            index: batch::take(py, k, &[], out.index)?.unbind(),
            residual_sq: batch::take(py, k, &[], out.residual_sq)?.unbind(),
            empty: PyArray1::from_vec(py, out.empty).unbind(),
            length: out.length.map(|l| batch::take(py, k, &[], l).map(Bound::unbind)).transpose()?,
            valid: PyArray1::from_vec(py, out.valid).unbind(),
            kind: kind.name(),
            task_axes: axes.axes().iter().map(|a| a.name()).collect(),
        })
    }
}

#[pymethods]
impl EllipsoidBatch {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.valid.bind(py).len().unwrap_or(0)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("EllipsoidBatch(kind='{}', k={}, task_axes={:?})", self.kind, self.__len__(py), self.task_axes)
    }
}

/// `free_flying_batch` results: stacked arrays over k postures.
#[pyclass(frozen, module = "spacearm._spacearm", name = "FreeFlyingBatch")]
pub struct FreeFlyingBatch {
    /// (k, 6, nq) generalized Jacobians.
    #[pyo3(get, name = "J_star")]
    j_star: Py<PyArrayDyn<f64>>,
    /// (k, nq, nq) generalized inertias.
    #[pyo3(get, name = "H_star")]
    h_star: Py<PyArrayDyn<f64>>,
    /// (k, 6, 6) hand maps.
    #[pyo3(get, name = "R_h")]
    r_h: Py<PyArrayDyn<f64>>,
    /// (k, 6, 6) locked inertias at the hand.
    #[pyo3(get, name = "K")]
    k: Py<PyArrayDyn<f64>>,
    /// (k, 6, 6) centroidal inertias.
    #[pyo3(get, name = "M_c")]
    m_c: Py<PyArrayDyn<f64>>,
    /// (k, 3) centres of mass, m.
    #[pyo3(get)]
    com: Py<PyArrayDyn<f64>>,
    /// (k, 3) hand points, m.
    #[pyo3(get)]
    hand_point: Py<PyArrayDyn<f64>>,
    /// (k,) total masses, kg.
    #[pyo3(get)]
    total_mass: Py<PyArrayDyn<f64>>,
    /// (k,) bool, the posture was computed.
    #[pyo3(get)]
    valid: Py<PyArray1<bool>>,
}

impl FreeFlyingBatch {
    /// The stacked records of a free-flying batch over `n` joints as numpy arrays, without copying.
    pub(crate) fn from_records(py: Python<'_>, rec: &mut Records<8>, n: usize) -> PyResult<Self> {
        Ok(FreeFlyingBatch {
            j_star: rec.take(py, 0, &[6, n])?.unbind(),
            h_star: rec.take(py, 1, &[n, n])?.unbind(),
            r_h: rec.take(py, 2, &[6, 6])?.unbind(),
            k: rec.take(py, 3, &[6, 6])?.unbind(),
            m_c: rec.take(py, 4, &[6, 6])?.unbind(),
            com: rec.take(py, 5, &[3])?.unbind(),
            hand_point: rec.take(py, 6, &[3])?.unbind(),
            total_mass: rec.take(py, 7, &[])?.unbind(),
            valid: rec.valid_array(py).unbind(),
        })
    }
}

#[pymethods]
impl FreeFlyingBatch {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.valid.bind(py).len().unwrap_or(0)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("FreeFlyingBatch(k={})", self.__len__(py))
    }
}
