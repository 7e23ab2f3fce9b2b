//! The exact polytopes of `spacearm_capability::polytope` (docs/theory.md §7) against
//! independent references: support functions and inscribed balls by an LP (clarabel), volumes by
//! the zonotope determinant formula and Monte Carlo, the vertex/half-space descriptions against
//! each other, the containments with the ellipsoids, and degenerate and invalid inputs.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};
use spacearm_capability::{CapabilityError, Ellipsoid, Polytope, Reach};
use spacearm_testutil::Rng;

/// A dense matrix as clarabel's CSC (all entries, zeros dropped).
fn csc(a: &DMatrix<f64>) -> CscMatrix<f64> {
    let (m, n) = a.shape();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..m {
            if a[(i, j)] != 0.0 {
                rowval.push(i);
                nzval.push(a[(i, j)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// `min cᵀx` subject to `A x ≤ b` (and `x[..eq]`-free equalities none): the optimal `x`, or
/// `None` when clarabel does not report it solved.
fn lp(c: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    let n = c.len();
    let p = CscMatrix::new(n, n, vec![0; n + 1], vec![], vec![]);
    let settings = DefaultSettingsBuilder::default().verbose(false).tol_gap_abs(1e-11).tol_gap_rel(1e-11).tol_feas(1e-11).build().unwrap();
    let cones = [SupportedConeT::NonnegativeConeT(a.nrows())];
    let mut s = DefaultSolver::new(&p, c.as_slice(), &csc(a), b.as_slice(), &cones, settings).unwrap();
    s.solve();
    matches!(s.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved).then(|| DVector::from_column_slice(&s.solution.x))
}

/// `max_{|t| ≤ 1} dᵀ(c + G t)` by the LP over `t`.
fn zonotope_support_lp(g: &DMatrix<f64>, c: &DVector<f64>, d: &DVector<f64>) -> f64 {
    let n = g.ncols();
    let cost = -(g.transpose() * d);
    let a = DMatrix::identity(n, n).insert_rows(n, n, 0.0);
    let mut a = a;
    for i in 0..n {
        a[(n + i, i)] = -1.0;
    }
    let t = lp(&cost, &a, &DVector::from_element(2 * n, 1.0)).expect("zonotope LP solved");
    d.dot(&(c + g * t))
}

/// `[Q; −Q] F ≤ [τ − b; τ + b]`.
fn section_rows(q: &DMatrix<f64>, b: &DVector<f64>, tau: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let n = q.nrows();
    let mut a = DMatrix::zeros(2 * n, q.ncols());
    a.rows_mut(0, n).copy_from(q);
    a.rows_mut(n, n).copy_from(&(-q));
    let mut r = DVector::zeros(2 * n);
    r.rows_mut(0, n).copy_from(&(tau - b));
    r.rows_mut(n, n).copy_from(&(tau + b));
    (a, r)
}

/// `max dᵀF` over the box section, by the LP over `F`.
fn section_support_lp(q: &DMatrix<f64>, b: &DVector<f64>, tau: &DVector<f64>, d: &DVector<f64>) -> f64 {
    let (a, r) = section_rows(q, b, tau);
    let f = lp(&(-d), &a, &r).expect("section LP solved");
    d.dot(&f)
}

fn unit(d: &DVector<f64>) -> DVector<f64> {
    d / d.norm()
}

/// A random zonotope: `G` (M×N, normal entries scaled by limits in [0.5, 2]) and a center.
fn random_zonotope(rng: &mut Rng, m: usize, n: usize) -> (DMatrix<f64>, DVector<f64>) {
    let mut g = rng.normal_matrix(m, n);
    for j in 0..n {
        let s = rng.range(0.5, 2.0);
        g.column_mut(j).scale_mut(s);
    }
    (g, rng.normal_vector(m))
}

/// A random non-empty box section: `Q` (N×M), limits in [0.5, 2], bias `b = −Q F₀ + β` with
/// `|βᵢ| < 0.5 τᵢ` (so `F₀` is inside).
fn random_section(rng: &mut Rng, m: usize, n: usize) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let q = rng.normal_matrix(n, m);
    let tau = DVector::from_fn(n, |_, _| rng.range(0.5, 2.0));
    let f0 = rng.normal_vector(m);
    let beta = DVector::from_fn(n, |i, _| 0.5 * tau[i] * rng.signed());
    let b = -(&q * f0) + beta;
    (q, b, tau)
}

fn row(p: &Polytope, i: usize) -> DVector<f64> {
    p.vertices().row(i).transpose()
}

/// Every vertex satisfies every half-space; every half-space has a unit normal and is tight at
/// vertices spanning an (M−1)-dimensional plane (≥ M affinely independent ones); no two alike.
fn check_descriptions(p: &Polytope, what: &str) {
    let m = p.dim();
    let (a, b) = p.halfspaces();
    let tol = 1e-8 * (1.0 + p.vertices().amax());
    for k in 0..a.nrows() {
        let n = a.row(k).transpose();
        assert!((n.norm() - 1.0).abs() < 1e-12, "{what}: normal {k} not unit");
        let mut tight = Vec::new();
        for i in 0..p.vertices().nrows() {
            let s = n.dot(&row(p, i)) - b[k];
            assert!(s <= tol, "{what}: vertex {i} violates half-space {k} by {s}");
            if s.abs() <= tol {
                tight.push(row(p, i));
            }
        }
        assert!(tight.len() >= m, "{what}: half-space {k} tight at {} < M vertices", tight.len());
        let diffs = DMatrix::from_fn(m, tight.len() - 1, |r, c| tight[c + 1][r] - tight[0][r]);
        let rank = if m == 1 { 0 } else { diffs.rank(1e-7 * (1.0 + diffs.amax())) };
        assert_eq!(rank, m - 1, "{what}: half-space {k} is not a facet (tight vertices span {rank} dimensions)");
        for k2 in 0..k {
            let same = (a.row(k2) - a.row(k)).amax() < 1e-9 && (b[k2] - b[k]).abs() < tol;
            assert!(!same, "{what}: half-spaces {k2} and {k} coincide");
        }
    }
    for i in 0..p.vertices().nrows() {
        for j in 0..i {
            assert!((row(p, i) - row(p, j)).amax() > tol, "{what}: vertices {i} and {j} coincide");
        }
    }
}

/// The support function `max dᵀF` of an ellipsoid (`d` unit): `dᵀF₀ + ‖diag(a) Uᵀd‖` from its
/// semi-axes `a` and axes `U`.
fn ellipsoid_support(e: &Ellipsoid, d: &DVector<f64>) -> f64 {
    let proj = e.axes().transpose() * d;
    d.dot(e.center()) + proj.component_mul(e.semi_axes()).norm()
}

fn binomial(n: usize, k: usize) -> usize {
    if k > n { 0 } else { (0..k).fold(1, |c, i| c * (n - i) / (i + 1)) }
}

#[test]
fn zonotope_support_matches_lp_and_counts_match_general_position() {
    let mut rng = Rng::new(16);
    for m in 2..=6 {
        for n in m..=9 {
            let (g, c) = random_zonotope(&mut rng, m, n);
            let p = Polytope::zonotope(&g, &c).unwrap();
            let what = format!("zonotope M={m} N={n}");
            assert_eq!(p.dim(), m);
            assert_eq!(p.affine_dim(), m);
            assert_eq!(p.halfspaces().0.nrows(), 2 * binomial(n, m - 1), "{what}: facets");
            let expected_vertices = 2 * (0..m).map(|k| binomial(n - 1, k)).sum::<usize>();
            assert_eq!(p.vertices().nrows(), expected_vertices, "{what}: vertices");
            assert_eq!(p.center(), &c);
            for _ in 0..20 {
                let d = rng.normal_vector(m);
                let du = unit(&d);
                let reference = zonotope_support_lp(&g, &c, &du);
                let closed = du.dot(&c) + (g.transpose() * &du).abs().sum();
                let h = p.support(&d).unwrap();
                assert!((h - reference).abs() < 1e-6 * (1.0 + reference.abs()), "{what}: support {h} vs LP {reference}");
                assert!((h - closed).abs() < 1e-10 * (1.0 + closed.abs()), "{what}: support {h} vs Σ|gᵢᵀd| {closed}");
                // The radial length from c: on the boundary, below the support.
                let len = p.length_along(&d).unwrap();
                assert!(len > 0.0 && len <= h - du.dot(&c) + 1e-12, "{what}: length_along {len}");
                assert!(p.contains(&(&c + &du * (len * (1.0 - 1e-7)))).unwrap(), "{what}: inside short of the length");
                assert!(!p.contains(&(&c + &du * (len * (1.0 + 1e-6)))).unwrap(), "{what}: outside beyond the length");
            }
            check_descriptions(&p, &what);
        }
    }
}

#[test]
fn box_section_support_matches_lp() {
    let mut rng = Rng::new(17);
    for m in 2..=6 {
        for n in m..=9 {
            let (q, b, tau) = random_section(&mut rng, m, n);
            let p = Polytope::box_section(&q, &b, &tau).unwrap();
            let what = format!("section M={m} N={n}");
            assert!(!p.is_empty() && p.affine_dim() == m, "{what}");
            for _ in 0..20 {
                let d = rng.normal_vector(m);
                let du = unit(&d);
                let reference = section_support_lp(&q, &b, &tau, &du);
                let h = p.support(&d).unwrap();
                assert!((h - reference).abs() < 1e-6 * (1.0 + reference.abs()), "{what}: support {h} vs LP {reference}");
                // The radial length from the center, row by row from the inequalities.
                let (qd, qc) = (&q * &du, &q * p.center() + &b);
                let radial = (0..n)
                    .map(|i| {
                        if qd[i] > 0.0 {
                            (tau[i] - qc[i]) / qd[i]
                        } else if qd[i] < 0.0 {
                            (-tau[i] - qc[i]) / qd[i]
                        } else {
                            f64::INFINITY
                        }
                    })
                    .fold(f64::INFINITY, f64::min);
                let len = p.length_along(&d).unwrap();
                assert!((len - radial).abs() < 1e-9 * (1.0 + radial), "{what}: length_along {len} vs {radial}");
            }
            check_descriptions(&p, &what);
            // Every vertex satisfies the original inequalities and is tight at M of them.
            for i in 0..p.vertices().nrows() {
                let t = &q * row(&p, i) + &b;
                let slack: Vec<f64> = (0..n).map(|j| tau[j] - t[j].abs()).collect();
                assert!(slack.iter().all(|&s| s > -1e-9), "{what}: vertex {i} outside the box");
                assert!(slack.iter().filter(|&&s| s.abs() < 1e-8).count() >= m, "{what}: vertex {i} tight at fewer than M rows");
            }
        }
    }
}

/// The vertices of a polytope are extreme: none is a convex combination of the others (LP
/// feasibility with clarabel), for general and non-general generators.
#[test]
fn vertices_are_extreme_points() {
    let mut rng = Rng::new(18);
    let mut cases = Vec::new();
    for (m, n) in [(3, 5), (4, 6), (5, 6)] {
        cases.push(Polytope::zonotope(&random_zonotope(&mut rng, m, n).0, &DVector::zeros(m)).unwrap());
        let (q, b, tau) = random_section(&mut rng, m, n + 1);
        cases.push(Polytope::box_section(&q, &b, &tau).unwrap());
    }
    // Non-general position: g₂ = g₀ + g₁ lies in the plane of g₀, g₁ (4-D).
    let mut g = rng.normal_matrix(4, 6);
    let sum = g.column(0) + g.column(1);
    g.set_column(2, &sum);
    cases.push(Polytope::zonotope(&g, &DVector::zeros(4)).unwrap());
    // sat7's structure (6-D, 7 generators, five of them dependent: 2⁷ − 2·2² = 120 vertices and
    // 2·(C(5,3) + 2) = 24 facets): every facet plane through g₅ or g₆ and four of the five holds
    // all five, one circuit (the single-dependency path of the construction).
    let mut g = rng.normal_matrix(6, 7);
    let dep = g.column(0) * 0.8 - g.column(1) * 1.3 + g.column(2) * 0.4 + g.column(3) * 2.1;
    g.set_column(4, &dep);
    let z = Polytope::zonotope(&g, &DVector::zeros(6)).unwrap();
    assert_eq!((z.vertices().nrows(), z.halfspaces().1.len()), (120, 24));
    check_descriptions(&z, "five dependent generators");
    cases.push(z);
    for (c, p) in cases.iter().enumerate() {
        let v = p.vertices();
        let k = v.nrows();
        for i in 0..k {
            // λ ≥ 0, Σλ = 1, Σ λⱼ vⱼ = vᵢ over j ≠ i: as inequalities A λ ≤ r.
            let others: Vec<usize> = (0..k).filter(|&j| j != i).collect();
            let m = p.dim();
            let eq = DMatrix::from_fn(m + 1, others.len(), |r, c| if r < m { v[(others[c], r)] } else { 1.0 });
            let rhs = DVector::from_fn(m + 1, |r, _| if r < m { v[(i, r)] } else { 1.0 });
            let mut a = DMatrix::zeros(2 * (m + 1) + others.len(), others.len());
            a.rows_mut(0, m + 1).copy_from(&eq);
            a.rows_mut(m + 1, m + 1).copy_from(&(-&eq));
            a.rows_mut(2 * (m + 1), others.len()).copy_from(&(-DMatrix::identity(others.len(), others.len())));
            let mut r = DVector::zeros(a.nrows());
            r.rows_mut(0, m + 1).copy_from(&rhs.add_scalar(1e-7));
            r.rows_mut(m + 1, m + 1).copy_from(&(-rhs.add_scalar(-1e-7)));
            // Feasible (a combination exists) would mean vᵢ is not a vertex.
            let feasible = lp(&DVector::zeros(others.len()), &a, &r).is_some();
            assert!(!feasible, "case {c}: vertex {i} is a convex combination of the others");
        }
    }
}

/// `2^M Σ_S |det g_S|` over the M-subsets of the columns of `g`.
fn zonotope_volume_formula(g: &DMatrix<f64>) -> f64 {
    let (m, n) = g.shape();
    let mut idx: Vec<usize> = (0..m).collect();
    let mut total = 0.0;
    loop {
        let sub = DMatrix::from_fn(m, m, |r, c| g[(r, idx[c])]);
        total += sub.determinant().abs();
        // next subset
        let mut i = m;
        loop {
            if i == 0 {
                return total * 2f64.powi(m as i32);
            }
            i -= 1;
            if idx[i] < n - m + i {
                idx[i] += 1;
                for j in i + 1..m {
                    idx[j] = idx[j - 1] + 1;
                }
                break;
            }
        }
    }
}

#[test]
fn zonotope_volume_matches_determinant_formula() {
    let mut rng = Rng::new(19);
    for m in 1..=6 {
        for n in m..=(m + 2).min(8) {
            let (g, c) = random_zonotope(&mut rng, m, n);
            let p = Polytope::zonotope(&g, &c).unwrap();
            let reference = zonotope_volume_formula(&g);
            let v = p.volume();
            assert!((v - reference).abs() < 1e-9 * reference, "M={m} N={n}: volume {v} vs 2^M Σ|det| {reference}");
        }
    }
}

#[test]
fn section_volume_matches_monte_carlo_3d() {
    let mut rng = Rng::new(20);
    for case in 0..3 {
        let (q, b, tau) = random_section(&mut rng, 3, 5 + case);
        let p = Polytope::box_section(&q, &b, &tau).unwrap();
        let v = p.vertices();
        let lo: Vec<f64> = (0..3).map(|j| v.column(j).min()).collect();
        let hi: Vec<f64> = (0..3).map(|j| v.column(j).max()).collect();
        let bbox: f64 = (0..3).map(|j| hi[j] - lo[j]).product();
        let samples = 200_000;
        let mut inside = 0usize;
        for _ in 0..samples {
            let f = DVector::from_fn(3, |j, _| rng.range(lo[j], hi[j]));
            let t = &q * f + &b;
            if (0..t.len()).all(|i| t[i].abs() <= tau[i]) {
                inside += 1;
            }
        }
        let frac = inside as f64 / samples as f64;
        let estimate = frac * bbox;
        let sigma = bbox * (frac * (1.0 - frac) / samples as f64).sqrt();
        let vol = p.volume();
        assert!((vol - estimate).abs() < 5.0 * sigma, "case {case}: volume {vol} vs Monte Carlo {estimate} ± {sigma}");
    }
}

#[test]
fn square_section_is_the_zonotope_of_the_inverse() {
    let mut rng = Rng::new(21);
    for m in 1..=6 {
        let q = rng.normal_matrix(m, m) + DMatrix::identity(m, m) * 0.5;
        let tau = DVector::from_fn(m, |_, _| rng.range(0.5, 2.0));
        let b = rng.normal_vector(m);
        let section = Polytope::box_section(&q, &b, &tau).unwrap();
        // F = Q⁻¹(τ∘t − b): generators Q⁻¹ diag(τ), center −Q⁻¹ b.
        let qi = q.clone().try_inverse().unwrap();
        let g = &qi * DMatrix::from_diagonal(&tau);
        let z = Polytope::zonotope(&g, &(-(&qi * &b))).unwrap();
        assert_eq!(section.vertices().nrows(), z.vertices().nrows(), "M={m}");
        assert_eq!(section.vertices().nrows(), 1 << m, "M={m}: a parallelotope");
        let scale = 1.0 + z.vertices().amax();
        for i in 0..z.vertices().nrows() {
            let zi = row(&z, i);
            let best = (0..section.vertices().nrows()).map(|j| (row(&section, j) - &zi).amax()).fold(f64::INFINITY, f64::min);
            assert!(best < 1e-9 * scale, "M={m}: zonotope vertex {i} not a section vertex ({best})");
        }
        assert!((section.volume() - z.volume()).abs() < 1e-9 * z.volume(), "M={m}: volumes");
        assert!((z.center() - section.center()).amax() < 1e-9 * scale, "M={m}: the vertex centroid of a parallelotope is its center");
    }
}

#[test]
fn ellipsoid_inside_section_inside_sqrt_n_ellipsoid() {
    let mut rng = Rng::new(22);
    for m in 2..=6 {
        for n in m..=9 {
            for biased in [false, true] {
                let (q, mut b, tau) = random_section(&mut rng, m, n);
                if !biased {
                    b.fill(0.0);
                }
                let p = Polytope::box_section(&q, &b, &tau).unwrap();
                let linv = DMatrix::from_diagonal(&tau.map(|t| 1.0 / t));
                let (a, c) = (&linv * &q, &linv * &b);
                let e = Ellipsoid::from_torque_map(&a, &c).unwrap();
                let sqn = (n as f64).sqrt();
                // {F : ‖L⁻¹(QF + b)‖ ≤ √N} ⊇ box section (|xᵢ| ≤ 1 ⇒ ‖x‖ ≤ √N).
                let e_n = Ellipsoid::from_torque_map(&(&a / sqn), &(&c / sqn)).unwrap();
                for _ in 0..20 {
                    let d = unit(&rng.normal_vector(m));
                    let h = p.support(&d).unwrap();
                    let h_e = ellipsoid_support(&e, &d);
                    assert!(h_e <= h + 1e-9 * (1.0 + h.abs()), "M={m} N={n}: IME support {h_e} beyond the section {h}");
                    let h_n = ellipsoid_support(&e_n, &d);
                    assert!(h <= h_n + 1e-9 * (1.0 + h.abs()), "M={m} N={n}: section support {h} beyond the √N ellipsoid {h_n}");
                    if !biased {
                        // Without bias all three are centered at 0 and the √N set is √N × the
                        // IME: radial lengths nest.
                        let (inner, len) = (e.length_along(&d).unwrap(), p.length_along(&d).unwrap());
                        assert!(p.center().amax() < 1e-12 * (1.0 + p.vertices().amax()), "M={m} N={n}: symmetric");
                        assert!(inner <= len * (1.0 + 1e-9) && len <= sqn * inner * (1.0 + 1e-9), "M={m} N={n}: {inner} ≤ {len} ≤ √N·{inner}");
                        assert!((e_n.length_along(&d).unwrap() - sqn * inner).abs() < 1e-9 * sqn * inner);
                    }
                }
            }
        }
    }
}

#[test]
fn zonotope_contains_the_torque_optimal_image_of_the_ball() {
    // {G t : ‖t‖ ≤ 1} ⊂ {G t : |t|∞ ≤ 1} ⊂ {G t : ‖t‖ ≤ √N}: support ‖Gᵀd‖ ≤ Σ|gᵢᵀd| ≤ √N ‖Gᵀd‖.
    let mut rng = Rng::new(23);
    for m in 2..=6 {
        let n = m + 2;
        let (g, c) = random_zonotope(&mut rng, m, n);
        let p = Polytope::zonotope(&g, &c).unwrap();
        for _ in 0..20 {
            let d = unit(&rng.normal_vector(m));
            let ball = (g.transpose() * &d).norm();
            let len = p.support(&d).unwrap() - d.dot(&c);
            assert!(ball <= len * (1.0 + 1e-12) && len <= (n as f64).sqrt() * ball * (1.0 + 1e-12));
        }
    }
}

#[test]
fn boundary_2d_is_counter_clockwise_and_convex() {
    let mut rng = Rng::new(24);
    for n in 2..=9 {
        let (g, c) = random_zonotope(&mut rng, 2, n);
        let (q, b, tau) = random_section(&mut rng, 2, n);
        for p in [Polytope::zonotope(&g, &c).unwrap(), Polytope::box_section(&q, &b, &tau).unwrap()] {
            let v = p.boundary_2d().unwrap();
            let k = v.nrows();
            let mut area = 0.0;
            for i in 0..k {
                let (a, b, c) = (v.row(i), v.row((i + 1) % k), v.row((i + 2) % k));
                let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
                assert!(cross > 0.0, "N={n}: turn {i} is not counter-clockwise ({cross})");
                area += a[0] * b[1] - b[0] * a[1];
            }
            let area = area / 2.0;
            assert!((area - p.volume()).abs() < 1e-10 * area, "N={n}: shoelace {area} vs volume {}", p.volume());
            assert!(p.faces().is_none());
        }
    }
}

#[test]
fn faces_3d_are_outward_and_closed() {
    let mut rng = Rng::new(25);
    for n in 3..=9 {
        let (g, c) = random_zonotope(&mut rng, 3, n);
        let (q, b, tau) = random_section(&mut rng, 3, n);
        for p in [Polytope::zonotope(&g, &c).unwrap(), Polytope::box_section(&q, &b, &tau).unwrap()] {
            let faces = p.faces().unwrap();
            let v = |i: usize| nalgebra::Vector3::new(p.vertices()[(i, 0)], p.vertices()[(i, 1)], p.vertices()[(i, 2)]);
            let center = nalgebra::Vector3::new(p.center()[0], p.center()[1], p.center()[2]);
            let mut signed = 0.0;
            let mut edges = std::collections::HashMap::new();
            for f in faces {
                let (a, b, c) = (v(f[0]) - center, v(f[1]) - center, v(f[2]) - center);
                let normal = (b - a).cross(&(c - a));
                assert!(normal.dot(&a) > 0.0, "N={n}: face {f:?} faces inward");
                signed += a.dot(&b.cross(&c)) / 6.0;
                for (x, y) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                    *edges.entry((x, y)).or_insert(0) += 1;
                }
            }
            // Closed and consistently oriented: each directed edge once, its reverse once.
            for (&(x, y), &count) in &edges {
                assert_eq!(count, 1, "N={n}: edge ({x}, {y}) used {count} times");
                assert!(edges.contains_key(&(y, x)), "N={n}: edge ({x}, {y}) has no twin");
            }
            let vol = p.volume();
            assert!((signed - vol).abs() < 1e-9 * vol, "N={n}: signed volume {signed} vs volume {vol}");
            assert!(p.boundary_2d().is_none());
        }
    }
}

#[test]
fn chebyshev_center_matches_lp() {
    let mut rng = Rng::new(26);
    for m in 1..=6 {
        let n = m + 2;
        let (g, c) = random_zonotope(&mut rng, m, n);
        let (q, b, tau) = random_section(&mut rng, m, n);
        for p in [Polytope::zonotope(&g, &c).unwrap(), Polytope::box_section(&q, &b, &tau).unwrap()] {
            let (x, r) = p.chebyshev_center().unwrap().unwrap();
            let (a, h) = p.halfspaces();
            // max r : a x + r ≤ h, variables (x, r), as min −r.
            let mut lhs = DMatrix::zeros(a.nrows(), m + 1);
            lhs.columns_mut(0, m).copy_from(a);
            lhs.column_mut(m).fill(1.0);
            let cost = DVector::from_fn(m + 1, |i, _| if i == m { -1.0 } else { 0.0 });
            let sol = lp(&cost, &lhs, h).unwrap();
            assert!((r - sol[m]).abs() < 1e-7 * (1.0 + r), "M={m}: radius {r} vs LP {}", sol[m]);
            assert!(r > 0.0);
            for k in 0..a.nrows() {
                assert!(a.row(k).transpose().dot(&x) + r <= h[k] + 1e-9 * (1.0 + h.amax()), "M={m}: ball leaves half-space {k}");
            }
            assert!(p.contains(&x).unwrap());
        }
    }
}

#[test]
fn reach_and_contains() {
    let mut rng = Rng::new(27);
    for m in 1..=6 {
        let n = m + 3;
        // The origin inside: F₀ = 0.
        let q = rng.normal_matrix(n, m);
        let tau = DVector::from_fn(n, |_, _| rng.range(0.5, 2.0));
        let b = DVector::from_fn(n, |i, _| 0.5 * tau[i] * rng.signed());
        let p = Polytope::box_section(&q, &b, &tau).unwrap();
        for _ in 0..20 {
            let d = unit(&rng.normal_vector(m));
            let Reach::Feasible(t) = p.reach_along(&d).unwrap() else { panic!("origin is inside") };
            // Reference: the largest t with |Q t d + b| ≤ τ, row by row.
            let qd = &q * &d;
            let reference = (0..n)
                .map(|i| {
                    if qd[i] > 0.0 {
                        (tau[i] - b[i]) / qd[i]
                    } else if qd[i] < 0.0 {
                        (-tau[i] - b[i]) / qd[i]
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(f64::INFINITY, f64::min);
            assert!((t - reference).abs() < 1e-10 * reference, "M={m}: reach {t} vs {reference}");
            assert!(p.contains(&(&d * (t * (1.0 - 1e-6)))).unwrap());
            assert!(!p.contains(&(&d * (t * (1.0 + 1e-6)))).unwrap());
        }
        // Shift the set off the origin: the reach is not defined from rest.
        let far = rng.normal_vector(m) * 100.0;
        let shifted = Polytope::box_section(&q, &(&b - &q * &far), &tau).unwrap();
        assert!(!shifted.contains(&DVector::zeros(m)).unwrap());
        assert_eq!(shifted.reach_along(&DVector::from_element(m, 1.0)).unwrap(), Reach::OriginOutside);
        assert!(shifted.contains(&far).unwrap());
    }
}

#[test]
fn parallel_and_zero_generators_are_merged_and_dropped() {
    let mut rng = Rng::new(28);
    for m in 2..=5 {
        let (g, c) = random_zonotope(&mut rng, m, m + 2);
        let base = Polytope::zonotope(&g, &c).unwrap();
        // Append −0.5 g₀, 2 g₁ and a zero column: the same set as g₀·1.5, g₁·3.
        let mut extra = g.clone().insert_columns(m + 2, 3, 0.0);
        extra.set_column(m + 2, &(g.column(0) * -0.5));
        extra.set_column(m + 3, &(g.column(1) * 2.0));
        let merged = Polytope::zonotope(&extra, &c).unwrap();
        let mut equivalent = g.clone();
        equivalent.column_mut(0).scale_mut(1.5);
        equivalent.column_mut(1).scale_mut(3.0);
        let reference = Polytope::zonotope(&equivalent, &c).unwrap();
        assert_eq!(merged.vertices().nrows(), base.vertices().nrows(), "M={m}");
        assert_eq!(merged.halfspaces().0.nrows(), base.halfspaces().0.nrows(), "M={m}");
        assert!((merged.volume() - zonotope_volume_formula(&equivalent)).abs() < 1e-9 * merged.volume(), "M={m}");
        for _ in 0..20 {
            let d = rng.normal_vector(m);
            let (a, b) = (merged.support(&d).unwrap(), reference.support(&d).unwrap());
            assert!((a - b).abs() < 1e-10 * (1.0 + b.abs()), "M={m}");
            assert!((a - zonotope_support_lp(&extra, &c, &unit(&d))).abs() < 1e-6 * (1.0 + b.abs()), "M={m}");
        }
        check_descriptions(&merged, "merged");
    }
}

#[test]
fn non_general_position_zonotope() {
    // Three generators in one plane of R⁴ (g₂ = g₀ + g₁), and two sharing another.
    let mut rng = Rng::new(29);
    for case in 0..5 {
        let mut g = rng.normal_matrix(4, 7);
        let s = g.column(0) - g.column(1) * 0.7;
        g.set_column(2, &s);
        if case % 2 == 1 {
            let s2 = g.column(3) * 0.3 + g.column(4) * 1.1;
            g.set_column(5, &s2);
        }
        let c = rng.normal_vector(4);
        let p = Polytope::zonotope(&g, &c).unwrap();
        check_descriptions(&p, "non-general");
        let v = p.volume();
        assert!((v - zonotope_volume_formula(&g)).abs() < 1e-9 * v, "case {case}: volume");
        for _ in 0..20 {
            let d = unit(&rng.normal_vector(4));
            let h = p.support(&d).unwrap();
            let reference = zonotope_support_lp(&g, &c, &d);
            assert!((h - reference).abs() < 1e-6 * (1.0 + reference.abs()), "case {case}: support {h} vs {reference}");
        }
    }
}

#[test]
fn flat_zonotopes() {
    let mut rng = Rng::new(30);
    // Rank 2 in R³, rank 1 in R³, rank 3 in R⁵, and no generators at all.
    for (m, rank, n) in [(3, 2, 5), (3, 1, 3), (5, 3, 6), (4, 0, 2)] {
        let basis = rng.normal_matrix(m, rank);
        let g = if rank == 0 { DMatrix::zeros(m, n) } else { &basis * rng.normal_matrix(rank, n) };
        let c = rng.normal_vector(m);
        let p = Polytope::zonotope(&g, &c).unwrap();
        let what = format!("M={m} rank={rank}");
        assert_eq!(p.affine_dim(), rank, "{what}");
        assert_eq!(p.volume(), 0.0, "{what}");
        assert!(p.faces().is_none() && p.boundary_2d().is_none());
        let (a, b) = p.halfspaces();
        assert!(a.iter().chain(b.iter()).chain(p.vertices().iter()).all(|x| x.is_finite()), "{what}: NaN");
        for i in 0..p.vertices().nrows() {
            let s = a * row(&p, i) - b;
            assert!(s.max() < 1e-9, "{what}: vertex {i} outside");
        }
        for _ in 0..20 {
            let d = unit(&rng.normal_vector(m));
            let h = p.support(&d).unwrap();
            let reference = d.dot(&c) + (g.transpose() * &d).abs().sum();
            assert!((h - reference).abs() < 1e-9 * (1.0 + reference.abs()), "{what}: support {h} vs {reference}");
        }
        assert!(p.contains(&c).unwrap());
        assert!(!p.contains(&(&c + DVector::from_element(m, 1e-3))).unwrap() || rank == m);
        let (_, r) = p.chebyshev_center().unwrap().unwrap();
        assert!(r.abs() < 1e-9, "{what}: a flat set has no inscribed ball ({r})");
    }
}

#[test]
fn one_dimensional_sets_are_intervals() {
    let g = DMatrix::from_row_slice(1, 3, &[2.0, -0.5, 1.0]);
    let c = DVector::from_element(1, 0.25);
    let z = Polytope::zonotope(&g, &c).unwrap();
    let v: Vec<f64> = z.vertices().iter().copied().collect();
    let (lo, hi) = (0.25 - 3.5, 0.25 + 3.5);
    assert_eq!(v.len(), 2);
    assert!(v.iter().any(|x| (x - lo).abs() < 1e-14) && v.iter().any(|x| (x - hi).abs() < 1e-14), "{v:?}");
    assert!((z.volume() - 7.0).abs() < 1e-14);
    assert_eq!(z.halfspaces().0.nrows(), 2);
    // |2F + 1| ≤ 3 and |−F| ≤ 1.5: F ∈ [−2, 1] ∩ [−1.5, 1.5] = [−1.5, 1].
    let q = DMatrix::from_column_slice(2, 1, &[2.0, -1.0]);
    let s = Polytope::box_section(&q, &DVector::from_vec(vec![1.0, 0.0]), &DVector::from_vec(vec![3.0, 1.5])).unwrap();
    let mut v: Vec<f64> = s.vertices().iter().copied().collect();
    v.sort_by(f64::total_cmp);
    assert!((v[0] + 1.5).abs() < 1e-14 && (v[1] - 1.0).abs() < 1e-14, "{v:?}");
    assert!((s.volume() - 2.5).abs() < 1e-14);
    assert_eq!(s.halfspaces().0.nrows(), 2, "the two redundant sides are dropped");
    assert_eq!(s.reach_along(&DVector::from_element(1, -2.0)).unwrap(), Reach::Feasible(1.5));
}

#[test]
fn rank_deficient_q_is_unbounded() {
    let mut rng = Rng::new(31);
    let q = rng.normal_matrix(7, 2) * rng.normal_matrix(2, 3); // rank 2, M = 3
    let err = Polytope::box_section(&q, &DVector::zeros(7), &DVector::from_element(7, 1.0)).unwrap_err();
    assert_eq!(err, CapabilityError::UnboundedSection { rank: 2, task_dim: 3 });
    assert!(err.to_string().contains("rank 2"), "{err}");
    // Fewer joints than task axes.
    let err = Polytope::box_section(&rng.normal_matrix(2, 3), &DVector::zeros(2), &DVector::from_element(2, 1.0)).unwrap_err();
    assert_eq!(err, CapabilityError::UnboundedSection { rank: 2, task_dim: 3 });
}

#[test]
fn empty_section() {
    let mut rng = Rng::new(32);
    for m in 1..=6 {
        let n = m + 1;
        let q = rng.normal_matrix(n, m);
        let tau = DVector::from_element(n, 1.0);
        // Rows 0 and n−1 made parallel with incompatible biases: q₀F ≤ 1 − 5 = −4 and q₀F ≥ −1.
        let mut q = q;
        let r0 = q.row(0).into_owned();
        q.set_row(n - 1, &r0);
        let mut b = DVector::zeros(n);
        b[0] = 5.0;
        let p = Polytope::box_section(&q, &b, &tau).unwrap();
        assert!(p.is_empty(), "M={m}");
        assert_eq!(p.vertices().nrows(), 0);
        assert_eq!(p.volume(), 0.0);
        let d = DVector::from_element(m, 1.0);
        assert_eq!(p.length_along(&d).unwrap(), 0.0);
        assert_eq!(p.reach_along(&d).unwrap(), Reach::OriginOutside);
        assert!(!p.contains(&DVector::zeros(m)).unwrap());
        assert_eq!(p.chebyshev_center().unwrap(), None);
        assert!(p.center().iter().all(|x| x.is_finite()));
        assert!(p.halfspaces().0.iter().all(|x| x.is_finite()));
    }
    // A zero row whose bias alone exceeds its limit.
    let q = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    let p = Polytope::box_section(&q, &DVector::from_vec(vec![0.0, 0.0, 2.0]), &DVector::from_element(3, 1.0)).unwrap();
    assert!(p.is_empty());
    let p = Polytope::box_section(&q, &DVector::from_vec(vec![0.0, 0.0, 0.5]), &DVector::from_element(3, 1.0)).unwrap();
    assert!(!p.is_empty() && (p.volume() - 4.0).abs() < 1e-14 && p.halfspaces().0.nrows() == 4);
}

#[test]
fn invalid_inputs_are_errors() {
    let g = DMatrix::from_element(2, 3, 1.0);
    let c = DVector::zeros(2);
    let mut bad = g.clone();
    bad[(1, 2)] = f64::NAN;
    assert!(matches!(Polytope::zonotope(&bad, &c), Err(CapabilityError::NonFinite { argument: "generators", .. })));
    assert!(matches!(Polytope::zonotope(&g, &DVector::from_vec(vec![0.0, f64::INFINITY])), Err(CapabilityError::NonFinite { argument: "center", .. })));
    assert!(matches!(Polytope::zonotope(&g, &DVector::zeros(3)), Err(CapabilityError::Shape { argument: "center", .. })));
    assert!(matches!(Polytope::zonotope(&DMatrix::zeros(7, 8), &DVector::zeros(7)), Err(CapabilityError::Shape { argument: "generators", .. })));
    assert!(matches!(Polytope::zonotope(&DMatrix::zeros(0, 3), &DVector::zeros(0)), Err(CapabilityError::Shape { argument: "generators", .. })));

    let q = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let (b, tau) = (DVector::zeros(3), DVector::from_element(3, 1.0));
    let mut bad_q = q.clone();
    bad_q[(2, 0)] = f64::NAN;
    assert!(matches!(Polytope::box_section(&bad_q, &b, &tau), Err(CapabilityError::NonFinite { argument: "q", .. })));
    assert!(matches!(Polytope::box_section(&q, &DVector::from_vec(vec![0.0, f64::NAN, 0.0]), &tau), Err(CapabilityError::NonFinite { argument: "b", .. })));
    assert_eq!(Polytope::box_section(&q, &b, &DVector::from_vec(vec![1.0, 0.0, 1.0])), Err(CapabilityError::TorqueLimit { joint: 1, value: 0.0 }));
    assert!(matches!(Polytope::box_section(&q, &b, &DVector::from_vec(vec![1.0, 1.0, f64::NAN])), Err(CapabilityError::TorqueLimit { joint: 2, .. })));
    assert!(matches!(Polytope::box_section(&q, &b, &DVector::from_element(2, 1.0)), Err(CapabilityError::Shape { argument: "tau_lim", .. })));
    assert!(matches!(Polytope::box_section(&q, &DVector::zeros(4), &tau), Err(CapabilityError::Shape { argument: "b", .. })));

    let p = Polytope::box_section(&q, &b, &tau).unwrap();
    assert_eq!(p.length_along(&DVector::zeros(2)), Err(CapabilityError::ZeroDirection { argument: "d" }));
    assert!(matches!(p.reach_along(&DVector::from_vec(vec![f64::NAN, 1.0])), Err(CapabilityError::NonFinite { argument: "d", .. })));
    assert!(matches!(p.contains(&DVector::zeros(3)), Err(CapabilityError::Shape { argument: "x", .. })));
    // Huge but finite direction.
    let h = p.length_along(&DVector::from_vec(vec![1e300, 1e300])).unwrap();
    assert!(h.is_finite() && h > 0.0);
}

#[test]
fn too_many_subsets_is_a_clear_error() {
    let mut rng = Rng::new(33);
    let n = 20; // C(20, 6) = 38760
    let q = rng.normal_matrix(n, 6);
    let err = Polytope::box_section(&q, &DVector::zeros(n), &DVector::from_element(n, 1.0)).unwrap_err();
    assert!(matches!(err, CapabilityError::PolytopeTooLarge { count: 38760, .. }), "{err}");
}

/// Extreme magnitudes: an answer that scales with the input, or a `Numerical` error; never a
/// panic or NaN.
#[test]
fn extreme_scales_scale_or_fail_cleanly() {
    let mut rng = Rng::new(34);
    for m in [2, 3, 6] {
        let (g, c) = random_zonotope(&mut rng, m, m + 1);
        let (q, b, tau) = random_section(&mut rng, m, m + 1);
        let z1 = Polytope::zonotope(&g, &c).unwrap();
        let s1 = Polytope::box_section(&q, &b, &tau).unwrap();
        for s in [1e-300, 1e-150, 1e-50, 1e50, 1e150, 1e300, 1e307] {
            let d = rng.normal_vector(m);
            match Polytope::zonotope(&(&g * s), &(&c * s)) {
                Ok(z) => {
                    assert_eq!(z.vertices().nrows(), z1.vertices().nrows(), "M={m} s={s}");
                    assert_eq!(z.halfspaces().0.nrows(), z1.halfspaces().0.nrows(), "M={m} s={s}");
                    let (h, h1) = (z.support(&d).unwrap(), z1.support(&d).unwrap());
                    assert!((h / s - h1).abs() < 1e-9 * (1.0 + h1.abs()), "M={m} s={s}: {h} vs {h1}·s");
                }
                Err(e) => assert!(matches!(e, CapabilityError::Numerical { .. }), "M={m} s={s}: {e}"),
            }
            // F ↦ F·s: Q/s, same b and limits.
            match Polytope::box_section(&(&q / s), &b, &tau) {
                Ok(p) => {
                    assert_eq!(p.vertices().nrows(), s1.vertices().nrows(), "M={m} s={s}");
                    assert_eq!(p.halfspaces().0.nrows(), s1.halfspaces().0.nrows(), "M={m} s={s}");
                    let (h, h1) = (p.support(&d).unwrap(), s1.support(&d).unwrap());
                    assert!((h / s - h1).abs() < 1e-9 * (1.0 + h1.abs()), "M={m} s={s}: {h} vs {h1}·s");
                    assert!(p.vertices().iter().chain(p.halfspaces().1.iter()).all(|x| x.is_finite()));
                }
                Err(e) => assert!(matches!(e, CapabilityError::Numerical { .. }), "M={m} s={s}: {e}"),
            }
        }
    }
}

/// A workspace reused across kinds, sizes and degenerate cases gives exactly what the one-shot
/// constructors give (no stale buffer leaks into a later result).
#[test]
fn workspace_matches_one_shot_constructors() {
    let mut rng = Rng::new(35);
    let mut ws = spacearm_capability::PolytopeWorkspace::new();
    for round in 0..3 {
        for (m, n) in [(6, 7), (3, 7), (2, 5), (1, 3), (4, 9)] {
            let (g, c) = random_zonotope(&mut rng, m, n);
            assert_eq!(ws.zonotope(&g, &c).unwrap(), &Polytope::zonotope(&g, &c).unwrap(), "round {round} zonotope {m}×{n}");
            let (q, b, tau) = random_section(&mut rng, m, n);
            assert_eq!(ws.box_section(&q, &b, &tau).unwrap(), &Polytope::box_section(&q, &b, &tau).unwrap(), "round {round} section {n}×{m}");
            // An empty section and a flat zonotope in between.
            let far = DVector::from_element(n, 1e3);
            assert!(ws.box_section(&q, &far, &tau).unwrap().is_empty());
            let flat = g.columns(0, 1) * rng.normal_matrix(1, n);
            assert_eq!(ws.zonotope(&flat, &c).unwrap(), &Polytope::zonotope(&flat, &c).unwrap(), "round {round} flat {m}×{n}");
            // A failed call leaves the last good polytope.
            assert!(ws.box_section(&DMatrix::zeros(n, m), &b, &tau).is_err());
            assert_eq!(ws.polytope(), &Polytope::zonotope(&flat, &c).unwrap());
        }
    }
}
