//! From the flat IR to the expression graph: each equation becomes one residual node
//! `lhs − rhs`, each variable gets its role (input, state, discrete, algebraic), each
//! relation outside `noEvent`/`smooth` becomes a held relation with a zero crossing,
//! and every index is checked (a bad id is an error, never a panic).

use crate::dag::{Dag, NodeId, Op, RelKind};
use crate::flat::{
    BinOp, Causality, Expr, FlatModel, Function, Origin, ScalarType, Variability, WhenAction,
};
use crate::CompileError;

/// What determines a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Given from outside: flat input element `k`.
    Input(u32),
    /// A continuous state (its derivative appears): block state `k`.
    State(u32),
    /// Assigned in a `when` clause, held otherwise: discrete state `k`.
    Discrete(u32),
    /// A discrete-time variable (an `Integer`, a `Boolean`, a `discrete Real`) that an
    /// equation outside `when` determines: an unknown like an algebraic variable, whose
    /// value before the current event (`pre()`) is kept in discrete state `k`.
    Defined(u32),
    /// Determined by the equations at every instant.
    Algebraic,
}

/// A relation that generates events: its crossing function is `a − b`.
#[derive(Clone, Copy, Debug)]
pub struct Relation {
    pub a: NodeId,
    pub b: NodeId,
    pub kind: RelKind,
    pub origin: Origin,
}

/// `sample(start, interval)`: both evaluated once per instance.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub start: NodeId,
    pub interval: NodeId,
    pub origin: Origin,
}

/// A lowered `when` action.
#[derive(Clone, Debug)]
pub enum Action {
    Assign {
        var: u32,
        value: NodeId,
    },
    Reinit {
        var: u32,
        value: NodeId,
    },
    Terminate {
        message: String,
        origin: Origin,
    },
    Assert {
        condition: NodeId,
        message: String,
        origin: Origin,
    },
}

#[derive(Clone, Debug)]
pub struct Branch {
    pub condition: NodeId,
    pub actions: Vec<Action>,
    /// The relations the condition reads (the crossings that may fire it).
    pub relations: Vec<u32>,
    /// Where the condition is written.
    pub origin: Origin,
    /// Whether the condition reads a discrete variable (which an event iteration may
    /// change at any crossing).
    pub reads_discrete: bool,
}

/// The model as graph nodes.
pub struct Lowered {
    pub dag: Dag,
    pub roles: Vec<Role>,
    /// The states, discrete variables (assigned and defined) and inputs in block order.
    pub states: Vec<u32>,
    pub discretes: Vec<u32>,
    pub inputs: Vec<u32>,
    pub residuals: Vec<NodeId>,
    pub initial_residuals: Vec<NodeId>,
    pub relations: Vec<Relation>,
    pub samples: Vec<Sample>,
    /// `when` clauses, each a list of branches.
    pub whens: Vec<Vec<Branch>>,
}

struct Lowerer<'m> {
    m: &'m FlatModel,
    dag: Dag,
    relations: Vec<Relation>,
    samples: Vec<Sample>,
    errors: Vec<CompileError>,
    roles: Vec<Role>,
    /// Each relation's index by its operands and kind.
    relation_index: std::collections::HashMap<(NodeId, NodeId, u32), u32>,
    /// The relations read since the last [`Lowerer::branch`] began.
    touched: Vec<u32>,
    /// Per graph node, once known: whether its value changes only at events.
    discrete_valued: Vec<Option<bool>>,
}

/// Lowers `m`; every error is collected.
pub fn lower(m: &FlatModel) -> Result<Lowered, Vec<CompileError>> {
    let mut errors = Vec::new();
    let roles = assign_roles(m, &mut errors);
    let mut lw = Lowerer {
        m,
        dag: Dag::new(),
        relations: Vec::new(),
        samples: Vec::new(),
        errors,
        roles,
        relation_index: Default::default(),
        touched: Vec::new(),
        discrete_valued: Vec::new(),
    };
    let residuals = lw.residuals(&m.equations);
    let initial_residuals = lw.residuals(&m.initial_equations);
    let whens = m
        .when_clauses
        .iter()
        .map(|w| w.branches.iter().map(|b| lw.branch(b)).collect())
        .collect();
    let Lowerer {
        dag,
        relations,
        samples,
        errors,
        roles,
        ..
    } = lw;
    if !errors.is_empty() {
        return Err(errors);
    }
    let pick = |f: fn(Role) -> bool| {
        (0..roles.len() as u32)
            .filter(|&v| f(roles[v as usize]))
            .collect::<Vec<_>>()
    };
    let mut states = pick(|r| matches!(r, Role::State(_)));
    states.sort_by_key(|&v| match roles[v as usize] {
        Role::State(k) => k,
        _ => 0,
    });
    let mut discretes = pick(|r| matches!(r, Role::Discrete(_) | Role::Defined(_)));
    discretes.sort_by_key(|&v| match roles[v as usize] {
        Role::Discrete(k) | Role::Defined(k) => k,
        _ => 0,
    });
    let mut inputs = pick(|r| matches!(r, Role::Input(_)));
    inputs.sort_by_key(|&v| match roles[v as usize] {
        Role::Input(k) => k,
        _ => 0,
    });
    Ok(Lowered {
        dag,
        roles,
        states,
        discretes,
        inputs,
        residuals,
        initial_residuals,
        relations,
        samples,
        whens,
    })
}

