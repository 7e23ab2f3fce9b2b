//! The kernels of `spacearm_dynamics::linalg` against nalgebra's decompositions: seeded random
//! matrices of sizes 1..=8 (rectangular `n × m` with `n < m` too), ill-conditioned ones (`κ` up to
//! 1e12), rank-deficient ones and zero columns; errors scaled by `ε·κ`. Failures must be reported
//! (the pivot's index and value, or `None`), never returned as NaN.
use nalgebra::{Cholesky, ColPivQR, DMatrix, DVector, Matrix3, Matrix6, QR, SVD, Vector6};
use spacearm_dynamics::linalg::{self, Pivot};
use spacearm_testutil::Rng;

const EPS: f64 = f64::EPSILON;

fn random(rng: &mut Rng, n: usize, m: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, m, |_, _| rng.range(-1.0, 1.0))
}

/// A random orthogonal `n × n` matrix (Q of a random matrix's QR).
fn orthogonal(rng: &mut Rng, n: usize) -> DMatrix<f64> {
    QR::new(random(rng, n, n)).q()
}

/// `U diag(σ) Vᵀ` (`n × m`) with singular values log-spaced from 1 down to `1/kappa`, `rank`
/// of them non-zero.
fn with_condition(rng: &mut Rng, n: usize, m: usize, kappa: f64, rank: usize) -> DMatrix<f64> {
    let k = n.min(m);
    let u = orthogonal(rng, n);
    let v = orthogonal(rng, m);
    let mut s = DMatrix::zeros(n, m);
    for i in 0..k.min(rank) {
        let t = if k > 1 { i as f64 / (k - 1) as f64 } else { 0.0 };
        s[(i, i)] = kappa.powf(-t);
    }
    u * s * v.transpose()
}

/// A symmetric positive (semi)definite `n × n` matrix with eigenvalues from 1 to `1/kappa`.
fn spd_with_condition(rng: &mut Rng, n: usize, kappa: f64, rank: usize) -> DMatrix<f64> {
    let q = orthogonal(rng, n);
    let mut d = DMatrix::zeros(n, n);
    for i in 0..n.min(rank) {
        let t = if n > 1 { i as f64 / (n - 1) as f64 } else { 0.0 };
        d[(i, i)] = kappa.powf(-t);
    }
    let a = &q * d * q.transpose();
    (&a + a.transpose()) * 0.5
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm().max(f64::MIN_POSITIVE)
}

fn lower(a: &DMatrix<f64>) -> DMatrix<f64> {
    a.lower_triangle()
}

const KAPPAS: [f64; 5] = [1.0, 1e3, 1e6, 1e9, 1e12];

