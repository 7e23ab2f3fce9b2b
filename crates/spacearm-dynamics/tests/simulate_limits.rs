//! Issue 13 items 3 and 5: the simulator's record is bounded and fallible (a record too large
//! for the memory is refused with `OutOfMemory`, never an abort; `record_every = k` records
//! exactly every k-th sample of the full run) and a diverging run says so (`Diverged`, kind
//! `NonFinite`), instead of blaming a massless link.

use core::num::NonZeroUsize;

use spacearm_dynamics::*;
use spacearm_model::{Base, ErrorKind};
use spacearm_testutil::sat7;

fn initial(model: &spacearm_model::Model) -> State {
    let mut s = State::new(model);
    s.q = nalgebra::DVector::from_vec(vec![0.3, -0.5, 0.8, 1.1, -0.4, 0.6, 0.2]);
    s.qd = nalgebra::DVector::from_vec(vec![0.1, -0.2, 0.05, 0.0, 0.3, -0.1, 0.2]);
    s
}

fn torques(t: f64, s: &State, tau: &mut [f64]) {
    for (j, x) in tau.iter_mut().enumerate() {
        *x = 5.0 * (1.3 * t + j as f64).sin() - s.qd[j];
    }
}

#[test]
fn a_record_too_large_for_memory_is_refused_before_any_step() {
    let model = sat7(Base::Floating);
    let mut sim = Simulator::new(&model, 1e-3, &initial(&model)).unwrap();
    // 1e15 samples: ~4e17 bytes.
    let steps = 1_000_000_000_000_000;
    let t0 = std::time::Instant::now();
    let err = sim.run(steps, NonZeroUsize::new(1).unwrap(), torques).unwrap_err();
    assert!(t0.elapsed().as_secs_f64() < 1.0, "refused only after {:?}", t0.elapsed());
    assert_eq!(err.kind(), ErrorKind::OutOfMemory, "{err}");
    match &err {
        DynamicsError::OutOfMemory { bytes, what } => {
            assert!(*bytes > 1e17 as u128, "{bytes}");
            assert!(what.contains("record_every = 1") && what.contains(&steps.to_string()), "{what}");
        }
        e => panic!("expected OutOfMemory, got {e:?}"),
    }
    assert!(err.to_string().contains("bytes"), "{err}");
    assert_eq!(sim.time(), 0.0, "no step was taken");
    // The same run recording every 1e12-th step needs a few kB: accepted (not run here).
    assert_eq!(Simulator::recorded_samples(steps, NonZeroUsize::new(1_000_000_000_000).unwrap()), 1001);
}

#[test]
fn record_every_k_gives_exactly_every_kth_sample_of_the_full_run() {
    let model = sat7(Base::Floating);
    let steps = 1000;
    let full = Simulator::new(&model, 1e-3, &initial(&model)).unwrap().run(steps, NonZeroUsize::new(1).unwrap(), torques).unwrap();
    assert_eq!(full.len(), steps + 1);
    for k in [1, 7, 100, 999, 1000, 5000] {
        let every = NonZeroUsize::new(k).unwrap();
        let part = Simulator::new(&model, 1e-3, &initial(&model)).unwrap().run(steps, every, torques).unwrap();
        let expect: Vec<usize> = (0..=steps).filter(|&i| i % k == 0 || i == steps).collect();
        assert_eq!(part.len(), expect.len(), "k = {k}");
        assert_eq!(part.len(), Simulator::recorded_samples(steps, every), "k = {k}");
        for (j, &i) in expect.iter().enumerate() {
            assert_eq!(part.samples()[j], full.samples()[i], "k = {k}: sample {j} vs step {i}");
            assert_eq!(part.q(j), full.q(i));
            assert_eq!(part.qd(j), full.qd(i));
        }
    }
}

#[test]
fn a_diverging_simulation_reports_divergence_not_a_massless_link() {
    let model = sat7(Base::Floating);
    let mut sim = Simulator::new(&model, 1e-2, &initial(&model)).unwrap();
    // Negative damping: the joint speeds grow exponentially until the velocity products
    // overflow (the torques themselves stay finite until then).
    let err = sim.run(100_000, NonZeroUsize::new(1000).unwrap(), |_, s, tau| {
        for (j, x) in tau.iter_mut().enumerate() {
            *x = 50.0 * s.qd[j];
        }
    });
    let err = err.unwrap_err();
    assert_eq!(err.kind(), ErrorKind::NonFinite, "{err:?}");
    let msg = err.to_string();
    assert!(matches!(err, DynamicsError::Diverged { .. }), "{err:?}");
    assert!(msg.contains("the simulation diverged at t = ") && !msg.contains("massless"), "{msg}");
    match err {
        DynamicsError::Diverged { time, .. } => assert!(time > 0.0 && time <= sim.time() + 1e-2, "t = {time}, sim at {}", sim.time()),
        _ => unreachable!(),
    }
    // The state is that of the last completed step, still finite.
    let s = sim.state();
    assert!(s.q.iter().chain(s.qd.iter()).all(|x| x.is_finite()));
}
