//! `spacearm.Ellipsoid`: an IME, DME or MFE at one posture (docs/theory.md §2.1).

use nalgebra::DVector;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use spacearm::capability::{Ellipsoid as RustEllipsoid, Reach, TaskAxes};

use crate::capability_args::axes_arg;
use crate::convert::{na_out, vec_out, vector};
use crate::errors::{capability_error, value_error};

/// Which set an ellipsoid is, for labels and units.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Ime,
    Dme,
    Mfe,
}

impl Kind {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Kind::Ime => "ime",
            Kind::Dme => "dme",
            Kind::Mfe => "mfe",
        }
    }
    /// Units of the linear and the angular components.
    pub(crate) fn units(self) -> (&'static str, &'static str) {
        match self {
            Kind::Ime | Kind::Mfe => ("N", "N·m"),
            Kind::Dme => ("m/s²", "rad/s²"),
        }
    }
}

/// The set `{x : ‖A x + c‖ ≤ 1}` of task wrenches (IME, MFE; N and N·m) or task accelerations
/// (DME; m/s² and rad/s²) reachable within the torque limits, in the coordinates `task_axes`
/// (a subset of vx vy vz wx wy wz, world axes at the hand point).
///
/// `center` (M,), `radii` (M,, descending; inf for an unbounded axis, all 0 when empty),
/// `axes` (M, M; column k is the direction of `radii[k]`), `index` (Eq. 13's w for the IME),
/// `empty` (the bias torque alone exceeds the limits).
#[pyclass(frozen, module = "spacearm._spacearm", name = "Ellipsoid")]
pub struct Ellipsoid {
    pub(crate) inner: RustEllipsoid,
    pub(crate) kind: Kind,
    /// The task axes (a bit set: nothing to allocate per call).
    pub(crate) task_axes: TaskAxes,
}

impl Ellipsoid {
    pub(crate) fn new(inner: RustEllipsoid, kind: Kind, axes: TaskAxes) -> Self {
        Ellipsoid { inner, kind, task_axes: axes }
    }

    fn direction(&self, d: &Bound<'_, PyAny>, arg: &str) -> PyResult<DVector<f64>> {
        let m = self.inner.dim();
        let v = vector(d, arg, m, &format!("one entry per task axis {}", self.axes_str()))?;
        Ok(DVector::from_vec(v))
    }

    fn axes_str(&self) -> String {
        format!("[{}]", self.task_axes.axes().iter().map(|a| a.name()).collect::<Vec<_>>().join(", "))
    }
}

#[pymethods]
impl Ellipsoid {
    /// Center `F₀` (M,): the least-squares wrench (or acceleration) that cancels the bias torque.
    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.inner.center().as_slice())
    }

    /// Semi-axis lengths (M,), descending; `inf` for an unbounded axis, all zero when empty.
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.inner.semi_axes().as_slice())
    }

    /// Principal directions (M, M), unit columns; column k goes with `radii[k]`.
    #[getter]
    fn axes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, self.inner.axes())
    }

    /// The scalar index attached to the set: the impedance-matching index `w = σ₁⋯σ_M(Q)`
    /// (Eq. 13) for the IME, `σ₁⋯σ_M` of `JᵀΛ` for the DME and of `Jᵀ` for the fixed-base MFE.
    #[getter]
    fn index(&self) -> Option<f64> {
        self.inner.index()
    }

    /// True when the bias torque alone exceeds the torque limits (no task quantity is reachable).
    #[getter]
    fn empty(&self) -> bool {
        self.inner.is_empty()
    }

    /// `r² = ‖c + A F₀‖²`, the normalized bias torque no task quantity can cancel (empty at 1).
    #[getter]
    fn residual_sq(&self) -> f64 {
        self.inner.residual_sq()
    }

    /// Task dimension M.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    /// The task axes, e.g. `["vx", "vz"]`, in canonical order.
    #[getter]
    fn task_axes(&self) -> Vec<&'static str> {
        self.task_axes.axes().iter().map(|a| a.name()).collect()
    }

    /// `"ime"`, `"dme"` or `"mfe"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind.name()
    }

    /// Unit of each component, e.g. `["N", "N", "N·m"]`.
    #[getter]
    fn units(&self) -> Vec<&'static str> {
        let (lin, ang) = self.kind.units();
        self.task_axes.axes().iter().map(|a| if a.index() < 3 { lin } else { ang }).collect()
    }

    /// True when every radius is finite.
    #[getter]
    fn bounded(&self) -> bool {
        self.inner.is_bounded()
    }

    /// Distance from the center to the boundary along direction `d` (M,, normalized here), in
    /// the set's units. `inf` along an unbounded direction, 0 when empty.
    fn length_along(&self, d: &Bound<'_, PyAny>) -> PyResult<f64> {
        let d = self.direction(d, "d")?;
        self.inner.length_along(&d).map_err(capability_error)
    }

    /// How far one can go from the ORIGIN (zero wrench / acceleration) along `d` and stay in the
    /// set; `None` when the origin itself is outside (e.g. the arm cannot hold itself).
    fn reach_along(&self, d: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
        let d = self.direction(d, "d")?;
        Ok(match self.inner.reach_along(&d).map_err(capability_error)? {
            Reach::Feasible(t) => Some(t),
            Reach::OriginOutside => None,
        })
    }

    /// Whether the task quantity `f` (M,) is in the set.
    fn contains(&self, f: &Bound<'_, PyAny>) -> PyResult<bool> {
        let f = self.direction(f, "f")?;
        self.inner.contains(&f).map_err(capability_error)
    }

    /// M-dimensional volume (0 when empty, inf when unbounded).
    fn volume(&self) -> f64 {
        self.inner.volume()
    }

    /// The shape matrix `AᵀA` (M, M): the set is `(x − F₀)ᵀ AᵀA (x − F₀) ≤ 1 − r²`.
    fn shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.shape())
    }

    /// The section through the other axes at zero: the set in the coordinates `axes` (names,
    /// e.g. `["vx", "vz"]`, a subset of `task_axes`) with every other component held at 0 —
    /// e.g. the pure forces of a six-axis IME. The index is not carried over.
    fn section(&self, axes: &Bound<'_, PyAny>) -> PyResult<Ellipsoid> {
        let wanted = axes_arg(Some(axes))?;
        let own = self.task_axes.axes();
        let coords = wanted
            .axes()
            .iter()
            .map(|axis| {
                own.iter()
                    .position(|a| a == axis)
                    .ok_or_else(|| value_error("axes", format!("'{}' is not one of this set's task axes {}", axis.name(), self.axes_str())))
            })
            .collect::<PyResult<Vec<usize>>>()?;
        let inner = self.inner.section(&coords).map_err(capability_error)?;
        Ok(Ellipsoid::new(inner, self.kind, wanted))
    }

    fn __repr__(&self) -> String {
        let r: Vec<String> = self.inner.semi_axes().iter().map(|x| format!("{x:.6}")).collect();
        format!(
            "Ellipsoid(kind='{}', task_axes={}, radii=[{}], empty={}, index={})",
            self.kind.name(),
            self.axes_str(),
            r.join(", "),
            if self.inner.is_empty() { "True" } else { "False" },
            self.inner.index().map_or("None".to_string(), |w| format!("{w:.6}"))
        )
    }
}