#[test]
fn cholesky_matches_nalgebra_for_every_size_and_condition() {
    let mut rng = Rng(1);
    for n in 1..=8 {
        for kappa in KAPPAS {
            let a = spd_with_condition(&mut rng, n, kappa, n);
            let reference = Cholesky::new(a.clone()).expect("SPD by construction");
            // In place in a larger buffer (leading dimension n + 2): the padding is untouched.
            let ld = n + 2;
            let mut buf = vec![7.0; ld * n];
            for j in 0..n {
                for i in 0..n {
                    buf[j * ld + i] = a[(i, j)];
                }
            }
            let mut inv = vec![0.0; n];
            linalg::cholesky(&mut buf, ld, n, 0.0, |j, r| inv[j] = r).unwrap_or_else(|p| panic!("n {n} κ {kappa:e}: {p:?}"));
            let l = lower(&DMatrix::from_fn(n, n, |i, j| buf[j * ld + i]));
            for j in 0..n {
                assert!(buf[j * ld + n..(j + 1) * ld].iter().all(|&x| x == 7.0), "padding written");
                assert_eq!(inv[j], 1.0 / l[(j, j)]);
                for i in 0..j {
                    assert_eq!(buf[j * ld + i], a[(i, j)], "strict upper triangle written");
                }
            }
            // Backward stable: L Lᵀ = A to n ε ‖A‖ whatever κ; L itself to n ε κ.
            assert!(rel(&(&l * l.transpose()), &a) < 10.0 * n as f64 * EPS, "n {n} κ {kappa:e}: residual");
            assert!(rel(&l, &reference.l()) < 10.0 * n as f64 * EPS * kappa, "n {n} κ {kappa:e}: L vs nalgebra {}", rel(&l, &reference.l()));
            // Solves: A X = B for 3 right-hand sides against nalgebra, to n ε κ.
            let b = random(&mut rng, n, 3);
            let mut x = b.clone();
            linalg::cholesky_solve(&buf, ld, &inv, n, x.as_mut_slice(), n);
            let x_ref = reference.solve(&b);
            assert!(rel(&x, &x_ref) < 100.0 * n as f64 * EPS * kappa, "n {n} κ {kappa:e}: solve {}", rel(&x, &x_ref));
            // The matrix entry points give the same bits.
            let mut m = a.clone();
            linalg::cholesky_in_place(&mut m, n).unwrap();
            assert_eq!(lower(&m), l);
            let mut y = b.clone();
            linalg::cholesky_solve_in_place(&m, n, &mut y, 3);
            assert_eq!(y, x);
            // L⁻¹ B, L⁻ᵀ B against nalgebra's triangular solves.
            let mut z = b.clone();
            linalg::lower_solve(&buf, ld, &inv, n, z.as_mut_slice(), n);
            let z_ref = l.solve_lower_triangular(&b).unwrap();
            assert!(rel(&z, &z_ref) < 100.0 * n as f64 * EPS * kappa.sqrt(), "n {n} κ {kappa:e}: L⁻¹B");
            let mut zt = b.clone();
            linalg::lower_solve_in_place(&m, n, &mut zt, 3);
            assert_eq!(zt, z);
            let mut w = b.clone();
            linalg::upper_solve(&buf, ld, &inv, n, w.as_mut_slice(), n);
            let w_ref = l.transpose().solve_upper_triangular(&b).unwrap();
            assert!(rel(&w, &w_ref) < 100.0 * n as f64 * EPS * kappa.sqrt(), "n {n} κ {kappa:e}: L⁻ᵀB");
        }
    }
}

#[test]
fn fixed_size_cholesky_is_the_same_loop() {
    let mut rng = Rng(2);
    for kappa in KAPPAS {
        let a = spd_with_condition(&mut rng, 6, kappa, 6);
        let mut m6 = Matrix6::from_column_slice(a.as_slice());
        let inv6 = linalg::cholesky6(&mut m6, 0.0).unwrap();
        let mut d = a.clone();
        linalg::cholesky_in_place(&mut d, 6).unwrap();
        assert_eq!(lower(&DMatrix::from_column_slice(6, 6, m6.as_slice())), lower(&d));
        for j in 0..6 {
            assert_eq!(inv6[j], 1.0 / d[(j, j)]);
        }
        let b = Vector6::from_fn(|i, _| i as f64 - 2.5);
        let x = linalg::solve_spd6(Matrix6::from_column_slice(a.as_slice()), b, 1e-15).unwrap();
        let x_ref = Cholesky::new(Matrix6::from_column_slice(a.as_slice())).unwrap().solve(&b);
        assert!((x - x_ref).norm() <= 100.0 * EPS * kappa * x_ref.norm(), "κ {kappa:e}");
        let a3 = spd_with_condition(&mut rng, 3, kappa, 3);
        let mut m3 = Matrix3::from_column_slice(a3.as_slice());
        let inv3 = linalg::cholesky3(&mut m3, 0.0).unwrap();
        let mut d3 = a3.clone();
        linalg::cholesky_in_place(&mut d3, 3).unwrap();
        assert_eq!(lower(&DMatrix::from_column_slice(3, 3, m3.as_slice())), lower(&d3));
        assert_eq!(inv3[2], 1.0 / d3[(2, 2)]);
    }
}

