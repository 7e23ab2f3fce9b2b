//! Worked example 1 (docs/theory.md §3, paper Figs. 3–7): the jumping leg.
//!
//! The 2-DOF leg of [`crate::models::jumping_leg`] with its foot pinned, the 1 kg body carried
//! at the hip as a point-mass payload, `τ^lim = 10 N·m`, task `[vx, vz]`, at rest and without
//! gravity in `b` (so the sets are centred at zero, Eq. 18).

use nalgebra::{DVector, Vector3};
use serde::Serialize;
use spacearm_capability::fixed_base::{Task, TorqueLimits, dme_at, ime_at, mfe_at};
use spacearm_capability::{CapabilityError, Ellipsoid, ImeVariant, TaskAxes, TaskAxis};
use spacearm_dynamics::{Data, ModelData, Payload};
use spacearm_model::Model;

/// Body (payload) mass, kg.
pub const BODY_MASS: f64 = 1.0;
/// Joint torque limit, N·m.
pub const TORQUE_LIMIT: f64 = 10.0;

/// One ellipse in the x–z plane.
#[derive(Debug, Clone, Serialize)]
pub struct Ellipse {
    /// Semi-axis lengths, largest first (N for IME/MFE, m/s² for the DME).
    pub semi_axes: [f64; 2],
    /// Unit principal directions `[x, z]`, matching `semi_axes`.
    pub axes: [[f64; 2]; 2],
    /// Centre `[x, z]`, in the units of `semi_axes` (zero here: `b = 0`, docs/theory.md §2.1).
    pub center: [f64; 2],
    /// Length from the centre along +x, in the units of `semi_axes`.
    pub along_x: f64,
    /// Length from the centre along +z, in the units of `semi_axes`.
    pub along_z: f64,
    /// Whether the set is empty (the bias torque alone exceeds the limits, docs/theory.md §2.1).
    pub empty: bool,
}

impl Ellipse {
    fn from(e: &Ellipsoid) -> Result<Self, CapabilityError> {
        let s = e.semi_axes();
        let a = e.axes();
        let c = e.center();
        Ok(Ellipse {
            semi_axes: [s[0], s[1]],
            axes: [[a[(0, 0)], a[(1, 0)]], [a[(0, 1)], a[(1, 1)]]],
            center: [c[0], c[1]],
            along_x: e.length_along(&DVector::from_vec(vec![1.0, 0.0]))?,
            along_z: e.length_along(&DVector::from_vec(vec![0.0, 1.0]))?,
            empty: e.is_empty(),
        })
    }
}

/// The three sets at one posture.
#[derive(Debug, Clone, Serialize)]
pub struct Posture {
    /// `φ₁`, the foot joint's angle from the ground, rad.
    pub phi1: f64,
    /// `φ₂`, the knee's angle relative to link 1, rad.
    pub phi2: f64,
    /// Hip position `[x, z]`, m.
    pub hip: [f64; 2],
    /// The IME with the 1 kg body as payload, N (docs/theory.md §2.1).
    pub ime: Ellipse,
    /// The DME, m/s² (docs/theory.md §2.2).
    pub dme: Ellipse,
    /// The MFE, N (docs/theory.md §2.2).
    pub mfe: Ellipse,
}

/// The Fig. 4/5 sweep with the foot under the hip, `φ₂ = π − 2φ₁`.
#[derive(Debug, Clone, Serialize)]
pub struct Sweep {
    /// The `φ₁` samples, rad: 0.05 to 1.50 in steps of 0.005.
    pub phi1: Vec<f64>,
    /// IME length along +z, N (Fig. 4).
    pub ime_z: Vec<f64>,
    /// DME length along +z, m/s² (Fig. 5).
    pub dme_z: Vec<f64>,
    /// `φ₁` of the IME peak (golden-section refined), rad.
    pub peak_phi1: f64,
    /// The IME length along +z at `peak_phi1`, N.
    pub peak_ime_z: f64,
}

/// Everything the example prints.
#[derive(Debug, Clone, Serialize)]
pub struct JumpingLeg {
    /// Fig. 3: the three sets at `φ₁ = 45°, φ₂ = 90°`.
    pub fig3: Posture,
    /// Figs. 4–5: the sweep with the foot under the hip.
    pub fig4: Sweep,
    /// Figs. 6–7: four postures on the sweep.
    pub fig67: Vec<Posture>,
}

/// The leg, its data with gravity off (the paper's figures), and the task.
pub struct Leg {
    /// The leg, with gravity set to zero.
    pub model: Model,
    /// The workspace of `model`.
    pub data: Data,
    /// Frame `hip`, task axes `[vx, vz]`, `τ^lim = 10 N·m` on both joints.
    pub task: Task,
}

