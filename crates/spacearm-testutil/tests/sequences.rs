//! The generators are frozen: fingerprints (FNV-1a over the bits) of what each draws for a few
//! seeds, recorded from the helpers the crates' tests used before they moved here. The tests'
//! seeds and tolerances were chosen with these numbers; a change here changes what they test.

use spacearm_model::{Base, ModelDescription};
use spacearm_testutil::{Fingerprint as Fp, Rng, planar_2r, random_inertial, random_tree, random_tree_description, rot_x, rot_y, rot_z, rpy_matrix};

/// A fingerprint of every name and number of `d`.
fn description(d: &ModelDescription) -> u64 {
    let mut h = Fp::new();
    h.s(&d.name);
    for l in &d.links {
        h.s(&l.name);
        match &l.inertial {
            None => h.u64(0),
            Some(i) => {
                h.u64(1);
                h.fs(&i.origin.xyz);
                h.fs(&i.origin.rpy);
                h.f(i.mass);
                h.fs(&i.inertia);
            }
        }
    }
    for j in &d.joints {
        h.s(&j.name);
        h.s(&format!("{:?}", j.kind));
        h.s(&j.parent);
        h.s(&j.child);
        h.fs(&j.origin.xyz);
        h.fs(&j.origin.rpy);
        h.fs(&j.axis);
        h.fs(&[j.limits.lower, j.limits.upper, j.limits.velocity, j.limits.effort]);
    }
    h.0
}

#[test]
fn the_raw_generator_is_splitmix64() {
    // SplitMix64 from state 0 (the reference implementation's first outputs).
    let mut r = Rng::new(0);
    assert_eq!([r.next_u64(), r.next_u64(), r.next_u64()], [0xe220_a839_7b1d_cdaf, 0x6e78_9e6a_a1b9_65f4, 0x06c4_5d18_8009_454f]);
    assert_eq!(Rng(7).next_u64(), Rng::new(7).next_u64());
}

#[test]
fn random_tree_descriptions_are_unchanged() {
    let expected = [
        ((1, 5), 0xaeaf_eaca_f1a3_f815, 0xd3a2_dc8c_ec43_a798),
        ((7, 12), 0xc7cb_735c_d9c1_c501, 0x9f78_4922_2ee6_cf99),
        ((42, 30), 0xa0e4_b614_6e11_8b19, 0xef9b_99a0_a86f_297c),
        ((3, 1), 0xa8a6_7fdb_6e59_0711, 0xfb0c_c7ef_f6ea_4a28),
    ];
    for ((seed, n), description_fp, names_fp) in expected {
        let (d, names) = random_tree_description(seed, n);
        let mut h = Fp::new();
        names.iter().for_each(|s| h.s(s));
        assert_eq!((description(&d), h.0), (description_fp, names_fp), "random_tree_description({seed}, {n})");
    }
}

#[test]
fn random_trees_are_unchanged() {
    let expected = [((21, 7), 0xd858_6018_b63e_cfce), ((300, 6), 0xf2f9_71f4_d614_89f9), ((5, 12), 0xa8b6_5779_49ff_6c3d), ((1, 1), 0x0eb0_9f78_ff42_2332)];
    for ((seed, n), fp) in expected {
        for base in [Base::Fixed, Base::Floating] {
            let m = random_tree(seed, n, base);
            assert_eq!((description(m.description()), m.nq()), (fp, n), "random_tree({seed}, {n}, {base:?})");
        }
    }
}

#[test]
fn planar_2r_is_unchanged() {
    assert_eq!(description(planar_2r(1.5, 0.7).description()), 0xa80e_cda5_0993_fb46);
}

#[test]
fn model_test_draws_are_unchanged() {
    // The draws of `random_tree_description`'s generator (state `seed ^ 0x9E37_79B9_7F4A_7C15`).
    let mut r = Rng::new(5 ^ 0x9E37_79B9_7F4A_7C15);
    let mut h = Fp::new();
    for _ in 0..3 {
        h.f(r.uniform());
    }
    h.f(r.range(-2.0, 3.0));
    h.u64(r.below(7) as u64);
    h.u64(r.chance(0.3) as u64);
    h.fs(&r.vec3(-1.0, 1.0));
    h.fs(&r.unit_vec3());
    let mut v: Vec<usize> = (0..10).collect();
    r.shuffle(&mut v);
    v.iter().for_each(|x| h.u64(*x as u64));
    let i = random_inertial(&mut r);
    h.fs(&i.origin.xyz);
    h.fs(&i.origin.rpy);
    h.f(i.mass);
    h.fs(&i.inertia);
    h.u64(r.next_u64());
    assert_eq!(h.0, 0x599e_8ace_30d9_c487);
}

#[test]
fn rotations_are_unchanged() {
    let mut h = Fp::new();
    for a in [0.3, -1.2] {
        h.fs(rot_x(a).as_slice());
        h.fs(rot_y(a).as_slice());
        h.fs(rot_z(a).as_slice());
    }
    h.fs(rpy_matrix([0.1, -0.7, 2.0]).as_slice());
    assert_eq!(h.0, 0x5873_4230_bcca_6b66);
}

#[test]
fn dynamics_test_draws_are_unchanged() {
    let mut r = Rng(21);
    let mut h = Fp::new();
    h.fs(&r.vec(5, -1.0, 1.0));
    h.f(r.range(0.3, 3.0));
    h.fs(r.unit_vector3().as_slice());
    h.u64(r.below(10) as u64);
    let i = r.inertia();
    h.f(i.mass);
    h.fs(i.com.as_slice());
    h.fs(i.rotational.as_slice());
    h.u64(r.next_u64());
    assert_eq!(h.0, 0x4207_cb22_b3f0_e435);
}

#[test]
fn capability_test_draws_are_unchanged() {
    let mut r = Rng::new(3);
    let mut h = Fp::new();
    h.f(r.uniform());
    h.f(r.range(5.0, 20.0));
    h.f(r.normal());
    h.fs(r.normal_matrix(3, 4).as_slice());
    h.fs(r.normal_vector(5).as_slice());
    h.fs(r.unit_vector(4).as_slice());
    h.fs(r.spd(3).as_slice());
    h.u64(r.next_u64());
    assert_eq!(h.0, 0x2118_83d1_7e34_f39e);
}

#[test]
fn optimize_test_draws_are_unchanged() {
    let mut r = Rng(9);
    let mut h = Fp::new();
    for _ in 0..1000 {
        h.f(r.signed());
    }
    h.fs(r.signed_matrix(7, 6).as_slice());
    assert_eq!(h.0, 0x24c0_5099_c529_d828);
}
