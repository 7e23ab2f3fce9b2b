//! The exact capability polytopes behind the ellipsoids (docs/theory.md §7): the IME, DME and
//! MFE over the torque box `|τᵢ| ≤ τᵢ^lim` instead of the ball `‖L⁻¹(τ − b)‖ ≤ 1`.
//!
//! Every set of this crate is a torque map `τ = X x + y` (`x` the task quantity; IME: `X = Q`,
//! `y = b`, Eq. 10; DME: `X = JᵀΛ`; MFE: `X = Jᵀ`, `y = G`), and the two variants give the two
//! kinds of polytope:
//!
//! - [`ImeVariant::Paper`] (the fixed inverse of Eq. 11): `x` is admissible when its torque is in
//!   the box, `{x : −τ^lim ≤ X x + y ≤ τ^lim}`: a **box section**. It contains the paper's
//!   ellipsoid (the ball lies in the box) and lies in `√N` times it.
//! - [`ImeVariant::TorqueOptimal`] (docs/theory.md §2.3): `x` is admissible when SOME torque in
//!   the box produces it, the null-space accelerations chosen freely. With `t = L⁻¹τ`, the map
//!   `(x, z) ↦ t = L⁻¹(X x + y + M Z z)` is a bijection, and `Yᵀ` (an orthonormal basis of
//!   `range(L M⁻¹ Jᵀ)`, orthogonal to `L⁻¹ M Z`) isolates `x`: `x = (YᵀL⁻¹X)⁻¹ Yᵀ(t − L⁻¹y)`.
//!   Over the box `|tᵢ| ≤ 1` this is the **zonotope** with generators the columns of
//!   `G = (YᵀL⁻¹X)⁻¹ Yᵀ` about `−G L⁻¹y` — the forward set, "what the joints can produce"; fixed
//!   base `G L⁻¹ = (M_p⁻¹ + Λ⁻¹)⁻¹ J M⁻¹`. It contains the torque-optimal ellipsoid (the image of
//!   the ball) and lies in `√N` times it. For `N = M` both variants give the same set.
//!
//! The fixed-base MFE is a static hold (no null-space motion, [`crate::fixed_base::mfe_at`]), so
//! both variants give its box section `{F : |JᵀF + G| ≤ τ^lim}` — pycapacity's force polytope.

use nalgebra::{DMatrix, DVector};

use crate::error::{CapabilityError, Result};
use crate::operational_space::OperationalSpace;
use crate::polytope::Polytope;
use crate::terms::{CheckedTerms, ImeTerms, PayloadInertia};
use crate::validate;
use crate::variant::ImeVariant;

/// The exact IME (docs/theory.md §7): payload wrenches (M; N, N·m) within the torque box, the box
/// section of `τ = Q F + b` ([`ImeVariant::Paper`]) or the forward zonotope
/// ([`ImeVariant::TorqueOptimal`]); see the module docs. Errors as [`crate::ime()`], plus those of
/// [`Polytope::box_section`] and [`Polytope::zonotope`].
pub fn ime_polytope(terms: &ImeTerms, payload: &PayloadInertia, variant: ImeVariant) -> Result<Polytope> {
    let checked = terms.check()?;
    let payload = payload.check(terms.jacobian.nrows())?;
    let ops = OperationalSpace::new(&checked)?;
    let q = terms.jacobian.transpose() + payload.right_solve(&ops.jt_lambda); // Eq. 10
    let b = &terms.bias - &ops.jt_lambda * (&terms.jdot_qdot - &terms.gravity);
    validate::finite_result("Q", q.iter())?;
    validate::finite_result("b", b.iter())?;
    from_torque_map(&checked, &ops, &q, &b, variant)
}

/// The exact DME (docs/theory.md §7): hand accelerations (M; m/s², rad/s²) within the torque box;
/// torque map `τ = JᵀΛ ẍ + C + G − JᵀΛJ̇q̇` (Eq. 19). [`ImeVariant::TorqueOptimal`] gives the
/// acceleration polytope `{J M⁻¹(τ − C − G) + J̇q̇ : |τ| ≤ τ^lim}` (pycapacity's
/// `acceleration_polytope` at rest without gravity).
pub fn dme_polytope(terms: &ImeTerms, variant: ImeVariant) -> Result<Polytope> {
    let checked = terms.check()?;
    let ops = OperationalSpace::new(&checked)?;
    let bias = &terms.bias - &ops.jt_lambda * &terms.jdot_qdot;
    validate::finite_result("C + G − Jᵀ Λ J̇q̇", bias.iter())?;
    from_torque_map(&checked, &ops, &ops.jt_lambda, &bias, variant)
}

/// The exact static MFE (docs/theory.md §7): wrenches (M; N, N·m) with `|JᵀF + bias| ≤ τ^lim`,
/// the box section of Eq. 21's map (pycapacity's force polytope for `bias = 0`). Arguments as
/// [`crate::mfe()`]; a rank-deficient `J` gives [`CapabilityError::UnboundedSection`].
pub fn mfe_polytope(jacobian: &DMatrix<f64>, torque_limits: &DVector<f64>, bias: &DVector<f64>) -> Result<Polytope> {
    crate::mfe::check_inputs(jacobian, torque_limits, bias)?;
    Polytope::box_section(&jacobian.transpose(), bias, torque_limits)
}

/// The polytope of the torque map `τ = X x + y` (N×M, N) for `variant` (module docs).
fn from_torque_map(checked: &CheckedTerms<'_>, ops: &OperationalSpace, x: &DMatrix<f64>, y: &DVector<f64>, variant: ImeVariant) -> Result<Polytope> {
    let limits = &checked.terms.torque_limits;
    let (n, m) = x.shape();
    if variant == ImeVariant::Paper || n == m {
        return Polytope::box_section(x, y, limits);
    }
    // The forward map F = G L⁻¹ (τ − y) is the left inverse of X that annihilates the null-space
    // torques M Z (module docs). Its rows lie in the row space of J M⁻¹ (J M⁻¹ M Z = J Z = 0),
    // which that condition spans exactly, so G L⁻¹ = (J M⁻¹ X)⁻¹ J M⁻¹: the `Yᵀ` form with
    // `L M⁻¹ Jᵀ = Y R` cancelled (`YᵀL⁻¹X = R⁻ᵀ J M⁻¹ X`), without the QR.
    let jm = ops.minv_jt.transpose();
    let lu = (&jm * x).lu();
    let (Some(gl), Some(center)) = (lu.solve(&jm), lu.solve(&(&jm * y))) else {
        return Err(CapabilityError::Numerical { what: "the forward map (J M⁻¹ X)⁻¹ J M⁻¹ of the zonotope" });
    };
    debug_assert_eq!(gl.shape(), (m, n));
    // G = (G L⁻¹) L: per unit normalized torque (column i scaled by τᵢ^lim).
    let mut g = gl;
    for (mut col, l) in g.column_iter_mut().zip(limits.iter()) {
        col *= *l;
    }
    validate::finite_result("the zonotope generators", g.iter().chain(center.iter()))?;
    Polytope::zonotope(&g, &(-center))
}
