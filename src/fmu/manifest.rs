//! `resources/spindle.json`: what the runtime needs to rebuild the exported model.

use serde::{Deserialize, Serialize};

/// Name of the manifest inside `resources/`.
pub const MANIFEST: &str = "spindle.json";

/// Current manifest format.
pub const FORMAT: u32 = 1;

/// A `-p name=value` override as recorded in the FMU.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestOverride {
    pub name: String,
    pub expr: String,
}

/// What the FMU was exported from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format: u32,
    /// The main model file, relative to `resources/`.
    pub main: String,
    pub overrides: Vec<ManifestOverride>,
    /// The exported variable groups and extra probe outputs (see [`super::layout::Interface`]).
    pub interface: Vec<String>,
    pub guid: String,
    pub model_identifier: String,
    /// A model built into the runtime instead of a model file (used by the runtime's own
    /// tests: a damped oscillator that can be told to fail).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub builtin: Option<String>,
}

impl Manifest {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a manifest always serialises")
    }
    pub fn from_json(s: &str) -> Result<Self, String> {
        let m: Manifest =
            serde_json::from_str(s).map_err(|e| format!("{MANIFEST} is not valid: {e}"))?;
        if m.format != FORMAT {
            return Err(format!(
                "{MANIFEST} has format {}, this runtime reads format {FORMAT}",
                m.format
            ));
        }
        Ok(m)
    }
}
