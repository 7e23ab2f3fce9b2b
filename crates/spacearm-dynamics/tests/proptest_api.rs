//! Property tests of the public API of spacearm-dynamics (issue 13, item 5): on random trees
//! (`spacearm_testutil::random_tree`, 0–5 moving joints, fixed or floating base) and random
//! inputs with hostile values mixed in (NaN, ±∞, ±1e300, 0, −0, 1e-300, empty or wrong-length
//! slices, frame ids past the last frame), every call returns — never panics — and
//!
//! - an error has a non-empty message and a kind ([`DynamicsError::kind`]);
//! - an `Ok` output has the right size and is finite (no NaN passed on as an answer);
//! - on ordinary draws: `M` from CRBA is symmetric, `rnea(q, v, aba(q, v, τ)) = τ`, and the
//!   free-flying `H*` is symmetric with `J*` the right shape.
//!
//! Few cases by default so the suite stays fast; `PROPTEST_CASES=1000 cargo test -p
//! spacearm-dynamics --test proptest_api` runs longer.

use std::num::NonZeroUsize;

use nalgebra::{Matrix3, Vector3, Vector6};
use proptest::prelude::*;
use spacearm_dynamics::*;
use spacearm_model::{Base, FrameId, Model};
use spacearm_testutil::prop::{config, draw, fit, floats, hostile};
use spacearm_testutil::random_tree;

fn model_of(seed: u64, n: usize, floating: bool) -> Model {
    random_tree(seed, n, if floating { Base::Floating } else { Base::Fixed })
}

/// A frame of `model`, sometimes (1 in 16) an id past the last frame.
fn frame_of(model: &Model, pick: usize) -> FrameId {
    let len = model.frames().len();
    FrameId(if pick == 15 { len + pick } else { pick % len })
}

/// `e` is a usable error: a message, and a kind.
fn check_error(e: &DynamicsError) {
    assert!(!e.to_string().trim().is_empty(), "empty message: {e:?}");
    let _ = e.kind();
}

/// Every entry of an `Ok` output is finite.
fn assert_finite<'a>(what: &str, x: impl IntoIterator<Item = &'a f64>) {
    for (k, v) in x.into_iter().enumerate() {
        assert!(v.is_finite(), "{what}: Ok with a non-finite entry {k} ({v})");
    }
}

/// Checks an outcome: an error is usable, an `Ok` output passes `ok`.
fn check<T>(r: Result<T, DynamicsError>, ok: impl FnOnce(T)) {
    match r {
        Ok(x) => ok(x),
        Err(e) => check_error(&e),
    }
}