/// Roles from causality, variability, the input ports' order and the `der()` calls.
fn assign_roles(m: &FlatModel, errors: &mut Vec<CompileError>) -> Vec<Role> {
    let n = m.variables.len();
    let mut roles = vec![Role::Algebraic; n];
    let mut flat = 0u32;
    for port in &m.inputs {
        for &v in &port.elements {
            match m.variables.get(v.0 as usize) {
                Some(var) if var.causality == Causality::Input => {
                    roles[v.0 as usize] = Role::Input(flat);
                    flat += 1;
                }
                Some(var) => errors.push(CompileError::new(
                    format!(
                        "input port `{}` lists `{}`, which is not an input",
                        port.name, var.name
                    ),
                    vec![port.origin, var.origin],
                )),
                None => errors.push(bad_id(port.origin)),
            }
        }
    }
    for (i, var) in m.variables.iter().enumerate() {
        if var.causality == Causality::Input && !matches!(roles[i], Role::Input(_)) {
            errors.push(CompileError::new(
                format!("input `{}` belongs to no input port", var.name),
                vec![var.origin],
            ));
        }
    }
    let mut derived = vec![false; n];
    for eq in m.equations.iter().chain(&m.initial_equations) {
        for e in [&eq.lhs, &eq.rhs] {
            visit(e, &mut |x| {
                if let Expr::Der(v) = x {
                    if let Some(d) = derived.get_mut(v.0 as usize) {
                        *d = true;
                    }
                }
            });
        }
    }
    let assigned = when_assigned(m, errors);
    let (mut ns, mut nd) = (0, 0);
    for (i, var) in m.variables.iter().enumerate() {
        if matches!(roles[i], Role::Input(_)) {
            if derived[i] {
                errors.push(CompileError::new(
                    format!("der({}) of an input is not supported", var.name),
                    vec![var.origin],
                ));
            }
            continue;
        }
        // Modelica 3.6, 3.8.4: a variable assigned in a when-clause is discrete-time;
        // so is every Integer and Boolean, and a Real declared `discrete`
        let discrete_time = var.variability == Variability::Discrete || var.ty != ScalarType::Real;
        if assigned[i] || discrete_time {
            if derived[i] {
                errors.push(CompileError::new(
                    format!("der({}) of a discrete variable", var.name),
                    vec![var.origin],
                ));
            }
            roles[i] = if assigned[i] {
                Role::Discrete(nd)
            } else {
                Role::Defined(nd)
            };
            nd += 1;
        } else if derived[i] {
            roles[i] = Role::State(ns);
            ns += 1;
        }
    }
    roles
}

/// Per variable: whether a `when` clause assigns it. Modelica 3.6, 8.3.5: one
/// when-clause assigns a variable, once per branch (its `elsewhen` branches may each
/// assign it); any other assignment is an error at both places.
fn when_assigned(m: &FlatModel, errors: &mut Vec<CompileError>) -> Vec<bool> {
    // per variable: the clause and the place of its first assignment
    let mut owner: Vec<Option<(usize, Origin)>> = vec![None; m.variables.len()];
    for (clause, w) in m.when_clauses.iter().enumerate() {
        for b in &w.branches {
            let mut in_branch: Vec<(u32, Origin)> = Vec::new();
            for a in &b.actions {
                let WhenAction::Assign { var, origin, .. } = a else {
                    continue;
                };
                let Some(slot) = owner.get_mut(var.0 as usize) else {
                    continue;
                };
                let name = &m.variables[var.0 as usize].name;
                let here = in_branch.iter().find(|(v, _)| *v == var.0).map(|&(_, o)| o);
                let conflict = match (here, *slot) {
                    (Some(earlier), _) => Some((
                        format!("`{name}` is assigned twice in one when-branch"),
                        earlier,
                    )),
                    (None, Some((c, earlier))) if c != clause => Some((
                        format!(
                            "`{name}` is assigned in two when-clauses; a variable belongs to \
                             one (give the other conditions as `elsewhen` branches of it)"
                        ),
                        earlier,
                    )),
                    _ => None,
                };
                match conflict {
                    Some((message, earlier)) => {
                        errors.push(CompileError::new(message, vec![*origin, earlier]))
                    }
                    None => *slot = Some((clause, *origin)),
                }
                in_branch.push((var.0, *origin));
            }
        }
    }
    owner.iter().map(Option::is_some).collect()
}

