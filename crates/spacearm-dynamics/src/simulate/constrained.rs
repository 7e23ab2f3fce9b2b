//! The robot under contact and lock constraints (docs/theory.md §6): accelerations from the KKT
//! system and plastic impulses, both by the range-space (Schur complement) method on the
//! Cholesky factor of `M`.
//!
//! Rows. A sticking contact constrains its point's world velocity, written in the contact's
//! basis `(n, t₁, t₂)`: rows `nᵀJ_p`, `t₁ᵀJ_p`, `t₂ᵀJ_p` (`J_p` the linear rows of the frame
//! Jacobian, world axes), multipliers `λ = [f_n, f₁, f₂]`, the contact force on the robot. A
//! sliding contact constrains only `nᵀJ_p`; its force is `(n − μ u) f_n` with `u` the unit slip
//! velocity, so its force row `(n − μ u)ᵀJ_p` differs from its constraint row. A locked joint `k`
//! is the row `e_kᵀ` (multiplier: the lock torque). With constraint rows `G`, force rows `F`:
//!
//! - accelerations: `M ν̇ = τ − h + Fᵀλ`, `G ν̇ = −Ġν` (`Ġν` the points' `J̇ν`, §6.2), so
//!   `(G M⁻¹ Fᵀ) λ = −Ġν − G ν̇₀` with `ν̇₀ = M⁻¹(τ − h)`, then `ν̇ = ν̇₀ + M⁻¹Fᵀλ`;
//! - impulses: `M (ν⁺ − ν₀) = Fᵀ p`, `G ν⁺ = c` (zero but for braked joints, which keep their
//!   rates), so `(G M⁻¹ Fᵀ) p = c − G ν₀` (§6.1, §6.3).
//!
//! `G M⁻¹ Fᵀ` is solved by Gaussian elimination with partial pivoting; a pivot below
//! [`DEPENDENT_TOL`] of the largest marks a row that repeats others (two contacts and a lock that
//! say the same thing) and its multiplier is set to zero. Every buffer is sized once, for all
//! contacts sticking and every joint locked.

use nalgebra::{DMatrix, DVector, Vector3};
use spacearm_model::{FrameId, Model};

use super::events::{Contact, ContactMode};
use crate::crba::crba;
use crate::data::Data;
use crate::error::DynamicsError;
use crate::jacobian::{frame_jacobian, frame_jdot_qdot};
use crate::kinematics::frame_placement;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::rnea::nonlinear_effects;

/// A pivot of `G M⁻¹ Fᵀ` below this fraction of its largest diagonal entry is a dependent row.
pub(super) const DEPENDENT_TOL: f64 = 1e-12;
/// Below this slip speed (m/s) a sliding contact keeps its last slip direction.
const SLIP_SPEED_TOL: f64 = 1e-12;

/// One contact and its state.
#[derive(Debug, Clone)]
pub(super) struct ContactState {
    pub spec: Contact,
    /// The frame in the model integrated now (the same name in the robot and the welded robot).
    pub frame: FrameId,
    pub t1: Vector3<f64>,
    pub t2: Vector3<f64>,
    pub mode: ContactMode,
    /// The unit slip direction (world, tangential) while sliding.
    pub slip: Vector3<f64>,
    /// The contact force on the robot at the last evaluation, world axes, N.
    pub force: Vector3<f64>,
    /// Its normal part, N.
    pub normal_force: f64,
}

impl ContactState {
    pub(super) fn new(spec: Contact) -> Self {
        let (t1, t2) = spec.tangents();
        ContactState { spec, frame: spec.frame, t1, t2, mode: ContactMode::Off, slip: t1, force: Vector3::zeros(), normal_force: 0.0 }
    }
    /// The tangential part of a world vector.
    pub(super) fn tangential(&self, v: &Vector3<f64>) -> Vector3<f64> {
        v - self.spec.normal * self.spec.normal.dot(v)
    }
}

/// Contacts, locks and the buffers of their solves.
#[derive(Debug, Clone)]
pub(super) struct Constraints {
    pub contacts: Vec<ContactState>,
    /// Per joint: locked now.
    pub locked: Vec<bool>,
    /// Per joint: the lock torque at the last evaluation (0 when free), N·m or N.
    pub lock_torque: Vec<f64>,
    /// Joints held at their rates in the next impulse (braked capture).
    pub braked: bool,
    nb: usize,
    chol: DMatrix<f64>,
    g: DMatrix<f64>,
    f: DMatrix<f64>,
    y: DMatrix<f64>,
    a: DMatrix<f64>,
    b: DVector<f64>,
    bias: DVector<f64>,
    /// Per contact: the slip direction of the last evaluation (sliding contacts).
    pub slip_now: Vec<Vector3<f64>>,
    /// The impulse's `c` per row: zero, or the rate a braked joint keeps.
    target: DVector<f64>,
    nu: DVector<f64>,
    m: usize,
}

