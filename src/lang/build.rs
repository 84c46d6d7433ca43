//! Assembling a [`FlatModel`] into a `spindle_components::System`, mapping every
//! assembly error back to the statement that caused it.

use std::panic::{catch_unwind, AssertUnwindSafe};

use spindle_components::{Assembly, AssemblyError, PortRef, System};

use super::diagnostics::{Diagnostic, Diagnostics};
use super::elaborate::FlatModel;
use super::source::Span;

fn internal(flat: &FlatModel, what: &str) -> Diagnostic {
    flat.sources.diag(
        flat.model_span,
        format!("internal error while {what} (please report this)"),
        None,
    )
}

impl FlatModel {
    fn instance_span(&self, name: &str) -> Span {
        self.blocks
            .iter()
            .find(|b| b.name == name)
            .map(|b| b.span)
            .or_else(|| {
                self.inputs
                    .iter()
                    .chain(&self.outputs)
                    .find(|io| io.name == name)
                    .map(|io| io.span)
            })
            .unwrap_or(self.model_span)
    }

    fn connection_span(&self, to: &PortRef) -> Option<Span> {
        self.connections
            .iter()
            .find(|c| {
                c.to.instance == to.instance
                    && c.to.port == to.port
                    && (to.element.is_none() || c.to.element == to.element)
            })
            .map(|c| c.span)
    }

    /// Where an assembly error is best shown.
    pub fn span_of(&self, e: &AssemblyError) -> Span {
        match e {
            AssemblyError::DuplicateName { name } => self.instance_span(name),
            AssemblyError::UnknownInstance { name, .. } => self.instance_span(name),
            AssemblyError::UnknownPort { instance, .. } => self.instance_span(instance),
            AssemblyError::ElementOutOfRange { port, .. } => self
                .connection_span(port)
                .unwrap_or_else(|| self.instance_span(&port.instance)),
            AssemblyError::SizeMismatch { to, .. }
            | AssemblyError::UnitMismatch { to, .. }
            | AssemblyError::WrongDirection { to, .. } => self
                .connection_span(to)
                .unwrap_or_else(|| self.instance_span(&to.instance)),
            AssemblyError::TwoDrivers { input, second, .. } => self
                .connections
                .iter()
                .filter(|c| c.to.instance == input.instance && c.to.port == input.port)
                .find(|c| c.from == *second)
                .map(|c| c.span)
                .unwrap_or_else(|| self.instance_span(&input.instance)),
            AssemblyError::Unconnected { input } => self.instance_span(&input.instance),
            AssemblyError::UnsolvableLoop { members, .. } => members
                .first()
                .map(|m| self.instance_span(m))
                .unwrap_or(self.model_span),
            AssemblyError::Parameter {
                instance,
                parameter,
                ..
            } => self
                .blocks
                .iter()
                .find(|b| b.name == *instance)
                .map(|b| b.param_spans.get(parameter).copied().unwrap_or(b.span))
                .unwrap_or(self.model_span),
            AssemblyError::UnknownBlockType { name, .. } => self
                .blocks
                .iter()
                .find(|b| b.type_name == *name)
                .map(|b| b.span)
                .unwrap_or(self.model_span),
        }
    }

    fn diag_of(&self, e: &AssemblyError, at: Option<Span>) -> Diagnostic {
        let span = at.unwrap_or_else(|| self.span_of(e));
        let msg =
            catch_unwind(AssertUnwindSafe(|| e.to_string())).unwrap_or_else(|_| format!("{e:?}"));
        let help = match e {
            AssemblyError::UnknownInstance {
                suggestion: Some(s),
                ..
            }
            | AssemblyError::UnknownPort {
                suggestion: Some(s),
                ..
            }
            | AssemblyError::UnknownBlockType {
                suggestion: Some(s),
                ..
            } => Some(format!("did you mean `{s}`?")),
            _ => None,
        };
        self.sources.diag(span, msg, help)
    }
}

/// Builds the system; every error of every step is reported.
pub fn assemble(flat: &FlatModel) -> Result<System, Diagnostics> {
    let r = catch_unwind(AssertUnwindSafe(|| assemble_inner(flat)));
    match r {
        Ok(r) => r,
        Err(_) => Err(Diagnostics(vec![internal(flat, "assembling the blocks")])),
    }
}

fn assemble_inner(flat: &FlatModel) -> Result<System, Diagnostics> {
    let mut diags = Vec::new();
    let mut asm = Assembly::new();
    for b in &flat.blocks {
        if let Err(errs) = asm.add_from_library(&b.name, &b.type_name, b.params.clone()) {
            for e in errs {
                diags.push(flat.diag_of(&e, None));
            }
        }
    }
    for io in &flat.inputs {
        if let Err(e) = asm.add_input(&io.name, io.size, &io.unit, &io.description, io.start) {
            diags.push(flat.diag_of(&e, Some(io.span)));
        }
    }
    for io in &flat.outputs {
        if let Err(e) = asm.add_output(&io.name, io.size, &io.unit, &io.description) {
            diags.push(flat.diag_of(&e, Some(io.span)));
        }
    }
    for c in &flat.connections {
        if let Err(e) = asm.connect(c.from.clone(), c.to.clone()) {
            diags.push(flat.diag_of(&e, Some(c.span)));
        }
    }
    if !diags.is_empty() {
        return Err(Diagnostics(diags));
    }
    asm.build()
        .map_err(|errs| Diagnostics(errs.iter().map(|e| flat.diag_of(e, None)).collect()))
}
