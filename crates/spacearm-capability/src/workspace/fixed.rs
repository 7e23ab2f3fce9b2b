//! The fixed-base capability sets on [`ImeWorkspace`]'s kernel (docs/theory.md §2, §2.1–§2.3, §7):
//! what [`crate::CapabilityWorkspace`] runs for a fixed base, allocation-free after the first call.
//!
//! The terms come from spacearm-dynamics into [`spacearm_dynamics::Data`] (nothing allocated
//! after its first `crba`), in the order of the generic [`crate::fixed_base::ime_terms`] (so the
//! same input is reported first): `C + G` at `(q, q̇)`, `J̇q̇`, `M`, `J`. Then the kernel with
//! `H = M`, `J` and the bias `v` (parent module):
//!
//! ```text
//! IME  Q = L_M Q_G (R_G + R_G⁻ᵀ M_p⁻¹),  b = C + G − L_M Q_G R_G⁻ᵀ (J̇q̇ − a_grav)   (Eq. 10)
//! DME  Q = L_M Q_G R_G⁻ᵀ = Jᵀ Λ,         b = C + G − L_M Q_G R_G⁻ᵀ J̇q̇              (Eq. 19)
//! MFE  Q = Jᵀ,                           b = G(q)      (static, both variants; Eq. 21)
//! ```
//!
//! with `M_p` the hand-frame payload rotated at `q` on the task axes, as
//! [`crate::fixed_base::payload_inertia`]. The generic path ([`crate::fixed_base`]) stays the
//! independent reference (`tests/fixed_kernel.rs`).

use spacearm_dynamics::{Data, crba, frame_jacobian, frame_jdot_qdot, frame_placement, gravity_torques, nonlinear_effects};
use spacearm_model::Model;

use super::{ImeWorkspace, PayloadTerm, Target};
use crate::ellipsoid::Ellipsoid;
use crate::error::{CapabilityError, Result};
use crate::payload_axes::effective_payload_on_axes_into;
use crate::polytope::Polytope;
use crate::request::CapabilitySet;
use crate::variant::ImeVariant;

impl ImeWorkspace {
    /// The set `set` of a fixed-base arm at `(q, q̇)` with the data's gravity: the same set, index
    /// and errors as [`crate::fixed_base::ime_at`], [`crate::fixed_base::dme_at`],
    /// [`crate::fixed_base::mfe_at`]. Allocates nothing after the first call, except for an MFE
    /// with more task axes than joints (the generic path).
    pub(crate) fn fixed_ellipsoid(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd: &[f64],
        set: &CapabilitySet,
        variant: ImeVariant,
    ) -> Result<&Ellipsoid> {
        self.fixed_to(model, data, q, qd, set, variant, Target::Ellipsoid)?;
        Ok(&self.out)
    }

    /// The exact polytope of `set` (docs/theory.md §7), as [`crate::fixed_base::polytope_at`]:
    /// the box section of `τ = Q x + b` ([`ImeVariant::Paper`], `N = M`, and the static MFE) or
    /// the forward zonotope, generators `B⁻¹ Q_Gᵀ L_M⁻¹ L` about `−B⁻¹ Q_Gᵀ L_M⁻¹ b`.
    pub(crate) fn fixed_polytope(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd: &[f64],
        set: &CapabilitySet,
        variant: ImeVariant,
    ) -> Result<&Polytope> {
        self.fixed_to(model, data, q, qd, set, variant, Target::Polytope)?;
        Ok(self.poly.polytope())
    }