impl Constraints {
    /// For `model` (floating: the base takes the first 6 velocity entries) and `contacts`.
    pub(super) fn new(model: &Model, contacts: &[Contact]) -> Self {
        let (nv, nq) = (model.nv(), model.nq());
        let rows = 3 * contacts.len() + nq;
        Constraints {
            contacts: contacts.iter().copied().map(ContactState::new).collect(),
            locked: vec![false; nq],
            lock_torque: vec![0.0; nq],
            braked: false,
            nb: model.base_dofs(),
            chol: DMatrix::zeros(nv, nv),
            g: DMatrix::zeros(rows, nv),
            f: DMatrix::zeros(rows, nv),
            y: DMatrix::zeros(nv, rows),
            a: DMatrix::zeros(rows, rows),
            b: DVector::zeros(rows),
            bias: DVector::zeros(rows),
            target: DVector::zeros(rows),
            slip_now: vec![Vector3::x(); contacts.len()],
            nu: DVector::zeros(nv),
            m: 0,
        }
    }

    /// Whether any constraint is active (else the dynamics are ABA's).
    pub(super) fn any_active(&self) -> bool {
        self.locked.iter().any(|&l| l) || self.contacts.iter().any(|c| c.mode != ContactMode::Off)
    }

    /// Points the contacts at their frames in `model` (looked up by name in `robot`'s frames).
    pub(super) fn retarget(&mut self, robot: &Model, model: &Model) -> Result<(), DynamicsError> {
        for c in &mut self.contacts {
            let name = &robot.frame(c.spec.frame).ok_or(DynamicsError::BadFrameId(c.spec.frame.0))?.name;
            c.frame = model.frame_id(name)?;
        }
        Ok(())
    }

    /// The world position and velocity of contact `i`'s point at `(q, ν)` (poses of `data`'s base set).
    pub(super) fn point(&self, model: &Model, data: &mut Data, q: &[f64], nu: &[f64], i: usize) -> Result<(Vector3<f64>, Vector3<f64>), DynamicsError> {
        let frame = self.contacts[i].frame;
        let p = frame_placement(model, data, q, frame)?.trans;
        let j = frame_jacobian(model, data, q, frame)?;
        Ok((p, linear_velocity(j, nu)))
    }

    /// `M` at `q` into the Cholesky buffer, factored.
    pub(super) fn factor(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
        let m = crba(model, data, q)?;
        self.chol.copy_from(m);
        let nv = self.chol.nrows();
        cholesky_in_place(&mut self.chol, nv).map_err(|p| DynamicsError::NotPositiveDefinite {
            what: "the mass matrix M",
            pivot: p.index,
            value: p.value,
            hint: "a body without inertia about a free axis; give every link a positive-definite inertia",
        })
    }

