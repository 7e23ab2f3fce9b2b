//! Overflow-proof inertia validation (issue 13 item 2): moments like (1e308, 1e308, −1e308)
//! overflowed the tolerance and passed; now inputs are bounded by `MAX_INERTIA_MAGNITUDE`, the
//! test runs on the scaled matrix, and legitimate inertias from 1e-9 to 1e9 kg·m² and masses
//! from 1e-6 to 1e9 kg load with the same verdicts.

use nalgebra::{Matrix3, Rotation3, Vector3};
use spacearm_model::validate::{InertiaDefect, MAX_INERTIA_MAGNITUDE, check_rotational_inertia};
use spacearm_model::{Base, InertialSpec, JointSpec, LinkSpec, Model, ModelDescription, ModelError, Placement};

fn urdf(mass: &str, [xx, xy, xz, yy, yz, zz]: [&str; 6]) -> String {
    format!(
        "<robot name=\"r\"><link name=\"base\"/><link name=\"big\"><inertial><mass value=\"{mass}\"/>\
         <inertia ixx=\"{xx}\" ixy=\"{xy}\" ixz=\"{xz}\" iyy=\"{yy}\" iyz=\"{yz}\" izz=\"{zz}\"/></inertial></link>\
         <joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"big\"/><axis xyz=\"0 0 1\"/></joint></robot>"
    )
}

/// A description with one body of `mass` and the principal `moments` in a generic rotation.
fn body(mass: f64, moments: [f64; 3]) -> ModelDescription {
    let r = Rotation3::from_euler_angles(0.4, 0.9, -1.3);
    let i = r.matrix() * Matrix3::from_diagonal(&Vector3::from(moments)) * r.matrix().transpose();
    ModelDescription::new("r")
        .link(LinkSpec::new("base"))
        .link(LinkSpec::new("big").with_inertial(InertialSpec::new(mass, Vector3::new(0.1, 0.0, 0.0), (i + i.transpose()) * 0.5)))
        .joint(JointSpec::continuous("j", "base", "big", [0.0, 0.0, 1.0]))
}

#[test]
fn overflowing_moments_are_refused() {
    let err = Model::from_urdf_str(&urdf("1", ["1e308", "0", "0", "1e308", "0", "-1e308"]), Base::Fixed).unwrap_err();
    assert!(matches!(&err, ModelError::InertiaTooLarge { link, value, .. } if link == "big" && *value == 1e308), "{err:?}");
    assert!(err.to_string().contains("big") && err.to_string().contains("1e20"), "{err}");
    // Off-diagonal: the eigenvalue 2e308 overflows.
    assert!(Model::from_urdf_str(&urdf("1", ["1e308", "1e308", "0", "1e308", "0", "1e308"]), Base::Fixed).is_err());
    let err = Model::from_urdf_str(&urdf("1e300", ["1", "0", "0", "1", "0", "1"]), Base::Fixed).unwrap_err();
    assert!(matches!(&err, ModelError::InertiaTooLarge { field, .. } if *field == "mass"), "{err:?}");
    // At the bound a non-physical inertia is still caught by the (scaled) eigenvalue test.
    let b = MAX_INERTIA_MAGNITUDE;
    assert!(matches!(body(1.0, [b, b, -b]).build(Base::Fixed), Err(ModelError::InertiaNotPositive { .. })));
    assert!(matches!(body(1.0, [b / 4.0, b / 4.0, b]).build(Base::Fixed), Err(ModelError::InertiaTriangle { .. })));
}

#[test]
fn the_same_verdicts_at_every_scale() {
    for s in [1e-9, 1e-6, 1.0, 1e6, 1e9, 1e19] {
        let ok = |m: [f64; 3]| body(1.0, m.map(|x| x * s)).build(Base::Fixed).is_ok();
        assert!(ok([1.0, 2.0, 3.0]), "scale {s}");
        assert!(ok([1.0, 1.0, 2.0]), "triangle boundary, scale {s}");
        assert!(ok([0.0, 1.0, 1.0]), "thin rod, scale {s}");
        assert!(ok([-1e-8, 1.0, 1.0]), "rounding below zero, scale {s}");
        assert!(!ok([1.0, 1.0, 2.0001]), "triangle violated, scale {s}");
        assert!(!ok([-1e-4, 1.0, 1.0]), "negative moment, scale {s}");
        // The moments reported are the matrix's own, not the scaled ones.
        let moments = check_rotational_inertia(&Matrix3::from_diagonal(&Vector3::new(3.0, 1.0, 2.0).map(|x| x * s))).unwrap();
        assert_eq!(moments, [s, 2.0 * s, 3.0 * s]);
    }
    assert_eq!(check_rotational_inertia(&Matrix3::zeros()), Ok([0.0; 3]));
    assert!(matches!(check_rotational_inertia(&(Matrix3::<f64>::identity() * f64::NAN)), Err(InertiaDefect::NonFinite { .. })));
}

#[test]
fn masses_from_a_microgram_to_a_megatonne_load() {
    for mass in ["1e-6", "0.001", "1", "1000", "1e9"] {
        let m = Model::from_urdf_str(&urdf(mass, ["1e-9", "0", "0", "1e-9", "0", "1e-9"]), Base::Floating).unwrap();
        assert_eq!(m.total_mass(), mass.parse::<f64>().unwrap());
        Model::from_urdf_str(&urdf(mass, ["1e9", "0", "0", "1e9", "0", "1e9"]), Base::Floating).unwrap();
    }
}

#[test]
fn a_far_merged_child_that_overflows_is_refused() {
    // Each number is in range; the fixed child's m |c|² shifted into the base is not.
    let d = ModelDescription::new("r")
        .link(LinkSpec::new("base"))
        .link(LinkSpec::new("far").with_inertial(InertialSpec::new(1e9, Vector3::zeros(), Matrix3::identity())))
        .joint(JointSpec::fixed("f", "base", "far").origin(Placement::translation([1e200, 0.0, 0.0])));
    let err = d.build(Base::Floating).unwrap_err();
    assert!(matches!(&err, ModelError::InertiaTooLarge { link, field, .. } if link == "base" && *field == "merged spatial inertia"), "{err:?}");
}
