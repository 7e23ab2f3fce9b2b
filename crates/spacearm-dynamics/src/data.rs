//! `Data`: every buffer the algorithms need, allocated once per model (docs/rust.md, "Model / Data").

use nalgebra::{DMatrix, DVector, Matrix6, Matrix6xX, UnitQuaternion, Vector3, Vector6};
use spacearm_model::{FrameId, Model, ModelId};

use crate::error::DynamicsError;
use crate::joint::JointModel;
use crate::spatial::{Force, Motion, Se3, SpatialInertia};

/// Work space and results for one model, one thread. Create with [`ModelData::data`].
///
/// The dense `nv × nv` buffers (the mass matrix and its factor, `H*` and its factor) are
/// allocated by the first algorithm that needs them, so a `Data` costs O(n) until then
/// (a 12,000-link chain would otherwise hold ~4.6 GB from the start); an allocation refused
/// there is [`DynamicsError::OutOfMemory`]. After that first call (or after
/// [`Data::reserve_dense`], which allocates them all at once) no algorithm of this crate
/// allocates.
#[derive(Debug, Clone)]
pub struct Data {
    /// The model this data was made for ([`Data::check`]), and its name for the error.
    pub(crate) model: ModelId,
    pub(crate) model_name: String,
    pub(crate) nq: usize,
    pub(crate) nv: usize,
    pub(crate) nb: usize,
    pub(crate) floating: bool,
    /// The base pose as the user set it (absolute, world), and its quaternion `[x, y, z, w]`
    /// exactly as given (reported back unchanged, sign included).
    pub(crate) base_pose: Se3,
    pub(crate) base_quaternion: [f64; 4],
    // Model constants in the form the loops want.
    pub(crate) parent: Vec<Option<usize>>,
    pub(crate) joints: Vec<JointModel>,
    pub(crate) inertia: Vec<SpatialInertia>,
    pub(crate) base_inertia: SpatialInertia,
    pub(crate) frame_body: Vec<Option<usize>>,
    pub(crate) frame_placement: Vec<Se3>,
    // Kinematics: `li_x`, `o_x` poses; `v`, `a`, `f` body-frame twists, accelerations, forces
    // (RNEA, `update_velocities_bias`); `o_s` world motion subspaces ⁰Sᵢ; `o_v`, `o_a` world
    // twists and accelerations (ABA); `ic[i]` the contributions to Iᶜᵢ (body coordinates) of the
    // children of body i other than i + 1 (CRBA).
    //
    // The `o_` quantities (`⁰` in the comments) are in the BASE FRAME (origin and axes), not in
    // the world: every spatial quantity is referred to the base origin, so moments `r × f` never
    // involve the base's distance from the world origin (7e6 m in orbit would cancel
    // catastrophically), and the algorithms compute the same numbers, bit for bit, whatever
    // the base pose. World axes and positions appear only in outputs: the base rotation is
    // applied to what an API reports in world axes (Jacobians, `A_g`, `J*`, `K`, ...), and the
    // base translation is added only where it reports an absolute world position
    // (`Data::body_pose`, `frame_placement`, `center_of_mass`, the CoM and hand point of §4).
    pub(crate) li_x: Vec<Se3>,
    pub(crate) o_x: Vec<Se3>,
    /// `o_x` belongs to the same `q` as `li_x`. The RNEA needs `λXᵢ` only and leaves `o_x`
    /// stale (clearing this); [`Data::body_pose`] then composes the poses from `li_x`.
    pub(crate) poses_current: bool,
    pub(crate) v: Vec<Motion>,
    pub(crate) a: Vec<Motion>,
    pub(crate) f: Vec<Force>,
    pub(crate) o_s: Vec<Motion>,
    pub(crate) o_v: Vec<Motion>,
    pub(crate) o_a: Vec<Motion>,
    pub(crate) ic: Vec<SpatialInertia>,
    // CRBA topology (crate::crba): a body's composite inertia goes to its parent in registers when
    // the parent is the previous index, else through `ic`: `ic_first[i]`, body i is the first
    // child of its parent to write there (the highest index); `ic_from_memory[i]`, body i has a
    // child other than `i + 1`.
    pub(crate) ic_first: Vec<bool>,
    pub(crate) ic_from_memory: Vec<bool>,
    // Results and linear-algebra scratch.
    pub(crate) tau: DVector<f64>,
    pub(crate) mass_matrix: DMatrix<f64>,
    pub(crate) jacobian: Matrix6xX<f64>,
    pub(crate) chol: DMatrix<f64>,
    pub(crate) minv_jt: DMatrix<f64>,
    pub(crate) lambda: Matrix6<f64>,
    // Free-flying buffers (crate::centroidal, crate::free_flying; docs/theory.md §4): the centroidal
    // result (A_g is 6 × nv) and the free-flying one (J*, H*, H_b⁻¹H_bm, the H* factor, H*⁻¹J*ᵀ).
    // Sized 0 for a fixed base, which those algorithms reject.
    pub(crate) centroidal: crate::centroidal::Centroidal,
    pub(crate) free_flying: crate::free_flying::FreeFlying,
    // ∂J*/∂q, ∂H*/∂q (crate::derivatives): empty until the first call, which sizes them (O(n³)).
    pub(crate) ff_derivatives: crate::derivatives::FreeFlyingDerivatives,
    // ABA buffers (crate::aba, RBDA Table 7.1 in world coordinates): per body IAᵢ, pAᵢ,
    // cᵢ = vᵢ × vJ, Uᵢ = IAᵢSᵢ, Dᵢ = SᵢᵀUᵢ, uᵢ = τᵢ − SᵢᵀpAᵢ; and the result ν̇.
    pub(crate) aba_ia: Vec<Matrix6<f64>>,
    pub(crate) aba_pa: Vec<Vector6<f64>>,
    pub(crate) aba_c: Vec<Motion>,
    pub(crate) aba_big_u: Vec<Vector6<f64>>,
    pub(crate) aba_d: Vec<f64>,
    pub(crate) aba_u: Vec<f64>,
    pub(crate) qdd: DVector<f64>,
}

