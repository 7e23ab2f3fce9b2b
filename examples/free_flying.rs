//! The free-flying API in one page (README "Free-flying tour"):
//! `cargo run --release --example free_flying`.

use std::num::NonZeroUsize;

use nalgebra::{DVector, Matrix3, Vector3, Vector6};
use spacearm::capability::free_flying::ime_at;
use spacearm::capability::{ImeVariant, Task, TorqueLimits};
use spacearm::dynamics::{Payload, Simulator, State, effective_payload, frame_placement, free_flying, q_star};
use spacearm::optimize::{Options, TorqueCost, optimize_release};
use spacearm::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Model::from_urdf_file("examples/models/sat7.urdf", Base::Floating)?; // root link = the base
    let mut data = model.data();
    let hand = model.frame_id("hand")?;
    let q = [0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0]; // posture A

    // J*, H*, R_h, K, M_c at q (docs/theory.md §4.2–4.4); the payload in the hand frame, turned to world axes.
    let r_hand = frame_placement(&model, &mut data, &q, hand)?.rot;
    let payload = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(100.0 * 0.25 / 6.0))?;
    let w = payload.spatial_inertia_world(&r_hand); // W about the hand point, world axes
    let ff = free_flying(&model, &mut data, &q, hand)?;
    println!("w = {:.1} kg, r_g = {:.4?} m, J* is {}×{}", ff.total_mass, ff.com.as_slice(), ff.j_star.nrows(), ff.j_star.ncols());
    let ws = effective_payload(ff, &w)?; // W·S = W − W(K+W)⁻¹W
    println!("payload felt along x: W·S[0,0] = {:.3} kg of {:.0} kg", ws[(0, 0)], w[(0, 0)]);

    // τ = Q* F_h for pushing it at 0.1 m/s² (Eq. 35).
    let accel = Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0);
    let tau = q_star(ff, &w)? * DVector::from_column_slice((w * accel).as_slice());
    println!("τ = Q* W V̇_h = {:.3?} N·m", tau.as_slice());

    // The free-flying IME (six axes, limits from the URDF).
    let e = ime_at(&model, &mut data, &q, &Task::new(hand).torque_limits(TorqueLimits::FromModel), &payload, ImeVariant::Paper)?;
    println!("IME along +x: {:.3} N", e.length_along(&DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))?);

    // Simulate: hold the payload, apply τ for 1 s, release it at 1 s, coast to 2 s (RK4, 1 ms).
    let mut start = State::new(&model);
    start.q = DVector::from_column_slice(&q);
    let mut sim = Simulator::with_payload(&model, 1e-3, &start, hand, &payload, Some(1.0))?;
    let traj =
        sim.run(2000, NonZeroUsize::new(500).unwrap(), |t, _s, out| out.iter_mut().zip(tau.iter()).for_each(|(o, t0)| *o = if t < 1.0 { *t0 } else { 0.0 }))?;
    let (first, last) = (&traj.samples()[0], traj.samples().last().unwrap());
    println!(
        "t = {:.1} s: payload released, moving at {:.5} m/s along x; momentum change {:.1e} N·s",
        last.time,
        last.payload.as_ref().map_or(0.0, |p| p.twist[0]),
        (last.linear_momentum - first.linear_momentum).norm()
    );

    // The posture needing the least Σ|τ| for the same push (docs/theory.md §5), 8 seeded random starts + A.
    let opts = Options { start: Some(q.to_vec()), ..Default::default() };
    let best = optimize_release(&model, hand, &payload, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0], TorqueCost::SumAbs, &opts, None)?;
    println!(
        "optimized Σ|τ| = {:.3} N·m (posture A: {:.3}), {:?}, {} starts in {:.3} s",
        best.cost,
        best.start_cost.unwrap_or(f64::NAN),
        best.status,
        best.starts,
        best.wall_time_s
    );
    Ok(())
}
