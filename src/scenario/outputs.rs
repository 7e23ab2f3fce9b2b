//! What [`super::Scenario::evaluate`] returns: the variables of a scenario ([`variables`]) and
//! the per-point columns of one chunk ([`MapChunk`]). Layout: point-major, C order — point `p`
//! of a variable with trailing shape `s` (`k = ∏ s`) holds `data[p·k .. (p+1)·k]`, its own
//! entries in C order.

use super::{Objective, Sampling, Scenario, TaskKind};

/// The status of one point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i8)]
pub enum Status {
    /// The optimizer converged (sampled postures: the torques were solved within the limits).
    Optimal = 0,
    /// The optimizer's best admissible point at the iteration limit.
    MaxIterations = 1,
    /// The optimizer's best admissible point, stopped before its KKT tolerance.
    Stalled = 2,
    /// No posture holds the hand pose within the torque limits (sampled postures: the task
    /// needs torques beyond the limits there).
    Infeasible = 3,
    /// A numerical error at this point (a singular posture, a failed solve); its message is not
    /// kept, the floats are NaN.
    Failed = 4,
}

/// The status codes and their names, the legend stored with every map.
pub const STATUS_LEGEND: [(i8, &str); 5] = [(0, "optimal"), (1, "max_iterations"), (2, "stalled"), (3, "infeasible"), (4, "failed")];

/// Element type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// `int8` (the status).
    I8,
    /// `bool`.
    Bool,
    /// `float64`; NaN where the point has no value.
    F64,
}

/// One output variable: its name, trailing shape (per point), units, description and type.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name, e.g. `sum_abs_tau`.
    pub name: &'static str,
    /// Shape of one point's value (`[]` for a scalar).
    pub shape: Vec<usize>,
    /// Units (`""` for dimensionless, codes and flags).
    pub units: &'static str,
    /// What it is.
    pub description: String,
    /// Element type.
    pub dtype: Dtype,
}

impl Variable {
    /// Entries per point, `∏ shape`.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// Whether a point's value has no entries.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The values of one variable for the points of a chunk.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// [`Dtype::I8`].
    I8(Vec<i8>),
    /// [`Dtype::Bool`].
    Bool(Vec<bool>),
    /// [`Dtype::F64`].
    F64(Vec<f64>),
}

impl Column {
    /// Bitwise equality (NaN equals NaN of the same bits), for determinism checks.
    pub fn bits_eq(&self, other: &Column) -> bool {
        match (self, other) {
            (Column::F64(a), Column::F64(b)) => a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
            (a, b) => a == b,
        }
    }
}

/// The results for points `start .. start + len` of a scenario, one column per
/// [`Variable`] of [`super::Scenario::outputs`], same order.
#[derive(Debug, Clone, PartialEq)]
pub struct MapChunk {
    /// First point's flat index.
    pub start: usize,
    /// Number of points.
    pub len: usize,
    /// The variables.
    pub variables: Vec<Variable>,
    /// One column per variable: `len × variable.len()` entries, point-major.
    pub columns: Vec<Column>,
}

impl MapChunk {
    /// The variables (name, trailing shape, units, description, type).
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// The column of `name`, if the scenario asked for it.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.variables.iter().position(|v| v.name == name).map(|i| &self.columns[i])
    }

    /// The float column of `name`.
    pub fn f64(&self, name: &str) -> Option<&[f64]> {
        match self.column(name)? {
            Column::F64(v) => Some(v),
            _ => None,
        }
    }

    /// Bitwise equality of every column (see [`Column::bits_eq`]).
    pub fn bits_eq(&self, other: &MapChunk) -> bool {
        self.start == other.start
            && self.len == other.len
            && self.variables == other.variables
            && self.columns.iter().zip(&other.columns).all(|(a, b)| a.bits_eq(b))
    }

    /// Appends `next` (the chunk right after this one).
    pub fn extend(&mut self, next: MapChunk) {
        self.len += next.len;
        for (a, b) in self.columns.iter_mut().zip(next.columns) {
            match (a, b) {
                (Column::I8(a), Column::I8(b)) => a.extend(b),
                (Column::Bool(a), Column::Bool(b)) => a.extend(b),
                (Column::F64(a), Column::F64(b)) => a.extend(b),
                _ => {}
            }
        }
    }
}

fn var(name: &'static str, shape: &[usize], units: &'static str, description: impl Into<String>, dtype: Dtype) -> Variable {
    Variable { name, shape: shape.to_vec(), units, description: description.into(), dtype }
}

/// The variables `scenario` computes, status first (docs/scenarios.md, "Outputs").
pub(crate) fn variables(sc: &Scenario) -> Vec<Variable> {
    let nq = sc.model.nq();
    let grid = matches!(sc.sampling, Sampling::Grid { .. });
    let torques = sc.objective != Objective::None;
    let f = Dtype::F64;
    let mut v = vec![var("status", &[], "", "0 optimal, 1 max_iterations, 2 stalled, 3 infeasible, 4 failed (status_legend)", Dtype::I8)];
    if torques {
        v.push(var("within_limits", &[], "", "every |τᵢ| ≤ τᵢ^lim (max_torque_ratio ≤ 1 + 1e-9)", Dtype::Bool));
    }
    v.push(var("q", &[nq], "rad", if grid { "joint angles holding the hand at the grid pose (optimizer)" } else { "the sampled joint angles" }, f));
    if torques {
        v.push(var("tau", &[nq], "N·m", "joint torques for the task at q", f));
        v.push(var("sum_abs_tau", &[], "N·m", "Σ|τᵢ|", f));
        v.push(var("max_torque_ratio", &[], "", "max |τᵢ|/τᵢ^lim", f));
    }
    if sc.ime_length {
        v.push(var("ime_length", &[], "N", "the IME's length along task.direction at q (docs/theory.md §4.5)", f));
    }
    if sc.polytope_length {
        v.push(var("polytope_length", &[], "N", "the exact (torque-optimal zonotope) IME polytope's length along task.direction at q (docs/theory.md §7)", f));
    }
    if sc.effective_mass {
        v.push(var("effective_mass", &[], "kg", "dᵀ(W·S)d along task.direction at q (docs/theory.md §4.3)", f));
    }
    if torques && sc.model.is_floating() {
        let what = match sc.kind {
            TaskKind::Release => "during the push (the kick)",
            TaskKind::Capture => "while braking the target",
        };
        v.push(var(
            "base_accel",
            &[6],
            "m/s², rad/s²",
            format!("base spatial acceleration [v̇; ω̇] in the base frame {what}, from τ on the robot holding the payload"),
            f,
        ));
    }
    if sc.impulse {
        v.push(var("impulse", &[], "N·s", "grasp impulse on the target along the approach, joints braked (docs/theory.md §6.1)", f));
        v.push(var("energy_lost", &[], "J", "kinetic energy lost in the grasp, joints braked", f));
        v.push(var("base_twist_after", &[6], "m/s, rad/s", "base twist [v; ω] in the base frame right after the grasp, joints braked", f));
    }
    if grid {
        v.push(var("hand_position_error", &[], "m", "distance of the hand from the grid position at q", f));
    }
    v
}
