//! `Polytope::section` (the other coordinates held at zero, as `Ellipsoid::section`) against the
//! half-spaces of the polytope it cuts, against the box section of the restricted torque map (the
//! same set built directly), against an LP over the zonotope's parameters, and against the
//! ellipsoid's section it must contain.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};
use spacearm_capability::{CapabilityError, Ellipsoid, Polytope};
use spacearm_testutil::Rng;

/// The point of the full space with `x` on `coords` and zero elsewhere.
fn lift(x: &DVector<f64>, coords: &[usize], m: usize) -> DVector<f64> {
    let mut full = DVector::zeros(m);
    for (t, &c) in coords.iter().enumerate() {
        full[c] = x[t];
    }
    full
}

/// Every vertex of the section is in `p` (lifted), tight on at least `coords.len()` of `p`'s
/// half-spaces, and satisfies every half-space of the section.
fn check_against_halfspaces(p: &Polytope, s: &Polytope, coords: &[usize]) {
    let m = p.dim();
    let k = coords.len();
    assert_eq!(s.dim(), k);
    assert!(!s.is_empty() && s.affine_dim() == k, "the section is a full {k}-D polytope");
    assert!(s.vertices().nrows() > k, "a full {k}-D polytope has more than {k} vertices");
    let (a, b) = p.halfspaces();
    let (sa, sb) = s.halfspaces();
    let tol = 1e-8 * p.vertices().row_iter().map(|v| v.norm()).fold(0.0, f64::max);
    for v in s.vertices().row_iter() {
        let v = v.transpose();
        let full = lift(&v, coords, m);
        assert!(p.contains(&full).unwrap(), "section vertex {v:?} outside the polytope");
        let tight = (0..a.nrows()).filter(|&i| (a.row(i).transpose().dot(&full) - b[i]).abs() <= tol).count();
        assert!(tight >= k, "section vertex {v:?} tight on {tight} half-spaces");
        for i in 0..sa.nrows() {
            assert!(sa.row(i).transpose().dot(&v) <= sb[i] + tol, "section vertex {v:?} violates its own half-space {i}");
        }
    }
    // Each half-space of the section is tight at some vertex (irredundant).
    for i in 0..sa.nrows() {
        let best = s.vertices().row_iter().map(|v| sb[i] - sa.row(i).dot(&v)).fold(f64::INFINITY, f64::min);
        assert!(best.abs() <= tol, "section half-space {i} is not tight at any vertex ({best})");
    }
}

/// The two vertex sets agree (same count, each matched).
fn same_vertices(x: &Polytope, y: &Polytope, tol: f64) {
    assert_eq!(x.vertices().nrows(), y.vertices().nrows(), "vertex counts {} and {}", x.vertices().nrows(), y.vertices().nrows());
    for v in x.vertices().row_iter() {
        assert!(y.vertices().row_iter().any(|w| (v - w).amax() <= tol), "vertex {v:?} has no match");
    }
}

/// A random box section with the origin inside: `Q` (N×M), `b = β` with `|βᵢ| < 0.5 τᵢ`.
fn random_section(rng: &mut Rng, m: usize, n: usize) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let q = rng.normal_matrix(n, m);
    let tau = DVector::from_fn(n, |_, _| rng.range(0.5, 2.0));
    let b = DVector::from_fn(n, |i, _| 0.5 * tau[i] * rng.signed());
    (q, b, tau)
}

#[test]
fn box_section_sections_are_the_restricted_box_sections() {
    let mut rng = Rng::new(61);
    for (m, n, coords) in [(6, 7, vec![0, 2]), (6, 7, vec![0, 2, 4]), (6, 9, vec![1]), (3, 5, vec![2, 0]), (2, 4, vec![0, 1])] {
        for _ in 0..10 {
            let (q, b, tau) = random_section(&mut rng, m, n);
            let p = Polytope::box_section(&q, &b, &tau).unwrap();
            let s = p.section(&coords).unwrap();
            check_against_halfspaces(&p, &s, &coords);
            // With the other coordinates at zero the torque map is Q's columns `coords`.
            let qc = DMatrix::from_fn(n, coords.len(), |i, j| q[(i, coords[j])]);
            let direct = Polytope::box_section(&qc, &b, &tau).unwrap();
            let tol = 1e-9 * direct.vertices().amax().max(1.0);
            same_vertices(&s, &direct, tol);
            assert!((s.volume() - direct.volume()).abs() <= 1e-9 * direct.volume(), "volumes {} and {}", s.volume(), direct.volume());
            if coords.len() == 2 {
                assert!(s.boundary_2d().is_some());
            }
        }
    }
}

/// `min cᵀx` subject to `A x ≤ b` by clarabel.
fn lp(c: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    let n = c.len();
    let (rows, cols) = a.shape();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..cols {
        for i in 0..rows {
            if a[(i, j)] != 0.0 {
                rowval.push(i);
                nzval.push(a[(i, j)]);
            }
        }
        colptr.push(rowval.len());
    }
    let a_csc = CscMatrix::new(rows, cols, colptr, rowval, nzval);
    let p = CscMatrix::new(n, n, vec![0; n + 1], vec![], vec![]);
    let settings = DefaultSettingsBuilder::default().verbose(false).tol_gap_abs(1e-11).tol_gap_rel(1e-11).tol_feas(1e-11).build().unwrap();
    let cones = [SupportedConeT::NonnegativeConeT(rows)];
    let mut s = DefaultSolver::new(&p, c.as_slice(), &a_csc, b.as_slice(), &cones, settings).unwrap();
    s.solve();
    matches!(s.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved).then(|| DVector::from_column_slice(&s.solution.x))
}