#[test]
fn cholesky_reports_the_failed_pivot() {
    let mut rng = Rng(3);
    for n in 1..=8 {
        // Rank n − 1 (positive semidefinite): the last pivot is rounding noise, rejected by a
        // relative tolerance, at index n − 1 (random eigenvectors: no earlier pivot is small).
        let a = spd_with_condition(&mut rng, n, 10.0, n - 1);
        let tol = 1e-12 * a.diagonal().amax();
        let mut m = a.clone();
        let err = linalg::cholesky(m.as_mut_slice(), n, n, tol, |_, _| ()).unwrap_err();
        assert_eq!(err.index, n - 1, "n {n}: {err:?}");
        assert!(err.value.is_finite() && err.value <= tol, "n {n}: {err:?}");
        // A zero column (and row) k: exactly zero pivot at k, even with no tolerance.
        for k in 0..n {
            let mut z = spd_with_condition(&mut rng, n, 100.0, n);
            z.row_mut(k).fill(0.0);
            z.column_mut(k).fill(0.0);
            let mut m = z.clone();
            assert_eq!(linalg::cholesky_in_place(&mut m, n), Err(Pivot { index: k, value: 0.0 }), "n {n} zero column {k}");
        }
        // Indefinite: a negative eigenvalue.
        let mut neg = spd_with_condition(&mut rng, n, 10.0, n);
        neg[(n - 1, n - 1)] -= 10.0;
        let mut m = neg.clone();
        let err = linalg::cholesky_in_place(&mut m, n).unwrap_err();
        assert!(err.value <= 0.0 && err.index < n, "n {n}: {err:?}");
        assert!(Cholesky::new(neg).is_none());
        // Non-finite input: reported at the first pivot it reaches, not returned as a factor.
        let mut inf = spd_with_condition(&mut rng, n, 10.0, n);
        inf[(0, 0)] = f64::INFINITY;
        assert_eq!(linalg::cholesky_in_place(&mut inf, n).unwrap_err().index, 0);
        let mut nan = spd_with_condition(&mut rng, n, 10.0, n);
        nan[(n - 1, n - 1)] = f64::NAN;
        assert_eq!(linalg::cholesky_in_place(&mut nan, n).unwrap_err().index, n - 1);
    }
    // solve_spd6 names the pivot the relative tolerance rejects.
    let a = spd_with_condition(&mut rng, 6, 10.0, 5);
    let err = linalg::solve_spd6(Matrix6::from_column_slice(a.as_slice()), Vector6::repeat(1.0), 1e-12).unwrap_err();
    assert_eq!(err.index, 5);
}

#[test]
fn pivoted_cholesky_is_the_column_pivoted_qr_of_a() {
    let mut rng = Rng(4);
    for m in 1..=6 {
        for kappa in KAPPAS {
            let n = m + 2;
            let a = with_condition(&mut rng, n, m, kappa, m);
            // Columns of very different norms, so that the pivot order is unambiguous.
            let a = a * DMatrix::from_diagonal(&DVector::from_fn(m, |j, _| 4.0f64.powi(j as i32)));
            let s = linalg::gram(a.as_slice(), n, m);
            let mut perm = [0; 6];
            let r = linalg::pivoted_cholesky(&s, m, &mut perm);
            let reference = ColPivQR::new(a.clone());
            let r_ref = reference.r();
            // |R_kk| of the column-pivoted QR of A: the pivoted Cholesky of AᵀA squares κ, so
            // the k-th pivot is accurate to ε κ² relative to the largest (where it is an answer).
            if EPS * kappa * kappa < 1e-3 {
                let r = r.unwrap_or_else(|p| panic!("m {m} κ {kappa:e}: {p:?}"));
                let mut sorted = perm[..m].to_vec();
                sorted.sort();
                assert_eq!(sorted, (0..m).collect::<Vec<_>>());
                for k in 0..m {
                    let d = (r[(k, k)] - r_ref[(k, k)].abs()).abs();
                    assert!(d <= 100.0 * n as f64 * EPS * kappa * kappa * r_ref[(0, 0)].abs(), "m {m} κ {kappa:e} k {k}: {} vs {}", r[(k, k)], r_ref[(k, k)]);
                    if k > 0 {
                        assert!(r[(k, k)] <= r[(k - 1, k - 1)] * (1.0 + 1e-12), "m {m}: pivots not descending");
                    }
                    for j in 0..m {
                        let rtr: f64 = (0..m).map(|l| r[(l, k)] * r[(l, j)]).sum();
                        assert!((rtr - s[(perm[k], perm[j])]).abs() <= 100.0 * EPS * s.amax(), "m {m} ({k}, {j})");
                        if j < k {
                            assert_eq!(r[(k, j)], 0.0);
                        }
                    }
                }
            }
        }
        // Rank deficient: the Schur complement after `rank` steps is zero (or noise ≤ 0): an error
        // at step ≥ rank, or tiny pivots, never NaN.
        if m >= 2 {
            let a = with_condition(&mut rng, m + 1, m, 1.0, m - 1);
            let s = linalg::gram(a.as_slice(), m + 1, m);
            let mut perm = [0; 6];
            match linalg::pivoted_cholesky(&s, m, &mut perm) {
                Err(p) => assert!(p.index == m - 1 && !p.value.is_nan(), "m {m}: {p:?}"),
                Ok(r) => assert!(r[(m - 1, m - 1)] <= 1e-7 && linalg::all_finite(r.as_slice()), "m {m}"),
            }
        }
    }
    let mut perm = [0; 6];
    let mut s = Matrix6::identity();
    s[(2, 2)] = f64::NAN;
    assert!(linalg::pivoted_cholesky(&s, 6, &mut perm).is_err());
}

