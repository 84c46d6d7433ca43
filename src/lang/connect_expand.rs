//! The expansion itself: one level of the instance tree at a time, names prefixed,
//! for-loops unrolled, connect statements turned into connection-set nodes.

use super::*;

/// A modifier of an inlined component: parameter name, value (already in the names of
/// the expanded model), where it was written.
type Mod = (String, Expr, Span);

impl Expander {
    /// The top-level model's own parameters, in the scope used to evaluate array sizes
    /// and loop ranges during the expansion.
    pub(super) fn top_parameters(
        &mut self,
        el: &mut Elaborator,
        m: &Merged,
        prefixes: &[String],
        given: &HashMap<String, Value>,
    ) {
        for (e, _) in &m.elements {
            if let Element::Parameter(p) = e {
                let keys: Vec<String> = prefixes
                    .iter()
                    .map(|pre| format!("{pre}{}", p.name.name))
                    .collect();
                let overridden = el.take_override(&keys);
                self.add_param(p.clone(), given.get(&p.name.name).cloned(), overridden);
            }
        }
        self.prefixes = prefixes.to_vec();
    }

    fn add_param(&mut self, decl: ParamDecl, given: Option<Value>, overridden: Option<Expr>) {
        if self.scope.index.contains_key(&decl.name.name) {
            return;
        }
        self.scope
            .index
            .insert(decl.name.name.clone(), self.scope.entries.len());
        self.scope.entries.push(ParamEntry {
            decl,
            given,
            overridden,
            slot: Slot::Pending,
            from_model: false,
        });
    }

    fn fail(
        &mut self,
        el: &mut Elaborator,
        span: Span,
        msg: impl Into<String>,
        help: Option<String>,
    ) {
        self.failed = true;
        el.err(span, msg, help);
    }