#[test]
fn zonotope_sections_match_the_lp_over_the_generators() {
    let mut rng = Rng::new(62);
    let (m, n, coords) = (4, 6, [1usize, 3]);
    for _ in 0..6 {
        let g = rng.normal_matrix(m, n);
        // The center on the plane, so that the plane cuts through the interior.
        let mut c = rng.normal_vector(m);
        for j in 0..m {
            if !coords.contains(&j) {
                c[j] = 0.0;
            }
        }
        let z = Polytope::zonotope(&g, &c).unwrap();
        let s = z.section(&coords).unwrap();
        check_against_halfspaces(&z, &s, &coords);
        // max dᵀx_c over {c + G t : |t| ≤ 1, (c + G t)_j = 0 off the plane}, by an LP in t.
        let others: Vec<usize> = (0..m).filter(|j| !coords.contains(j)).collect();
        let rows = 2 * n + 2 * others.len();
        let mut a = DMatrix::zeros(rows, n);
        let mut b = DVector::zeros(rows);
        for i in 0..n {
            a[(i, i)] = 1.0;
            a[(n + i, i)] = -1.0;
            b[i] = 1.0;
            b[n + i] = 1.0;
        }
        for (r, &j) in others.iter().enumerate() {
            for i in 0..n {
                a[(2 * n + 2 * r, i)] = g[(j, i)];
                a[(2 * n + 2 * r + 1, i)] = -g[(j, i)];
            }
            b[2 * n + 2 * r] = -c[j];
            b[2 * n + 2 * r + 1] = c[j];
        }
        for k in 0..24 {
            let th = std::f64::consts::TAU * k as f64 / 24.0 + 0.1;
            let d = DVector::from_vec(vec![th.cos(), th.sin()]);
            let cost = -DVector::from_fn(n, |i, _| d[0] * g[(coords[0], i)] + d[1] * g[(coords[1], i)]);
            let t = lp(&cost, &a, &b).expect("LP solved");
            let x = &c + &g * t;
            let want = d[0] * x[coords[0]] + d[1] * x[coords[1]];
            let got = s.support(&d).unwrap();
            assert!((got - want).abs() <= 1e-6 * (1.0 + want.abs()), "support {got} vs LP {want}");
        }
    }
}

#[test]
fn the_ellipsoid_section_lies_in_the_polytope_section() {
    let mut rng = Rng::new(63);
    for _ in 0..10 {
        let (q, b, tau) = random_section(&mut rng, 6, 7);
        let p = Polytope::box_section(&q, &b, &tau).unwrap();
        // The paper's ellipsoid of the same torque map, ‖L⁻¹(Q F + b)‖ ≤ 1: in the box.
        let a = DMatrix::from_fn(7, 6, |i, j| q[(i, j)] / tau[i]);
        let c = DVector::from_fn(7, |i, _| b[i] / tau[i]);
        let e = Ellipsoid::from_torque_map(&a, &c).unwrap().section(&[0, 2]).unwrap();
        let s = p.section(&[0, 2]).unwrap();
        for k in 0..72 {
            let th = std::f64::consts::TAU * k as f64 / 72.0;
            let d = DVector::from_vec(vec![th.cos(), th.sin()]);
            let x = e.center() + &d * e.length_along(&d).unwrap();
            assert!(s.contains(&x).unwrap(), "ellipse boundary point {x:?} outside the polygon");
        }
    }
}

#[test]
fn a_plane_missing_the_polytope_gives_an_empty_section() {
    // x ∈ [−1, 1], y ∈ [4, 6]: the line y = 0 misses it.
    let q = DMatrix::identity(2, 2);
    let p = Polytope::box_section(&q, &DVector::from_vec(vec![0.0, -5.0]), &DVector::from_vec(vec![1.0, 1.0])).unwrap();
    let s = p.section(&[0]).unwrap();
    assert!(s.is_empty() && s.vertices().nrows() == 0 && s.volume() == 0.0);
    // y = 0 in x ∈ [−1, 1], y ∈ [−1, 1] is the segment [−1, 1].
    let p = Polytope::box_section(&q, &DVector::zeros(2), &DVector::from_vec(vec![1.0, 1.0])).unwrap();
    let s = p.section(&[0]).unwrap();
    assert!((s.volume() - 2.0).abs() < 1e-12, "{}", s.volume());
    // A joint the task does not move, its bias over its limit: the polytope itself is empty.
    let q0 = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    let e = Polytope::box_section(&q0, &DVector::from_vec(vec![0.0, 0.0, 3.0]), &DVector::from_element(3, 1.0)).unwrap();
    assert!(e.is_empty() && e.section(&[1]).unwrap().is_empty());
}

#[test]
fn bad_coords_are_refused() {
    let p = Polytope::box_section(&DMatrix::identity(3, 3), &DVector::zeros(3), &DVector::from_element(3, 1.0)).unwrap();
    for coords in [vec![], vec![3], vec![0, 0]] {
        assert!(matches!(p.section(&coords), Err(CapabilityError::Shape { argument: "coords", .. })), "{coords:?}");
    }
}