/// `model.data()`.
pub trait ModelData {
    /// Allocates the [`Data`] for this model (base pose: identity).
    fn data(&self) -> Data;
}

impl ModelData for Model {
    fn data(&self) -> Data {
        Data::new(self)
    }
}

impl Data {
    /// The workspace for `model` (the same as `model.data()`): every buffer its algorithms use,
    /// sized once, tied to this model by its [`ModelId`].
    pub fn new(model: &Model) -> Self {
        let n = model.nq();
        let nv = model.nv();
        let bodies = model.bodies();
        Data {
            model: model.id(),
            model_name: model.name().to_owned(),
            nq: n,
            nv,
            nb: model.base_dofs(),
            floating: model.is_floating(),
            base_pose: Se3::IDENTITY,
            base_quaternion: [0.0, 0.0, 0.0, 1.0],
            parent: bodies.iter().map(|b| b.parent).collect(),
            joints: bodies.iter().map(|b| JointModel::new(&b.joint)).collect(),
            inertia: bodies.iter().map(|b| SpatialInertia::from_inertia(&b.inertia)).collect(),
            base_inertia: SpatialInertia::from_inertia(model.base_inertia()),
            frame_body: model.frames().iter().map(|f| f.body).collect(),
            frame_placement: model.frames().iter().map(|f| Se3::from_isometry(&f.placement)).collect(),
            li_x: vec![Se3::IDENTITY; n],
            o_x: vec![Se3::IDENTITY; n],
            poses_current: true,
            v: vec![Motion::ZERO; n],
            a: vec![Motion::ZERO; n],
            f: vec![Force::ZERO; n],
            o_s: vec![Motion::ZERO; n],
            o_v: vec![Motion::ZERO; n],
            o_a: vec![Motion::ZERO; n],
            ic: vec![SpatialInertia::ZERO; n],
            ic_first: (0..n).map(|i| bodies[i].parent.is_some_and(|p| p + 1 != i && !(i + 1..n).any(|j| bodies[j].parent == Some(p)))).collect(),
            ic_from_memory: (0..n).map(|i| (i + 2..n).any(|j| bodies[j].parent == Some(i))).collect(),
            tau: DVector::zeros(nv),
            // Dense nv × nv buffers: allocated on first use (`dense`).
            mass_matrix: DMatrix::zeros(0, 0),
            jacobian: Matrix6xX::zeros(nv),
            chol: DMatrix::zeros(0, 0),
            minv_jt: DMatrix::zeros(nv, 6),
            lambda: Matrix6::zeros(),
            // Free-flying buffers
            centroidal: crate::centroidal::Centroidal::new(if model.is_floating() { nv } else { 0 }),
            free_flying: crate::free_flying::FreeFlying::new(if model.is_floating() { n } else { 0 }),
            ff_derivatives: crate::derivatives::FreeFlyingDerivatives::default(),
            // ABA buffers
            aba_ia: vec![Matrix6::zeros(); n],
            aba_pa: vec![Vector6::zeros(); n],
            aba_c: vec![Motion::ZERO; n],
            aba_big_u: vec![Vector6::zeros(); n],
            aba_d: vec![0.0; n],
            aba_u: vec![0.0; n],
            qdd: DVector::zeros(nv),
        }
    }

