//! The exact polytopes of docs/theory.md §7: construction with vertices and irredundant
//! half-spaces (`cargo bench -p spacearm-capability --bench polytope`).
//!
//! - `polytope/zonotope_6x7`: a 6-D zonotope from a 6×7 generator matrix (42 facets, 126
//!   vertices), the forward set of a 7-joint arm with a six-axis task;
//! - `polytope/zonotope_3x7`: the 3-D zonotope of a 3×7 matrix (with its triangulated boundary);
//! - `polytope/box_section_7x3`, `polytope/box_section_7x6`: the box sections of 7×3 and 7×6
//!   torque maps `Q` with a bias `b` (7 and 35 row subsets).
//!
//! - `polytope/workspace/*`: the 6-D zonotope and the 7×6 section on one reused
//!   `PolytopeWorkspace` (no allocation per call);
//! - `polytope/volume_6x7`: the volume of the 6-D zonotopes (`2^M Σ|det g_S|`).
//!
//! Each bench cycles through 1024 seeded random inputs (normal entries, limits in [0.5, 2], a
//! bias that keeps the section non-empty), one per iteration, so no single lucky matrix is timed.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};
use spacearm_capability::{Polytope, PolytopeWorkspace};
use spacearm_testutil::Rng;

const INPUTS: usize = 1024;

fn zonotopes(m: usize, n: usize, seed: u64) -> Vec<(DMatrix<f64>, DVector<f64>)> {
    let mut rng = Rng::new(seed);
    (0..INPUTS)
        .map(|_| {
            let mut g = rng.normal_matrix(m, n);
            for j in 0..n {
                let s = rng.range(0.5, 2.0);
                g.column_mut(j).scale_mut(s);
            }
            (g, rng.normal_vector(m))
        })
        .collect()
}

fn sections(n: usize, m: usize, seed: u64) -> Vec<(DMatrix<f64>, DVector<f64>, DVector<f64>)> {
    let mut rng = Rng::new(seed);
    (0..INPUTS)
        .map(|_| {
            let q = rng.normal_matrix(n, m);
            let tau = DVector::from_fn(n, |_, _| rng.range(0.5, 2.0));
            let f0 = rng.normal_vector(m);
            let beta = DVector::from_fn(n, |i, _| 0.5 * tau[i] * rng.signed());
            let b = -(&q * f0) + beta;
            (q, b, tau)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    for (m, n) in [(6, 7), (3, 7)] {
        let inputs = zonotopes(m, n, 100 + m as u64);
        let mut k = 0;
        c.bench_function(&format!("polytope/zonotope_{m}x{n}"), |b| {
            b.iter(|| {
                let (g, center) = &inputs[k % INPUTS];
                k += 1;
                Polytope::zonotope(black_box(g), black_box(center)).unwrap().vertices().nrows()
            })
        });
    }
    for (n, m) in [(7, 3), (7, 6)] {
        let inputs = sections(n, m, 200 + m as u64);
        let mut k = 0;
        c.bench_function(&format!("polytope/box_section_{n}x{m}"), |b| {
            b.iter(|| {
                let (q, bias, tau) = &inputs[k % INPUTS];
                k += 1;
                Polytope::box_section(black_box(q), black_box(bias), black_box(tau)).unwrap().vertices().nrows()
            })
        });
    }
    // The same on a reused PolytopeWorkspace (allocation-free after the first call).
    let mut ws = PolytopeWorkspace::new();
    let inputs = zonotopes(6, 7, 106);
    let mut k = 0;
    c.bench_function("polytope/workspace/zonotope_6x7", |b| {
        b.iter(|| {
            let (g, center) = &inputs[k % INPUTS];
            k += 1;
            ws.zonotope(black_box(g), black_box(center)).unwrap().vertices().nrows()
        })
    });
    let inputs = sections(7, 6, 206);
    let mut k = 0;
    c.bench_function("polytope/workspace/box_section_7x6", |b| {
        b.iter(|| {
            let (q, bias, tau) = &inputs[k % INPUTS];
            k += 1;
            ws.box_section(black_box(q), black_box(bias), black_box(tau)).unwrap().vertices().nrows()
        })
    });
    // The volume of the 6-D zonotope (the determinant formula), for scale.
    let inputs = zonotopes(6, 7, 106);
    let polys: Vec<Polytope> = inputs.iter().map(|(g, c)| Polytope::zonotope(g, c).unwrap()).collect();
    let mut k = 0;
    let mut group = c.benchmark_group("polytope");
    group.sample_size(20);
    group.bench_function("volume_6x7", |b| {
        b.iter(|| {
            k += 1;
            black_box(&polys[k % INPUTS]).volume()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
