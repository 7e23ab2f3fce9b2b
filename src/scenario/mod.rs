//! Mission studies from a scenario file (docs/scenarios.md): a TOML file names the robot, the
//! payload and its mass sweep, the task (release or capture), the points to evaluate (a grid of
//! hand poses, or random postures) and what to compute at each; [`Scenario::evaluate`] computes
//! a contiguous range of points, one chunk of a capability map.
//!
//! ```no_run
//! let sc = spacearm::scenario::Scenario::from_file("examples/scenarios/sat7_release_map.toml")?;
//! let chunk = sc.evaluate(0..sc.n_points())?;
//! println!("{:?}", chunk.column("sum_abs_tau"));
//! # Ok::<(), spacearm::scenario::ScenarioError>(())
//! ```

mod error;
mod evaluate;
mod load;
mod outputs;
mod schema;

use std::path::{Path, PathBuf};

use spacearm_model::{FrameId, Model};

pub use error::ScenarioError;
pub use outputs::{Column, Dtype, MapChunk, STATUS_LEGEND, Status, Variable};

/// The largest number of points a scenario may have.
pub const MAX_POINTS: u128 = 100_000_000;

/// Release (push the payload away) or capture (catch a target and brake it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskKind {
    /// Push the held payload from rest at `accel` along the direction.
    Release,
    /// Grasp a target approaching along the direction at `speed` and stop it in `stop_time`.
    Capture,
}

/// Which torques the optimizer (or, for sampled postures, the inner problem) minimizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// `Σ|τᵢ|`, N·m.
    SumAbs,
    /// `max |τᵢ|/τᵢ^lim`.
    MaxRatio,
    /// No torques (sampled postures only).
    None,
}

/// The points of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum Sampling {
    /// Hand poses: world positions on an x × y × z grid, times orientations (unit quaternions
    /// `[x, y, z, w]`).
    Grid {
        /// m.
        x: Vec<f64>,
        /// m.
        y: Vec<f64>,
        /// m.
        z: Vec<f64>,
        /// Unit quaternions `[x, y, z, w]`, world from hand.
        orientations: Vec<[f64; 4]>,
    },
    /// Random joint postures within the joint bounds, seeded
    /// ([`crate::optimize::random_start`] with `(seed, index)`).
    Postures {
        /// Number of postures.
        count: usize,
        /// Seed of the postures.
        seed: u64,
    },
}

/// The coordinates of [`Scenario::dims`]: `mass` always; a grid's `x`, `y`, `z` and
/// `orientation`, or the sampled postures.
#[derive(Debug, Clone, PartialEq)]
pub struct Coords {
    /// Payload masses, kg.
    pub mass: Vec<f64>,
    /// Grid positions, m (empty for postures).
    pub x: Vec<f64>,
    /// m.
    pub y: Vec<f64>,
    /// m.
    pub z: Vec<f64>,
    /// Hand orientations, unit quaternions `[x, y, z, w]` (empty for postures).
    pub orientation: Vec<[f64; 4]>,
    /// Sampled postures, rad, `count` rows of `nq` (empty for a grid).
    pub sample: Vec<Vec<f64>>,
}

/// A loaded, validated scenario: the model, the point set and the evaluation settings.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The normalized file ([`Scenario::to_toml`]).
    file: schema::File,
    name: String,
    path: Option<PathBuf>,
    model: Model,
    frame: FrameId,
    limits: Vec<f64>,
    /// Reference mass (kg), CoM (m, hand frame), inertia `[ixx, iyy, izz, ixy, ixz, iyz]` at it.
    payload_mass: f64,
    payload_com: [f64; 3],
    payload_inertia: [f64; 6],
    masses: Vec<f64>,
    kind: TaskKind,
    /// Unit world direction.
    direction: [f64; 3],
    accel: f64,
    speed: f64,
    stop_time: f64,
    sampling: Sampling,
    objective: Objective,
    ime_length: bool,
    polytope_length: bool,
    effective_mass: bool,
    impulse: bool,
    starts: usize,
    seed: u64,
    max_iterations: usize,
    tolerance: f64,
    min_singular_value: Option<f64>,
}

impl PartialEq for Scenario {
    /// Same normalized file and same model (its JSON form).
    fn eq(&self, other: &Self) -> bool {
        self.to_toml() == other.to_toml() && self.model.to_json() == other.model.to_json()
    }
}