    /// Sets the base pose: position (m) and unit quaternion `[x, y, z, w]` of the root link in
    /// the world. The quaternion must have norm 1 within 1e-9 (it is not rescaled silently).
    pub fn set_base_pose(&mut self, position: [f64; 3], quaternion_xyzw: [f64; 4]) -> Result<(), DynamicsError> {
        if !position.iter().chain(quaternion_xyzw.iter()).all(|x| x.is_finite()) {
            return Err(DynamicsError::BadBasePose(format!("non-finite value in {position:?} / {quaternion_xyzw:?}")));
        }
        let [x, y, z, w] = quaternion_xyzw;
        let q = nalgebra::Quaternion::new(w, x, y, z);
        if (q.norm() - 1.0).abs() > 1e-9 {
            return Err(DynamicsError::BadBasePose(format!("quaternion {quaternion_xyzw:?} has norm {}, not 1", q.norm())));
        }
        let r = UnitQuaternion::new_unchecked(q).to_rotation_matrix();
        self.base_pose = Se3 { rot: *r.matrix(), trans: Vector3::from(position) };
        self.base_quaternion = quaternion_xyzw;
        Ok(())
    }

    /// Sets the base pose from a checked rotation and its unit quaternion (the simulator's state).
    pub(crate) fn set_base_pose_checked(&mut self, pose: Se3, quaternion_xyzw: [f64; 4]) {
        self.base_pose = pose;
        self.base_quaternion = quaternion_xyzw;
    }

