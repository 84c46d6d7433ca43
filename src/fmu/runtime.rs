//! `fmi2Instantiate`'s work: locate the resources, read the manifest, check the GUID,
//! build the model.

use std::path::{Path, PathBuf};

use spindle_fmi::types::fmi2CallbackFunctions;

use super::backend::{Backend, Factory, Oscillator, SpindleBackend};
use super::instance::Instance;
use super::layout::{self, Interface};
use super::manifest::{Manifest, MANIFEST};
use crate::model::Override;

/// The GUID of a model export: its texts, overrides and interface.
pub fn model_guid(texts: &[&str], overrides: &[Override], iface: &Interface) -> String {
    let mut parts: Vec<String> = vec!["spindle-fmu-1".into()];
    parts.extend(texts.iter().map(|t| format!("text:{t}")));
    parts.extend(
        overrides
            .iter()
            .map(|o| format!("override:{}={}", o.name, o.expr)),
    );
    parts.push(format!("interface:{}", iface.to_items().join(",")));
    let refs: Vec<&str> = parts.iter().map(String::as_str).collect();
    layout::guid(&refs)
}

fn factory_for(resources: &Path, m: &Manifest) -> Result<(Factory, Interface), String> {
    let iface = Interface::parse(&m.interface)?;
    if let Some(b) = &m.builtin {
        if b != "Oscillator" {
            return Err(format!("unknown built-in model {b:?}"));
        }
        let f: Factory = Box::new(|| Ok(Box::new(Oscillator::new()) as Box<dyn Backend>));
        return Ok((f, iface));
    }
    let main: PathBuf = resources.join(&m.main);
    let overrides: Vec<Override> = m
        .overrides
        .iter()
        .map(|o| Override {
            name: o.name.clone(),
            expr: o.expr.clone(),
        })
        .collect();
    let iface2 = iface.clone();
    let f: Factory = Box::new(move || {
        SpindleBackend::load(main.clone(), overrides.clone(), iface2.clone())
            .map(|b| Box::new(b) as Box<dyn Backend>)
    });
    Ok((f, iface))
}

/// Creates an instance (for Model Exchange or Co-Simulation) from a resource location URI.
pub fn create(
    name: &str,
    callbacks: fmi2CallbackFunctions,
    logging_on: bool,
    guid: &str,
    location: &str,
    model_exchange: bool,
) -> Result<Instance, String> {
    let resources = spindle_fmi::uri::resource_uri_to_path(location)?;
    let manifest_path = resources.join(MANIFEST);
    let text = std::fs::read_to_string(&manifest_path).map_err(|e| {
        format!(
            "cannot read {} (resource location {location:?}): {e}",
            manifest_path.display()
        )
    })?;
    let manifest = Manifest::from_json(&text)?;
    if manifest.guid != guid {
        return Err(format!(
            "the GUID {guid} does not match this FMU's {} (modelDescription.xml and resources/ are from different exports)",
            manifest.guid
        ));
    }
    let (factory, iface) = factory_for(&resources, &manifest)?;
    let backend = factory()?;
    let instance = Instance::new(
        name,
        callbacks,
        logging_on,
        manifest.guid.clone(),
        factory,
        backend,
        &iface,
    )?;
    if model_exchange {
        instance.for_model_exchange(&iface)
    } else {
        Ok(instance)
    }
}