    /// Fills the constraint and force rows (and `J̇ν` in `bias` when `with_bias`) of the active
    /// constraints at `(q, ν)`, and each row's impulse target (braked joints keep their rate in
    /// `nu_minus`).
    fn rows(&mut self, model: &Model, data: &mut Data, q: &[f64], nu: &[f64], with_bias: bool, nu_minus: &[f64]) -> Result<(), DynamicsError> {
        let nb = self.nb;
        self.g.fill(0.0);
        self.f.fill(0.0);
        let mut r = 0;
        for i in 0..self.contacts.len() {
            let mode = self.contacts[i].mode;
            if mode == ContactMode::Off {
                continue;
            }
            let c = &self.contacts[i];
            let (n, t1, t2, mu, frame) = (c.spec.normal, c.t1, c.t2, c.spec.mu, c.frame);
            let jac = frame_jacobian(model, data, q, frame)?;
            // The slip direction: the point's tangential velocity while it moves the way it
            // slipped (a reversal within a step keeps the friction's direction, so that the
            // stick event `v_t · u = 0` is crossed and located).
            let mut u = c.slip;
            if mode == ContactMode::Slide {
                let vt = c.tangential(&linear_velocity(jac, nu));
                if vt.norm() > SLIP_SPEED_TOL && vt.dot(&c.slip) > 0.0 {
                    u = vt.normalize();
                }
            }
            let bias = if with_bias { frame_jdot_qdot(model, data, q, nu, frame)?.fixed_rows::<3>(0).into_owned() } else { Vector3::zeros() };
            let jac = &data.jacobian;
            // `dᵀ J_p`, column by column.
            let row = |d: &Vector3<f64>, c: usize| d.x * jac[(0, c)] + d.y * jac[(1, c)] + d.z * jac[(2, c)];
            let nv = jac.ncols();
            match mode {
                ContactMode::Stick => {
                    for (k, d) in [n, t1, t2].iter().enumerate() {
                        for col in 0..nv {
                            let v = row(d, col);
                            self.g[(r + k, col)] = v;
                            self.f[(r + k, col)] = v;
                        }
                        self.bias[r + k] = d.dot(&bias);
                        self.target[r + k] = 0.0;
                    }
                    r += 3;
                }
                ContactMode::Slide => {
                    let force_dir = n - u * mu;
                    for col in 0..nv {
                        self.g[(r, col)] = row(&n, col);
                        self.f[(r, col)] = row(&force_dir, col);
                    }
                    self.bias[r] = n.dot(&bias);
                    self.target[r] = 0.0;
                    self.slip_now[i] = u;
                    r += 1;
                }
                ContactMode::Off => {}
            }
        }
        for k in 0..self.locked.len() {
            if self.locked[k] || self.braked {
                self.g[(r, nb + k)] = 1.0;
                self.f[(r, nb + k)] = 1.0;
                self.bias[r] = 0.0;
                self.target[r] = if self.locked[k] { 0.0 } else { nu_minus[nb + k] };
                r += 1;
            }
        }
        self.m = r;
        Ok(())
    }

    /// Solves `(G M⁻¹ Fᵀ) λ = b` for the `m` active rows, `b` already in `self.b`; leaves
    /// `M⁻¹Fᵀ` in `y` and `λ` in `b`.
    fn solve_multipliers(&mut self) {
        let (m, nv) = (self.m, self.chol.nrows());
        for r in 0..m {
            for c in 0..nv {
                self.y[(c, r)] = self.f[(r, c)];
            }
        }
        cholesky_solve_in_place(&self.chol, nv, &mut self.y, m);
        for i in 0..m {
            for j in 0..m {
                let mut s = 0.0;
                for c in 0..nv {
                    s += self.g[(i, c)] * self.y[(c, j)];
                }
                self.a[(i, j)] = s;
            }
        }
        gauss_solve(&mut self.a, &mut self.b, m);
    }