impl Scenario {
    /// Reads and validates a scenario file; the URDF path is relative to the file's folder.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: name.clone(),
            key: "(file)".into(),
            line: None,
            message: format!("cannot read the scenario file: {e}"),
        })?;
        let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut sc = load::load(&text, &base_dir, &name, None)?;
        sc.path = Some(path.to_path_buf());
        Ok(sc)
    }

    /// Validates scenario text; relative paths are taken from `base_dir`; errors name
    /// `file_name` (e.g. `<string>`).
    pub fn from_toml_str(text: &str, base_dir: impl AsRef<Path>, file_name: &str) -> Result<Scenario, ScenarioError> {
        load::load(text, base_dir.as_ref(), file_name, None)
    }

    /// As [`Scenario::from_toml_str`] with the model given instead of read from `robot.urdf`
    /// (no file is read: a scenario shipped to another machine with its model).
    pub fn from_toml_str_with_model(text: &str, model: Model, file_name: &str) -> Result<Scenario, ScenarioError> {
        load::load(text, Path::new(""), file_name, Some(model))
    }

    /// The normalized scenario: every default filled in, `robot.urdf` absolute. Loading it
    /// again ([`Scenario::from_toml_str`], any `base_dir`) gives an equal scenario.
    pub fn to_toml(&self) -> String {
        // Plain data of strings, finite floats, integers and booleans: always serializes.
        toml::to_string(&self.file).unwrap_or_default()
    }

    /// The file it was read from, if any.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// The name errors use (the path as given, or the name passed with the text).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The robot model, loaded once.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The hand frame and its name.
    pub fn frame(&self) -> (FrameId, &str) {
        (self.frame, self.file.robot.frame.get_ref())
    }

    /// Torque limits, N·m, model joint order (given, or the URDF effort limits).
    pub fn torque_limits(&self) -> &[f64] {
        &self.limits
    }

    /// Release or capture.
    pub fn kind(&self) -> TaskKind {
        self.kind
    }

    /// The task's unit world direction (normalized from the file).
    pub fn direction(&self) -> [f64; 3] {
        self.direction
    }

    /// The point set.
    pub fn sampling(&self) -> &Sampling {
        &self.sampling
    }

    /// The payload masses swept, kg.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// The dimensions of the point set, in order: grid `mass, x, y, z, orientation`; postures
    /// `mass, sample`. A point's flat index runs over them in C order (the last fastest).
    pub fn dims(&self) -> Vec<(&'static str, usize)> {
        let nm = self.masses.len();
        match &self.sampling {
            Sampling::Grid { x, y, z, orientations } => vec![("mass", nm), ("x", x.len()), ("y", y.len()), ("z", z.len()), ("orientation", orientations.len())],
            Sampling::Postures { count, .. } => vec![("mass", nm), ("sample", *count)],
        }
    }

    /// Number of points (the product of [`Scenario::dims`], at most [`MAX_POINTS`]).
    pub fn n_points(&self) -> usize {
        self.dims().iter().map(|d| d.1).product()
    }

    /// The multi-index of flat point `i` over [`Scenario::dims`] (C order).
    pub fn unravel(&self, i: usize) -> Vec<usize> {
        let dims = self.dims();
        let mut idx = vec![0; dims.len()];
        let mut rest = i;
        for (k, (_, n)) in dims.iter().enumerate().rev() {
            idx[k] = rest % n;
            rest /= n;
        }
        idx
    }

    /// The sampled posture `i` (rad), for [`Sampling::Postures`]; `None` for a grid.
    pub fn sample_posture(&self, i: usize) -> Option<Vec<f64>> {
        match self.sampling {
            Sampling::Postures { seed, .. } => {
                let (lb, ub) = crate::optimize::joint_bounds(&self.model);
                Some(crate::optimize::random_start(seed, i, &lb, &ub))
            }
            Sampling::Grid { .. } => None,
        }
    }

    /// The coordinate values of every dimension.
    pub fn coords(&self) -> Coords {
        let mut c = Coords { mass: self.masses.clone(), x: vec![], y: vec![], z: vec![], orientation: vec![], sample: vec![] };
        match &self.sampling {
            Sampling::Grid { x, y, z, orientations } => {
                (c.x, c.y, c.z, c.orientation) = (x.clone(), y.clone(), z.clone(), orientations.clone());
            }
            Sampling::Postures { count, .. } => c.sample = (0..*count).filter_map(|i| self.sample_posture(i)).collect(),
        }
        c
    }

    /// The variables [`Scenario::evaluate`] returns, in order (status first).
    pub fn outputs(&self) -> Vec<Variable> {
        outputs::variables(self)
    }
}