fn bad_id(origin: Origin) -> CompileError {
    CompileError::new(
        "reference to a variable or parameter that does not exist",
        vec![origin],
    )
}

/// Calls `f` on every subexpression of `e` (iteratively).
pub fn visit(e: &Expr, f: &mut dyn FnMut(&Expr)) {
    let mut stack = vec![e];
    while let Some(e) = stack.pop() {
        f(e);
        stack.extend(children(e).iter());
    }
}

impl Lowerer<'_> {
    fn residuals(&mut self, eqs: &[crate::flat::Equation]) -> Vec<NodeId> {
        eqs.iter()
            .map(|eq| {
                let l = self.expr(&eq.lhs, eq.origin);
                let r = self.expr(&eq.rhs, eq.origin);
                self.dag.sub(l, r)
            })
            .collect()
    }

    fn branch(&mut self, b: &crate::flat::WhenBranch) -> Branch {
        self.touched.clear();
        let condition = self.expr(&b.condition, b.origin);
        let mut relations = std::mem::take(&mut self.touched);
        relations.sort_unstable();
        relations.dedup();
        let actions = b.actions.iter().map(|a| self.action(a)).collect();
        let mut reads_discrete = false;
        visit(&b.condition, &mut |e| {
            if let Expr::Var(v) | Expr::Pre(v) = e {
                let role = self.roles.get(v.0 as usize);
                reads_discrete |= matches!(role, Some(Role::Discrete(_) | Role::Defined(_)));
            }
        });
        Branch {
            condition,
            actions,
            relations,
            origin: b.origin,
            reads_discrete,
        }
    }

    fn action(&mut self, a: &WhenAction) -> Action {
        match a {
            WhenAction::Assign { var, value, origin } => {
                let value = self.expr(value, *origin);
                if !matches!(self.role(var.0, *origin), Some(Role::Discrete(_))) {
                    self.fail_var(
                        var.0,
                        *origin,
                        "is assigned in a `when` clause but is not discrete",
                    );
                }
                Action::Assign { var: var.0, value }
            }
            WhenAction::Reinit { var, value, origin } => {
                let value = self.expr(value, *origin);
                if !matches!(self.role(var.0, *origin), Some(Role::State(_))) {
                    self.fail_var(
                        var.0,
                        *origin,
                        "is reinitialised but is not a state (no der() of it)",
                    );
                }
                Action::Reinit { var: var.0, value }
            }
            WhenAction::Terminate { message, origin } => Action::Terminate {
                message: message.clone(),
                origin: *origin,
            },
            WhenAction::Assert {
                condition,
                message,
                origin,
            } => {
                let condition = self.expr(condition, *origin);
                Action::Assert {
                    condition,
                    message: message.clone(),
                    origin: *origin,
                }
            }
        }
    }

    fn role(&mut self, v: u32, origin: Origin) -> Option<Role> {
        let r = self.roles.get(v as usize).copied();
        if r.is_none() {
            self.errors.push(bad_id(origin));
        }
        r
    }

    fn fail_var(&mut self, v: u32, origin: Origin, what: &str) {
        if let Some(var) = self.m.variables.get(v as usize) {
            self.errors.push(CompileError::new(
                format!("`{}` {what}", var.name),
                vec![origin, var.origin],
            ));
        }
    }

    /// An expression as a node. Events are generated outside `noEvent`/`smooth`.
    fn expr(&mut self, e: &Expr, origin: Origin) -> NodeId {
        self.expr_in(e, origin, true)
    }

    fn expr_in(&mut self, e: &Expr, origin: Origin, events: bool) -> NodeId {
        // deep expressions (long sums) are lowered with an explicit stack
        let mut stack: Vec<(&Expr, bool, bool)> = vec![(e, events, false)];
        let mut out: Vec<NodeId> = Vec::new();
        while let Some((e, ev, done)) = stack.pop() {
            let kids = children(e);
            if !done {
                stack.push((e, ev, true));
                let inner = ev && !matches!(e, Expr::NoEvent(_) | Expr::Smooth(..));
                // pushed in reverse so that they are finished in order
                stack.extend(kids.iter().rev().map(|c| (c, inner, false)));
                continue;
            }
            let args: Vec<NodeId> = out.split_off(out.len() - kids.len());
            let id = self.node(e, &args, ev, origin);
            out.push(id);
        }
        out.pop().unwrap_or(0)
    }

    fn node(&mut self, e: &Expr, a: &[NodeId], events: bool, origin: Origin) -> NodeId {
        let d = &mut self.dag;
        match e {
            Expr::Const(v) => d.constant(*v),
            Expr::Param(p) => {
                if (p.0 as usize) < self.m.parameters.len() {
                    d.leaf(Op::Param, p.0 as u64)
                } else {
                    self.errors.push(bad_id(origin));
                    d.constant(0.0)
                }
            }
            Expr::Var(v) | Expr::Der(v) | Expr::Pre(v) => {
                let Some(role) = self.roles.get(v.0 as usize).copied() else {
                    self.errors.push(bad_id(origin));
                    return self.dag.constant(0.0);
                };
                match e {
                    Expr::Der(_) => self.dag.leaf(Op::Der, v.0 as u64),
                    // pre() of a continuous variable is its value
                    Expr::Pre(_) if matches!(role, Role::Discrete(_) | Role::Defined(_)) => {
                        self.dag.leaf(Op::Pre, v.0 as u64)
                    }
                    _ => self.dag.var(v.0),
                }
            }
            Expr::Time => d.leaf(Op::Time, 0),
            Expr::Initial => d.leaf(Op::Initial, 0),
            Expr::Neg(_) => d.neg(a[0]),
            Expr::Not(_) => d.op(Op::Not, a),
            Expr::NoEvent(_) | Expr::Smooth(..) => a[0],
            Expr::If(..) => d.op(Op::If, a),
            Expr::Sample(..) => {
                let k = self.samples.len() as u64;
                self.samples.push(Sample {
                    start: a[0],
                    interval: a[1],
                    origin,
                });
                self.dag.leaf(Op::Sample, k)
            }
            Expr::Call(f, args) => {
                let (op, n) = function_op(*f);
                if args.len() != n {
                    self.errors.push(CompileError::new(
                        format!("{f:?} takes {n} argument(s), {} given", args.len()),
                        vec![origin],
                    ));
                    return self.dag.constant(0.0);
                }
                self.dag.op(op, a)
            }
            Expr::Binary(op, _, _) => {
                let kind = match op {
                    BinOp::Lt => Some(RelKind::Lt),
                    BinOp::Le => Some(RelKind::Le),
                    BinOp::Gt => Some(RelKind::Gt),
                    BinOp::Ge => Some(RelKind::Ge),
                    _ => None,
                };
                match kind {
                    Some(kind) if events && !self.discrete_operands(a) => {
                        let k = self.relation(a[0], a[1], kind, origin);
                        self.dag.held(k, kind, a[0], a[1])
                    }
                    _ => self.dag.op(binary_op(*op), a),
                }
            }
        }
    }

    /// The index of relation `a kind b`: one held value however often it is written
    /// (`impact = h <= 0` and `when h <= 0` cross together and must agree).
    fn relation(&mut self, a: NodeId, b: NodeId, kind: RelKind, origin: Origin) -> u32 {
        let next = self.relations.len() as u32;
        let k = *self
            .relation_index
            .entry((a, b, kind as u32))
            .or_insert(next);
        if k == next {
            self.relations.push(Relation { a, b, kind, origin });
        }
        self.touched.push(k);
        k
    }

    /// Both operands change only at events (parameters, discrete variables, `pre()`,
    /// held relations): such a relation is compared directly — Modelica 3.6, 8.5
    /// generates no crossing function for it, and the event iteration sees it change
    /// with the discrete variables it reads.
    fn discrete_operands(&mut self, a: &[NodeId]) -> bool {
        a.iter().all(|&x| self.is_discrete_valued(x))
    }

    /// Whether node `root` changes only at events; memoised, walked with an explicit
    /// stack (operands have smaller ids than their users).
    fn is_discrete_valued(&mut self, root: NodeId) -> bool {
        if self.discrete_valued.len() < self.dag.len() {
            self.discrete_valued.resize(self.dag.len(), None);
        }
        let mut stack = vec![root];
        while let Some(&id) = stack.last() {
            if self.discrete_valued[id as usize].is_some() {
                stack.pop();
                continue;
            }
            let n = self.dag.node(id);
            let value = match n.op {
                Op::Const | Op::Param | Op::Pre | Op::Held | Op::Sample | Op::Initial => Some(true),
                Op::Time | Op::Der => Some(false),
                Op::Var => Some(matches!(
                    self.roles.get(n.aux as usize),
                    Some(Role::Discrete(_) | Role::Defined(_))
                )),
                op => {
                    let args = &n.args[..op.arity()];
                    let pending: Vec<NodeId> = args
                        .iter()
                        .copied()
                        .filter(|&k| self.discrete_valued[k as usize].is_none())
                        .collect();
                    if pending.is_empty() {
                        Some(
                            args.iter()
                                .all(|&k| self.discrete_valued[k as usize] == Some(true)),
                        )
                    } else {
                        stack.extend(pending);
                        None
                    }
                }
            };
            if let Some(v) = value {
                self.discrete_valued[id as usize] = Some(v);
                stack.pop();
            }
        }
        self.discrete_valued[root as usize] == Some(true)
    }
}