impl Leg {
    /// Sets up the study on `model` (the built-in leg or the shipped URDF): gravity off, the task
    /// at frame `hip`. Fails if `model` has no frame `hip`.
    pub fn new(mut model: Model) -> Result<Self, CapabilityError> {
        model.set_gravity(Vector3::zeros()).map_err(spacearm_dynamics::DynamicsError::from)?;
        let data = model.data();
        let hip = model.frame_id("hip")?;
        let axes = TaskAxes::new(&[TaskAxis::Vx, TaskAxis::Vz])?;
        let task = Task::new(hip).axes(axes).torque_limits(TorqueLimits::Given(vec![TORQUE_LIMIT; 2]));
        Ok(Leg { model, data, task })
    }

    /// IME, DME and MFE at `(φ₁, φ₂)`, rad, at rest, and the hip position there.
    pub fn posture(&mut self, phi1: f64, phi2: f64) -> Result<Posture, CapabilityError> {
        let q = [phi1, phi2];
        let rest = [0.0; 2];
        let payload = Payload::point_mass(BODY_MASS)?;
        let ime = ime_at(&self.model, &mut self.data, &q, &rest, &self.task, &payload, ImeVariant::Paper)?;
        let dme = dme_at(&self.model, &mut self.data, &q, &rest, &self.task, ImeVariant::Paper)?;
        let mfe = mfe_at(&self.model, &mut self.data, &q, &self.task, ImeVariant::Paper)?;
        let hip = spacearm_dynamics::frame_placement(&self.model, &mut self.data, &q, self.task.frame)?.trans;
        Ok(Posture { phi1, phi2, hip: [hip.x, hip.z], ime: Ellipse::from(&ime)?, dme: Ellipse::from(&dme)?, mfe: Ellipse::from(&mfe)? })
    }

    /// IME length along +z with the foot under the hip.
    pub fn ime_z(&mut self, phi1: f64) -> Result<f64, CapabilityError> {
        let q = [phi1, std::f64::consts::PI - 2.0 * phi1];
        let e = ime_at(&self.model, &mut self.data, &q, &[0.0; 2], &self.task, &Payload::point_mass(BODY_MASS)?, ImeVariant::Paper)?;
        e.length_along(&DVector::from_vec(vec![0.0, 1.0]))
    }

    /// DME length along +z with the foot under the hip.
    pub fn dme_z(&mut self, phi1: f64) -> Result<f64, CapabilityError> {
        let q = [phi1, std::f64::consts::PI - 2.0 * phi1];
        let e = dme_at(&self.model, &mut self.data, &q, &[0.0; 2], &self.task, ImeVariant::Paper)?;
        e.length_along(&DVector::from_vec(vec![0.0, 1.0]))
    }
}

/// Runs the whole study on `model` (the built-in leg or the shipped URDF).
pub fn run(model: Model) -> Result<JumpingLeg, CapabilityError> {
    let mut leg = Leg::new(model)?;
    let fig3 = leg.posture(45f64.to_radians(), 90f64.to_radians())?;
    // φ₁ ∈ [0.05, 1.50] rad: both ends stop short of the folded (φ₁ → 0) and stretched
    // (φ₁ → π/2) singular postures.
    let phi1: Vec<f64> = (0..=290).map(|k| 0.05 + 0.005 * k as f64).collect();
    let mut ime_z = Vec::with_capacity(phi1.len());
    let mut dme_z = Vec::with_capacity(phi1.len());
    for &p in &phi1 {
        ime_z.push(leg.ime_z(p)?);
        dme_z.push(leg.dme_z(p)?);
    }
    let k = (0..ime_z.len()).max_by(|&a, &b| ime_z[a].total_cmp(&ime_z[b])).unwrap_or(0);
    let (lo, hi) = (phi1[k.saturating_sub(1)], phi1[(k + 1).min(phi1.len() - 1)]);
    let peak_phi1 = golden_max(lo, hi, |p| leg.ime_z(p))?;
    let peak_ime_z = leg.ime_z(peak_phi1)?;
    let fig67 =
        [30.0f64, 45.0, 60.0, 75.0].iter().map(|d| leg.posture(d.to_radians(), std::f64::consts::PI - 2.0 * d.to_radians())).collect::<Result<Vec<_>, _>>()?;
    Ok(JumpingLeg { fig3, fig4: Sweep { phi1, ime_z, dme_z, peak_phi1, peak_ime_z }, fig67 })
}

/// Maximizer of a unimodal `f` on `[lo, hi]` to 1e-9 rad.
fn golden_max(mut lo: f64, mut hi: f64, mut f: impl FnMut(f64) -> Result<f64, CapabilityError>) -> Result<f64, CapabilityError> {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    while hi - lo > 1e-9 {
        if fa > fb {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - r * (hi - lo);
            fa = f(a)?;
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + r * (hi - lo);
            fb = f(b)?;
        }
    }
    Ok(0.5 * (lo + hi))
}
