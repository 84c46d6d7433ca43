//! Parse once, instantiate many: a model file read and parsed once, then elaborated and
//! built for each set of parameter values without reading or parsing text again.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use super::{read_model_file, Diagnostics, Model, Override};
use crate::lang::{Diagnostic, Parsed};

/// A model whose text (the main file and every model file it uses) has been read and
/// parsed; [`ParametricModel::instantiate`] builds it for one set of parameter values.
/// It can be shared by threads: every instance is built on its own.
#[derive(Clone, Debug)]
pub struct ParametricModel {
    parsed: Parsed,
}

impl ParametricModel {
    /// Reads and parses the model in `path` and the models it uses (looked for as
    /// `<Name>.mo` next to it).
    pub fn load(path: &Path) -> Result<ParametricModel, Diagnostics> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            Diagnostics(vec![Diagnostic {
                file: name.clone(),
                line: 1,
                column: 1,
                message: format!("cannot read model file: {e}"),
                source_line: String::new(),
                help: None,
            }])
        })?;
        let dir = path.parent().map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        });
        Self::from_text(&name, &text, dir)
    }

    /// Parses `text` (named `file_name` in diagnostics); models it uses are read from
    /// `search_dir`.
    pub fn from_text(
        file_name: &str,
        text: &str,
        search_dir: Option<&Path>,
    ) -> Result<ParametricModel, Diagnostics> {
        Ok(ParametricModel {
            parsed: Parsed::new(file_name, text, search_dir, &read_model_file)?,
        })
    }

    /// Elaborates and builds the model with `overrides` (as `-p` gives them), without
    /// reading or parsing any model text.
    pub fn instantiate(&self, overrides: &[Override]) -> Result<Model, Diagnostics> {
        let (flat, system) = crate::lang::load_parsed(&self.parsed, overrides)?;
        let mut model = Model::from_parts(flat, system);
        model.integer_parameters = self.integer_parameters(&model);
        Ok(model)
    }

    /// The scalar top-level parameters of `model` that its class declares `Integer`.
    fn integer_parameters(&self, model: &Model) -> std::collections::BTreeSet<String> {
        use crate::lang::ast::{Element, ParamType};
        let Some(class) = self
            .parsed
            .main
            .models
            .iter()
            .find(|c| c.name.name == model.name)
        else {
            return Default::default();
        };
        class
            .elements
            .iter()
            .filter_map(|e| match e {
                Element::Parameter(p) if p.ty == ParamType::Integer && p.dims.is_empty() => {
                    Some(p.name.name.clone())
                }
                _ => None,
            })
            .filter(|n| model.parameters.iter().any(|p| &p.name == n))
            .collect()
    }

    /// The main file, as diagnostics name it.
    pub fn file_name(&self) -> &str {
        self.parsed.file_name()
    }
}

/// A model file parsed on first use, once, however many threads or clones ask for it:
/// a study's or an optimisation's cases share one parse.
#[derive(Clone, Debug)]
pub struct LazyModel {
    path: PathBuf,
    parsed: Arc<OnceLock<Result<ParametricModel, Diagnostics>>>,
}

impl LazyModel {
    pub fn new(path: &Path) -> LazyModel {
        LazyModel {
            path: path.to_path_buf(),
            parsed: Arc::new(OnceLock::new()),
        }
    }

    /// The parsed model (its syntax errors when the file does not parse).
    pub fn get(&self) -> Result<&ParametricModel, Diagnostics> {
        self.parsed
            .get_or_init(|| ParametricModel::load(&self.path))
            .as_ref()
            .map_err(Clone::clone)
    }

    /// Builds the model with `overrides` (see [`ParametricModel::instantiate`]).
    pub fn instantiate(&self, overrides: &[Override]) -> Result<Model, Diagnostics> {
        self.get()?.instantiate(overrides)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}
