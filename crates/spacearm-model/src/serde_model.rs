//! JSON (serde) form of a model: its description, base and gravity. Deserializing re-runs
//! every validation, so a hand-edited JSON file cannot smuggle in a bad model.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::description::ModelDescription;
use crate::error::ModelError;
use crate::model::{Base, Model};

#[derive(Serialize, Deserialize)]
struct ModelFile {
    base: Base,
    gravity: [f64; 3],
    description: ModelDescription,
}

impl Serialize for Model {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ModelFile { base: self.base, gravity: self.gravity.into(), description: self.description.clone() }.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Model {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let f = ModelFile::deserialize(d)?;
        let mut m = Model::from_description(f.description, f.base).map_err(serde::de::Error::custom)?;
        m.set_gravity(Vector3::from(f.gravity)).map_err(serde::de::Error::custom)?;
        Ok(m)
    }
}

impl Model {
    /// The model as JSON: `{"base", "gravity", "description"}`; infinite limits are `null`.
    pub fn to_json(&self) -> String {
        let f = ModelFile { base: self.base, gravity: self.gravity.into(), description: self.description.clone() };
        // A struct of strings, finite floats and nulls always serializes.
        serde_json::to_string_pretty(&f).unwrap_or_default()
    }

    /// A model from [`Model::to_json`] output, validated like any other.
    pub fn from_json(json: &str) -> Result<Model, ModelError> {
        let f: ModelFile = serde_json::from_str(json).map_err(|e| ModelError::Json(e.to_string()))?;
        let mut m = Model::from_description(f.description, f.base)?;
        m.set_gravity(Vector3::from(f.gravity))?;
        Ok(m)
    }
}
