//! The XML of an SSP file as a small tree: each element with its namespace URI (SSP 1.0
//! and 2.0 are told apart by URI, never by prefix), local name, attributes and the
//! line and column where it starts, so that every later check can point at it.

use quick_xml::events::Event;
use quick_xml::name::ResolveResult;
use quick_xml::NsReader;

use super::{Loc, SspError};

/// The SSP standards a namespace URI can belong to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ns {
    /// `SystemStructureDescription` (`ssd:`).
    Ssd,
    /// `SystemStructureCommon` (`ssc:`).
    Ssc,
    /// `SystemStructureParameterValues` (`ssv:`).
    Ssv,
    /// `SystemStructureParameterMapping` (`ssm:`).
    Ssm,
    /// `SystemStructureSignalDictionary` (`ssb:`).
    Ssb,
    /// Any other namespace (a tool's annotations) or none.
    Other,
}

/// The SSP 1.0 and 2.0 namespaces share their last segment.
fn classify(uri: &str) -> Ns {
    let rest = uri
        .strip_prefix("http://ssp-standard.org/SSP1/")
        .or_else(|| uri.strip_prefix("http://ssp-standard.org/SSP2/"));
    match rest {
        Some("SystemStructureDescription") => Ns::Ssd,
        Some("SystemStructureCommon") => Ns::Ssc,
        Some("SystemStructureParameterValues") => Ns::Ssv,
        Some("SystemStructureParameterMapping") => Ns::Ssm,
        Some("SystemStructureSignalDictionary") => Ns::Ssb,
        _ => Ns::Other,
    }
}

/// One element of the tree.
#[derive(Clone, Debug)]
pub struct Element {
    pub ns: Ns,
    /// The name as written (with its prefix), for messages.
    pub qname: String,
    pub name: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub loc: Loc,
}

impl Element {
    pub fn is(&self, ns: Ns, name: &str) -> bool {
        self.ns == ns && self.name == name
    }

    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// A required attribute, or an error at the element naming it.
    pub fn required(&self, key: &str) -> Result<&str, SspError> {
        self.attr(key).ok_or_else(|| {
            self.loc
                .error(format!("<{}> needs the attribute `{key}`", self.qname))
        })
    }

    /// A numeric attribute, if present; an error at the element if it is not a number.
    pub fn number(&self, key: &str) -> Result<Option<f64>, SspError> {
        match self.attr(key) {
            None => Ok(None),
            Some(s) => s.trim().parse::<f64>().map(Some).map_err(|_| {
                self.loc.error(format!(
                    "<{}> attribute `{key}` = {s:?} is not a number",
                    self.qname
                ))
            }),
        }
    }

    pub fn child(&self, ns: Ns, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.is(ns, name))
    }

    pub fn children_named<'a>(
        &'a self,
        ns: Ns,
        name: &'a str,
    ) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.is(ns, name))
    }

    /// An error at this element.
    pub fn error(&self, message: impl Into<String>) -> SspError {
        self.loc.error(message)
    }
}

/// 1-based line and column of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// Parses `text` (named `file` in errors) into its root element.
pub fn parse(file: &str, text: &str) -> Result<Element, SspError> {
    let mut reader = NsReader::from_str(text);
    reader.config_mut().trim_text(true);
    let at = |offset: usize| {
        let (line, column) = line_column(text, offset);
        Loc {
            file: file.to_string(),
            line,
            column,
        }
    };
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let (ns, event) = match reader.read_resolved_event() {
            Ok((ns, ev)) => (
                match ns {
                    ResolveResult::Bound(n) => classify(AsRef::<str>::as_ref(&n)),
                    _ => Ns::Other,
                },
                ev,
            ),
            Err(e) => {
                let pos = reader.error_position() as usize;
                return Err(at(pos).error(format!("malformed XML: {e}")));
            }
        };
        let end = reader.buffer_position() as usize;
        let (start, empty) = match event {
            Event::Start(s) => (s, false),
            Event::Empty(s) => (s, true),
            Event::End(_) => {
                let done = stack.pop().expect("the reader checks that tags match");
                match stack.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => root = Some(done),
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        // attribute values cannot hold a raw `<`, so the last one before the end is the tag's
        let tag_start = text[..end].rfind('<').unwrap_or(0);
        let loc = at(tag_start);
        let qname = AsRef::<str>::as_ref(&start.name()).to_string();
        let name = AsRef::<str>::as_ref(&start.local_name()).to_string();
        let mut attrs = Vec::new();
        for a in start.attributes() {
            let a = a.map_err(|e| loc.error(format!("malformed attribute in <{qname}>: {e}")))?;
            let key = AsRef::<str>::as_ref(&a.key).to_string();
            if key == "xmlns" || key.starts_with("xmlns:") {
                continue;
            }
            let value = a
                .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .map_err(|e| loc.error(format!("bad value of `{key}` in <{qname}>: {e}")))?
                .into_owned();
            let local = AsRef::<str>::as_ref(&a.key.local_name()).to_string();
            attrs.push((local, value));
        }
        let element = Element {
            ns,
            qname,
            name,
            attrs,
            children: Vec::new(),
            loc,
        };
        if empty {
            match stack.last_mut() {
                Some(parent) => parent.children.push(element),
                None => root = Some(element),
            }
        } else {
            stack.push(element);
        }
    }
    if let Some(open) = stack.last() {
        return Err(at(text.len()).error(format!("malformed XML: <{}> is not closed", open.qname)));
    }
    root.ok_or_else(|| at(0).error("malformed XML: no root element"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_carry_namespace_and_position() {
        let text = "<?xml version=\"1.0\"?>\n<a:Root xmlns:a=\"http://ssp-standard.org/SSP1/SystemStructureDescription\">\n  <a:System name=\"S\"/>\n</a:Root>";
        let root = parse("x.ssd", text).unwrap();
        assert!(root.is(Ns::Ssd, "Root"));
        let s = &root.children[0];
        assert!(s.is(Ns::Ssd, "System"));
        assert_eq!(s.attr("name"), Some("S"));
        assert_eq!((s.loc.line, s.loc.column), (3, 3));
    }

    #[test]
    fn malformed_xml_is_located() {
        let e = parse("x.ssd", "<a>\n  <b></c>\n</a>").unwrap_err();
        assert_eq!((e.loc.line, e.loc.file.as_str()), (2, "x.ssd"), "{e}");
        assert!(e.message.contains("malformed XML"), "{e}");
    }
}
