//! The README's tour: load a URDF, run the dynamics, ask for the IME.
//! `cargo run --release --example quickstart`

use nalgebra::{DVector, Vector3};
use spacearm::capability::fixed_base::{Task, TorqueLimits, ime_at, mfe_at};
use spacearm::capability::{ImeVariant, TaskAxes, TaskAxis};
use spacearm::dynamics::{Payload, crba, frame_jacobian, gravity_torques};
use spacearm::prelude::*;

/// `[a, b, …]` with 4 decimals.
fn row(v: impl IntoIterator<Item = f64>) -> String {
    let parts: Vec<String> = v.into_iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", parts.join(", "))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/models/jumping_leg.urdf");
    let model = Model::from_urdf_file(path, Base::Fixed)?;
    println!("{}: nq = {}, joints {:?}, frames {:?}", model.name(), model.nq(), model.joint_names(), model.frame_names());

    let mut data = model.data(); // every buffer, allocated once
    let q = [45f64.to_radians(), 90f64.to_radians()];
    let m = crba(&model, &mut data, &q)?;
    println!("M(q) = [{}, {}] kg·m²", row(m.row(0).iter().copied()), row(m.row(1).iter().copied()));
    println!("G(q) = {} N·m", row(gravity_torques(&model, &mut data, &q)?.iter().copied()));
    let hip = model.frame_id("hip")?;
    let j = frame_jacobian(&model, &mut data, &q, hip)?;
    println!("J(q) rows vx, vz = [{}, {}] m", row(j.row(0).iter().copied()), row(j.row(2).iter().copied()));

    // The IME of the paper's Fig. 3: body 1 kg at the hip, 10 N·m limits, task [x, z],
    // at rest and without gravity in b.
    let mut model = model;
    model.set_gravity(Vector3::zeros())?;
    let task = Task::new(hip).axes(TaskAxes::new(&[TaskAxis::Vx, TaskAxis::Vz])?).torque_limits(TorqueLimits::Given(vec![10.0, 10.0]));
    let ime = ime_at(&model, &mut data, &q, &[0.0; 2], &task, &Payload::point_mass(1.0)?, ImeVariant::Paper)?;
    let mfe = mfe_at(&model, &mut data, &q, &task, ImeVariant::Paper)?;
    let up = DVector::from_vec(vec![0.0, 1.0]);
    println!("IME semi-axes {} N, index w = σ₁σ₂(Q) = {:.4}", row(ime.semi_axes().iter().copied()), ime.index().unwrap_or(f64::NAN));
    println!("force along +z: IME {:.4} N, MFE {:.4} N", ime.length_along(&up)?, mfe.length_along(&up)?);
    Ok(())
}
