//! Loading is linear in the number of links (issue 13 item 3): a 12,000-link URDF loads in a
//! debug build well within the test budget, and the time per link does not grow with n.
//!
//! `cargo test --release -p spacearm-model --test load_scaling -- --ignored --nocapture`
//! prints the release-mode timings of n = 1k, 4k, 16k (the numbers in the report).

use std::time::{Duration, Instant};

use spacearm_model::urdf::description_from_urdf_str;
use spacearm_model::{Base, Model};

/// A chain of `n` revolute joints (n + 1 links), every number written out.
fn chain(n: usize) -> String {
    let mut xml = String::with_capacity(600 * (n + 1));
    xml += "<?xml version=\"1.0\"?>\n<robot name=\"chain\">\n  <link name=\"l0\"/>\n";
    for i in 1..=n {
        xml += &format!(
            "  <link name=\"l{i}\">\n    <inertial>\n      <origin xyz=\"0.05 0 0\" rpy=\"0 0 0\"/>\n      <mass value=\"1\"/>\n      \
             <inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/>\n    </inertial>\n  </link>\n  \
             <joint name=\"j{i}\" type=\"revolute\">\n    <origin xyz=\"0.1 0 0\" rpy=\"0 0 0\"/>\n    <parent link=\"l{}\"/>\n    \
             <child link=\"l{i}\"/>\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/>\n  </joint>\n",
            i - 1
        );
    }
    xml += "</robot>\n";
    xml
}

/// (parse, compile) wall times of one load.
fn time_load(xml: &str) -> (Duration, Duration, usize) {
    let t0 = Instant::now();
    let d = description_from_urdf_str(xml).unwrap();
    let t1 = Instant::now();
    let m = Model::from_description(d, Base::Floating).unwrap();
    let t2 = Instant::now();
    (t1 - t0, t2 - t1, m.nq())
}

#[test]
fn twelve_thousand_links_load_quickly() {
    let n = 12_000;
    let xml = chain(n);
    let (parse, compile, nq) = time_load(&xml);
    assert_eq!(nq, n);
    // Before the fix this took tens of seconds even in release mode (superlinear urdf-rs path).
    assert!(parse + compile < Duration::from_secs(8), "parse {parse:?}, compile {compile:?}");
}

#[test]
fn time_per_link_does_not_grow() {
    // Best of three, so a busy machine does not fail the test; 16x the links must cost well
    // under 16 * 4 the time (a quadratic load would cost 256x).
    let best = |n: usize| {
        let xml = chain(n);
        (0..3).map(|_| time_load(&xml)).map(|(p, c, _)| p + c).min().unwrap()
    };
    let small = best(500);
    let large = best(8000);
    let ratio = large.as_secs_f64() / small.as_secs_f64().max(1e-6);
    assert!(ratio < 64.0, "500 links: {small:?}, 8000 links: {large:?}, ratio {ratio:.1} (linear: 16)");
}

#[test]
#[ignore = "timing report; run in release with --ignored --nocapture"]
fn report_scaling() {
    for n in [1000, 4000, 16000] {
        let xml = chain(n);
        let (parse, compile, _) = time_load(&xml);
        println!("n = {n:6}: {} bytes, parse {:8.3} s, compile {:8.3} s", xml.len(), parse.as_secs_f64(), compile.as_secs_f64());
    }
}

#[test]
fn a_long_cycle_is_reported_in_linear_time() {
    // Links 0 -> 1 -> ... -> n-1 -> 0 and no root: the cycle report walked its path with a
    // linear search per step (O(n²): seconds at this size).
    use spacearm_model::{JointSpec, LinkSpec, ModelDescription, ModelError};
    let n = 100_000;
    let mut d = ModelDescription::new("loop");
    for i in 0..n {
        d = d.link(LinkSpec::new(format!("l{i}")));
    }
    for i in 0..n {
        d = d.joint(JointSpec::fixed(&format!("j{i}"), &format!("l{i}"), &format!("l{}", (i + 1) % n)));
    }
    let t = Instant::now();
    let err = d.build(Base::Fixed).unwrap_err();
    let took = t.elapsed();
    assert!(matches!(&err, ModelError::Cycle(c) if c.len() == n), "{:?}", std::mem::discriminant(&err));
    assert!(took < Duration::from_secs(2), "{took:?}");
}
