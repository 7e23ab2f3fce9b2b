//! The exact capability polytope of sat7 next to its IME (docs/theory.md §7): posture A, the
//! 100 kg cube of the release study in the hand, torque limits from the URDF.
//!
//! ```text
//! cargo run --release -p spacearm-capability --example polytope
//! ```

use nalgebra::{DVector, Matrix3, Vector3};
use spacearm_capability::{CapabilityRequest, CapabilityWorkspace, ImeVariant, Task, TaskAxes};
use spacearm_dynamics::{ModelData, Payload};
use spacearm_model::{Base, Model};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf");
    let model = Model::from_urdf_file(urdf, Base::Floating)?;
    let mut data = model.data();
    let cube = Payload::new(100.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::from_diagonal_element(100.0 * 0.25 / 6.0))?;
    let q = [0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0]; // posture A
    let task = Task::new(model.frame_id("hand")?).axes(TaskAxes::LINEAR);
    let push = DVector::from_vec(vec![1.0, 0.0, 0.0]);
    for variant in [ImeVariant::Paper, ImeVariant::TorqueOptimal] {
        let ws = CapabilityWorkspace::new(&model, &CapabilityRequest::ime(task.clone(), cube).variant(variant))?;
        let p = ws.evaluate_polytope(&model, &mut data, &q)?;
        let mut ws = ws;
        let e = ws.evaluate(&model, &mut data, &q)?;
        let (a, _) = p.halfspaces();
        println!(
            "{variant:?}: {} vertices, {} facets, {} faces, volume {:.4e} N³; along +x: polytope {:.3} N, IME {:.3} N",
            p.vertices().nrows(),
            a.nrows(),
            p.faces().map_or(0, |f| f.len()),
            p.volume(),
            p.length_along(&push)?,
            e.length_along(&push)?
        );
    }
    Ok(())
}
