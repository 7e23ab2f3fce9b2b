//! The dynamics entry points do not allocate after `sa_data_new` (the header's promise): a
//! counting global allocator sees no allocation on this thread during successful calls.

mod common;

use std::ptr;

use common::*;
use spacearm_c::*;
use spacearm_testutil::{CountingAllocator, count};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn dynamics_calls_do_not_allocate() {
    for floating in [0, 1] {
        let (model, data) = load(floating);
        let frame = hand(model);
        let (mut nv, q) = (0usize, POSTURE_A);
        // SAFETY: live handle, valid out pointer.
        assert_eq!(unsafe { sa_model_nv(model, &mut nv) }, SA_OK);
        let v: Vec<f64> = (0..nv).map(|i| 0.1 * i as f64).collect();
        let (mut m, mut tau, mut a, mut j) = (vec![0.0; nv * nv], vec![0.0; nv], vec![0.0; nv], vec![0.0; 6 * nv]);
        let (mut com, mut p, mut r) = ([0.0; 3], [0.0; 3], [0.0; 9]);
        let (mut js, mut hs, mut k, mut qs) = (vec![0.0; 42], vec![0.0; 49], [0.0; 36], vec![0.0; 42]);
        let (mut w, mut w_point) = ([0.0; 36], [0.0; 36]);
        let payload = cube_payload(100.0);
        let point = sa_payload { mass: 5.0, com: [0.0; 3], inertia: [0.0; 9] };
        let n = count(|| {
            // SAFETY: live handles, buffers of the documented sizes.
            unsafe {
                assert_eq!(sa_crba(model, data, q.as_ptr(), 7, m.as_mut_ptr(), nv * nv), SA_OK);
                assert_eq!(sa_rnea(model, data, q.as_ptr(), 7, v.as_ptr(), nv, v.as_ptr(), nv, tau.as_mut_ptr(), nv), SA_OK);
                assert_eq!(sa_aba(model, data, q.as_ptr(), 7, v.as_ptr(), nv, tau.as_ptr(), nv, a.as_mut_ptr(), nv), SA_OK);
                assert_eq!(sa_frame_jacobian(model, data, q.as_ptr(), 7, frame, j.as_mut_ptr(), 6 * nv), SA_OK);
                assert_eq!(sa_center_of_mass(model, data, q.as_ptr(), 7, com.as_mut_ptr()), SA_OK);
                assert_eq!(sa_frame_placement(model, data, q.as_ptr(), 7, frame, p.as_mut_ptr(), r.as_mut_ptr()), SA_OK);
                assert_eq!(sa_payload_spatial_inertia(&payload, w.as_mut_ptr()), SA_OK);
                assert_eq!(sa_payload_spatial_inertia(&point, w_point.as_mut_ptr()), SA_OK);
                if floating == 1 {
                    assert_eq!(sa_free_flying(model, data, q.as_ptr(), 7, frame, js.as_mut_ptr(), 42, hs.as_mut_ptr(), 49, k.as_mut_ptr()), SA_OK);
                    assert_eq!(sa_q_star(model, data, q.as_ptr(), 7, frame, &payload, qs.as_mut_ptr(), 42), SA_OK);
                    assert_eq!(sa_q_star(model, data, q.as_ptr(), 7, frame, &point, qs.as_mut_ptr(), 42), SA_OK);
                }
            }
        });
        assert_eq!(n, 0, "{n} allocations in the dynamics calls (floating = {floating})");
        if floating == 1 {
            // The IME allocates its buffers on the first call for a task, then nothing.
            let (mut semi, mut axes, mut len) = ([0.0; 6], [0.0; 36], 0.0);
            let dir = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
            // SAFETY: live handles, buffers of the documented sizes.
            let ime = |semi: &mut [f64; 6], axes: &mut [f64; 36], len: &mut f64| unsafe {
                sa_free_flying_ime(
                    model,
                    data,
                    q.as_ptr(),
                    7,
                    frame,
                    &payload,
                    ptr::null(),
                    0,
                    SA_IME_PAPER,
                    semi.as_mut_ptr(),
                    axes.as_mut_ptr(),
                    dir.as_ptr(),
                    len,
                )
            };
            assert_eq!(ime(&mut semi, &mut axes, &mut len), SA_OK);
            let first = semi;
            let n = count(|| assert_eq!(ime(&mut semi, &mut axes, &mut len), SA_OK));
            assert_eq!(n, 0, "{n} allocations in a repeated sa_free_flying_ime");
            assert_eq!(semi, first);
            assert!((len - 41.062).abs() < 1e-3, "IME along +x at posture A: {len}");
            // Given torque limits (the header: "later calls with the same task allocate nothing"):
            // compared in place with the workspace's copy, so a repeat allocates nothing either.
            let limits = [80.0, 90.0, 100.0, 110.0, 120.0, 130.0, 140.0];
            // SAFETY: live handles, buffers of the documented sizes.
            let ime_given = |semi: &mut [f64; 6], len: &mut f64| unsafe {
                sa_free_flying_ime(
                    model,
                    data,
                    q.as_ptr(),
                    7,
                    frame,
                    &payload,
                    limits.as_ptr(),
                    7,
                    SA_IME_PAPER,
                    semi.as_mut_ptr(),
                    ptr::null_mut(),
                    dir.as_ptr(),
                    len,
                )
            };
            assert_eq!(ime_given(&mut semi, &mut len), SA_OK, "{}", last_error());
            let first = (semi, len);
            let n = count(|| {
                for _ in 0..3 {
                    assert_eq!(ime_given(&mut semi, &mut len), SA_OK);
                }
            });
            assert_eq!(n, 0, "{n} allocations in repeated sa_free_flying_ime calls with given torque limits");
            assert_eq!((semi, len), first);
        }
        // The counter works: a failing call allocates its message.
        // SAFETY: live handles; the wrong length is rejected before any access.
        let failing = count(|| assert_eq!(unsafe { sa_crba(model, data, q.as_ptr(), 6, m.as_mut_ptr(), nv * nv) }, SA_ERR_ARGUMENT));
        assert!(failing > 0);
        free(model, data);
    }
}