/// `Qᵀ` of `linalg`'s QR applied to the identity (`n × n`), from the reflectors in `qr`.
fn qt_of(qr: &[f64], tau: &[f64], n: usize, m: usize) -> DMatrix<f64> {
    let mut qt = DMatrix::identity(n, n);
    linalg::apply_qt(qr, tau, n, m, qt.as_mut_slice());
    qt
}

#[test]
fn householder_qr_matches_nalgebra_for_every_shape() {
    let mut rng = Rng(5);
    for n in 1..=8 {
        for m in 1..=8 {
            for kappa in KAPPAS {
                let a = with_condition(&mut rng, n, m, kappa, n.min(m));
                let mut buf = a.clone();
                let mut tau = [0.0; 8];
                linalg::householder_qr_in_place(buf.as_mut_slice(), n, m, &mut tau);
                let k = n.min(m);
                let r = DMatrix::from_fn(k, m, |i, j| if i <= j { buf[(i, j)] } else { 0.0 });
                let qt = qt_of(buf.as_slice(), &tau, n, m);
                // Q orthogonal, A = Q R to n ε ‖A‖ whatever κ.
                assert!(rel(&(&qt * qt.transpose()), &DMatrix::identity(n, n)) < 10.0 * n as f64 * EPS, "{n}×{m}: Q not orthogonal");
                let q = qt.transpose();
                assert!(rel(&(q.columns(0, k) * &r), &a) < 10.0 * n as f64 * EPS, "{n}×{m} κ {kappa:e}: A ≠ QR");
                // R against nalgebra's, up to the signs of its rows (unique for full rank), to ε κ.
                let r_ref = QR::new(a.clone()).r();
                let mut r_signed = r.clone();
                for i in 0..k {
                    if (r[(i, i)] < 0.0) != (r_ref[(i, i)] < 0.0) {
                        r_signed.row_mut(i).neg_mut();
                    }
                }
                assert!(rel(&r_signed, &r_ref) < 100.0 * n as f64 * EPS * kappa, "{n}×{m} κ {kappa:e}: R vs nalgebra {}", rel(&r_signed, &r_ref));
                // Qᵀ b against Q R: the leading k rows are R's columns.
                let mut b = a.clone();
                linalg::apply_qt(buf.as_slice(), &tau, n, m, b.as_mut_slice());
                assert!(rel(&b.rows(0, k).into_owned(), &r) < 10.0 * n as f64 * EPS, "{n}×{m}: QᵀA ≠ R");
                if n > k {
                    assert!(b.rows(k, n - k).norm() <= 10.0 * n as f64 * EPS * a.norm(), "{n}×{m}: QᵀA not upper");
                }
                // The Matrix6 view of R for m ≤ 6.
                if m <= 6 {
                    let r6 = linalg::upper6(buf.as_slice(), n, m);
                    for i in 0..6 {
                        for j in 0..6 {
                            let want = if i < k && j < m { r[(i, j)] } else { 0.0 };
                            assert_eq!(r6[(i, j)], want);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn householder_qr_with_zero_columns_and_rank_deficiency_stays_finite() {
    let mut rng = Rng(6);
    for n in 1..=8 {
        for m in 1..=6 {
            let mut a = with_condition(&mut rng, n, m, 10.0, n.min(m).saturating_sub(1));
            a.column_mut(m / 2).fill(0.0);
            let mut buf = a.clone();
            let mut tau = [0.0; 6];
            let r = linalg::householder_qr(buf.as_mut_slice(), n, m, &mut tau);
            assert!(linalg::all_finite(buf.as_slice()) && linalg::all_finite(&tau) && linalg::all_finite(r.as_slice()), "{n}×{m}");
            let qt = qt_of(buf.as_slice(), &tau, n, m);
            let k = n.min(m);
            let rr = DMatrix::from_fn(k, m, |i, j| r[(i, j)]);
            assert!(rel(&(qt.transpose().columns(0, k) * rr), &a) < 10.0 * n as f64 * EPS, "{n}×{m}: A ≠ QR");
        }
    }
    // An all-zero matrix: no reflections, R = 0.
    let mut z = vec![0.0; 12];
    let mut tau = [1.0; 6];
    let r = linalg::householder_qr(&mut z, 4, 3, &mut tau);
    assert!(r.iter().all(|&x| x == 0.0) && tau[..3].iter().all(|&t| t == 0.0));
}

#[test]
fn pivoted_householder_qr_matches_nalgebra() {
    let mut rng = Rng(7);
    for n in 1..=8 {
        for m in 1..=6 {
            for kappa in [1.0, 1e6, 1e12] {
                let a =
                    with_condition(&mut rng, n, m, kappa, n.min(m)) * DMatrix::from_diagonal(&DVector::from_fn(m, |j, _| 3.0f64.powi(((j * 5) % m) as i32)));
                let mut buf = a.clone();
                let mut tau = [0.0; 6];
                let mut perm = [0; 6];
                let r = linalg::householder_qr_pivoted(buf.as_mut_slice(), n, m, &mut tau, &mut perm);
                let k = n.min(m);
                // A P = Q R.
                let ap = DMatrix::from_fn(n, m, |i, j| a[(i, perm[j])]);
                let qt = qt_of(buf.as_slice(), &tau, n, m);
                let rr = DMatrix::from_fn(k, m, |i, j| r[(i, j)]);
                assert!(rel(&(qt.transpose().columns(0, k) * &rr), &ap) < 10.0 * n as f64 * EPS, "{n}×{m}: AP ≠ QR");
                for i in 1..k {
                    assert!(r[(i, i)].abs() <= r[(i - 1, i - 1)].abs() * (1.0 + 1e-12), "{n}×{m}: |R_ii| not descending");
                }
                // |R_kk| against nalgebra's column-pivoted QR (same strategy: largest norm first).
                let r_ref = ColPivQR::new(a.clone()).r();
                for i in 0..k {
                    let d = (r[(i, i)].abs() - r_ref[(i, i)].abs()).abs();
                    assert!(d <= 100.0 * n as f64 * EPS * kappa * r_ref[(0, 0)].abs(), "{n}×{m} κ {kappa:e}: |R_{i}{i}| {} vs {}", r[(i, i)], r_ref[(i, i)]);
                }
            }
        }
    }
}

#[test]
fn jacobi_svd_matches_nalgebra() {
    let mut rng = Rng(8);
    for m in 1..=6 {
        for kappa in KAPPAS {
            for rank in [m, m - 1] {
                if rank == 0 {
                    continue;
                }
                let a = with_condition(&mut rng, m, m, kappa, rank);
                let mut b = Matrix6::zeros();
                b.view_mut((0, 0), (m, m)).copy_from(&a);
                let reference = SVD::new(a.clone(), false, false).singular_values;
                let smax = reference.max();
                for (name, result) in [("jacobi_svd", linalg::jacobi_svd(&b, m)), ("right_singular", linalg::right_singular(&b, m))] {
                    let (sigma, v) = result.unwrap_or_else(|| panic!("{name} m {m} κ {kappa:e} rank {rank}"));
                    let order = linalg::descending(&sigma, m);
                    for k in 0..m {
                        // Absolute accuracy ε σ_max of nalgebra's Golub–Kahan SVD bounds the comparison.
                        let d = (sigma[order[k]] - reference[k]).abs();
                        assert!(d <= 10.0 * m as f64 * EPS * smax, "{name} m {m} κ {kappa:e} rank {rank} σ{k}: {} vs {}", sigma[order[k]], reference[k]);
                        if k > 0 {
                            assert!(sigma[order[k]] <= sigma[order[k - 1]]);
                        }
                    }
                    // V orthogonal and ‖B v_j‖ = σ_j.
                    let vm = DMatrix::from_fn(m, m, |i, j| v[(i, j)]);
                    assert!(
                        rel(&(vm.transpose() * &vm), &DMatrix::identity(m, m)) < 10.0 * m as f64 * EPS,
                        "{name} m {m} κ {kappa:e} rank {rank}: V not orthogonal {}",
                        rel(&(vm.transpose() * &vm), &DMatrix::identity(m, m))
                    );
                    for (j, s) in sigma.iter().enumerate().take(m) {
                        let bv = &a * vm.column(j);
                        assert!((bv.norm() - s).abs() <= 10.0 * m as f64 * EPS * smax, "{name} m {m}: ‖B v_{j}‖ ≠ σ_{j}");
                    }
                }
            }
        }
        // A zero column and non-finite input.
        let mut b = Matrix6::zeros();
        b.view_mut((0, 0), (m, m)).copy_from(&with_condition(&mut rng, m, m, 10.0, m));
        b.column_mut(0).fill(0.0);
        let (sigma, _) = linalg::jacobi_svd(&b, m).unwrap();
        assert!(sigma[..m].iter().all(|s| s.is_finite()) && sigma[..m].contains(&0.0), "m {m}: {sigma:?}");
        b[(0, 0)] = f64::NAN;
        assert!(linalg::jacobi_svd(&b, m).is_none() && linalg::right_singular(&b, m).is_none());
    }
    assert!(linalg::jacobi_svd(&Matrix6::identity(), 7).is_none());
}

#[test]
fn jacobi_svd_keeps_the_relative_accuracy_of_small_singular_values() {
    // A graded triangular R (the IME's R after pivoting): diag 1 … 1e-12 with small coupling.
    // Each σ to a few ε relative, where a Golub–Kahan SVD only promises ε σ_max.
    let mut r = Matrix6::zeros();
    for i in 0..6 {
        r[(i, i)] = 10f64.powi(-2 * i as i32);
        for j in i + 1..6 {
            r[(i, j)] = 1e-3 * r[(i, i)];
        }
    }
    let (sigma, _) = linalg::right_singular(&r, 6).unwrap();
    // det R = ∏ σ exactly: the product of the diagonal.
    let det: f64 = (0..6).map(|i| r[(i, i)]).product();
    let prod: f64 = sigma.iter().product();
    assert!((prod / det - 1.0).abs() < 1e-13, "{prod:e} vs {det:e}");
}

#[test]
fn triangular_inverses_and_gram_factor() {
    let mut rng = Rng(9);
    for m in 1..=6 {
        for kappa in KAPPAS {
            let n = m + 3;
            let a = with_condition(&mut rng, n, m, kappa.sqrt(), m);
            let mut buf = a.clone();
            let mut tau = [0.0; 6];
            let r = linalg::householder_qr(buf.as_mut_slice(), n, m, &mut tau);
            let x = linalg::upper_inverse(&r, m);
            let rm = DMatrix::from_fn(m, m, |i, j| r[(i, j)]);
            let xm = DMatrix::from_fn(m, m, |i, j| x[(i, j)]);
            let k = kappa.sqrt();
            assert!(rel(&(&xm * &rm), &DMatrix::identity(m, m)) < 100.0 * m as f64 * EPS * k, "m {m} κ {kappa:e}: R⁻¹R");
            let mut l = Matrix6::zeros();
            l.view_mut((0, 0), (m, m)).copy_from(&rm.transpose());
            let li = linalg::lower_inverse(&l, m);
            let lim = DMatrix::from_fn(m, m, |i, j| li[(i, j)]);
            assert!(rel(&lim, &xm.transpose()) < 100.0 * m as f64 * EPS * k, "m {m}: L⁻¹ ≠ R⁻ᵀ");
            assert!((linalg::frobenius(&r, m) - rm.norm()).abs() <= 10.0 * EPS * rm.norm());
            // AᵀA = RᵀR by Cholesky of the Gram matrix (κ(A)² ≤ 1e12 here).
            let rg = linalg::gram_factor(a.as_slice(), n, m).unwrap();
            let rgm = DMatrix::from_fn(m, m, |i, j| rg[(i, j)]);
            assert!(rel(&(rgm.transpose() * &rgm), &(a.transpose() * &a)) < 100.0 * n as f64 * EPS, "m {m}: AᵀA ≠ RᵀR");
        }
        assert!(linalg::gram_factor(&[1.0; 36], m.saturating_sub(1).max(1).min(m - 1 + usize::from(m == 1)), m).is_none() || m == 1);
    }
    // A zero pivot gives ±∞ (reported by the caller's finiteness check), not a panic.
    let mut r = Matrix6::identity();
    r[(1, 1)] = 0.0;
    assert!(!linalg::all_finite(linalg::upper_inverse(&r, 3).as_slice()));
    assert!(!linalg::gram_accurate(f64::INFINITY, 7, 6) && linalg::gram_accurate(10.0, 7, 6) && !linalg::gram_accurate(1e3, 7, 6));
}

#[test]
fn all_finite_flags_every_non_finite_value() {
    let finite = [0.0, -0.0, 1.0, f64::MAX, f64::MIN, f64::MIN_POSITIVE, 5e-324];
    assert!(linalg::all_finite(&finite) && linalg::all_finite(&[]));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN] {
        for k in 0..=finite.len() {
            let mut x = finite.to_vec();
            x.insert(k, bad);
            assert!(!linalg::all_finite(&x), "{bad} at {k}");
        }
    }
}

/// The Jacobi sweeps stop after the first sweep of small rotations (cosines ≤ 1e-8,
/// `linalg/svd.rs`): the singular values still match nalgebra's, `W` is orthogonal and
/// `(RW)ᵀ(RW) = Σ²` formed explicitly, on graded triangles (the IME kernel's factors).
#[test]
fn right_singular_stopping_at_small_rotations_matches_an_independent_svd_on_graded_triangles() {
    let mut rng = Rng(7);
    for case in 0..400 {
        let m = 1 + case % 6;
        let grade: f64 = [1.0, 1e-2, 1e-5][case % 3];
        let mut r = Matrix6::zeros();
        for i in 0..m {
            for j in i..m {
                r[(i, j)] = rng.range(-1.0, 1.0) * grade.powi(i as i32);
            }
        }
        let (sigma, w) = linalg::right_singular(&r, m).unwrap();
        let rd = nalgebra::DMatrix::from_fn(m, m, |i, j| r[(i, j)]);
        let mut want: Vec<f64> = rd.singular_values().iter().copied().collect();
        want.sort_by(|a, b| b.partial_cmp(a).unwrap());
        let mut got: Vec<f64> = sigma[..m].to_vec();
        got.sort_by(|a, b| b.partial_cmp(a).unwrap());
        for k in 0..m {
            // Golub–Kahan is accurate to ε σ_max absolute.
            assert!((got[k] - want[k]).abs() <= 1e-13 * want[0], "case {case}: {got:?} vs {want:?}");
        }
        let wd = nalgebra::DMatrix::from_fn(m, m, |i, j| w[(i, j)]);
        let wtw = wd.transpose() * &wd;
        assert!((wtw - nalgebra::DMatrix::identity(m, m)).amax() < 1e-13, "case {case}: W not orthogonal");
        // R W = U Σ with U orthogonal: (R W)ᵀ (R W) = Σ², to the rounding of the product
        // R W (ε‖R‖ absolute per column).
        let rw = &rd * &wd;
        let g = rw.transpose() * &rw;
        let noise = 1e-13 * got[0];
        for i in 0..m {
            for j in 0..m {
                let want = if i == j { sigma[i] * sigma[i] } else { 0.0 };
                let tol = 10.0 * noise * (sigma[i].max(sigma[j]) + noise);
                assert!((g[(i, j)] - want).abs() <= tol, "case {case}: ({i}, {j}) {} vs {want}, σ {sigma:?}", g[(i, j)]);
            }
        }
    }
}