    /// The base pose (root link in the world).
    pub fn base_pose(&self) -> Se3 {
        self.base_pose
    }
    /// The base orientation exactly as given to [`Data::set_base_pose`] (`[x, y, z, w]`; `q` and
    /// `−q` are the same rotation, and the sign given is the one reported).
    pub fn base_quaternion(&self) -> [f64; 4] {
        self.base_quaternion
    }
    /// An absolute world position from a point `p` given in world axes relative to the base
    /// origin (the base translation added once, at the output).
    #[inline]
    pub(crate) fn world_point_of(&self, p: &Vector3<f64>) -> Vector3<f64> {
        p + self.base_pose.trans
    }
    /// A base-frame pose (`o_x`) as a world pose.
    #[inline]
    pub(crate) fn world_pose(&self, x: &Se3) -> Se3 {
        Se3 { rot: self.base_pose.rot * x.rot, trans: self.world_point_of(&(self.base_pose.rot * x.trans)) }
    }
    /// A base-frame pose (`o_x`) in world axes, still relative to the base origin.
    #[inline]
    pub(crate) fn world_axes(&self, x: &Se3) -> Se3 {
        Se3 { rot: self.base_pose.rot * x.rot, trans: self.base_pose.rot * x.trans }
    }
    /// World pose of body `i` at the joint positions of the last algorithm run on this data
    /// (`None` past the last body).
    pub fn body_pose(&self, i: usize) -> Option<Se3> {
        if self.poses_current {
            return self.o_x.get(i).map(|x| self.world_pose(x));
        }
        // ⁰Xᵢ = ⁰X_root ⋯ λXᵢ from the joint transforms the last pass left.
        let mut x = *self.li_x.get(i)?;
        let mut body = self.parent[i];
        while let Some(p) = body {
            x = self.li_x[p].compose(&x);
            body = self.parent[p];
        }
        Some(self.world_pose(&x))
    }
    /// Torques of the last [`rnea`](fn@crate::rnea) call.
    pub fn tau(&self) -> &DVector<f64> {
        &self.tau
    }
    /// Mass matrix of the last [`crba`](fn@crate::crba) call (both triangles filled); 0 × 0
    /// before the first one.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass_matrix
    }
    /// Jacobian of the last [`crate::frame_jacobian`] call.
    pub fn jacobian(&self) -> &Matrix6xX<f64> {
        &self.jacobian
    }
    /// Accelerations `ν̇` of the last [`aba`](fn@crate::aba) call.
    pub fn qdd(&self) -> &DVector<f64> {
        &self.qdd
    }

    /// Allocates now every dense buffer the algorithms would allocate on first use (for callers
    /// that promise no allocation after setup, e.g. the C API's `sa_data_new`).
    pub fn reserve_dense(&mut self) -> Result<(), DynamicsError> {
        let nv = self.nv;
        dense(&mut self.mass_matrix, nv, nv, "the mass matrix")?;
        dense(&mut self.chol, nv, nv, "the mass matrix factor")?;
        if self.floating {
            self.free_flying.reserve(self.nq)?;
        }
        Ok(())
    }

    /// The identity of the model this data was made for.
    pub fn model_id(&self) -> ModelId {
        self.model
    }

    /// Errors unless this data was made for `model` (or a clone of it): the data holds that
    /// model's inertias and joints, so any other pairing would compute the other model.
    pub fn check(&self, model: &Model) -> Result<(), DynamicsError> {
        if self.model != model.id() {
            return Err(DynamicsError::DataMismatch {
                data_model: format!("'{}' {}", self.model_name, self.model),
                model: format!("'{}' {}", model.name(), model.id()),
            });
        }
        Ok(())
    }

    pub(crate) fn check_frame(&self, frame: FrameId) -> Result<(), DynamicsError> {
        if frame.0 >= self.frame_body.len() { Err(DynamicsError::BadFrameId(frame.0)) } else { Ok(()) }
    }
}

/// Sizes `m` to `rows × cols` (zeros) unless it has that shape already: the lazy dense buffers
/// of [`Data`]. A refused allocation is [`DynamicsError::OutOfMemory`], never an abort.
pub(crate) fn dense(m: &mut DMatrix<f64>, rows: usize, cols: usize, what: &'static str) -> Result<(), DynamicsError> {
    if m.shape() == (rows, cols) {
        return Ok(());
    }
    let bytes = rows as u128 * cols as u128 * 8;
    let refused = || DynamicsError::OutOfMemory { what: format!("{what} ({rows} × {cols})"), bytes };
    let len = rows.checked_mul(cols).ok_or_else(refused)?;
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| refused())?;
    v.resize(len, 0.0);
    *m = DMatrix::from_vec(rows, cols, v);
    Ok(())
}
