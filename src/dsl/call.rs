//! Calls: the functions `sqrt`, `linspace`, `logspace`, and model values such as
//! `dmt(bond = 8)`, whose arguments are checked against the registry.

use super::eval::{Evaluator, MAX_LIST_LEN};
use super::program::FileId;
use super::registry::{self, Kind};
use super::syntax::*;
use super::value::{ModelValue, Value};
use crate::diag::did_you_mean;
use crate::units::Quantity;

impl Evaluator<'_> {
    pub(super) fn call(
        &mut self,
        callee: &Ident,
        args: &[Arg],
        span: Span,
        file: FileId,
    ) -> Option<Value> {
        if let Some(m) = registry::model(&callee.name) {
            return self.model(m, args, span, file);
        }
        let Some((_, usage)) = registry::FUNCTIONS.iter().find(|(f, _)| *f == callee.name) else {
            let mut candidates: Vec<&str> = registry::FUNCTIONS.iter().map(|(f, _)| *f).collect();
            candidates.extend(registry::models().map(|m| m.name));
            let hints = did_you_mean(&callee.name, candidates).into_iter().collect();
            self.error_with(
                file,
                callee.span.clone(),
                format!("unknown function or model `{}`", callee.name),
                hints,
            );
            return None;
        };
        let arity = if callee.name == "sqrt" { 1 } else { 3 };
        if args.len() != arity || args.iter().any(|a| a.name.is_some()) {
            self.error_with(
                file,
                span,
                format!(
                    "`{}` takes {arity} positional argument{}",
                    callee.name,
                    if arity == 1 { "" } else { "s" }
                ),
                vec![format!("usage: {usage}")],
            );
            return None;
        }
        let vals: Vec<Option<Value>> = args.iter().map(|a| self.eval(&a.value, file)).collect();
        let vals: Vec<Value> = vals.into_iter().collect::<Option<_>>()?;
        if callee.name == "sqrt" {
            return self.map_numbers(&vals[0], span, file, &|q| match q.dim.sqrt() {
                Some(d) if q.value >= 0.0 => Ok(Quantity::new(q.value.sqrt(), d)),
                Some(_) => Err("square root of a negative number".into()),
                None => Err(format!(
                    "square root of {} has no dimension",
                    q.dim.describe()
                )),
            });
        }
        // linspace / logspace
        let scalar = |this: &mut Self, v: &Value, a: &Arg| match v {
            Value::Quantity(q) => Some(*q),
            other => {
                this.error(
                    file,
                    a.value.span.clone(),
                    format!("expected a number, found {}", other.describe()),
                );
                None
            }
        };
        let (a, b, n) = (
            scalar(self, &vals[0], &args[0]),
            scalar(self, &vals[1], &args[1]),
            scalar(self, &vals[2], &args[2]),
        );
        let (a, b, n) = (a?, b?, n?);
        if a.dim != b.dim {
            self.error(
                file,
                span,
                format!(
                    "`{}` ends differ in dimension: {} and {}",
                    callee.name,
                    a.dim.describe(),
                    b.dim.describe()
                ),
            );
            return None;
        }
        if !n.dim.is_dimensionless() || n.value.fract() != 0.0 || n.value < 2.0 {
            self.error(
                file,
                args[2].value.span.clone(),
                "the count must be a whole number ≥ 2",
            );
            return None;
        }
        if n.value > MAX_LIST_LEN as f64 {
            self.error_with(
                file,
                args[2].value.span.clone(),
                format!(
                    "`{}` of {} values: at most {MAX_LIST_LEN} are allowed",
                    callee.name, n.value
                ),
                vec![
                    "use fewer values; a sweep over more points would not fit a run either".into(),
                ],
            );
            return None;
        }
        let n = n.value as usize;
        self.spend(n, &span, file)?;
        let log = callee.name == "logspace";
        if log && (a.value <= 0.0 || b.value <= 0.0) {
            self.error(
                file,
                span,
                "`logspace` ends must be positive (they are the values, not exponents)",
            );
            return None;
        }
        let values = (0..n).map(|i| {
            let t = i as f64 / (n - 1) as f64;
            let x = if log {
                (a.value.ln() + t * (b.value.ln() - a.value.ln())).exp()
            } else {
                a.value + t * (b.value - a.value)
            };
            // Exact endpoints: logspace(0.01, 3, n) starts at 0.01 and ends at 3.
            let x = if i == 0 {
                a.value
            } else if i == n - 1 {
                b.value
            } else {
                x
            };
            Value::Quantity(Quantity::new(x, a.dim))
        });
        Some(Value::List(values.collect()))
    }

    /// Builds a model value, checking its arguments against the registry.
    pub(super) fn model(
        &mut self,
        m: &'static registry::Model,
        args: &[Arg],
        span: Span,
        file: FileId,
    ) -> Option<Value> {
        let mut ok = true;
        let mut out: Vec<(&'static str, Value)> = Vec::new();
        let positional = m.positional && args.iter().any(|a| a.name.is_none());
        for (i, a) in args.iter().enumerate() {
            let key = match &a.name {
                Some(n) => match m.param(&n.name) {
                    Some(k) => k,
                    None => {
                        let hints = did_you_mean(&n.name, m.params.iter().map(|k| k.name))
                            .into_iter()
                            .collect();
                        self.error_with(
                            file,
                            n.span.clone(),
                            format!("`{}` has no parameter `{}`", m.name, n.name),
                            hints,
                        );
                        ok = false;
                        continue;
                    }
                },
                None if m.positional && i < m.params.len() => &m.params[i],
                None => {
                    let names: Vec<String> = m
                        .params
                        .iter()
                        .map(|k| format!("`{} = …`", k.name))
                        .collect();
                    self.error_with(
                        file,
                        a.value.span.clone(),
                        format!("`{}` takes named parameters", m.name),
                        if names.is_empty() {
                            vec![]
                        } else {
                            vec![format!("write {}", names.join(" or "))]
                        },
                    );
                    ok = false;
                    continue;
                }
            };
            if out.iter().any(|(n, _)| *n == key.name) {
                self.error(
                    file,
                    a.value.span.clone(),
                    format!("parameter `{}` given twice", key.name),
                );
                ok = false;
                continue;
            }
            let Some(v) = self.eval(&a.value, file) else {
                ok = false;
                continue;
            };
            let checked = match key.kind {
                Kind::Quantity(_) => self
                    .expect_scalar(key, &v, a.value.span.clone(), file)
                    .is_some(),
                Kind::Bool => {
                    let b = matches!(v, Value::Bool(_));
                    if !b {
                        self.error(
                            file,
                            a.value.span.clone(),
                            format!(
                                "expected `true` or `false` for `{}`, found {}",
                                key.name,
                                v.describe()
                            ),
                        );
                    }
                    b
                }
                _ => true,
            };
            ok &= checked;
            out.push((key.name, v));
        }
        for k in m.params.iter().filter(|k| k.required) {
            if !out.iter().any(|(n, _)| *n == k.name) && ok {
                self.error_with(
                    file,
                    span.clone(),
                    format!("`{}` needs `{}`", m.name, k.name),
                    vec![format!("write `{}({} = …)`", m.name, k.name)],
                );
                ok = false;
            }
        }
        if !m.one_of.is_empty() && ok {
            let given = out.iter().filter(|(n, _)| m.one_of.contains(n)).count();
            if given != 1 {
                let choices: Vec<String> = m.one_of.iter().map(|n| format!("`{n}`")).collect();
                self.error(
                    file,
                    span,
                    format!("`{}` needs exactly one of {}", m.name, choices.join(", ")),
                );
                ok = false;
            }
        }
        ok.then_some({
            Value::Model(ModelValue {
                name: m.name,
                args: out,
                positional,
            })
        })
    }

    /// Applies `f` to every number of `v` (element-wise on lists).
    pub(super) fn map_numbers(
        &mut self,
        v: &Value,
        span: Span,
        file: FileId,
        f: &dyn Fn(Quantity) -> Result<Quantity, String>,
    ) -> Option<Value> {
        match v {
            Value::Quantity(q) => match f(*q) {
                Ok(q) => Some(Value::Quantity(q)),
                Err(msg) => {
                    self.error(file, span, msg);
                    None
                }
            },
            Value::List(items) => {
                self.spend(items.len(), &span, file)?;
                let mut out = Vec::with_capacity(items.len());
                for i in items {
                    out.push(self.map_numbers(i, span.clone(), file, f)?);
                }
                Some(Value::List(out))
            }
            other => {
                self.error(
                    file,
                    span,
                    format!("expected a number, found {}", other.describe()),
                );
                None
            }
        }
    }
}