    #[allow(clippy::too_many_arguments)]
    fn fixed_to(&mut self, model: &Model, data: &mut Data, q: &[f64], qd: &[f64], set: &CapabilitySet, variant: ImeVariant, target: Target) -> Result<()> {
        if model.is_floating() {
            return Err(CapabilityError::FloatingBase);
        }
        match set {
            CapabilitySet::Ime(payload) => {
                let v = self.fixed_terms(model, data, q, qd, true)?;
                // M_p: the hand-frame payload in world axes at this posture, on the task axes.
                let rotation = frame_placement(model, data, q, self.task.frame)?.rot;
                let mp = effective_payload_on_axes_into(&payload.spatial_inertia_world(&rotation), &self.task.axes)?;
                self.solve_with(data.jacobian(), data.mass_matrix(), PayloadTerm::Inertia(&mp), variant, target, Some(v))
            }
            CapabilitySet::Dme => {
                let v = self.fixed_terms(model, data, q, qd, false)?;
                self.solve_with(data.jacobian(), data.mass_matrix(), PayloadTerm::None, variant, target, Some(v))
            }
            CapabilitySet::Mfe => self.fixed_mfe(model, data, q, target),
        }
    }

    /// `C + G` into `nle`, `M` and `J` into `data`; returns `v` on the task rows: `J̇q̇ − a_grav`
    /// (`payload_gravity`: the IME) or `J̇q̇` (the DME).
    fn fixed_terms(&mut self, model: &Model, data: &mut Data, q: &[f64], qd: &[f64], payload_gravity: bool) -> Result<[f64; 6]> {
        self.nle.copy_from(nonlinear_effects(model, data, q, qd)?);
        let jdot = frame_jdot_qdot(model, data, q, qd, self.task.frame)?;
        crba(model, data, q)?;
        frame_jacobian(model, data, q, self.task.frame)?;
        let g = model.gravity();
        let grav = [g.x, g.y, g.z, 0.0, 0.0, 0.0];
        let mut v = [0.0; 6];
        for (k, x) in v.iter_mut().enumerate().take(self.m) {
            let r = self.t[k];
            *x = jdot[r] - if payload_gravity { grav[r] } else { 0.0 };
        }
        Ok(v)
    }

    /// The static MFE (docs/theory.md §2.2, Eq. 21 with the bias `G(q)`; both variants,
    /// [`crate::fixed_base::mfe_at`] says why): `A = L⁻¹ Jᵀ`, `c = L⁻¹ G`, index `w(Jᵀ)`; a
    /// rank-deficient `J` gives infinite semi-axes (the polytope: `UnboundedSection`) and takes
    /// the index from the generic SVD.
    fn fixed_mfe(&mut self, model: &Model, data: &mut Data, q: &[f64], target: Target) -> Result<()> {
        let (n, m) = (self.n, self.m);
        self.nle.copy_from(gravity_torques(model, data, q)?);
        let j = frame_jacobian(model, data, q, self.task.frame)?;
        self.task_rows_of(j)?;
        self.q.copy_from(&self.jt);
        if target == Target::Polytope {
            self.poly.box_section(&self.q, &self.nle, &self.limits)?;
            return Ok(());
        }
        if n < m {
            // More task axes than joints: the generic path pads A (allocates; a degenerate task).
            self.out = crate::mfe(&self.jt.transpose(), &self.limits, &self.nle)?;
            return Ok(());
        }
        for ((a_col, q_col), _) in self.a.as_mut_slice().chunks_exact_mut(n).zip(self.q.as_slice().chunks_exact(n)).zip(0..m) {
            for ((a, x), r) in a_col.iter_mut().zip(q_col).zip(&self.limits_inv) {
                *a = x * r;
            }
        }
        for ((c, g), r) in self.c.iter_mut().zip(self.nle.iter()).zip(&self.limits_inv) {
            *c = g * r;
        }
        self.out.set_torque_map(self.a.as_slice(), self.c.as_slice(), n, self.scratch.as_mut_slice(), self.qtc.as_mut_slice())?;
        // w(Jᵀ); for a rank-deficient J (unbounded axes) it is rounding noise, taken from the
        // generic SVD so that the two paths report the same noise (allocates: a degenerate task).
        let index = if self.out.is_bounded() { self.index(n, m)? } else { crate::impedance_index(&self.q)? };
        self.out.set_index(Some(index));
        Ok(())
    }
}
