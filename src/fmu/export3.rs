//! What an FMI 3.0 export has that a 2.0 one has not: its `modelDescription.xml` (the
//! 3.0 variables of [`layout3`], checked against the 3.0 rules before anything is
//! written), the binary's place under the 3.0 platform tuple
//! (`binaries/x86_64-linux/`), and a documentation page that lists the 3.0 variables
//! with their value references and dimensions. The resources and the binary itself are
//! those of the 2.0 export: one runtime library carries both APIs.

use spindle_fmi::description3_writer::{ModelDescription3, Type3};

use super::layout::{FmuVar, ModelView};
use super::layout3;

/// The version-specific entries of an FMI 3.0 FMU.
pub struct Parts3 {
    /// `modelDescription.xml`.
    pub model_description: String,
    /// The binary's path inside the archive.
    pub binary: String,
    /// `documentation/index.html`.
    pub documentation: String,
}

/// The archive path of the runtime binary of an FMU whose modelIdentifier is `id`.
pub fn binary_path(id: &str) -> String {
    format!(
        "binaries/{}/{id}.{}",
        spindle_fmi::PLATFORM3,
        spindle_fmi::LIB_EXTENSION
    )
}

/// The 3.0 entries of the FMU with scalar layout `vars`; an error names the 3.0 rules
/// the description would break (an internal error: the layout is built to obey them).
pub fn parts(
    view: &ModelView,
    vars: &[FmuVar],
    token: &str,
    id: &str,
    offer_me: bool,
) -> Result<Parts3, String> {
    let md = layout3::model_description(view, vars, token, id, offer_me);
    let problems = md.check();
    if !problems.is_empty() {
        return Err(format!(
            "internal error: the model description breaks FMI 3.0 rules:\n  {}",
            problems.join("\n  ")
        ));
    }
    Ok(Parts3 {
        model_description: md.to_xml(),
        binary: binary_path(id),
        documentation: documentation_html(view, &md, offer_me),
    })
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `documentation/index.html`: the experiment and a table of the 3.0 variables.
fn documentation_html(view: &ModelView, md: &ModelDescription3, offer_me: bool) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">");
    h.push_str(&format!("<title>{}</title>", esc(&view.name)));
    h.push_str("<style>body{font-family:sans-serif}table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px;text-align:left}</style></head><body>\n");
    h.push_str(&format!("<h1>{}</h1>\n", esc(&view.name)));
    if !view.description.is_empty() {
        h.push_str(&format!("<p>{}</p>\n", esc(&view.description)));
    }
    let e = &view.experiment;
    h.push_str(&format!(
        "<p>FMI 3.0 {} FMU exported by Spindle {}. Instantiation token <code>{}</code>. Default experiment: {} s to {} s, communication step {} s, tolerance {}.</p>\n",
        if offer_me { "Model Exchange and Co-Simulation" } else { "Co-Simulation" },
        env!("CARGO_PKG_VERSION"), esc(&md.instantiation_token), e.start, e.stop, e.interval, e.tolerance
    ));
    h.push_str("<table><tr><th>name</th><th>value reference</th><th>dimensions</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>\n");
    for v in &md.variables {
        let dims: Vec<String> = v.dimensions.iter().map(usize::to_string).collect();
        let (unit, start) = match &v.ty {
            Type3::Float64 { unit, start, .. } => (
                unit.clone().unwrap_or_default(),
                start.iter().map(|x| format!("{x}")).collect::<Vec<_>>(),
            ),
            Type3::Int32 { start } => (
                String::new(),
                start.iter().map(i32::to_string).collect::<Vec<_>>(),
            ),
            Type3::Boolean { start } => (
                String::new(),
                start.iter().map(bool::to_string).collect::<Vec<_>>(),
            ),
        };
        h.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(&v.name),
            v.value_reference,
            dims.join(" × "),
            v.causality,
            v.variability,
            v.ty.element_name(),
            esc(&unit),
            esc(&start.join(" ")),
            esc(v.description.as_deref().unwrap_or(""))
        ));
    }
    h.push_str("</table>\n</body></html>\n");
    h
}