/// A base pose drawn from hostile numbers: the quaternion normalized when it can be (so most
/// draws are valid), raw otherwise.
fn base_pose(p: &[f64], quat: &[f64], normalize: bool) -> ([f64; 3], [f64; 4]) {
    let mut q = [quat[0], quat[1], quat[2], quat[3]];
    let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if normalize && norm.is_finite() && norm > 1e-3 {
        q.iter_mut().for_each(|x| *x /= norm);
    }
    ([p[0], p[1], p[2]], q)
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn kinematics_never_panic(
        seed in 0u64..1000, n in 0usize..6, floating in any::<bool>(), pick in 0usize..16,
        q in draw(120), v in draw(120), p in floats(3, 120), quat in floats(4, 120), normalize in any::<bool>(),
    ) {
        let model = model_of(seed, n, floating);
        let (nq, nv) = (model.nq(), model.nv());
        let frame = frame_of(&model, pick);
        let mut data = model.data();
        let (p, quat) = base_pose(&p, &quat, normalize);
        check(data.set_base_pose(p, quat), |()| {
            assert_eq!(data.base_quaternion(), quat);
        });
        let (q, v) = (fit(&q, nq), fit(&v, nv));
        check(forward_kinematics(&model, &mut data, &q), |()| {});
        check(frame_placement(&model, &mut data, &q, frame), |x| assert_finite("frame_placement", x.rot.iter().chain(x.trans.iter())));
        check(center_of_mass(&model, &mut data, &q), |c| assert_finite("center_of_mass", c.iter()));
        check(frame_jacobian(&model, &mut data, &q, frame), |j| {
            assert_eq!(j.ncols(), nv);
            assert_finite("frame_jacobian", j.iter());
        });
        check(frame_jdot_qdot(&model, &mut data, &q, &v, frame), |x| assert_finite("frame_jdot_qdot", x.iter()));
        for rows in [&[0usize, 1, 2][..], &[3, 4, 5], &[0, 1, 2, 3, 4, 5], &[], &[0, 0], &[6]] {
            check(operational_space_inertia(&model, &mut data, &q, frame, rows), |l| {
                assert_eq!(l.iter().count(), rows.len() * rows.len());
                assert_finite("operational_space_inertia", l.iter());
            });
        }
    }

    #[test]
    fn inverse_and_forward_dynamics_never_panic(
        seed in 0u64..1000, n in 0usize..6, floating in any::<bool>(), q in draw(120), v in draw(120), a in draw(120),
    ) {
        let model = model_of(seed, n, floating);
        let (nq, nv) = (model.nq(), model.nv());
        let mut data = model.data();
        let (q, v, a) = (fit(&q, nq), fit(&v, nv), fit(&a, nv));
        check(rnea(&model, &mut data, &q, &v, &a), |t| {
            assert_eq!(t.len(), nv);
            assert_finite("rnea", t.iter());
        });
        check(nonlinear_effects(&model, &mut data, &q, &v), |t| assert_finite("nonlinear_effects", t.iter()));
        check(gravity_torques(&model, &mut data, &q), |t| assert_finite("gravity_torques", t.iter()));
        check(coriolis_torques(&model, &mut data, &q, &v), |t| assert_finite("coriolis_torques", t.iter()));
        check(crba(&model, &mut data, &q), |m| {
            assert_eq!((m.nrows(), m.ncols()), (nv, nv));
            assert_finite("crba", m.iter());
            // M is symmetric (the CRBA fills both triangles).
            assert!((m - m.transpose()).amax() <= 1e-12 * (1.0 + m.amax()), "crba: M not symmetric");
        });
        check(aba(&model, &mut data, &q, &v, &a), |x| {
            assert_eq!(x.len(), nv);
            assert_finite("aba", x.iter());
        });
        if floating {
            check(centroidal(&model, &mut data, &q), |c| {
                assert_finite("centroidal", c.m_c.iter().chain(c.a_g.iter()).chain(c.com.iter()));
                assert_eq!(c.a_g.ncols(), nv);
            });
        }
    }

    /// `rnea(q, v, aba(q, v, τ)) = τ` on ordinary draws (every link of a random tree has mass,
    /// so `M` is positive definite and moderately conditioned), and `aba` unchanged by a
    /// translation of a floating base to orbit coordinates.
    #[test]
    fn aba_inverts_rnea(
        seed in 0u64..1000, n in 0usize..6, floating in any::<bool>(),
        q in proptest::collection::vec(-1.0..1.0f64, 5), v in proptest::collection::vec(-1.0..1.0f64, 11),
        tau in proptest::collection::vec(-1.0..1.0f64, 11),
    ) {
        let model = model_of(seed, n, floating);
        let (nq, nv) = (model.nq(), model.nv());
        let mut data = model.data();
        let (q, v, tau) = (&q[..nq], &v[..nv], &tau[..nv]);
        let qdd = aba(&model, &mut data, q, v, tau).expect("aba on a random tree").clone_owned();
        let back = rnea(&model, &mut data, q, v, qdd.as_slice()).expect("rnea").clone_owned();
        let m_scale = crba(&model, &mut data, q).unwrap().amax();
        let scale = 1.0 + m_scale * qdd.amax();
        for k in 0..nv {
            prop_assert!((back[k] - tau[k]).abs() <= 1e-9 * scale, "entry {}: rnea(aba(τ)) = {} vs τ = {}", k, back[k], tau[k]);
        }
        // The same system translated to the GEO radius (a floating base; the base frame's
        // quantities do not depend on where it is).
        if floating {
            data.set_base_pose([4.2164e7, -1.0e6, 3.0e5], [0.0, 0.0, 0.0, 1.0]).unwrap();
            let far = aba(&model, &mut data, q, v, tau).expect("aba in orbit coordinates");
            for k in 0..nv {
                prop_assert!((far[k] - qdd[k]).abs() <= 1e-9 * (1.0 + qdd.amax()), "entry {}: {} in orbit vs {}", k, far[k], qdd[k]);
            }
        }
    }

    #[test]
    fn free_flying_never_panics(
        seed in 0u64..1000, n in 0usize..6, floating in any::<bool>(), pick in 0usize..16, q in draw(120),
        p in floats(3, 120), quat in floats(4, 120), normalize in any::<bool>(), which in 0u8..3,
    ) {
        let model = model_of(seed, n, floating);
        let nq = model.nq();
        let frame = frame_of(&model, pick);
        let mut data = model.data();
        let (p, quat) = base_pose(&p, &quat, normalize);
        let _ = data.set_base_pose(p, quat);
        let q = fit(&q, nq);
        let shape = |j: &nalgebra::Matrix6xX<f64>, h: &nalgebra::DMatrix<f64>| {
            assert_eq!(j.ncols(), nq);
            assert_eq!((h.nrows(), h.ncols()), (nq, nq));
            assert_finite("J*", j.iter());
            assert_finite("H*", h.iter());
            assert!((h - h.transpose()).amax() <= 1e-12 * (1.0 + h.amax()), "H* not symmetric");
        };
        match which {
            0 => check(jstar_hstar(&model, &mut data, &q, frame), |jh| {
                shape(&jh.j_star, &jh.h_star);
                assert_finite("hb_inv_hbm", jh.hb_inv_hbm().iter());
            }),
            1 => check(free_flying_terms(&model, &mut data, &q, frame), |t| {
                shape(&t.j_star, &t.h_star);
                assert_finite("free_flying_terms", t.k.iter().chain(t.r_h.iter()).chain(t.m_c.iter()).chain(t.com.iter()));
                assert!(t.total_mass > 0.0 && t.total_mass.is_finite());
                if let Some(k_inv) = t.k_inverse() {
                    assert_finite("k_inverse", k_inv.iter());
                }
            }),
            _ => check(free_flying(&model, &mut data, &q, frame), |ff| {
                shape(&ff.j_star, &ff.h_star);
                check(ff.lambda_star(), |l| assert_finite("lambda_star", l.iter()));
                let w = Payload::point_mass(2.0).unwrap().spatial_inertia();
                check(q_star(ff, &w), |qs| assert_finite("q_star", qs.iter()));
                check(effective_payload(ff, &w), |x| assert_finite("effective_payload", x.iter()));
                check(s_matrix(ff, &w), |x| assert_finite("s_matrix", x.iter()));
            }),
        }
    }

    #[test]
    fn payload_constructors_never_panic(mass in hostile(120), com in floats(3, 120), inertia in floats(9, 120), scale in prop_oneof![Just(1.0), Just(1e150), Just(1e300)], symmetric in any::<bool>()) {
        let com = Vector3::from_column_slice(&com);
        let mut i = Matrix3::from_column_slice(&inertia) * scale;
        if symmetric {
            i = 0.5 * (i + i.transpose());
        }
        for m in [mass, mass.abs(), mass.abs() * scale] {
            check(Payload::point_mass(m), |p| {
                assert_eq!(p.mass(), m);
                assert_finite("point_mass W", p.spatial_inertia().iter());
            });
            check(Payload::new(m, com, i), |p| {
                let w = p.spatial_inertia();
                assert_finite("Payload::new W", w.iter());
                assert!((w - w.transpose()).amax() <= 1e-9 * (1.0 + w.amax()), "W not symmetric");
                assert_finite("spatial_inertia_world", p.spatial_inertia_world(&Matrix3::identity()).iter());
                if let Some(inv) = p.spatial_inertia_inverse() {
                    assert_finite("spatial_inertia_inverse", inv.iter());
                }
            });
        }
    }

    #[test]
    fn a_short_simulation_never_panics(
        seed in 0u64..1000, n in 0usize..4, floating in any::<bool>(), dt in prop_oneof![4 => Just(0.01), 1 => hostile(120)],
        q in draw(120), qd in draw(120), twist in floats(6, 120), p in floats(3, 120), tau in floats(4, 120), steps in 0usize..4, every in 1usize..3,
        with_payload in any::<bool>(), pick in 0usize..16, release in proptest::option::of(hostile(120)), orbit in any::<bool>(),
    ) {
        let model = model_of(seed, n, floating);
        let nq = model.nq();
        let mut state = State::new(&model);
        state.q = fit(&q, nq).into();
        state.qd = fit(&qd, nq).into();
        state.base_twist = Vector6::from_column_slice(&twist);
        // Sometimes in orbit coordinates (LEO radius, m).
        state.base_position = Vector3::from_column_slice(&p) * if orbit { 7.0e6 } else { 1.0 };
        let sim = if with_payload {
            let frame = frame_of(&model, pick);
            Simulator::with_payload(&model, dt, &state, frame, &Payload::point_mass(1.0).unwrap(), release)
        } else {
            Simulator::new(&model, dt, &state)
        };
        let mut sim = match sim {
            Ok(s) => s,
            Err(e) => {
                check_error(&e);
                return Ok(());
            }
        };
        let torque = |_: f64, _: &State, out: &mut [f64]| out.iter_mut().zip(tau.iter().cycle()).for_each(|(o, t)| *o = *t);
        check(sim.run(steps, NonZeroUsize::new(every).unwrap(), torque), |traj| {
            assert_eq!(traj.len(), Simulator::recorded_samples(steps, NonZeroUsize::new(every).unwrap()));
            for (i, s) in traj.samples().iter().enumerate() {
                assert_finite("sample", s.base_position.iter().chain(s.base_twist.iter()).chain(s.base_orientation.iter()));
                assert_finite("sample q", traj.q(i).iter().chain(traj.qd(i).iter()));
            }
        });
    }
}

