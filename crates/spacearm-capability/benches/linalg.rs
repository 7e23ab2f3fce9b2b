//! The kernels of `spacearm_dynamics::linalg` against nalgebra's decompositions on the sizes of
//! the hot paths (6×6 and 3×3 SPD, the 7×7 `H*` of sat7, a 13×13 floating-base `M`, the 7×6 and
//! 13×6 `G = L⁻¹Jᵀ`, the 6×6 `R` of the IME's SVD), and against the duplicates the module
//! replaced (`old/…`): `cargo bench -p spacearm-capability --bench linalg`.
//!
//! Every nalgebra call here allocates nothing either: fixed sizes live on the stack, and the
//! dynamic Cholesky takes its buffer by value and gives it back (`unpack_dirty`).
//!
//! Every bench cycles through [`SETS`] seeded random inputs of its kind (SPD matrices `B Bᵀ + n I`,
//! uniform `G` and right-hand sides, the `R` of each `G`'s pivoted QR), one per iteration: the
//! kernels with data-dependent work (Jacobi sweeps of the SVDs, pivoting) are timed on a spread of
//! inputs, not one.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Cholesky, ColPivQR, DMatrix, Matrix3, Matrix6, QR, SMatrix, SVD, Vector6};
use spacearm_dynamics::linalg;
use spacearm_testutil::Cycle;

/// The number of random inputs of each kind the benches cycle through, one per iteration.
const SETS: usize = 1024;

/// SplitMix64 (deterministic, dependency-free).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^= z >> 31;
        2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }
    /// `B Bᵀ + n I` for a random `n × n` `B`: SPD, well conditioned.
    fn spd(&mut self, n: usize) -> DMatrix<f64> {
        let b = DMatrix::from_fn(n, n, |_, _| self.uniform());
        &b * b.transpose() + DMatrix::identity(n, n) * n as f64
    }
}

/// The row-oriented Cholesky `spacearm_dynamics::linalg` had before (dot products of rows of
/// `L`), on any contiguous matrix.
fn old_row_cholesky(a: &mut [f64], ld: usize, n: usize) -> Result<(), usize> {
    for j in 0..n {
        let mut d = a[j * ld + j];
        for k in 0..j {
            d -= a[k * ld + j] * a[k * ld + j];
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return Err(j);
        }
        let d = d.sqrt();
        a[j * ld + j] = d;
        let inv = 1.0 / d;
        for i in j + 1..n {
            let mut s = a[j * ld + i];
            for k in 0..j {
                s -= a[k * ld + i] * a[k * ld + j];
            }
            a[j * ld + i] = s * inv;
        }
    }
    Ok(())
}

/// The multi-column solve `spacearm_dynamics::linalg` had before: row by row across the
/// columns (the columns' chains overlap), dividing once per row.
fn old_interleaved_solve(l: &[f64], ld: usize, n: usize, b: &mut [f64], ldb: usize, m: usize) {
    for i in 0..n {
        let inv = 1.0 / l[i * ld + i];
        for c in 0..m {
            let mut s = b[c * ldb + i];
            for k in 0..i {
                s -= l[k * ld + i] * b[c * ldb + k];
            }
            b[c * ldb + i] = s * inv;
        }
    }
    for i in (0..n).rev() {
        let inv = 1.0 / l[i * ld + i];
        for c in 0..m {
            let mut s = b[c * ldb + i];
            for k in i + 1..n {
                s -= l[i * ld + k] * b[c * ldb + k];
            }
            b[c * ldb + i] = s * inv;
        }
    }
}

