//! Timings for issue 13 (not asserted: `cargo test -p spacearm-dynamics --release --test timing
//! -- --ignored --nocapture` prints them): `free_flying` at 300 links with and without the `H*`
//! factorization (item 4), and `Data::new` on a 12,000-link chain (item 2).

use std::time::Instant;

use spacearm_dynamics::*;
use spacearm_model::{Base, FrameId, Inertia, JointSpec, LinkSpec, ModelDescription, Placement};
use spacearm_testutil::{Rng, random_tree};

fn mean_us(mut f: impl FnMut(), reps: usize) -> f64 {
    f();
    let t0 = Instant::now();
    for _ in 0..reps {
        f();
    }
    t0.elapsed().as_secs_f64() / reps as f64 * 1e6
}

#[test]
#[ignore = "timing; run with --ignored --nocapture"]
fn free_flying_at_300_links() {
    let model = random_tree(300, 300, Base::Floating);
    let mut data = model.data();
    let frame = FrameId(model.frames().len() - 1);
    let mut rng = Rng(3);
    let qs: Vec<Vec<f64>> = (0..20).map(|_| rng.vec(model.nq(), -1.0, 1.0)).collect();
    let mut k = 0;
    let crba_us = mean_us(
        || {
            k += 1;
            crba(&model, &mut data, &qs[k % qs.len()]).unwrap();
        },
        200,
    );
    let terms_us = mean_us(
        || {
            k += 1;
            let ff = free_flying(&model, &mut data, &qs[k % qs.len()], frame).unwrap();
            std::hint::black_box(ff.h_star[(0, 0)]);
        },
        200,
    );
    let factored_us = mean_us(
        || {
            k += 1;
            let ff = free_flying(&model, &mut data, &qs[k % qs.len()], frame).unwrap();
            std::hint::black_box(ff.lambda_star().ok());
        },
        100,
    );
    println!("300 links: crba {crba_us:.0} µs, free_flying (J*, H*, K) {terms_us:.0} µs, free_flying + lambda_star (H* factored) {factored_us:.0} µs");
}

#[test]
#[ignore = "timing; run with --ignored --nocapture"]
fn data_new_on_a_12000_link_chain() {
    let mut d = ModelDescription::new("chain").link(LinkSpec::new("l0").with_inertia(Inertia::point(1.0, nalgebra::Vector3::zeros())));
    for k in 1..=12_000 {
        let (p, c) = (format!("l{}", k - 1), format!("l{k}"));
        d = d
            .joint(JointSpec::revolute(&format!("j{k}"), &p, &c, [0.0, 0.0, 1.0]).origin(Placement::new([0.1, 0.0, 0.0], [0.0; 3])))
            .link(LinkSpec::new(c).with_inertia(Inertia::point(1.0, nalgebra::Vector3::new(0.05, 0.0, 0.0))));
    }
    let model = d.build(Base::Floating).unwrap();
    let t0 = Instant::now();
    let data = model.data();
    let us = t0.elapsed().as_secs_f64() * 1e6;
    println!("12,000-link chain: Data::new {us:.0} µs");
    drop(data);
}
