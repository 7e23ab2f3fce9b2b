//! Task-space selection: which components of the hand twist `[vx vy vz wx wy wz]` an index is
//! asked about (docs/theory.md §0).
//!
//! A planar leg in the x–z plane uses `[vx, vz]`, a translation-only task `[vx, vy, vz]`
//! ([`TaskAxes::LINEAR`]). Selecting rows of a 6×N Jacobian (world-aligned, linear rows first)
//! gives the `M×N` task Jacobian `J` of docs/theory.md §2; selecting the same rows and columns of a 6×6
//! spatial inertia gives the task-space payload inertia `M_p`.

use std::fmt;
use std::str::FromStr;

use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

use crate::error::{CapabilityError, Result};

/// One component of a twist (or, dually, of a wrench), linear first as in docs/theory.md §0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskAxis {
    /// Linear velocity along x (m/s); force along x (N).
    Vx,
    /// Linear velocity along y (m/s); force along y (N).
    Vy,
    /// Linear velocity along z (m/s); force along z (N).
    Vz,
    /// Angular velocity about x (rad/s); moment about x (N·m).
    Wx,
    /// Angular velocity about y (rad/s); moment about y (N·m).
    Wy,
    /// Angular velocity about z (rad/s); moment about z (N·m).
    Wz,
}

impl TaskAxis {
    /// All six, in canonical order.
    pub const ALL: [TaskAxis; 6] = [TaskAxis::Vx, TaskAxis::Vy, TaskAxis::Vz, TaskAxis::Wx, TaskAxis::Wy, TaskAxis::Wz];

    /// Row of this component in a 6-vector `[v; ω]` (0..6).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The name used in files and in the Python API: `"vx"`, …, `"wz"`.
    pub const fn name(self) -> &'static str {
        match self {
            TaskAxis::Vx => "vx",
            TaskAxis::Vy => "vy",
            TaskAxis::Vz => "vz",
            TaskAxis::Wx => "wx",
            TaskAxis::Wy => "wy",
            TaskAxis::Wz => "wz",
        }
    }

    /// Parses `"vx"`, …, `"wz"` (exact, lowercase).
    pub fn from_name(name: &str) -> Result<Self> {
        TaskAxis::ALL.into_iter().find(|axis| axis.name() == name).ok_or_else(|| CapabilityError::UnknownTaskAxis { name: name.to_owned() })
    }
}

impl fmt::Display for TaskAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TaskAxis {
    type Err = CapabilityError;

    fn from_str(s: &str) -> Result<Self> {
        TaskAxis::from_name(s)
    }
}

/// A non-empty set of twist components, always iterated in canonical order
/// `vx, vy, vz, wx, wy, wz` whatever order it was built from.
///
/// `M = dim()` is the task dimension of docs/theory.md §2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "Vec<TaskAxis>", into = "Vec<TaskAxis>")]
pub struct TaskAxes {
    /// Bit `i` set ⇔ component `i` selected.
    mask: u8,
}

impl TaskAxes {
    /// All six components (a full spatial task, M = 6).
    pub const ALL: TaskAxes = TaskAxes { mask: 0b11_1111 };
    /// `[vx, vy, vz]`: translation only (M = 3).
    pub const LINEAR: TaskAxes = TaskAxes { mask: 0b00_0111 };
    /// `[wx, wy, wz]`: rotation only (M = 3).
    pub const ANGULAR: TaskAxes = TaskAxes { mask: 0b11_1000 };

    /// The set of the given axes. Errors if `axes` is empty or lists an axis twice.
    pub fn new(axes: &[TaskAxis]) -> Result<Self> {
        let mut mask = 0u8;
        for &axis in axes {
            let bit = 1u8 << axis.index();
            if mask & bit != 0 {
                return Err(CapabilityError::DuplicateTaskAxis { axis });
            }
            mask |= bit;
        }
        if mask == 0 {
            return Err(CapabilityError::EmptyTask);
        }
        Ok(TaskAxes { mask })
    }

    /// The set of the named axes (`"vx"`, …, `"wz"`). Errors name the unknown or repeated axis.
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self> {
        let axes = names.iter().map(|name| TaskAxis::from_name(name.as_ref())).collect::<Result<Vec<_>>>()?;
        TaskAxes::new(&axes)
    }

    /// Task dimension `M` (1..=6).
    pub const fn dim(&self) -> usize {
        self.mask.count_ones() as usize
    }

    /// Whether `axis` is selected.
    pub const fn contains(&self, axis: TaskAxis) -> bool {
        self.mask & (1u8 << axis.index()) != 0
    }