/// The `solve_spd6` of `aba.rs` before (dividing, iterator sums).
fn old_solve_spd6(mut a: Matrix6<f64>, mut b: Vector6<f64>) -> Option<Vector6<f64>> {
    let tol = 1e-12 * a.diagonal().amax();
    for j in 0..6 {
        let d = a[(j, j)] - (0..j).map(|k| a[(j, k)] * a[(j, k)]).sum::<f64>();
        if !d.is_finite() || d <= tol {
            return None;
        }
        let l = d.sqrt();
        a[(j, j)] = l;
        for i in j + 1..6 {
            a[(i, j)] = (a[(i, j)] - (0..j).map(|k| a[(i, k)] * a[(j, k)]).sum::<f64>()) / l;
        }
    }
    for i in 0..6 {
        b[i] = (b[i] - (0..i).map(|k| a[(i, k)] * b[k]).sum::<f64>()) / a[(i, i)];
    }
    for i in (0..6).rev() {
        b[i] = (b[i] - (i + 1..6).map(|k| a[(k, i)] * b[k]).sum::<f64>()) / a[(i, i)];
    }
    Some(b)
}

fn bench(c: &mut Criterion) {
    let mut rng = Rng(7);
    // SETS random inputs of each kind; every bench takes the next one at each iteration.
    let a6s: Vec<Matrix6<f64>> = (0..SETS).map(|_| Matrix6::from_column_slice(rng.spd(6).as_slice())).collect();
    let b6s: Vec<Vector6<f64>> = (0..SETS).map(|_| Vector6::from_fn(|_, _| rng.uniform())).collect();
    let a3s: Vec<Matrix3<f64>> = (0..SETS).map(|_| Matrix3::from_column_slice(rng.spd(3).as_slice())).collect();
    let mut k = Cycle::new(SETS);

    // 6×6 SPD: factor + one solve (K + W, IA₀).
    c.bench_function("linalg/spd6_solve/linalg", |b| {
        b.iter(|| {
            let i = k.next();
            linalg::solve_spd6(black_box(a6s[i]), black_box(b6s[i]), 1e-12).unwrap()[0]
        })
    });
    c.bench_function("linalg/spd6_solve/nalgebra", |b| {
        b.iter(|| {
            let i = k.next();
            Cholesky::new(black_box(a6s[i])).unwrap().solve(&black_box(b6s[i]))[0]
        })
    });
    c.bench_function("linalg/spd6_solve/old_aba", |b| {
        b.iter(|| {
            let i = k.next();
            old_solve_spd6(black_box(a6s[i]), black_box(b6s[i])).unwrap()[0]
        })
    });
    // 6×6 SPD: factor + L⁻¹ B with B 6×6 (W·S = W − YᵀY, Y = L⁻¹W).
    c.bench_function("linalg/chol6_lsolve6/linalg", |b| {
        b.iter(|| {
            let i = k.next();
            let mut l = black_box(a6s[i]);
            let inv = linalg::cholesky6(&mut l, 0.0).unwrap();
            let mut y = black_box(a6s[i]);
            linalg::lower_solve(l.as_slice(), 6, &inv, 6, y.as_mut_slice(), 6);
            y[(5, 5)]
        })
    });
    c.bench_function("linalg/chol6_lsolve6/nalgebra", |b| {
        b.iter(|| {
            let i = k.next();
            let chol = Cholesky::new(black_box(a6s[i])).unwrap();
            let mut y = black_box(a6s[i]);
            chol.l_dirty().solve_lower_triangular_mut(&mut y);
            y[(5, 5)]
        })
    });
    // 6×6 and 3×3 factorization alone.
    c.bench_function("linalg/chol6_factor/linalg", |b| {
        b.iter(|| {
            let i = k.next();
            let mut l = black_box(a6s[i]);
            linalg::cholesky6(&mut l, 0.0).unwrap()[5]
        })
    });
    c.bench_function("linalg/chol6_factor/old_row", |b| {
        b.iter(|| {
            let i = k.next();
            let mut l = black_box(a6s[i]);
            old_row_cholesky(l.as_mut_slice(), 6, 6).unwrap();
            l[(5, 5)]
        })
    });
    c.bench_function("linalg/chol6_factor/nalgebra", |b| {
        b.iter(|| {
            let i = k.next();
            Cholesky::new(black_box(a6s[i])).unwrap().l_dirty()[(5, 5)]
        })
    });
    // 6×6 SPD inverse (Λ*, K⁻¹ in free_flying.rs: nalgebra).
    c.bench_function("linalg/spd6_inverse/nalgebra", |b| {
        b.iter(|| {
            let i = k.next();
            Cholesky::new(black_box(a6s[i])).unwrap().inverse()[(5, 5)]
        })
    });
    c.bench_function("linalg/spd6_inverse/linalg", |b| {
        b.iter(|| {
            let i = k.next();
            let mut l = black_box(a6s[i]);
            let inv = linalg::cholesky6(&mut l, 0.0).unwrap();
            let mut x = Matrix6::identity();
            linalg::cholesky_solve(l.as_slice(), 6, &inv, 6, x.as_mut_slice(), 6);
            x[(5, 5)]
        })
    });
    // 3×3 SPD factor + solve (I_c of H_b).
    c.bench_function("linalg/spd3_solve/linalg", |b| {
        b.iter(|| {
            let i = k.next();
            let mut l = black_box(a3s[i]);
            let inv = linalg::cholesky3(&mut l, 0.0).unwrap();
            let mut y = nalgebra::Vector3::new(1.0, 2.0, 3.0);
            linalg::cholesky_solve(l.as_slice(), 3, &inv, 3, y.as_mut_slice(), 3);
            y[2]
        })
    });
    // The same 3×3 factor, 7 solves (H_b⁻¹ H_bm in free_flying.rs): the loop vs BaseBlock's
    // former hand-unrolled substitution vs nalgebra.
    let rhs3: Vec<nalgebra::Vector3<f64>> = (0..7).map(|_| nalgebra::Vector3::new(rng.uniform(), rng.uniform(), rng.uniform())).collect();
    c.bench_function("linalg/spd3_solve7/linalg", |b| {
        b.iter(|| {
            let i = k.next();
            let mut l = black_box(a3s[i]);
            let inv = linalg::cholesky3(&mut l, 0.0).unwrap();
            let mut acc = 0.0;
            for r in black_box(&rhs3) {
                let mut y = *r;
                linalg::cholesky_solve(l.as_slice(), 3, &inv, 3, y.as_mut_slice(), 3);
                acc += y[2];
            }
            acc
        })
    });
    c.bench_function("linalg/spd3_solve7/old_unrolled", |b| {
        b.iter(|| {
            let i = k.next();
            let mut l = black_box(a3s[i]);
            let inv = linalg::cholesky3(&mut l, 0.0).unwrap();
            let mut acc = 0.0;
            for r in black_box(&rhs3) {
                let mut y = *r;
                y[0] *= inv[0];
                y[1] = (y[1] - l[(1, 0)] * y[0]) * inv[1];
                y[2] = (y[2] - l[(2, 0)] * y[0] - l[(2, 1)] * y[1]) * inv[2];
                y[2] *= inv[2];
                y[1] = (y[1] - l[(2, 1)] * y[2]) * inv[1];
                y[0] = (y[0] - l[(1, 0)] * y[1] - l[(2, 0)] * y[2]) * inv[0];
                acc += y[2];
            }
            acc
        })
    });
    c.bench_function("linalg/spd3_solve7/nalgebra", |b| {
        b.iter(|| {
            let i = k.next();
            let chol = Cholesky::new(black_box(a3s[i])).unwrap();
            let mut acc = 0.0;
            for r in black_box(&rhs3) {
                acc += chol.solve(r)[2];
            }
            acc
        })
    });
    c.bench_function("linalg/spd3_solve/nalgebra", |b| {
        b.iter(|| {
            let i = k.next();
            Cholesky::new(black_box(a3s[i])).unwrap().solve(&nalgebra::Vector3::new(1.0, 2.0, 3.0))[2]
        })
    });

    // n×n dynamic SPD (H* of sat7: 7; floating-base M of sat7: 13): factor + 6 right-hand sides.
    for n in [7, 13] {
        let as_: Vec<DMatrix<f64>> = (0..SETS).map(|_| rng.spd(n)).collect();
        let rhss: Vec<DMatrix<f64>> = (0..SETS).map(|_| DMatrix::from_fn(n, 6, |_, _| rng.uniform())).collect();
        let mut buf = as_[0].clone();
        let mut x = rhss[0].clone();
        c.bench_function(&format!("linalg/chol{n}_solve6/linalg"), |b| {
            b.iter(|| {
                let i = k.next();
                buf.copy_from(black_box(&as_[i]));
                linalg::cholesky_in_place(&mut buf, n).unwrap();
                x.copy_from(black_box(&rhss[i]));
                linalg::cholesky_solve_in_place(&buf, n, &mut x, 6);
                x[(0, 0)]
            })
        });
        c.bench_function(&format!("linalg/chol{n}_solve6/old_row"), |b| {
            b.iter(|| {
                let i = k.next();
                buf.copy_from(black_box(&as_[i]));
                old_row_cholesky(buf.as_mut_slice(), n, n).unwrap();
                x.copy_from(black_box(&rhss[i]));
                linalg::cholesky_solve_in_place(&buf, n, &mut x, 6);
                x[(0, 0)]
            })
        });
        c.bench_function(&format!("linalg/chol{n}_factor/linalg"), |b| {
            b.iter(|| {
                let i = k.next();
                buf.copy_from(black_box(&as_[i]));
                linalg::cholesky_in_place(&mut buf, n).unwrap();
                buf[(n - 1, n - 1)]
            })
        });
        c.bench_function(&format!("linalg/chol{n}_factor/old_row"), |b| {
            b.iter(|| {
                let i = k.next();
                buf.copy_from(black_box(&as_[i]));
                old_row_cholesky(buf.as_mut_slice(), n, n).unwrap();
                buf[(n - 1, n - 1)]
            })
        });
        let ls: Vec<DMatrix<f64>> = as_
            .iter()
            .map(|a| {
                let mut l = a.clone();
                linalg::cholesky_in_place(&mut l, n).unwrap();
                l
            })
            .collect();
        c.bench_function(&format!("linalg/chol{n}_solve6_only/linalg"), |b| {
            b.iter(|| {
                let i = k.next();
                x.copy_from(black_box(&rhss[i]));
                linalg::cholesky_solve_in_place(black_box(&ls[i]), n, &mut x, 6);
                x[(0, 0)]
            })
        });
        c.bench_function(&format!("linalg/chol{n}_solve6_only/old_interleaved"), |b| {
            b.iter(|| {
                let i = k.next();
                x.copy_from(black_box(&rhss[i]));
                old_interleaved_solve(black_box(ls[i].as_slice()), n, n, x.as_mut_slice(), n, 6);
                x[(0, 0)]
            })
        });
        let mut owned = as_[0].clone();
        c.bench_function(&format!("linalg/chol{n}_solve6/nalgebra"), |b| {
            b.iter(|| {
                let i = k.next();
                let mut m = std::mem::replace(&mut owned, DMatrix::zeros(0, 0));
                m.copy_from(black_box(&as_[i]));
                let chol = Cholesky::new(m).unwrap();
                x.copy_from(black_box(&rhss[i]));
                chol.solve_mut(&mut x);
                owned = chol.unpack_dirty();
                x[(0, 0)]
            })
        });
    }

    // n×6 Householder QR (G = L⁻¹J*ᵀ on the fallback path; the torque-optimal basis).
    let g7ds: Vec<DMatrix<f64>> = (0..SETS).map(|_| DMatrix::from_fn(7, 6, |_, _| rng.uniform())).collect();
    let g7ss: Vec<SMatrix<f64, 7, 6>> = g7ds.iter().map(|g| SMatrix::from_column_slice(g.as_slice())).collect();
    let mut qr_buf = g7ds[0].clone();
    c.bench_function("linalg/qr7x6/linalg", |b| {
        b.iter(|| {
            let i = k.next();
            qr_buf.copy_from(black_box(&g7ds[i]));
            let mut tau = [0.0; 6];
            linalg::householder_qr(qr_buf.as_mut_slice(), 7, 6, &mut tau)[(5, 5)]
        })
    });
    c.bench_function("linalg/qr7x6/nalgebra_fixed", |b| {
        b.iter(|| {
            let i = k.next();
            QR::new(black_box(g7ss[i])).r()[(5, 5)]
        })
    });
    c.bench_function("linalg/qr7x6/nalgebra_dyn_alloc", |b| {
        b.iter(|| {
            let i = k.next();
            QR::new(black_box(&g7ds[i]).clone()).r()[(5, 5)]
        })
    });
    c.bench_function("linalg/qr7x6_pivoted/linalg", |b| {
        b.iter(|| {
            let i = k.next();
            qr_buf.copy_from(black_box(&g7ds[i]));
            let mut tau = [0.0; 6];
            let mut perm = [0; 6];
            linalg::householder_qr_pivoted(qr_buf.as_mut_slice(), 7, 6, &mut tau, &mut perm)[(5, 5)]
        })
    });
    c.bench_function("linalg/qr7x6_pivoted/nalgebra_fixed", |b| {
        b.iter(|| {
            let i = k.next();
            ColPivQR::new(black_box(g7ss[i])).r()[(5, 5)]
        })
    });
    let g13ds: Vec<DMatrix<f64>> = (0..SETS).map(|_| DMatrix::from_fn(13, 6, |_, _| rng.uniform())).collect();
    let mut qr13 = g13ds[0].clone();
    c.bench_function("linalg/qr13x6/linalg", |b| {
        b.iter(|| {
            let i = k.next();
            qr13.copy_from(black_box(&g13ds[i]));
            let mut tau = [0.0; 6];
            linalg::householder_qr(qr13.as_mut_slice(), 13, 6, &mut tau)[(5, 5)]
        })
    });
    let g13ss: Vec<SMatrix<f64, 13, 6>> = g13ds.iter().map(|g| SMatrix::from_column_slice(g.as_slice())).collect();
    c.bench_function("linalg/qr13x6/nalgebra_fixed", |b| {
        b.iter(|| {
            let i = k.next();
            QR::new(black_box(g13ss[i])).r()[(5, 5)]
        })
    });

    // 6×6 SVD with the right singular vectors (the IME's axes from R).
    let r6s: Vec<_> = g7ds
        .iter()
        .map(|g| {
            let (mut tau, mut perm, mut gp) = ([0.0; 6], [0; 6], g.clone());
            linalg::householder_qr_pivoted(gp.as_mut_slice(), 7, 6, &mut tau, &mut perm)
        })
        .collect();
    c.bench_function("linalg/svd6_v/linalg_right_singular", |b| {
        b.iter(|| {
            let i = k.next();
            linalg::right_singular(black_box(&r6s[i]), 6).unwrap().0[0]
        })
    });
    c.bench_function("linalg/svd6_v/linalg_jacobi", |b| {
        b.iter(|| {
            let i = k.next();
            linalg::jacobi_svd(black_box(&r6s[i]), 6).unwrap().0[0]
        })
    });
    c.bench_function("linalg/svd6_v/nalgebra", |b| {
        b.iter(|| {
            let i = k.next();
            SVD::new(black_box(r6s[i]), false, true).singular_values[0]
        })
    });
    c.bench_function("linalg/svd6_sigma/nalgebra", |b| {
        b.iter(|| {
            let i = k.next();
            SVD::new(black_box(r6s[i]), false, false).singular_values[0]
        })
    });
    // Pivoted Cholesky of AᵀA (the Gram route of the IME's SVD) against the pivoted QR above.
    c.bench_function("linalg/gram_pivoted_cholesky7x6/linalg", |b| {
        b.iter(|| {
            let i = k.next();
            let mut perm = [0; 6];
            linalg::pivoted_cholesky(&linalg::gram(black_box(g7ds[i].as_slice()), 7, 6), 6, &mut perm).unwrap()[(5, 5)]
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
