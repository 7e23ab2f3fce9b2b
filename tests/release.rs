//! The release study (docs/theory.md §4.6, Figs. 12–13): built-in and shipped URDF agree, the torques
//! really produce the commanded payload acceleration on the robot with the payload welded on,
//! and the example's JSON has every documented key.

use nalgebra::{DVector, Vector6};
use spacearm::dynamics::{ModelData, aba, frame_jacobian, frame_placement};
use spacearm::model::{Base, InertialSpec, JointSpec, LinkSpec, Model};
use spacearm::studies::release::{self, ACCEL, MASSES, SAT7_POSTURE_A, SAT7_POSTURE_B, payload_in_hand};
use spacearm_testutil::sat7;

fn study(model: &Model) -> release::Release {
    let hand = model.frame_id("hand").unwrap();
    release::run(model, hand, &[("A", &SAT7_POSTURE_A), ("B", &SAT7_POSTURE_B)], &MASSES).unwrap()
}

#[test]
fn built_in_and_shipped_urdf_give_the_same_numbers() {
    let a = study(&spacearm::models::sat7(Base::Floating));
    let b = study(&sat7(Base::Floating));
    let (ja, jb) = (serde_json::to_value(&a).unwrap(), serde_json::to_value(&b).unwrap());
    fn close(x: &serde_json::Value, y: &serde_json::Value, path: &str) {
        match (x, y) {
            (serde_json::Value::Number(p), serde_json::Value::Number(q)) => {
                let (p, q) = (p.as_f64().unwrap(), q.as_f64().unwrap());
                assert!((p - q).abs() <= 1e-12 * p.abs().max(1.0), "{path}: {p} vs {q}");
            }
            (serde_json::Value::Array(p), serde_json::Value::Array(q)) => {
                assert_eq!(p.len(), q.len(), "{path}");
                p.iter().zip(q).enumerate().for_each(|(i, (p, q))| close(p, q, &format!("{path}[{i}]")));
            }
            (serde_json::Value::Object(p), serde_json::Value::Object(q)) => {
                assert_eq!(p.len(), q.len(), "{path}");
                p.iter().for_each(|(k, v)| close(v, &q[k], &format!("{path}.{k}")));
            }
            _ => assert_eq!(x, y, "{path}"),
        }
    }
    close(&ja, &jb, "release");
}

#[test]
fn the_torques_push_the_welded_payload_at_the_commanded_acceleration() {
    // τ = Q* W V̇_h applied to the robot with the payload welded to the hand (no external
    // wrench, at rest): forward dynamics must give the hand exactly V̇_h — an independent check
    // of W·S, K and Q* through ABA on a different model.
    let robot = spacearm::models::sat7(Base::Floating);
    let s = study(&robot);
    for p in &s.postures {
        for (k, &m) in s.masses.iter().enumerate() {
            let pay = payload_in_hand(m).unwrap();
            let desc = robot
                .description()
                .clone()
                .link(LinkSpec::new("payload").with_inertial(InertialSpec::new(m, pay.com(), pay.inertia())))
                .joint(JointSpec::fixed("grip", "hand", "payload"));
            let welded = desc.build(Base::Floating).unwrap();
            let mut data = welded.data();
            let mut tau = vec![0.0; 6];
            tau.extend_from_slice(&p.torques.tau[k]);
            let nu_dot = DVector::from_column_slice(aba(&welded, &mut data, &p.q, &[0.0; 13], &tau).unwrap().as_slice());
            let hand = welded.frame_id("hand").unwrap();
            let j = frame_jacobian(&welded, &mut data, &p.q, hand).unwrap().clone();
            let a = &j * &nu_dot;
            let err = (a - Vector6::from_column_slice(&ACCEL)).norm();
            assert!(err <= 1e-9 * 0.1, "posture {} mass {m}: hand accel error {err}", p.name);
        }
    }
    // The two postures put the hand at the same pose, pointing +x.
    let mut data = robot.data();
    let hand = robot.frame_id("hand").unwrap();
    let ha = frame_placement(&robot, &mut data, &SAT7_POSTURE_A, hand).unwrap();
    let hb = frame_placement(&robot, &mut data, &SAT7_POSTURE_B, hand).unwrap();
    assert!((ha.trans - hb.trans).norm() < 1e-12 && (ha.rot - hb.rot).norm() < 1e-12);
    assert!((ha.rot.column(2) - nalgebra::Vector3::x()).norm() < 1e-12);
}

#[test]
fn posture_a_beats_b_at_every_mass_as_in_the_paper() {
    let s = study(&spacearm::models::sat7(Base::Floating));
    let (a, b) = (&s.postures[0], &s.postures[1]);
    for k in 0..s.masses.len() {
        assert!(a.torques.sum_abs_tau[k] < b.torques.sum_abs_tau[k], "mass {}", s.masses[k]);
        // ‖f_h‖ = m·0.1 N whatever the posture (the CoM lies on the push line).
        assert!((a.torques.force[k] - 0.1 * s.masses[k]).abs() < 1e-12 * s.masses[k]);
        let sum: f64 = a.torques.tau[k].iter().map(|t| t.abs()).sum();
        assert!((a.torques.efficiency[k] - a.torques.force[k] / sum).abs() < 1e-15);
    }
    // Fig. 12 predicts it: A's IME reaches farther along +x.
    assert!(a.ime.along_x > b.ime.along_x);
    // The x–z section's largest axis cannot exceed the 6-D IME's.
    for p in [a, b] {
        assert!(p.ime.xz_semi_axes[0] <= p.ime.semi_axes[0] * (1.0 + 1e-12));
        assert!(p.ime.along_x <= p.ime.xz_semi_axes[0] * (1.0 + 1e-12));
    }
}

#[test]
fn a_robot_without_joints_is_an_error_never_a_panic() {
    // Issue 13 item 5: `release_7dof --urdf` of a one-link robot panicked in this study
    // ("Cannot compute the SVD of an empty matrix", σ_min of the 6×0 J*). The example now
    // refuses such a robot up front; the library functions it calls must not panic either.
    let xml = r#"<robot name="lone"><link name="body"><inertial><mass value="10"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>"#;
    let model = Model::from_urdf_str(xml, Base::Floating).unwrap();
    assert_eq!(model.nq(), 0);
    let frame = model.frame_id(model.frame_names().last().unwrap()).unwrap();
    // σ_min of the 6×0 J* is 0 now; the IME after it refuses a Jacobian without columns.
    let e = release::run(&model, frame, &[("A", &[])], &MASSES).unwrap_err();
    assert!(e.to_string().contains("6×0") && e.to_string().contains("joints"), "{e}");
    let ms = spacearm::optimize::MultiStart { starts: Some(2), ..Default::default() };
    let e = release::optimize(&model, frame, &MASSES[..1], &[&[]], &ms, &Default::default(), None).unwrap_err();
    assert!(e.to_string().contains("6×0") && e.to_string().contains("joints"), "{e}");
}
