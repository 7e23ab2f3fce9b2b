//! The dynamics methods of `spacearm.Robot`: mass matrix, inverse and forward dynamics, the
//! nonlinear and gravity terms, frame Jacobians and placements, the centre of mass and the
//! free-flying quantities, at one posture or over a stack of postures (docs/python.md). Each
//! method parses its arguments, runs the Rust algorithm on the robot's `Data` (a copy of it per
//! job for the batches, with the GIL released) and returns numpy arrays.

use numpy::{PyArray1, PyArray2, PyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyString;
use spacearm::capability::OnError;
use spacearm::dynamics::{
    Data, aba, center_of_mass, crba, frame_jacobian, frame_placement, free_flying, free_flying_derivatives, gravity_torques, nonlinear_effects, rnea,
};

use crate::batch::{self, Records, batch_error, on_error_arg};
use crate::batch_results::{FreeFlyingBatch, ff_widths, write_free_flying};
use crate::convert::{fill_out, mat_out, owned_out, vec_out, write_row_major, zeros2};
use crate::errors::{Error, dynamics_error};
use crate::free_flying::FreeFlying;
use crate::robot::Robot;

impl Robot {
    /// Runs `row` for every posture of the stack `qs` (k, nq) on a copy of the robot's `Data`
    /// per job, with the GIL released, into `N` stacked output fields of `widths`.
    fn run_batch<'py, const N: usize, F>(&self, py: Python<'py>, qs: &Bound<'py, PyAny>, widths: [usize; N], on_error: OnError, row: F) -> PyResult<Records<N>>
    where
        F: Fn(&mut Data, &[f64], &mut [&mut [f64]; N]) -> Result<(), Error> + Send + Sync,
    {
        let (k, qs) = self.qs_arg(qs)?;
        let template = self.lock(py).data.clone();
        let nq = self.model().nq();
        py.detach(|| batch::run(&template, &qs, nq, k, widths, on_error, row)).map_err(|e| batch_error(py, *e))
    }
}

#[pymethods]
impl Robot {
    /// The joint-space mass matrix `M(q)` (nv, nv): kg·m², kg·m, kg. Floating base: the first 6
    /// rows/columns belong to the base twist in the base frame.
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q_arg(q)?;
        let nv = self.model().nv();
        // Made before the lock (allocating can run Python code), filled under it.
        let out = zeros2(py, nv, nv);
        fill_out(&out, |s| crba(&self.model(), &mut self.lock(py).data, &q).map(|m| write_row_major(m, s)))?.map_err(dynamics_error)?;
        Ok(out)
    }

    /// Inverse dynamics `τ = M(q) a + C(q, v) v + G(q)` (nv,) with the robot's gravity; `v`, `a`
    /// (nv,). Floating base: `τ[:6]` is the wrench on the base (base frame).
    fn rnea<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, a: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q_arg(q)?;
        let v = self.nv_arg(v, "v", "generalized velocities")?;
        let a = self.nv_arg(a, "a", "generalized accelerations")?;
        let tau = rnea(&self.model(), &mut self.lock(py).data, &q, &v, &a).map_err(dynamics_error)?.clone();
        Ok(vec_out(py, tau.as_slice()))
    }

    /// Forward dynamics `a = M(q)⁻¹ (τ − C(q, v) v − G(q))` (nv,) by the articulated-body
    /// algorithm; `v`, `tau` (nv,). Floating base: `tau[:6]` is a wrench on the base (base frame).
    fn aba<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q_arg(q)?;
        let v = self.nv_arg(v, "v", "generalized velocities")?;
        let tau = self.nv_arg(tau, "tau", "generalized forces")?;
        let a = aba(&self.model(), &mut self.lock(py).data, &q, &v, &tau).map_err(dynamics_error)?.clone();
        Ok(vec_out(py, a.as_slice()))
    }

    /// `C(q, v) v + G(q)` (nv,): RNEA at zero acceleration.
    fn nonlinear_effects<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q_arg(q)?;
        let v = self.nv_arg(v, "v", "generalized velocities")?;
        let tau = nonlinear_effects(&self.model(), &mut self.lock(py).data, &q, &v).map_err(dynamics_error)?.clone();
        Ok(vec_out(py, tau.as_slice()))
    }

    /// `G(q)` (nv,): the generalized gravity forces.
    fn gravity_torques<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q_arg(q)?;
        let tau = gravity_torques(&self.model(), &mut self.lock(py).data, &q).map_err(dynamics_error)?.clone();
        Ok(vec_out(py, tau.as_slice()))
    }

    /// The frame Jacobian (6, nv): `[ṗ; ω] = J ν`, velocity of the frame origin and angular
    /// velocity in world axes (Pinocchio's LOCAL_WORLD_ALIGNED).
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, frame: &Bound<'py, PyString>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q_arg(q)?;
        let f = self.frame_of(frame)?;
        let out = zeros2(py, 6, self.model().nv());
        fill_out(&out, |s| frame_jacobian(&self.model(), &mut self.lock(py).data, &q, f).map(|j| write_row_major(j, s)))?.map_err(dynamics_error)?;
        Ok(out)
    }

    /// The frame's pose in the world as a 4×4 homogeneous matrix (rotation, position in m).
    fn frame_placement<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, frame: &Bound<'py, PyString>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q_arg(q)?;
        let f = self.frame_of(frame)?;
        let x = frame_placement(&self.model(), &mut self.lock(py).data, &q, f).map_err(dynamics_error)?;
        mat_out(py, 4, 4, |r, c| match (r, c) {
            (3, 3) => 1.0,
            (3, _) => 0.0,
            (_, 3) => x.trans[r],
            _ => x.rot[(r, c)],
        })
    }

    /// The centre of mass of the whole robot (base included) in the world (3,), m.
    fn center_of_mass<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q_arg(q)?;
        let c = center_of_mass(&self.model(), &mut self.lock(py).data, &q).map_err(dynamics_error)?;
        Ok(vec_out(py, c.as_slice()))
    }

    /// The free-flying quantities of hand `frame` at joint positions `q` (floating base only):
    /// `J*`, `H*`, `R_h`, `K`, `M_c`, CoM, total mass (docs/theory.md §4).
    fn free_flying(&self, q: &Bound<'_, PyAny>, frame: &Bound<'_, PyString>) -> PyResult<FreeFlying> {
        let py = q.py();
        let q = self.q_arg(q)?;
        let f = self.frame_of(frame)?;
        // Boxed: the Python object then holds a pointer, not a copy moved through every frame.
        let ff = Box::new(free_flying(&self.model(), &mut self.lock(py).data, &q, f).map_err(dynamics_error)?.clone());
        // The name as an exact `str` (a subclass instance is copied, as extracting it did).
        let name = if frame.is_exact_instance_of::<PyString>() { frame.clone() } else { PyString::new(py, &frame.to_cow()?) };
        Ok(FreeFlying { inner: ff, frame: name.unbind() })
    }

    /// Exact (analytic) derivatives of `J*` and `H*` of hand `frame` with respect to the joint
    /// positions at `q` (floating base only; docs/theory.md §4.3, "Derivatives of J* and H*"):
    /// `(dJ, dH)` with `dJ[k] = ∂J*/∂q_k` (nq, 6, nq; world axes at the hand point) and
    /// `dH[k] = ∂H*/∂q_k` (nq, nq, nq; each symmetric, kg·m² between revolute joints), per rad of
    /// a revolute `q_k`, per m of a prismatic one.
    #[allow(clippy::type_complexity)]
    fn free_flying_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &Bound<'py, PyString>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>)> {
        let q = self.q_arg(q)?;
        let f = self.frame_of(frame)?;
        let n = q.len();
        let what = "the derivatives of J* and H*";
        let nn = crate::alloc::entries::<f64>(n, n, "q", what)?;
        let mut dj = crate::alloc::filled(crate::alloc::entries::<f64>(6 * n, n, "q", what)?, 0.0, "q", what)?;
        let mut dh = crate::alloc::filled(crate::alloc::entries::<f64>(nn, n, "q", what)?, 0.0, "q", what)?;
        {
            let mut state = self.lock(py);
            let d = free_flying_derivatives(&self.model(), &mut state.data, &q, f).map_err(dynamics_error)?;
            for (k, (a, b)) in d.dj_star().iter().zip(d.dh_star()).enumerate() {
                write_row_major(a, &mut dj[6 * n * k..6 * n * (k + 1)]);
                write_row_major(b, &mut dh[nn * k..nn * (k + 1)]);
            }
        }
        Ok((owned_out(py, &[n, 6, n], dj)?, owned_out(py, &[n, n, n], dh)?))
    }

    /// Exact derivatives with respect to the joint positions at `q` of `K` (the locked robot's
    /// spatial inertia about the hand point) and of the effective payload `W·S` of `payload`
    /// (a hand-frame `Payload`, or a mass in kg for a point mass at the hand point), floating
    /// base only (docs/theory.md §4.3–4.4): `(dK, dWS)`, each (nq, 6, 6) with `dK[k] = ∂K/∂q_k`,
    /// `dWS[k] = ∂(W·S)/∂q_k` (world axes at the hand point, symmetric), per rad or m of `q_k`.
    #[allow(clippy::type_complexity)]
    fn free_flying_payload_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &Bound<'py, PyString>,
        payload: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>)> {
        let q = self.q_arg(q)?;
        let f = self.frame_of(frame)?;
        let payload = crate::payload::payload_arg(payload, "payload")?;
        let n = q.len();
        let what = "the derivatives of K and W·S";
        let mut dk = crate::alloc::filled(crate::alloc::entries::<f64>(36, n, "q", what)?, 0.0, "q", what)?;
        let mut dws = crate::alloc::filled(crate::alloc::entries::<f64>(36, n, "q", what)?, 0.0, "q", what)?;
        let mut tmp = crate::alloc::filled(n, nalgebra::Matrix6::zeros(), "q", what)?;
        {
            let mut state = self.lock(py);
            let d = free_flying_derivatives(&self.model(), &mut state.data, &q, f).map_err(dynamics_error)?;
            d.effective_payload_derivatives_into(&payload, &mut tmp).map_err(dynamics_error)?;
            for (k, (a, b)) in d.dk().iter().zip(&tmp).enumerate() {
                write_row_major(a, &mut dk[36 * k..36 * (k + 1)]);
                write_row_major(b, &mut dws[36 * k..36 * (k + 1)]);
            }
        }
        Ok((owned_out(py, &[n, 6, 6], dk)?, owned_out(py, &[n, 6, 6], dws)?))
    }

    /// `free_flying` over a stack of postures `qs` (k, nq), in parallel with the GIL released.
    /// Returns a `FreeFlyingBatch` of stacked arrays: `J_star` (k, 6, nq), `H_star` (k, nq, nq),
    /// `R_h`, `K`, `M_c` (k, 6, 6), `com`, `hand_point` (k, 3), `total_mass` (k,), `valid` (k,).
    #[pyo3(signature = (qs, frame, on_error = "raise"))]
    fn free_flying_batch<'py>(&self, py: Python<'py>, qs: &Bound<'py, PyAny>, frame: &str, on_error: &str) -> PyResult<FreeFlyingBatch> {
        let on_error = on_error_arg(on_error)?;
        let f = self.frame_arg(frame)?;
        let n = self.model().nq();
        let model_arc = self.model();
        let model = &*model_arc;
        let mut rec = self.run_batch(py, qs, ff_widths(n), on_error, |data, q, out| {
            write_free_flying(free_flying(model, data, q, f)?, out);
            Ok(())
        })?;
        FreeFlyingBatch::from_records(py, &mut rec, n)
    }

    /// `mass_matrix` over a stack of postures: (k, nv, nv).
    fn mass_matrix_batch<'py>(&self, py: Python<'py>, qs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.model().nv();
        let model_arc = self.model();
        let model = &*model_arc;
        let mut rec = self.run_batch(py, qs, [nv * nv], OnError::Stop, |data, q, out| {
            write_row_major(crba(model, data, q)?, out[0]);
            Ok(())
        })?;
        rec.take(py, 0, &[nv, nv])
    }

    /// `jacobian` over a stack of postures: (k, 6, nv).
    fn jacobian_batch<'py>(&self, py: Python<'py>, qs: &Bound<'py, PyAny>, frame: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.model().nv();
        let f = self.frame_arg(frame)?;
        let model_arc = self.model();
        let model = &*model_arc;
        let mut rec = self.run_batch(py, qs, [6 * nv], OnError::Stop, |data, q, out| {
            write_row_major(frame_jacobian(model, data, q, f)?, out[0]);
            Ok(())
        })?;
        rec.take(py, 0, &[6, nv])
    }

    /// `center_of_mass` over a stack of postures: (k, 3).
    fn center_of_mass_batch<'py>(&self, py: Python<'py>, qs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let model_arc = self.model();
        let model = &*model_arc;
        let mut rec = self.run_batch(py, qs, [3], OnError::Stop, |data, q, out| {
            out[0].copy_from_slice(center_of_mass(model, data, q)?.as_slice());
            Ok(())
        })?;
        rec.take(py, 0, &[3])
    }
}