/// Found by `kinematics_never_panic`: `operational_space_inertia` of a fixed-base model without
/// joints (`nv = 0`) panicked in `lambda_from_g` (`chunks_exact(0)`); it is a rank-0 Jacobian.
#[test]
fn operational_space_inertia_without_joints_is_a_rank_error() {
    let model = model_of(3, 0, false);
    let mut data = model.data();
    let e = operational_space_inertia(&model, &mut data, &[], FrameId(0), &[0, 1, 2]).unwrap_err();
    assert!(matches!(e, DynamicsError::NotPositiveDefinite { what: "J M⁻¹ Jᵀ", pivot: 0, .. }), "{e}");
    let mut scratch = [0.0; 6];
    assert_eq!(opspace::lambda_from_g(&[], 0, 3, &mut scratch, 1e-10), Err(opspace::LambdaError::Rank { rank: 0, smallest: 0.0 }));
}

/// Found by `inverse_and_forward_dynamics_never_panic` and `free_flying_never_panics`: a
/// prismatic joint at 1e154 m (finite) made the locked inertia `I_g = Σ mᵢ r̃ᵢᵀ r̃ᵢ` overflow, and
/// `centroidal` returned it as `Ok` with `+∞` entries, `free_flying_terms` a `K` of `+∞` and
/// `s_matrix` NaN. The overflow is now a `NonFiniteResult` error at its source (the locked
/// inertia, `K`, `A_g`).
#[test]
fn an_overflowing_locked_inertia_is_an_error_not_infinity() {
    // The minimal failing draws: a one-joint tree and a four-joint tree.
    for (seed, n, q) in [(816, 1, -1.3965105632269113e154), (983, 4, 8.949323022252229e154)] {
        let model = model_of(seed, n, true);
        let mut data = model.data();
        let mut qs = vec![0.0; n];
        qs[0] = q;
        match centroidal(&model, &mut data, &qs) {
            Ok(c) => assert_finite("centroidal", c.m_c.iter().chain(c.a_g.iter())),
            Err(e) => assert!(matches!(e, DynamicsError::NonFiniteResult { .. }), "{e}"),
        }
        match free_flying_terms(&model, &mut data, &qs, FrameId(0)) {
            Ok(t) => assert_finite("K", t.k.iter()),
            Err(e) => assert!(matches!(e, DynamicsError::NonFiniteResult { .. }), "{e}"),
        }
        // At an ordinary posture both are fine.
        assert!(centroidal(&model, &mut data, &vec![0.5; n]).is_ok());
        assert!(free_flying_terms(&model, &mut data, &vec![0.5; n], FrameId(0)).is_ok());
    }
}