/// The operands of an expression, in order (no allocation: lowering visits every
/// node of a model of 10⁶ equations).
fn children(e: &Expr) -> Children<'_> {
    let mut c = Children {
        items: [None; 3],
        rest: &[],
    };
    match e {
        Expr::Neg(a) | Expr::Not(a) | Expr::NoEvent(a) | Expr::Smooth(_, a) => c.items[0] = Some(a),
        Expr::Binary(_, a, b) | Expr::Sample(a, b) => c.items = [Some(a), Some(b), None],
        Expr::Call(_, args) => c.rest = args,
        Expr::If(x, a, b) => c.items = [Some(x), Some(a), Some(b)],
        _ => {}
    }
    c
}

struct Children<'e> {
    items: [Option<&'e Expr>; 3],
    rest: &'e [Expr],
}

impl<'e> Children<'e> {
    fn len(&self) -> usize {
        self.items.iter().flatten().count() + self.rest.len()
    }
    fn iter(&self) -> impl DoubleEndedIterator<Item = &'e Expr> + '_ {
        self.items.iter().flatten().copied().chain(self.rest.iter())
    }
}

pub(crate) fn binary_op(op: BinOp) -> Op {
    match op {
        BinOp::Add => Op::Add,
        BinOp::Sub => Op::Sub,
        BinOp::Mul => Op::Mul,
        BinOp::Div => Op::Div,
        BinOp::Pow => Op::Pow,
        BinOp::Lt => Op::Lt,
        BinOp::Le => Op::Le,
        BinOp::Gt => Op::Gt,
        BinOp::Ge => Op::Ge,
        BinOp::Eq => Op::Eq,
        BinOp::Ne => Op::Ne,
        BinOp::And => Op::And,
        BinOp::Or => Op::Or,
    }
}