    /// The selected axes in canonical order.
    pub fn axes(&self) -> Vec<TaskAxis> {
        TaskAxis::ALL.into_iter().filter(|&axis| self.contains(axis)).collect()
    }

    /// Rows of the selected components in a 6-vector, ascending (canonical order).
    pub fn indices(&self) -> Vec<usize> {
        self.axes().into_iter().map(TaskAxis::index).collect()
    }

    /// The `M×N` task Jacobian from a 6×N one (rows `[v; ω]`).
    pub fn select_rows(&self, jacobian6: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        if jacobian6.nrows() != 6 {
            return Err(CapabilityError::Shape {
                argument: "jacobian6",
                found: format!("{}×{}", jacobian6.nrows(), jacobian6.ncols()),
                expected: format!("6×{} (one row per twist component)", jacobian6.ncols()),
            });
        }
        Ok(jacobian6.select_rows(self.indices().iter()))
    }

    /// The selected components of a twist, acceleration or wrench.
    pub fn select(&self, v: &Vector6<f64>) -> DVector<f64> {
        let idx = self.indices();
        DVector::from_iterator(idx.len(), idx.iter().map(|&i| v[i]))
    }

    /// The `M×M` block of a 6×6 matrix (e.g. a spatial inertia about the hand point, giving the
    /// task-space payload inertia `M_p` of Eq. 6): rows and columns of the selected components.
    pub fn select_block(&self, m: &Matrix6<f64>) -> DMatrix<f64> {
        let idx = self.indices();
        DMatrix::from_fn(idx.len(), idx.len(), |r, c| m[(idx[r], idx[c])])
    }
}

impl Default for TaskAxes {
    /// All six components, as in the Python API.
    fn default() -> Self {
        TaskAxes::ALL
    }
}

impl TryFrom<Vec<TaskAxis>> for TaskAxes {
    type Error = CapabilityError;

    fn try_from(axes: Vec<TaskAxis>) -> Result<Self> {
        TaskAxes::new(&axes)
    }
}

impl From<TaskAxes> for Vec<TaskAxis> {
    fn from(axes: TaskAxes) -> Self {
        axes.axes()
    }
}

impl fmt::Display for TaskAxes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = self.axes().into_iter().map(TaskAxis::name).collect();
        write!(f, "[{}]", names.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_have_the_expected_components() {
        assert_eq!(TaskAxes::ALL.indices(), vec![0, 1, 2, 3, 4, 5]);
        assert_eq!(TaskAxes::LINEAR.indices(), vec![0, 1, 2]);
        assert_eq!(TaskAxes::ANGULAR.indices(), vec![3, 4, 5]);
        assert_eq!(TaskAxes::ANGULAR.dim(), 3);
    }

    #[test]
    fn order_of_construction_does_not_matter() {
        let a = TaskAxes::new(&[TaskAxis::Vz, TaskAxis::Vx]).unwrap();
        let b = TaskAxes::from_names(&["vx", "vz"]).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.indices(), vec![0, 2]);
        assert_eq!(a.to_string(), "[vx, vz]");
    }

    #[test]
    fn bad_sets_are_errors() {
        assert_eq!(TaskAxes::new(&[]), Err(CapabilityError::EmptyTask));
        assert_eq!(TaskAxes::new(&[TaskAxis::Wy, TaskAxis::Wy]), Err(CapabilityError::DuplicateTaskAxis { axis: TaskAxis::Wy }));
        let err = TaskAxes::from_names(&["vx", "vq"]).unwrap_err();
        assert_eq!(err, CapabilityError::UnknownTaskAxis { name: "vq".to_owned() });
        assert!(err.to_string().contains("\"vq\""));
    }

    #[test]
    fn selection_picks_rows_and_blocks() {
        let axes = TaskAxes::from_names(&["wz", "vy"]).unwrap();
        let j6 = DMatrix::from_fn(6, 3, |r, c| (10 * r + c) as f64);
        let j = axes.select_rows(&j6).unwrap();
        assert_eq!(j.shape(), (2, 3));
        assert_eq!(j[(0, 2)], 12.0);
        assert_eq!(j[(1, 1)], 51.0);

        let v = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert_eq!(axes.select(&v), DVector::from_vec(vec![2.0, 6.0]));

        let m6 = Matrix6::from_fn(|r, c| (10 * r + c) as f64);
        let block = axes.select_block(&m6);
        assert_eq!(block, DMatrix::from_row_slice(2, 2, &[11.0, 15.0, 51.0, 55.0]));

        let err = axes.select_rows(&DMatrix::zeros(5, 3)).unwrap_err();
        assert!(err.to_string().contains("jacobian6 is 5×3 but must be 6×3"));
    }
}
