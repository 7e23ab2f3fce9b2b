//! After a first call, `PolytopeWorkspace` builds a zonotope or box section of the same sizes
//! without allocating (counting allocator: this test binary only).

use nalgebra::DVector;
use spacearm_capability::PolytopeWorkspace;
use spacearm_testutil::{CountingAllocator, Rng, count};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn workspace_allocates_nothing_after_the_first_call() {
    let mut rng = Rng::new(40);
    let mut ws = PolytopeWorkspace::new();
    // The counter counts: a one-shot constructor allocates its buffers.
    let (g, c) = (rng.normal_matrix(6, 7), rng.normal_vector(6));
    assert!(count(|| drop(spacearm_capability::Polytope::zonotope(&g, &c).unwrap())) > 0);
    // Zonotopes in general position: the counts depend on M and N only.
    for (m, n) in [(6, 7), (3, 7), (2, 6), (4, 8)] {
        let inputs: Vec<_> = (0..20).map(|_| (rng.normal_matrix(m, n), rng.normal_vector(m))).collect();
        ws.zonotope(&inputs[0].0, &inputs[0].1).unwrap();
        for (g, c) in &inputs[1..] {
            let allocations = count(|| {
                ws.zonotope(g, c).unwrap();
            });
            assert_eq!(allocations, 0, "zonotope {m}×{n}");
        }
    }
    // A box section, the same input twice (vertex counts vary between inputs).
    for (n, m) in [(7, 3), (7, 6), (9, 4)] {
        let q = rng.normal_matrix(n, m);
        let tau = DVector::from_element(n, 1.0);
        let b = DVector::from_fn(n, |_, _| 0.3 * rng.signed());
        ws.box_section(&q, &b, &tau).unwrap();
        let allocations = count(|| {
            ws.box_section(&q, &b, &tau).unwrap();
        });
        assert_eq!(allocations, 0, "box section {n}×{m}");
    }
}