    /// Expands one instance of class `m` under `prefix` (empty at the top level).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn level(
        &mut self,
        el: &mut Elaborator,
        m: &Rc<Merged>,
        prefix: &str,
        mods: &[Mod],
        span: Span,
        top: bool,
        depth: usize,
        instances: &mut usize,
    ) {
        if depth > MAX_NESTING {
            self.fail(
                el,
                span,
                "components nested too deeply (or a class that contains itself)",
                None,
            );
            return;
        }
        let mut lv = Level {
            prefix: prefix.to_string(),
            names: HashMap::new(),
            span,
            top,
        };
        for (e, _) in &m.elements {
            lv.names.insert(element_name(e).to_string(), None);
        }
        // Parameters first: array sizes and modifiers may read them.
        for (name, _, at) in mods {
            let known = m
                .elements
                .iter()
                .any(|(e, _)| matches!(e, Element::Parameter(p) if p.name.name == *name));
            if !known {
                self.fail(
                    el,
                    *at,
                    format!("`{}` has no parameter `{name}`", m.entry.full),
                    None,
                );
            }
        }
        for (e, _) in &m.elements {
            let Element::Parameter(p) = e else { continue };
            if top {
                self.elements.push(e.clone());
                continue;
            }
            match self.renamed_param(el, &lv, p, mods) {
                Ok(decl) => {
                    let keys: Vec<String> = self
                        .prefixes
                        .iter()
                        .map(|pre| format!("{pre}{}", decl.name.name))
                        .collect();
                    let overridden = el.take_override(&keys);
                    self.add_param(decl.clone(), None, overridden);
                    self.elements.push(Element::Parameter(decl));
                }
                Err(d) => self.report(el, d),
            }
        }
        // The kinds and sizes of the components.
        for (e, ctx) in &m.elements {
            let Element::Component(c) = e else { continue };
            let kind = el.kind_of(c, ctx, top);
            let size = match c.dims.as_slice() {
                [] => Some(None),
                [d] => self
                    .int_value(el, &lv, d, "an array size")
                    .map(|n| Some(n as usize)),
                [_, d, ..] => {
                    self.fail(
                        el,
                        d.span,
                        "only one-dimensional arrays of components are supported",
                        None,
                    );
                    None
                }
            };
            let kind = if size.is_none() { Kind::Broken } else { kind };
            lv.names
                .insert(c.name.name.clone(), Some((kind, size.flatten())));
        }
        for (e, _) in &m.elements {
            match e {
                Element::Parameter(_) => {}
                Element::Variable(v) => self.variable(el, &lv, v),
                Element::Io(io) => self.io(el, &lv, io),
                Element::Component(c) => self.component(el, &lv, c, depth, instances),
            }
        }
        for eq in &m.equations {
            let mut out = Vec::new();
            self.equation(el, &lv, eq, &mut out, false, 0);
            self.equations.extend(out);
        }
        for eq in &m.initial {
            let mut out = Vec::new();
            self.equation(el, &lv, eq, &mut out, true, 0);
            self.initial.extend(out);
        }
        for (sections, initial) in [(&m.algorithms, false), (&m.initial_algorithms, true)] {
            for body in sections {
                match self.statements(el, &lv, body, 0) {
                    Ok(s) if initial => self.initial_algorithms.push(s),
                    Ok(s) => self.algorithms.push(s),
                    Err(d) => self.report(el, d),
                }
            }
        }
    }

    /// Adds a variable to the expanded model.
    fn push_var(&mut self, v: VarDecl) {
        self.var_names.insert(v.name.name.clone());
        self.elements.push(Element::Variable(v));
    }

    fn report(&mut self, el: &mut Elaborator, d: Diagnostic) {
        self.failed = true;
        el.push(d);
    }

    /// A parameter of an inlined instance: its value from the modifier, else its own.
    fn renamed_param(
        &mut self,
        el: &Elaborator,
        lv: &Level,
        p: &ParamDecl,
        mods: &[Mod],
    ) -> Result<ParamDecl, Diagnostic> {
        let value = match mods.iter().find(|(n, _, _)| *n == p.name.name) {
            Some((_, v, _)) => Some(v.clone()),
            None => match &p.value {
                Some(v) => Some(self.rename(el, lv, v)?),
                None => None,
            },
        };
        Ok(ParamDecl {
            name: Ident {
                name: format!("{}{}", lv.prefix, p.name.name),
                span: p.name.span,
            },
            dims: self.rename_all(el, lv, &p.dims)?,
            attrs: self.rename_mods(el, lv, &p.attrs)?,
            value,
            ..p.clone()
        })
    }

    fn rename_mods(
        &mut self,
        el: &Elaborator,
        lv: &Level,
        mods: &[Modifier],
    ) -> Result<Vec<Modifier>, Diagnostic> {
        mods.iter()
            .map(|a| {
                Ok(Modifier {
                    value: self.rename(el, lv, &a.value)?,
                    ..a.clone()
                })
            })
            .collect()
    }

    fn rename_all(
        &mut self,
        el: &Elaborator,
        lv: &Level,
        es: &[Expr],
    ) -> Result<Vec<Expr>, Diagnostic> {
        es.iter().map(|e| self.rename(el, lv, e)).collect()
    }

    /// An integer evaluated now (array sizes, subscripts of components).
    fn int_value(&mut self, el: &mut Elaborator, lv: &Level, e: &Expr, what: &str) -> Option<i64> {
        let r = self
            .rename(el, lv, e)
            .and_then(|r| eval(&r, &mut self.scope, &el.sm))
            .and_then(|v| as_int(&el.sm, e.span, &v, what));
        match r {
            Ok(n) if (0..=MAX_INSTANCES as i64).contains(&n) => Some(n),
            Ok(n) => {
                self.fail(el, e.span, format!("{what} {n} is out of range"), None);
                None
            }
            Err(d) => {
                self.report(el, d);
                None
            }
        }
    }

    /// A variable of the model: kept at the top level, prefixed in an inlined instance.
    fn variable(&mut self, el: &mut Elaborator, lv: &Level, v: &VarDecl) {
        if lv.top {
            if v.flow {
                self.fail(el, v.span, "`flow` variables belong in a connector", None);
            } else if v.dir.is_some() {
                self.fail(
                    el,
                    v.span,
                    "only `Real` inputs and outputs are ports of a model",
                    Some("declare it as a variable and set it in an equation".into()),
                );
            }
            self.push_var(v.clone());
            return;
        }
        if v.flow {
            self.fail(el, v.span, "`flow` variables belong in a connector", None);
            return;
        }
        match self.renamed_var(el, lv, v, &lv.prefix) {
            Ok(d) => self.push_var(d),
            Err(d) => self.report(el, d),
        }
    }

    fn renamed_var(
        &mut self,
        el: &Elaborator,
        lv: &Level,
        v: &VarDecl,
        prefix: &str,
    ) -> Result<VarDecl, Diagnostic> {
        Ok(VarDecl {
            name: Ident {
                name: format!("{prefix}{}", v.name.name),
                span: lv.span,
            },
            dims: self.rename_all(el, lv, &v.dims)?,
            attrs: self.rename_mods(el, lv, &v.attrs)?,
            value: match &v.value {
                Some(e) => Some(self.rename(el, lv, e)?),
                None => None,
            },
            flow: false,
            dir: None,
            ..v.clone()
        })
    }

    /// An input or output: a port at the top level, a variable in an inlined instance.
    fn io(&mut self, el: &mut Elaborator, lv: &Level, io: &IoDecl) {
        if lv.top {
            self.elements.push(Element::Io(io.clone()));
            return;
        }
        let v = VarDecl {
            ty: ParamType::Real,
            discrete: false,
            flow: false,
            dir: None,
            name: io.name.clone(),
            dims: io.dims.clone(),
            attrs: io.attrs.clone(),
            value: None,
            description: io.description.clone(),
            span: io.span,
        };
        match self.renamed_var(el, lv, &v, &lv.prefix) {
            Ok(d) => self.push_var(d),
            Err(d) => self.report(el, d),
        }
    }

    fn component(
        &mut self,
        el: &mut Elaborator,
        lv: &Level,
        c: &ComponentDecl,
        depth: usize,
        instances: &mut usize,
    ) {
        let Some(Some((kind, size))) = lv.names.get(&c.name.name).cloned() else {
            return;
        };
        let span = if lv.top { c.name.span } else { lv.span };
        let n = size.unwrap_or(1);
        *instances += n;
        if *instances > MAX_INSTANCES {
            self.fail(
                el,
                c.name.span,
                format!("more than {MAX_INSTANCES} component instances"),
                None,
            );
            return;
        }
        let path = |k: usize| match size {
            Some(_) => format!("{}{}[{}]", lv.prefix, c.name.name, k + 1),
            None => format!("{}{}", lv.prefix, c.name.name),
        };
        match kind {
            Kind::Broken => self.failed = true,
            Kind::Opaque if lv.top => self.elements.push(Element::Component(c.clone())),
            Kind::Opaque => self.fail(
                el,
                c.type_name.span,
                format!(
                    "`{}` is a library block: it can be used at the top level of a model with connectors, not inside a component",
                    c.type_name.name
                ),
                None,
            ),
            Kind::Connector(cm) => {
                if let Some(md) = c.mods.first() {
                    self.fail(el, md.name.span, "modifiers of connectors are not supported", None);
                }
                let Some(members) = self.members(el, &cm) else { return };
                for k in 0..n {
                    let p = path(k);
                    let inner = Level {
                        prefix: format!("{p}."),
                        names: HashMap::new(),
                        span,
                        top: false,
                    };
                    for (e, _) in &cm.elements {
                        if let Element::Variable(v) = e {
                            match self.renamed_var(el, &inner, v, &inner.prefix) {
                                Ok(d) => self.push_var(d),
                                Err(d) => self.report(el, d),
                            }
                        } else if let Element::Io(io) = e {
                            self.io(el, &inner, io);
                        }
                    }
                    self.conn_by_path.insert(p.clone(), self.conns.len());
                    self.conns.push(ConnInst {
                        path: p,
                        class: cm.entry.full.clone(),
                        members: members.clone(),
                        top: lv.top,
                        span,
                    });
                }
            }
            Kind::Inlined(sm) => {
                for k in 0..n {
                    let mut mods = Vec::new();
                    for md in &c.mods {
                        match self.rename(el, lv, &md.value) {
                            Ok(v) => {
                                let v = self.element_of(el, v, k, size, md.each);
                                mods.push((md.name.name.clone(), v, md.name.span));
                            }
                            Err(d) => self.report(el, d),
                        }
                    }
                    let p = format!("{}.", path(k));
                    self.level(el, &sm, &p, &mods, span, false, depth + 1, instances);
                }
            }
        }
    }

    /// The part of a modifier value for element `k` of an array of `n` components:
    /// without `each`, a vector of `n` values is split.
    fn element_of(
        &mut self,
        el: &Elaborator,
        v: Expr,
        k: usize,
        size: Option<usize>,
        each: bool,
    ) -> Expr {
        let Some(n) = size.filter(|_| !each) else {
            return v;
        };
        let is_vector = match eval(&v, &mut self.scope, &el.sm) {
            Ok(Value {
                v: Val::Vector(x), ..
            }) => x.len() == n,
            Ok(Value {
                v: Val::Matrix(x), ..
            }) => x.len() == n,
            _ => false,
        };
        if !is_vector {
            return v;
        }
        let span = v.span;
        Expr {
            kind: ExprKind::Index(Box::new(v), vec![num((k + 1) as f64, span)]),
            span,
        }
    }

    /// The members of a connector class (its variables and inputs/outputs).
    fn members(&mut self, el: &mut Elaborator, cm: &Merged) -> Option<Vec<Member>> {
        let mut out = Vec::new();
        for (e, _) in &cm.elements {
            let (name, dims, attrs, flow, dir) = match e {
                Element::Variable(v) => (&v.name, &v.dims, &v.attrs, v.flow, v.dir),
                Element::Io(io) => (&io.name, &io.dims, &io.attrs, false, Some(io.dir)),
                other => {
                    self.fail(
                        el,
                        element_span(other),
                        "a connector holds variables only (`Real v;`, `flow Real i;`, `input Real u;`)",
                        None,
                    );
                    return None;
                }
            };
            let size = match dims.as_slice() {
                [] => None,
                [d] => {
                    let lv = Level {
                        prefix: String::new(),
                        names: HashMap::new(),
                        span: d.span,
                        top: false,
                    };
                    Some(self.int_value(el, &lv, d, "an array size")? as usize)
                }
                [_, d, ..] => {
                    self.fail(
                        el,
                        d.span,
                        "only one-dimensional arrays are supported",
                        None,
                    );
                    return None;
                }
            };
            let unit = attrs
                .iter()
                .find(|a| a.name.name == "unit")
                .and_then(|a| match &a.value.kind {
                    ExprKind::Str(s) => Some(s.clone()),
                    _ => None,
                })
                .unwrap_or_default();
            out.push(Member {
                name: name.name.clone(),
                size,
                flow,
                dir,
                unit,
            });
        }
        Some(out)
    }
}

#[path = "connect_equations.rs"]
mod equations;
