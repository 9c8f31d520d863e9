//! Evaluation of expressions at one sweep point, with dimensional analysis.
//!
//! Evaluation is lazy and memoised: `let`s, the scales (`d_l`, `t_c` …) and the particle and
//! material keys they need are nodes computed on first use, so `diameter = d_l / 7` works in
//! any order, and a node met again while it is being computed is a cycle.

//!
//! Functions and model values are in [`super::call`], arithmetic in [`super::arith`].

use super::program::{FileId, Program};
use super::registry::{self, Kind};
use super::syntax::*;
use super::value::Value;
use crate::diag::{Diagnostics, did_you_mean};
use crate::physics::params::PairConstants;
use crate::scene::{Particle, Scales};
use crate::units::{self, Dim, Quantity};
use std::collections::HashMap;

/// A lazily computed value.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum Node {
    Let(usize),
    Sweep(usize),
    Scale(&'static str),
    /// A key of a particle block.
    ParticleKey(String, &'static str),
    /// A key of a material block.
    MaterialKey(String, &'static str),
}

impl Node {
    fn label(&self) -> String {
        match self {
            Node::Let(_) | Node::Sweep(_) => String::new(),
            Node::Scale(s) => format!("`{s}`"),
            Node::ParticleKey(p, k) => format!("`{k}` of particle `{p}`"),
            Node::MaterialKey(m, k) => format!("`{k}` of material `{m}`"),
        }
    }
}

/// Default gravity, docs/physics.md §1.
pub const STANDARD_GRAVITY: f64 = 9.8;

/// Evaluates expressions at one sweep point. `choice[s]` is the element of sweep `s`.
pub struct Evaluator<'a> {
    prog: &'a Program,
    choice: &'a [usize],
    /// Swept let → (sweep, component of a zipped tuple).
    swept: HashMap<&'a str, (usize, Option<usize>)>,
    memo: HashMap<Node, Option<Value>>,
    stack: Vec<(Node, String)>,
    /// How many times a swept variable's value was computed (see [`Evaluator::sweep_list`]).
    swept_reads: usize,
    /// List elements computed so far (see [`MAX_ELEMENTS_PER_POINT`]).
    elements: usize,
    /// Nesting of [`Evaluator::eval`] calls now (through `let`s, scales and expressions).
    depth: usize,
    /// Deepest nesting reached so far inside the node being computed.
    deepest: usize,
    /// Nesting a computed node needed below itself: a memoised node met again counts it,
    /// so that a chain of `let`s hits [`MAX_EVAL_DEPTH`] at the same length whatever the
    /// order it is declared in (evaluated in declaration order, a forward chain would
    /// otherwise be read one memoised link at a time and never reach the limit).
    heights: HashMap<Node, usize>,
    /// Evaluated lists of sweeps that depend on no swept variable, shared by every point
    /// (`None` for the others): a point reads its element without re-evaluating the list.
    shared: &'a [Option<Vec<Value>>],
    pub diags: &'a mut Diagnostics,
}

/// Deepest evaluation: expression levels plus `let`s and scales used through each other
/// (`let a1 = a2`, `let a2 = a3` …): evaluation recurses once per level, so checking runs on
/// a thread with a large stack ([`crate::dsl::CHECK_STACK_BYTES`]); `tests/it/input_limits.rs`
/// evaluates a chain just inside this bound.
pub const MAX_EVAL_DEPTH: usize = 2000;

/// Longest list `linspace`/`logspace` build, and the most list elements one sweep point may
/// compute in all: bounds the time and memory of checking (a list element is 40 bytes).
pub const MAX_LIST_LEN: usize = 1_000_000;
pub const MAX_ELEMENTS_PER_POINT: usize = 10_000_000;

impl<'a> Evaluator<'a> {
    /// `choice` empty: every `let` takes its own value (used to count sweep elements).
    pub fn new(prog: &'a Program, choice: &'a [usize], diags: &'a mut Diagnostics) -> Self {
        let mut swept = HashMap::new();
        if !choice.is_empty() {
            for (s, sw) in prog.sweeps.iter().enumerate() {
                for (j, n) in sw.names.iter().enumerate() {
                    swept.insert(n.name.as_str(), (s, sw.zipped.then_some(j)));
                }
            }
        }
        Evaluator {
            prog,
            choice,
            swept,
            memo: HashMap::new(),
            stack: Vec::new(),
            swept_reads: 0,
            elements: 0,
            depth: 0,
            deepest: 0,
            heights: HashMap::new(),
            shared: &[],
            diags,
        }
    }

    /// Reads the sweeps in `shared` (see [`Evaluator::sweep_list`]) instead of evaluating them.
    pub fn with_shared(mut self, shared: &'a [Option<Vec<Value>>]) -> Self {
        self.shared = shared;
        self
    }

    /// Gives the scales their values instead of computing them from particles (a registry
    /// default evaluated for a scene that is already resolved, see [`super::defaults`]).
    pub fn with_scales(mut self, scales: &Scales) -> Self {
        let known = [
            ("d_l", scales.d_l, units::LENGTH),
            ("d_f", scales.d_f, units::LENGTH),
            ("g", scales.g, units::ACCELERATION),
            ("t_g", scales.t_g, units::TIME),
            ("v_g", scales.v_g, units::VELOCITY),
            ("t_c", scales.t_c, units::TIME),
        ];
        for (name, value, dim) in known {
            let q = Value::Quantity(Quantity::new(value, dim));
            self.memo.insert(Node::Scale(name), Some(q));
        }
        self
    }

    /// The value of sweep `s`'s list expression at this point, and whether it read any swept
    /// variable (if not, it is the same at every point and can be shared).
    pub fn sweep_list(&mut self, s: usize) -> (Option<Value>, bool) {
        let before = self.swept_reads;
        let sw = &self.prog.sweeps[s];
        let v = self.eval(&sw.value, 0);
        (v, self.swept_reads != before)
    }

    pub fn error(&mut self, file: FileId, span: Span, msg: impl Into<String>) {
        let f = self.prog.files[file].clone();
        self.diags.error(&f, span, msg);
    }
    pub fn error_with(
        &mut self,
        file: FileId,
        span: Span,
        msg: impl Into<String>,
        hints: Vec<String>,
    ) {
        let f = self.prog.files[file].clone();
        self.diags.error_with(&f, span, msg, hints);
    }

    /// Value of `let` number `i` at this point.
    pub fn let_value(&mut self, i: usize) -> Option<Value> {
        let span = self.prog.lets[i].name.span.clone();
        self.node(Node::Let(i), span, 0)
    }

    /// A scale (`d_l`, `d_f`, `g`, `t_g`, `v_g`, `t_c`), SI.
    pub fn scale(&mut self, name: &'static str, span: Span, file: FileId) -> Option<f64> {
        match self.node(Node::Scale(name), span, file)? {
            Value::Quantity(q) => Some(q.value),
            _ => None,
        }
    }

    /// A resolved particle (diameter, material values), `None` if anything is missing or wrong.
    pub fn particle(&mut self, name: &str) -> Option<Particle> {
        let def = self.prog.particle(name)?;
        let material = match &def.get("material")?.value.kind {
            ExprKind::Name(m) => m.clone(),
            _ => return None,
        };
        let diameter = self.checked_key(Node::ParticleKey(name.into(), "diameter"));
        let density = self.checked_key(Node::MaterialKey(material.clone(), "density"));
        let young = self.checked_key(Node::MaterialKey(material.clone(), "young"));
        let poisson = self.checked_key(Node::MaterialKey(material.clone(), "poisson"));
        Some(Particle {
            name: name.into(),
            material,
            diameter: diameter?,
            density: density?,
            young: young?,
            poisson: poisson?,
        })
    }

    /// Evaluates a particle or material key and checks it against the registry.
    fn checked_key(&mut self, node: Node) -> Option<f64> {
        let (block, name, key) = match &node {
            Node::ParticleKey(p, k) => ("particle", self.prog.particle(p), *k),
            Node::MaterialKey(m, k) => ("material", self.prog.material(m), *k),
            _ => unreachable!(),
        };
        let setting = name?.get(key)?.clone();
        let spec = registry::block(block)
            .and_then(|b| b.key(key))
            .expect("registry key");
        let v = self.node(node, setting.value.span.clone(), 0)?;
        self.expect_scalar(spec, &v, setting.value.span.clone(), 0)
    }

    /// Checks that `v` is one quantity of `key`'s dimension, in its range.
    pub fn expect_scalar(
        &mut self,
        key: &registry::Key,
        v: &Value,
        span: Span,
        file: FileId,
    ) -> Option<f64> {
        let Kind::Quantity(dim) = key.kind else {
            unreachable!("scalar key")
        };
        let q = self.expect_dim(key.name, dim, v, span.clone(), file)?;
        self.expect_range(key, q, span, file)
    }

    pub fn expect_dim(
        &mut self,
        what: &str,
        dim: Dim,
        v: &Value,
        span: Span,
        file: FileId,
    ) -> Option<f64> {
        match v {
            Value::Quantity(q) if q.dim == dim => Some(q.value),
            other => {
                self.error(
                    file,
                    span,
                    format!(
                        "expected {} for `{what}`, found {}",
                        dim.describe(),
                        other.describe()
                    ),
                );
                None
            }
        }
    }

    /// Checks `x` against `key`'s range. The one place a user's number meets its physical
    /// range: the message names the key, the value in SI and the valid range.
    pub fn expect_range(
        &mut self,
        key: &registry::Key,
        x: f64,
        span: Span,
        file: FileId,
    ) -> Option<f64> {
        if key.range.contains(x) {
            Some(x)
        } else {
            let unit = key.unit();
            let found = registry::number_text(x);
            let found = if unit.is_empty() {
                found
            } else {
                format!("{found} {unit}")
            };
            self.error(
                file,
                span,
                format!(
                    "`{}` must satisfy {}, found {found}",
                    key.name,
                    key.range_text()
                ),
            );
            None
        }
    }

    fn node(&mut self, node: Node, use_span: Span, use_file: FileId) -> Option<Value> {
        if let Some(v) = self.memo.get(&node) {
            let v = v.clone();
            let reach = self.depth + self.heights.get(&node).copied().unwrap_or(0);
            if reach > MAX_EVAL_DEPTH {
                self.too_deep(use_file, use_span);
                return None;
            }
            self.deepest = self.deepest.max(reach);
            return v;
        }
        if let Some(pos) = self.stack.iter().position(|(n, _)| *n == node) {
            let mut chain: Vec<String> = self.stack[pos..].iter().map(|(_, l)| l.clone()).collect();
            chain.push(self.stack[pos].1.clone());
            self.error(use_file, use_span, format!("cycle: {}", chain.join(" → ")));
            self.memo.insert(node, None);
            return None;
        }
        let label = match &node {
            Node::Let(i) => format!("`{}`", self.prog.lets[*i].name.name),
            Node::Sweep(s) => format!("`{}`", self.prog.sweeps[*s].names[0].name),
            n => n.label(),
        };
        self.stack.push((node.clone(), label));
        let outer = std::mem::replace(&mut self.deepest, self.depth);
        let v = self.compute(&node);
        self.heights
            .insert(node.clone(), self.deepest.saturating_sub(self.depth));
        self.deepest = self.deepest.max(outer);
        self.stack.pop();
        // A cycle may have stored `None` for this node meanwhile; keep the first verdict.
        self.memo.entry(node).or_insert(v).clone()
    }

    fn compute(&mut self, node: &Node) -> Option<Value> {
        let prog = self.prog;
        match node {
            Node::Let(i) => {
                let def = &prog.lets[*i];
                match self.swept.get(def.name.name.as_str()).copied() {
                    Some((s, component)) => {
                        self.swept_reads += 1;
                        self.swept_value(s, component)
                    }
                    None => self.eval(&def.value, def.file),
                }
            }
            Node::Sweep(s) => self.eval(&prog.sweeps[*s].value, 0),
            Node::Scale(name) => self.compute_scale(name).map(Value::Quantity),
            Node::ParticleKey(p, k) => {
                let s = prog.particle(p)?.get(k)?;
                self.eval(&s.value, 0)
            }
            Node::MaterialKey(m, k) => {
                let s = prog.material(m)?.get(k)?;
                self.eval(&s.value, 0)
            }
        }
    }

    /// Element `choice[s]` of sweep `s` (component `component` of a zipped tuple). A literal
    /// list is evaluated element by element, so elements may use the other swept values.
    fn swept_value(&mut self, s: usize, component: Option<usize>) -> Option<Value> {
        let sw = &self.prog.sweeps[s];
        let k = self.choice[s];
        let element = match &sw.value.kind {
            ExprKind::List(items) => {
                let item = &items[k];
                match (&item.kind, component) {
                    (ExprKind::Tuple(parts), Some(j)) if parts.len() == sw.names.len() => {
                        return self.eval(&parts[j], 0);
                    }
                    _ => self.eval(item, 0)?,
                }
            }
            _ => match self.shared.get(s) {
                Some(Some(items)) => items.get(k)?.clone(),
                _ => match self.node(Node::Sweep(s), sw.value.span.clone(), 0)? {
                    Value::List(items) => items.get(k)?.clone(),
                    _ => return None,
                },
            },
        };
        match component {
            None => Some(element),
            Some(j) => match element {
                Value::Tuple(parts) if parts.len() == sw.names.len() => Some(parts[j].clone()),
                _ => None, // reported when the sweep is counted
            },
        }
    }

    fn compute_scale(&mut self, name: &str) -> Option<Quantity> {
        let prog = self.prog;
        let q = |v, d| Some(Quantity::new(v, d));
        match name {
            "g" => match &prog.gravity {
                Some(e) => {
                    let v = self.eval(e, 0)?;
                    let key = &registry::TOP_LEVEL[2];
                    let g =
                        self.expect_dim("gravity", units::ACCELERATION, &v, e.span.clone(), 0)?;
                    q(
                        self.expect_range(key, g, e.span.clone(), 0)?,
                        units::ACCELERATION,
                    )
                }
                None => q(STANDARD_GRAVITY, units::ACCELERATION),
            },
            "d_l" | "d_f" => {
                let p = if name == "d_l" {
                    prog.large.clone()?
                } else {
                    prog.fine.clone()?
                };
                let d = self.checked_key(Node::ParticleKey(p, "diameter"))?;
                q(d, units::LENGTH)
            }
            "t_g" => {
                let (d, g) = self.dl_g()?;
                q((d / g).sqrt(), units::TIME)
            }
            "v_g" => {
                let (d, g) = self.dl_g()?;
                q((d * g).sqrt(), units::VELOCITY)
            }
            "t_c" => {
                let large = self.particle(&prog.large.clone()?)?;
                let fine = self.particle(&prog.fine.clone()?)?;
                let (d, g) = self.dl_g()?;
                let pc = PairConstants::new(&large, &fine);
                q(
                    pc.hertz_contact_time(pc.fine_mass, (g * d).sqrt()),
                    units::TIME,
                )
            }
            _ => None,
        }
    }

    fn dl_g(&mut self) -> Option<(f64, f64)> {
        let d = self.node(Node::Scale("d_l"), 0..0, 0);
        let g = self.node(Node::Scale("g"), 0..0, 0);
        match (d?, g?) {
            (Value::Quantity(d), Value::Quantity(g)) => Some((d.value, g.value)),
            _ => None,
        }
    }

    /// Evaluates an expression of source `file`.
    pub fn eval(&mut self, e: &Expr, file: FileId) -> Option<Value> {
        if self.depth >= MAX_EVAL_DEPTH {
            self.too_deep(file, e.span.clone());
            return None;
        }
        self.depth += 1;
        self.deepest = self.deepest.max(self.depth);
        let v = self.eval_inner(e, file);
        self.depth -= 1;
        v
    }

    fn too_deep(&mut self, file: FileId, span: Span) {
        self.error(
            file,
            span,
            format!(
                "evaluation nested more than {MAX_EVAL_DEPTH} levels deep (expressions and the `let`s they use); split the chain"
            ),
        );
    }

    /// Charges `n` list elements to this point's budget; an error (once) when it runs out.
    pub(super) fn spend(&mut self, n: usize, span: &Span, file: FileId) -> Option<()> {
        if self.elements > MAX_ELEMENTS_PER_POINT {
            return None;
        }
        self.elements = self.elements.saturating_add(n);
        if self.elements > MAX_ELEMENTS_PER_POINT {
            self.error(
                file,
                span.clone(),
                format!(
                    "this scenario computes more than {MAX_ELEMENTS_PER_POINT} list elements at one sweep point; use shorter lists"
                ),
            );
            return None;
        }
        Some(())
    }

    fn eval_inner(&mut self, e: &Expr, file: FileId) -> Option<Value> {
        match &e.kind {
            ExprKind::Number(x) if !x.is_finite() => {
                self.error(
                    file,
                    e.span.clone(),
                    "this number is beyond the range of 64-bit floats (|x| < 1.8e308); \
                     write it in a unit that keeps it small (`10 GPa`, not `1e400 mPa`)",
                );
                None
            }
            ExprKind::Number(x) => Some(Value::Quantity(Quantity::number(*x))),
            ExprKind::Str(s) => Some(Value::Text(s.clone())),
            ExprKind::Name(n) => self.name(n, e.span.clone(), file),
            ExprKind::List(items) => {
                self.spend(items.len(), &e.span, file)?;
                let vals: Vec<Option<Value>> = items.iter().map(|i| self.eval(i, file)).collect();
                vals.into_iter()
                    .collect::<Option<Vec<_>>>()
                    .map(Value::List)
            }
            ExprKind::Tuple(items) => {
                let vals: Vec<Option<Value>> = items.iter().map(|i| self.eval(i, file)).collect();
                vals.into_iter()
                    .collect::<Option<Vec<_>>>()
                    .map(Value::Tuple)
            }
            ExprKind::Neg(x) => {
                let v = self.eval(x, file)?;
                self.map_numbers(&v, e.span.clone(), file, &|q| {
                    Ok(Quantity::new(-q.value, q.dim))
                })
            }
            ExprKind::Binary { op, lhs, rhs } => {
                let (l, r) = (self.eval(lhs, file), self.eval(rhs, file));
                self.binary(*op, &l?, &r?, e.span.clone(), file)
            }
            ExprKind::Call { callee, args } => self.call(callee, args, e.span.clone(), file),
        }
    }

    fn name(&mut self, n: &str, span: Span, file: FileId) -> Option<Value> {
        if let Some(i) = self.prog.let_index(n) {
            return self.node(Node::Let(i), span, file);
        }
        if let Some((s, _)) = registry::SCALES.iter().find(|(s, _)| *s == n) {
            return self.node(Node::Scale(s), span, file);
        }
        match n {
            "true" => return Some(Value::Bool(true)),
            "false" => return Some(Value::Bool(false)),
            _ => {}
        }
        if let Some(m) = registry::model(n) {
            return self.model(m, &[], span, file);
        }
        if let Some(u) = units::unit(n) {
            return Some(Value::Quantity(Quantity::new(u.factor, u.dim)));
        }
        let mut candidates: Vec<&str> = self
            .prog
            .lets
            .iter()
            .map(|l| l.name.name.as_str())
            .collect();
        candidates.extend(registry::SCALES.iter().map(|(s, _)| *s));
        candidates.extend(registry::models().map(|m| m.name));
        candidates.extend(units::UNITS.iter().map(|u| u.symbol));
        let hints = did_you_mean(n, candidates).into_iter().collect();
        self.error_with(file, span, format!("undefined variable `{n}`"), hints);
        None
    }
}
