//! The free-flying IME zonotope of the shipped sat7 (100 kg payload, its URDF torque limits)
//! on the 1024 seeded `States::bench` postures through the front door, against references
//! computed here from the physics (docs/theory.md §7):
//!
//! - volume = `2^M Σ_S |det G*_S|` over the M-subsets of the generators
//!   `G* = ((W·S)⁻¹ + Λ*⁻¹)⁻¹ J* H*⁻¹ L` built here from `J*`, `H*`, `W·S`;
//! - the support `max dᵀv` over the vertices is the zonotope's `Σᵢ |gᵢᵀd|` in random directions;
//! - every half-space `nᵀx ≤ h` supports it (`h = Σᵢ |gᵢᵀn|`) and is a facet (tight at vertices
//!   spanning M − 1 dimensions);
//! - every vertex is tight at half-spaces whose normals span all M axes (an extreme point, not a
//!   point on a face or a rounding twin) and is the sign point `Σᵢ sign(gᵢᵀd) gᵢ` of its cone.
//!
//! sat7's free-flying generators have one exact dependency among five of them (theory §7): the
//! degenerate case, where rounding decides the combinatorics. Before the closed-form forward map
//! and the conditioning-aware plane test, 8 of these postures had 124–126 "vertices" (120 are
//! extreme) and one (796, near a second, 3e-5 dependency) a volume off by a factor 1.5.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use spacearm_capability::{CapabilityRequest, CapabilityWorkspace, ImeVariant, Task, TaskAxes};
use spacearm_dynamics::{ModelData, Payload, effective_payload_of, free_flying_terms};
use spacearm_model::{Base, Model};
use spacearm_testutil::{Rng, States};

/// `2^M Σ_S |det g_S|` over the M-subsets of the columns of `g`.
fn zonotope_volume_formula(g: &DMatrix<f64>) -> f64 {
    let (m, n) = g.shape();
    let mut total = 0.0;
    for mask in 0u32..(1 << n) {
        if mask.count_ones() as usize == m {
            let cols: Vec<usize> = (0..n).filter(|i| mask & (1 << i) != 0).collect();
            total += DMatrix::from_fn(m, m, |r, c| g[(r, cols[c])]).determinant().abs();
        }
    }
    total * 2f64.powi(m as i32)
}

#[test]
fn sat7_free_flying_zonotopes_match_their_generators() {
    let model = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf"), Base::Floating).unwrap();
    let hand = model.frame_id("hand").unwrap();
    let mut data = model.data();
    let states = States::bench(&model);
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 10.4).unwrap();
    let request = CapabilityRequest::ime(Task::new(hand).axes(TaskAxes::ALL), payload).variant(ImeVariant::TorqueOptimal);
    let ws = CapabilityWorkspace::new(&model, &request).unwrap();
    let limits = DMatrix::from_diagonal(&DVector::from_vec(model.effort_limits()));
    let n = 7;
    let mut rng = Rng(20261217);
    let mut checked = 0;
    for i in 0..states.len() {
        let q = states.q(i);
        let Ok(p) = ws.evaluate_polytope(&model, &mut data, q) else { continue };
        let ff = free_flying_terms(&model, &mut data, q, hand).unwrap();
        let js = DMatrix::from_column_slice(6, n, ff.j_star.as_slice());
        let h_inv = DMatrix::from_column_slice(n, n, ff.h_star.as_slice()).try_inverse().unwrap();
        let ws6 = effective_payload_of(ff, &payload).unwrap();
        let ws_inv = DMatrix::from_column_slice(6, 6, ws6.try_inverse().unwrap().as_slice());
        let g = (ws_inv + &js * &h_inv * js.transpose()).try_inverse().unwrap() * &js * &h_inv * &limits;
        let support = |d: &DVector<f64>| g.column_iter().map(|c| c.dot(d).abs()).sum::<f64>();
        let scale = g.column_iter().map(|c| c.norm()).sum::<f64>();
        let tol = 1e-9 * scale;

        let reference = zonotope_volume_formula(&g);
        assert!((p.volume() - reference).abs() <= 1e-9 * reference, "state {i}: volume {} vs 2^M Σ|det G_S| {reference}", p.volume());
        for _ in 0..20 {
            let d = rng.unit_vector(6);
            let from_vertices = p.vertices().row_iter().map(|v| v.transpose().dot(&d)).fold(f64::NEG_INFINITY, f64::max);
            assert!((support(&d) - from_vertices).abs() <= tol, "state {i}: support {from_vertices} from the vertices vs Σ|gᵢᵀd| {}", support(&d));
        }
        let (a, b) = p.halfspaces();
        let verts: Vec<DVector<f64>> = p.vertices().row_iter().map(|v| v.transpose()).collect();
        for (k, nk) in a.row_iter().enumerate() {
            let nk = nk.transpose();
            assert!((b[k] - support(&nk)).abs() <= tol, "state {i}: half-space {k} offset {} vs support {}", b[k], support(&nk));
            let on: Vec<&DVector<f64>> = verts.iter().filter(|v| (nk.dot(v) - b[k]).abs() <= tol).collect();
            let diffs = DMatrix::from_fn(6, on.len().saturating_sub(1), |r, c| on[c + 1][r] - on[0][r]);
            assert_eq!(diffs.rank(1e-7 * scale), 5, "state {i}: half-space {k} is not a facet ({} vertices on it)", on.len());
        }
        for (k, v) in verts.iter().enumerate() {
            let tight: Vec<usize> = (0..a.nrows()).filter(|&r| (a.row(r).transpose().dot(v) - b[r]).abs() <= tol).collect();
            let cone = DMatrix::from_fn(tight.len(), 6, |r, c| a[(tight[r], c)]);
            assert_eq!(cone.rank(1e-9), 6, "state {i}: vertex {k} of {} is tight at {} half-spaces (not extreme)", verts.len(), tight.len());
            // The sum of the tight normals is inside the vertex's normal cone, where the
            // zonotope's support point is Σᵢ sign(gᵢᵀd) gᵢ.
            let d = cone.row_sum().transpose();
            let s = DVector::from_iterator(n, g.column_iter().map(|c| c.dot(&d).signum()));
            assert!((&g * s - v).amax() <= tol, "state {i}: vertex {k} is not the sign point of its normal cone");
        }
        checked += 1;
    }
    assert!(checked > 1000, "only {checked} of {} states evaluated", states.len());
}