pub(crate) fn function_op(f: Function) -> (Op, usize) {
    use Function as F;
    match f {
        F::Sin => (Op::Sin, 1),
        F::Cos => (Op::Cos, 1),
        F::Tan => (Op::Tan, 1),
        F::Asin => (Op::Asin, 1),
        F::Acos => (Op::Acos, 1),
        F::Atan => (Op::Atan, 1),
        F::Atan2 => (Op::Atan2, 2),
        F::Sinh => (Op::Sinh, 1),
        F::Cosh => (Op::Cosh, 1),
        F::Tanh => (Op::Tanh, 1),
        F::Exp => (Op::Exp, 1),
        F::Log => (Op::Log, 1),
        F::Log10 => (Op::Log10, 1),
        F::Sqrt => (Op::Sqrt, 1),
        F::Abs => (Op::Abs, 1),
        F::Sign => (Op::Sign, 1),
        F::Min => (Op::Min, 2),
        F::Max => (Op::Max, 2),
        F::Floor => (Op::Floor, 1),
        F::Ceil => (Op::Ceil, 1),
        F::Integer => (Op::Integer, 1),
        F::Mod => (Op::Mod, 2),
        F::Rem => (Op::Rem, 2),
        F::Div => (Op::IntDiv, 2),
    }
}
