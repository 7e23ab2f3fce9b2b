//! After setup (`model.data()`, `ImeWorkspace::new`), the free-flying capability path allocates
//! nothing: `free_flying`, `free_flying_terms`, `jstar_hstar`, `W·S` (`effective_payload`,
//! `effective_payload_of`), `M_p` on the task axes, `q_star_into`, and the IME / MFE / DME of
//! `ImeWorkspace` and of the front door `CapabilityWorkspace::evaluate` for every task subset and
//! variant.

use nalgebra::{DMatrix, Matrix3, Vector3};
use spacearm_capability::{
    CapabilityRequest, CapabilitySet, CapabilityWorkspace, ImeVariant, ImeWorkspace, Task, TaskAxes, TorqueLimits, effective_payload_on_axes_into,
};
use spacearm_dynamics::{ModelData, Payload, effective_payload, effective_payload_of, free_flying, free_flying_terms, jstar_hstar, q_star_into};
use spacearm_model::{Base, FrameId, Model};
use spacearm_testutil::{CountingAllocator, Rng, count, random_tree};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Evaluates and discards (a `&T` result too).
fn ignore<T>(_: T) {}

fn check(model: &Model, frame: FrameId, q: &[f64], label: &str) {
    let n = model.nq();
    let mut data = model.data();
    let rigid = Payload::new(50.0, Vector3::new(0.1, -0.2, 0.3), Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0))).unwrap();
    let point = Payload::point_mass(20.0).unwrap();
    let w = rigid.spatial_inertia();
    let mut out = DMatrix::zeros(n, 6);
    let ffc = free_flying(model, &mut data, q, frame).unwrap().clone(); // warm up
    let dynamics: [(&str, usize); 7] = [
        ("free_flying", count(|| ignore(free_flying(model, &mut data, q, frame).unwrap()))),
        ("free_flying_terms", count(|| ignore(free_flying_terms(model, &mut data, q, frame).unwrap()))),
        ("jstar_hstar", count(|| ignore(jstar_hstar(model, &mut data, q, frame).unwrap()))),
        ("effective_payload", count(|| ignore(effective_payload(&ffc, &w).unwrap()))),
        ("effective_payload_of", count(|| ignore(effective_payload_of(&ffc, &rigid).unwrap()))),
        (
            "q_star_into (rigid)",
            count(|| {
                let ff = free_flying(model, &mut data, q, frame).unwrap();
                q_star_into(ff, &w, &mut out).unwrap()
            }),
        ),
        ("q_star_into (point mass)", count(|| q_star_into(&ffc, &point.spatial_inertia(), &mut out).unwrap())),
    ];
    for (what, allocs) in dynamics {
        assert_eq!(allocs, 0, "{label}: {what} allocated {allocs} times");
    }
    for axes in [TaskAxes::ALL, TaskAxes::LINEAR, TaskAxes::ANGULAR, TaskAxes::from_names(&["vx", "wz"]).unwrap()] {
        let ws6 = effective_payload_of(&ffc, &point).unwrap();
        assert_eq!(count(|| ignore(effective_payload_on_axes_into(&ws6, &axes).unwrap())), 0, "{label}: M_p on {axes}");
        for limits in [TorqueLimits::FromModel, TorqueLimits::Given(vec![25.0; n])] {
            let task = Task::new(frame).axes(axes).torque_limits(limits);
            let mut ws = ImeWorkspace::new(model, &task).unwrap();
            for variant in [ImeVariant::Paper, ImeVariant::TorqueOptimal] {
                let _ = ws.ime(model, &mut data, q, &rigid, variant).unwrap(); // warm up
                let calls: [(&str, usize); 4] = [
                    ("ime (rigid)", count(|| ignore(ws.ime(model, &mut data, q, &rigid, variant).unwrap()))),
                    ("ime (point mass)", count(|| ignore(ws.ime(model, &mut data, q, &point, variant)))),
                    ("mfe", count(|| ignore(ws.mfe(model, &mut data, q, variant).unwrap()))),
                    ("dme", count(|| ignore(ws.dme(model, &mut data, q, variant).unwrap()))),
                ];
                for (what, allocs) in calls {
                    assert_eq!(allocs, 0, "{label}: {what} on {axes}, {variant:?}, allocated {allocs} times");
                }
                // The front door on the same task: every set, after `CapabilityWorkspace::new`.
                for set in [CapabilitySet::Ime(rigid), CapabilitySet::Ime(point), CapabilitySet::Dme, CapabilitySet::Mfe] {
                    let mut front = CapabilityWorkspace::new(model, &CapabilityRequest::new(set, task.clone()).variant(variant)).unwrap();
                    let _ = front.evaluate(model, &mut data, q); // warm up
                    let allocs = count(|| ignore(front.evaluate(model, &mut data, q)));
                    assert_eq!(allocs, 0, "{label}: CapabilityWorkspace::evaluate ({}) on {axes}, {variant:?}, allocated {allocs} times", set.name());
                }
            }
        }
    }
}

#[test]
fn free_flying_capability_path_does_not_allocate() {
    let model = random_tree(31, 7, Base::Floating);
    let q = Rng(31).vec(7, -1.0, 1.0);
    check(&model, FrameId(model.frames().len() - 1), &q, "random tree");
    let sat7 = spacearm_testutil::sat7(Base::Floating);
    check(&sat7, sat7.frame_id("hand").unwrap(), &[0.1, -0.9, 0.7, 1.1, -0.3, 0.5, 0.2], "sat7");
    // 20 joints: H* factored by columns (the long-chain form of the kernel).
    let (chain, hand) = spacearm_testutil::satellite_chain(20, Base::Floating);
    check(&chain, hand, &Rng(20).vec(20, -1.0, 1.0), "20-joint chain");
}
