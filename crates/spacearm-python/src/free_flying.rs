//! `spacearm.FreeFlying`: the free-flying quantities of one hand frame at one posture
//! (docs/theory.md §4.1–4.4).

use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyString;
use spacearm::dynamics::{FreeFlying as RustFreeFlying, effective_payload, q_star_into, s_matrix};

use crate::convert::{na_out, vec_out};
use crate::errors::dynamics_error;
use crate::payload::spatial_inertia_arg;

/// `J*`, `H*`, `R_h`, `K`, `M_c`, the CoM and the total mass of a free-flying robot for one hand
/// frame at one posture, at rest in orbit. World axes at the hand point; `nq` joints.
#[pyclass(frozen, module = "spacearm._spacearm", name = "FreeFlying")]
pub struct FreeFlying {
    pub(crate) inner: Box<RustFreeFlying>,
    pub(crate) frame: Py<PyString>,
}

#[pymethods]
impl FreeFlying {
    /// The generalized Jacobian `J* = J_m − J_b H_b⁻¹ H_bm` (6, nq): hand twist `[v; ω]` per
    /// joint rate at zero total momentum (m/s, rad/s per rad/s).
    #[getter(J_star)]
    fn j_star<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.j_star)
    }

    /// The generalized inertia `H* = H_m − H_bmᵀ H_b⁻¹ H_bm` (nq, nq; kg·m²), symmetric.
    #[getter(H_star)]
    fn h_star<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.h_star)
    }

    /// The hand map `R_h = [[I, −r_gh×], [0, I]]` (6, 6), `r_gh` from the CoM to the hand point.
    #[getter(R_h)]
    fn r_h<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.r_h)
    }

    /// `K = R_h⁻ᵀ M_c R_h⁻¹` (6, 6): the locked robot's spatial inertia about the hand point.
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.k)
    }

    /// `M_c = diag(w I₃, I_g)` (6, 6): total mass and locked inertia about the CoM (kg, kg·m²).
    #[getter(M_c)]
    fn m_c<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.m_c)
    }

    /// The robot's centre of mass `r_g` in the world (3,), m.
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.inner.com.as_slice())
    }

    /// The total mass `w`, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.total_mass
    }

    /// The hand point `r_h` (the frame's origin) in the world (3,), m.
    #[getter]
    fn hand_point<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.inner.hand_point.as_slice())
    }

    /// The hand frame's rotation in the world (3, 3; world ← hand): a hand-frame payload has
    /// `c = R c_h`, `I_c = R I_h Rᵀ` at this posture.
    #[getter]
    fn hand_rotation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.hand_rotation)
    }

    /// The hand frame's name.
    #[getter]
    fn frame(&self, py: Python<'_>) -> Py<PyString> {
        self.frame.clone_ref(py)
    }

    /// `H_b⁻¹ H_bm` (6, nq): the zero-momentum base twist (base frame) is `−H_b⁻¹ H_bm φ̇`.
    fn hb_inv_hbm<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, self.inner.hb_inv_hbm())
    }

    /// The effective payload `W·S = W − W (K + W)⁻¹ W` (6, 6) for a payload `W`: a
    /// `spacearm.Payload` (hand frame, rotated with the hand at this posture) or a (6, 6) spatial
    /// inertia about the hand point in world axes. The payload as the joints feel it
    /// (docs/theory.md §4.4, Eqs. 26–31).
    #[allow(non_snake_case)]
    fn effective_payload<'py>(&self, py: Python<'py>, W: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = spatial_inertia_arg(W, "W", &self.inner.hand_rotation)?;
        na_out(py, &effective_payload(&self.inner, &w).map_err(dynamics_error)?)
    }

    /// `S = (K + W)⁻¹ K` (6, 6): the hand's acceleration at rest is `S J* φ̈` (Eq. 30). `W` as
    /// in `effective_payload`: a hand-frame `Payload` (rotated with the hand at this posture) or a
    /// (6, 6) world-aligned spatial inertia about the hand point.
    #[allow(non_snake_case)]
    fn s_matrix<'py>(&self, py: Python<'py>, W: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = spatial_inertia_arg(W, "W", &self.inner.hand_rotation)?;
        na_out(py, &s_matrix(&self.inner, &w).map_err(dynamics_error)?)
    }

    /// `Q*` (nq, 6): `τ = Q* F_h` at rest in orbit, the joint torques (N·m) that make the hand
    /// exert the wrench `F_h` on a payload `W` (Eqs. 33–35; docs/theory.md §4.4). `W` as in
    /// `effective_payload`: a hand-frame `Payload` (rotated with the hand at this posture) or a
    /// (6, 6) world-aligned spatial inertia about the hand point.
    #[allow(non_snake_case)]
    fn q_star<'py>(&self, py: Python<'py>, W: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = spatial_inertia_arg(W, "W", &self.inner.hand_rotation)?;
        let mut out = DMatrix::zeros(self.inner.j_star.ncols(), 6);
        q_star_into(&self.inner, &w, &mut out).map_err(dynamics_error)?;
        na_out(py, &out)
    }

    /// `Λ* = (J* H*⁻¹ J*ᵀ)⁻¹` (6, 6), the free-flying operational-space inertia at the hand.
    fn lambda_star<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        na_out(py, &self.inner.lambda_star().map_err(dynamics_error)?)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let frame = self.frame.bind(py).to_cow()?;
        Ok(format!("FreeFlying(frame='{}', nq={}, total_mass={})", frame, self.inner.j_star.ncols(), self.inner.total_mass))
    }
}