/// `sa_capability` on a floating base: the first call for a request may allocate (the
/// workspace in the data); repeating it allocates nothing, for every set, both variants, several
/// task-axis masks, given or model torque limits. Changing only the set, the payload or the
/// variant keeps the workspace (same task): nothing allocated either. `sa_free_flying_ime` is the
/// same request as the six-axis IME: alternating the two allocates nothing.
#[test]
fn capability_calls_do_not_allocate_on_a_floating_base() {
    let (model, data) = load(1);
    let frame = hand(model);
    let q = POSTURE_A;
    let payload = lopsided_payload();
    let limits = [80.0, 90.0, 100.0, 110.0, 120.0, 130.0, 140.0];
    let (mut semi, mut axes, mut center, mut index, mut r2, mut empty, mut len) = ([0.0; 6], [0.0; 36], [0.0; 6], 0.0, 0.0, 0, 0.0);
    let dir = [1.0, 0.5, -0.3, 0.2, 0.1, 0.4];
    let mut eval = |req: &sa_request| {
        let m = req.axes.count_ones() as usize;
        let out = sa_ellipsoid_out {
            dim: m,
            semi_axes: semi.as_mut_ptr(),
            axes: axes.as_mut_ptr(),
            center: center.as_mut_ptr(),
            index: &mut index,
            residual_sq: &mut r2,
            empty: &mut empty,
            direction: dir.as_ptr(),
            length: &mut len,
        };
        // SAFETY: live handles; buffers of at least the documented sizes for M (<= 6).
        let rc = unsafe { sa_capability(model, data, req, q.as_ptr(), 7, &out) };
        assert_eq!(rc, SA_OK, "{req:?}: {}", last_error());
        (semi, len)
    };
    let lin = SA_AXIS_VX | SA_AXIS_VY | SA_AXIS_VZ;
    let mut checked = 0;
    for axes in [SA_AXES_ALL, lin, SA_AXIS_VX | SA_AXIS_VZ, SA_AXIS_WY] {
        for set in [SA_SET_IME, SA_SET_DME, SA_SET_MFE] {
            for variant in [SA_IME_PAPER, SA_IME_TORQUE_OPTIMAL] {
                for given in [false, true] {
                    let mut req = request(set, frame, axes, (set == SA_SET_IME).then_some(&payload));
                    req.variant = variant;
                    if given {
                        (req.torque_limits, req.torque_limits_len) = (limits.as_ptr(), 7);
                    }
                    let first = eval(&req);
                    let mut again = first;
                    let n = count(|| again = eval(&req));
                    assert_eq!(n, 0, "{n} allocations in a repeated sa_capability: {req:?}");
                    assert_eq!(again, first);
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 48);
    // Same task (frame, axes, model limits), other set, payload or variant: the workspace stays.
    let ime = request(SA_SET_IME, frame, SA_AXES_ALL, Some(&payload));
    eval(&ime);
    let other = cube_payload(100.0);
    let mut torque_optimal = ime;
    torque_optimal.variant = SA_IME_TORQUE_OPTIMAL;
    let sequence = [
        request(SA_SET_DME, frame, SA_AXES_ALL, None),
        request(SA_SET_MFE, frame, SA_AXES_ALL, None),
        request(SA_SET_IME, frame, SA_AXES_ALL, Some(&other)),
        torque_optimal,
        ime,
    ];
    for req in &sequence {
        let n = count(|| {
            eval(req);
        });
        assert_eq!(n, 0, "{n} allocations switching to {req:?}");
    }
    // sa_free_flying_ime is the six-axis IME request: no new workspace either way.
    let (mut s6, mut l6) = ([0.0; 6], 0.0);
    let n = count(|| {
        // SAFETY: live handles, buffers of the documented sizes.
        let rc = unsafe {
            sa_free_flying_ime(
                model,
                data,
                q.as_ptr(),
                7,
                frame,
                &payload,
                ptr::null(),
                0,
                SA_IME_PAPER,
                s6.as_mut_ptr(),
                ptr::null_mut(),
                dir.as_ptr(),
                &mut l6,
            )
        };
        assert_eq!(rc, SA_OK, "{}", last_error());
        let (semi, len) = eval(&ime);
        assert_eq!((semi, len), (s6, l6));
    });
    assert_eq!(n, 0, "{n} allocations alternating sa_free_flying_ime and sa_capability");
    free(model, data);
}
