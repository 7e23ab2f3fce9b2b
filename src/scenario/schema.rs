//! The scenario file as written (docs/scenarios.md): serde structs, every table
//! `deny_unknown_fields`, the values checked after parsing wrapped in [`Spanned`] so that an
//! out-of-range value is reported on its line. Serializing gives the normalized file
//! ([`super::Scenario::to_toml`]).

use std::fmt;

use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use toml::Spanned;

/// The whole file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct File {
    pub robot: RobotSection,
    pub payload: PayloadSection,
    pub task: TaskSection,
    pub sampling: SamplingSection,
    #[serde(default)]
    pub compute: ComputeSection,
    #[serde(default)]
    pub solver: SolverSection,
}

/// `fixed` | `floating`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BaseKind {
    Fixed,
    Floating,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    pub urdf: Spanned<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<BaseKind>,
    pub frame: Spanned<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Spanned<[f64; 3]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limits: Option<Spanned<Vec<f64>>>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSection {
    pub mass: Spanned<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com: Option<Spanned<[f64; 3]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<Spanned<[f64; 6]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub masses: Option<Spanned<Masses>>,
}

/// `linear` | `log`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Spacing {
    #[default]
    Linear,
    Log,
}

/// A range `{ start, stop, count [, spacing] }` (both ends included).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    pub start: Spanned<f64>,
    pub stop: Spanned<f64>,
    pub count: Spanned<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<Spacing>,
}

/// `masses`: an explicit list or a range.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Masses {
    List(Vec<f64>),
    Range(Range),
}

/// A grid axis: one value or a range.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Axis {
    Value(f64),
    Range(Range),
}

/// A range table deserialized from the map the visitor got, so that its own unknown or missing
/// keys are reported by the `toml` deserializer with their spans.
fn range_from_map<'de, A: MapAccess<'de>>(map: A) -> Result<Range, A::Error> {
    Range::deserialize(de::value::MapAccessDeserializer::new(map))
}

impl<'de> Deserialize<'de> for Masses {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Masses;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of masses (kg) or a table { start, stop, count, spacing }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Masses, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(Masses::List(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Masses, A::Error> {
                range_from_map(map).map(Masses::Range)
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for Axis {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Axis;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number (m) or a table { start, stop, count }")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Axis, E> {
                Ok(Axis::Value(x))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Axis, E> {
                Ok(Axis::Value(x as f64))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Axis, E> {
                Ok(Axis::Value(x as f64))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Axis, A::Error> {
                range_from_map(map).map(Axis::Range)
            }
        }
        d.deserialize_any(V)
    }
}

/// `release` | `capture`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    Release,
    Capture,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSection {
    pub kind: TaskKind,
    pub direction: Spanned<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_time: Option<Spanned<f64>>,
}

/// `grid` | `postures`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SamplingKind {
    #[default]
    Grid,
    Postures,
}

/// `x` | `y` | `z` (a hand axis).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HandAxis {
    X,
    Y,
    Z,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Pointing {
    pub axis: HandAxis,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub along: Option<Spanned<[f64; 3]>>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SamplingSection {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<SamplingKind>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<Spanned<Axis>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<Spanned<Axis>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<Spanned<Axis>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientations: Option<Vec<Spanned<[f64; 4]>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pointing: Option<Spanned<Pointing>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<Spanned<i64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// `sum_abs` | `max_ratio` | `none`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Optimize {
    #[default]
    SumAbs,
    MaxRatio,
    None,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ComputeSection {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ime_length: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polytope_length: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimize: Option<Spanned<Optimize>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effective_mass: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impulse: Option<Spanned<bool>>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub starts: Option<Spanned<i64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<Spanned<i64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_singular_value: Option<Spanned<f64>>,
}

/// A value the normalizer fills in (no span: it is not in the file).
pub fn filled<T>(value: T) -> Spanned<T> {
    Spanned::new(0..0, value)
}
