//! After their first call (which allocates the lazy dense buffers of `Data`), the fixed- and
//! floating-base hot paths allocate nothing; after `Data::reserve_dense` not even the first.

use spacearm_dynamics::*;
use spacearm_model::{Base, FrameId};
use spacearm_testutil::{CountingAllocator, Rng, count, random_tree};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn dynamics_hot_paths_do_not_allocate() {
    for base in [Base::Fixed, Base::Floating] {
        let model = random_tree(21, 7, base);
        let mut data = model.data();
        let mut rng = Rng(21);
        let q = rng.vec(model.nq(), -1.0, 1.0);
        let v = rng.vec(model.nv(), -1.0, 1.0);
        let a = rng.vec(model.nv(), -1.0, 1.0);
        let frame = FrameId(model.frames().len() - 1);
        // Warm up: the first calls allocate the dense buffers (crba, opspace, free_flying).
        let fresh = model.data();
        crba(&model, &mut data, &q).unwrap();
        let _ = operational_space_inertia(&model, &mut data, &q, frame, &[0, 1, 2]);
        if base == Base::Floating {
            let _ = free_flying(&model, &mut data, &q, frame).map(|ff| ff.lambda_star().is_ok());
            // Its first call sizes the O(n³) result (not part of reserve_dense).
            let _ = free_flying_derivatives(&model, &mut data, &q, frame);
        }
        let mut checks: Vec<(&str, usize)> = vec![
            ("forward_kinematics", count(|| forward_kinematics(&model, &mut data, &q).unwrap())),
            (
                "frame_placement",
                count(|| {
                    let _ = frame_placement(&model, &mut data, &q, frame).unwrap();
                }),
            ),
            (
                "center_of_mass",
                count(|| {
                    let _ = center_of_mass(&model, &mut data, &q).unwrap();
                }),
            ),
            (
                "frame_jacobian",
                count(|| {
                    let _ = frame_jacobian(&model, &mut data, &q, frame).unwrap();
                }),
            ),
            (
                "frame_jdot_qdot",
                count(|| {
                    let _ = frame_jdot_qdot(&model, &mut data, &q, &v, frame).unwrap();
                }),
            ),
            (
                "rnea",
                count(|| {
                    let _ = rnea(&model, &mut data, &q, &v, &a).unwrap();
                }),
            ),
            (
                "nonlinear_effects",
                count(|| {
                    let _ = nonlinear_effects(&model, &mut data, &q, &v).unwrap();
                }),
            ),
            (
                "crba",
                count(|| {
                    let _ = crba(&model, &mut data, &q).unwrap();
                }),
            ),
            // A singular posture is possible on a random tree; the error path must not allocate either.
            (
                "operational_space_inertia",
                count(|| {
                    let _ = operational_space_inertia(&model, &mut data, &q, frame, &[0, 1, 2]);
                }),
            ),
        ];
        checks.push(("aba", count(|| drop(aba(&model, &mut data, &q, &v, &a)))));
        checks.push(("gravity_torques", count(|| drop(gravity_torques(&model, &mut data, &q)))));
        checks.push(("coriolis_torques", count(|| drop(coriolis_torques(&model, &mut data, &q, &v)))));
        if base == Base::Floating {
            checks.push(("centroidal", count(|| drop(centroidal(&model, &mut data, &q)))));
            checks.push(("free_flying", count(|| drop(free_flying(&model, &mut data, &q, frame)))));
            checks.push(("free_flying_derivatives", count(|| drop(free_flying_derivatives(&model, &mut data, &q, frame)))));
        }
        // With reserve_dense, even the first calls do not allocate.
        let mut data = fresh;
        data.reserve_dense().unwrap();
        checks.push(("crba (first call after reserve_dense)", count(|| drop(crba(&model, &mut data, &q)))));
        checks.push(("operational_space_inertia (first call)", count(|| drop(operational_space_inertia(&model, &mut data, &q, frame, &[0, 1, 2])))));
        if base == Base::Floating {
            checks
                .push(("free_flying + lambda_star (first call)", count(|| drop(free_flying(&model, &mut data, &q, frame).map(|ff| ff.lambda_star().is_ok())))));
        }
        for (name, n) in checks {
            assert_eq!(n, 0, "{base:?}: {name} allocated {n} times");
        }
        // Errors for bad input must not allocate either (they carry only static strings).
        assert_eq!(count(|| drop(rnea(&model, &mut data, &q[..1], &v, &a))), 0);
    }
}