    /// `ν̇` at `(q, ν)` under the active constraints for generalized forces `tau` (`[0₆; τ]`);
    /// updates the contact forces and lock torques. The base pose of `data` must be set.
    pub(super) fn accelerations<'a>(
        &'a mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        nu: &[f64],
        tau: &[f64],
    ) -> Result<&'a DVector<f64>, DynamicsError> {
        self.factor(model, data, q)?;
        let h = nonlinear_effects(model, data, q, nu)?;
        for i in 0..self.nu.len() {
            self.nu[i] = tau[i] - h[i];
        }
        cholesky_solve_in_place(&self.chol, self.nu.len(), &mut self.nu, 1);
        self.rows(model, data, q, nu, true, nu)?;
        let m = self.m;
        for i in 0..m {
            let gv: f64 = (0..self.nu.len()).map(|c| self.g[(i, c)] * self.nu[c]).sum();
            self.b[i] = -self.bias[i] - gv;
        }
        self.solve_multipliers();
        for j in 0..m {
            let l = self.b[j];
            for c in 0..self.nu.len() {
                self.nu[c] += self.y[(c, j)] * l;
            }
        }
        self.read_multipliers();
        Ok(&self.nu)
    }

    /// Applies the plastic impulse that brings the active constraints to `G ν⁺ = c` from the
    /// velocity `nu` (overwritten with `ν⁺`); `nu_minus` gives the rates braked joints keep.
    /// Returns the multipliers' buffer (`p`, in row order) and leaves the contact impulses in
    /// the contacts' `force` (N·s) and the lock impulses in `lock_torque` (N·m·s).
    pub(super) fn impulse(&mut self, model: &Model, data: &mut Data, q: &[f64], nu: &mut DVector<f64>, nu_minus: &[f64]) -> Result<(), DynamicsError> {
        self.factor(model, data, q)?;
        self.rows(model, data, q, nu.as_slice(), false, nu_minus)?;
        let (m, nv) = (self.m, nu.len());
        for i in 0..m {
            let gv: f64 = (0..nv).map(|c| self.g[(i, c)] * nu[c]).sum();
            self.b[i] = self.target[i] - gv;
        }
        self.solve_multipliers();
        for j in 0..m {
            let l = self.b[j];
            for c in 0..nv {
                nu[c] += self.y[(c, j)] * l;
            }
        }
        self.read_multipliers();
        Ok(())
    }

    /// `M⁻¹ x` with the factor of the last solve.
    pub(super) fn solve_mass(&self, x: &mut DVector<f64>) {
        cholesky_solve_in_place(&self.chol, x.len(), x, 1);
    }

    /// Copies the multipliers (in `b`) into the contacts' forces and the lock torques.
    fn read_multipliers(&mut self) {
        let mut r = 0;
        for (i, c) in self.contacts.iter_mut().enumerate() {
            match c.mode {
                ContactMode::Off => {
                    c.force = Vector3::zeros();
                    c.normal_force = 0.0;
                }
                ContactMode::Stick => {
                    let (fn_, f1, f2) = (self.b[r], self.b[r + 1], self.b[r + 2]);
                    c.force = c.spec.normal * fn_ + c.t1 * f1 + c.t2 * f2;
                    c.normal_force = fn_;
                    r += 3;
                }
                ContactMode::Slide => {
                    let fn_ = self.b[r];
                    c.force = (c.spec.normal - self.slip_now[i] * c.spec.mu) * fn_;
                    c.normal_force = fn_;
                    r += 1;
                }
            }
        }
        for k in 0..self.locked.len() {
            if self.locked[k] || self.braked {
                self.lock_torque[k] = self.b[r];
                r += 1;
            } else {
                self.lock_torque[k] = 0.0;
            }
        }
    }

    /// `½ νᵀ M ν` with `M` at `q` (J).
    pub(super) fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], nu: &DVector<f64>) -> Result<f64, DynamicsError> {
        let m = crba(model, data, q)?;
        Ok(0.5 * (0..nu.len()).map(|i| nu[i] * (0..nu.len()).map(|j| m[(i, j)] * nu[j]).sum::<f64>()).sum::<f64>())
    }
}

/// `J_p ν`: the linear rows of a frame Jacobian times `ν` (world axes).
fn linear_velocity(j: &nalgebra::Matrix6xX<f64>, nu: &[f64]) -> Vector3<f64> {
    let mut v = Vector3::zeros();
    for (c, &x) in nu.iter().enumerate() {
        v += j.fixed_view::<3, 1>(0, c) * x;
    }
    v
}

/// Solves `a x = b` in place (`x` into `b`) for the leading `m × m` block by Gaussian
/// elimination with partial pivoting; a pivot below [`DEPENDENT_TOL`] of the largest diagonal
/// entry drops its row (multiplier zero).
fn gauss_solve(a: &mut DMatrix<f64>, b: &mut DVector<f64>, m: usize) {
    let scale = (0..m).map(|i| a[(i, i)].abs()).fold(0.0, f64::max);
    let tol = DEPENDENT_TOL * scale.max(f64::MIN_POSITIVE);
    let mut skip = [false; 64];
    let mut dropped = vec![];
    for k in 0..m {
        let p = (k..m).max_by(|&i, &j| a[(i, k)].abs().total_cmp(&a[(j, k)].abs())).unwrap_or(k);
        if a[(p, k)].abs() <= tol {
            // A dependent row: its multiplier is zero, its equation already satisfied.
            if k < 64 {
                skip[k] = true;
            } else {
                dropped.push(k);
            }
            for i in k..m {
                a[(i, k)] = 0.0;
            }
            a[(k, k)] = 1.0;
            continue;
        }
        if p != k {
            a.swap_rows(p, k);
            b.swap_rows(p, k);
        }
        let inv = 1.0 / a[(k, k)];
        for i in k + 1..m {
            let l = a[(i, k)] * inv;
            if l != 0.0 {
                for j in k..m {
                    a[(i, j)] -= l * a[(k, j)];
                }
                b[i] -= l * b[k];
            }
        }
    }
    for k in (0..m).rev() {
        if (k < 64 && skip[k]) || dropped.contains(&k) {
            b[k] = 0.0;
            continue;
        }
        let s: f64 = (k + 1..m).map(|j| a[(k, j)] * b[j]).sum();
        b[k] = (b[k] - s) / a[(k, k)];
    }
}
