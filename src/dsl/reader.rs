//! Reading a block's (or a measurement's) keys as typed values at one sweep point, with
//! the registry's dimensions, ranges and defaults.

use super::eval::Evaluator;
use super::program::FileId;
use super::registry::{self, Describe, Kind};
use super::syntax::*;
use super::value::Value;
use crate::diag::did_you_mean;
use crate::scene::Export;
use crate::spec::args::{Arg, Args, PairScale};
use crate::units::DIMENSIONLESS;

/// Computed whole numbers must be below this, 2^53: from there on, f64 (53 significand
/// bits) no longer holds every whole number, so `2^53 + 1` would silently become `2^53`.
pub const MAX_EXACT_INTEGER: f64 = 9_007_199_254_740_992.0;

/// Evaluates a block key against its registry spec.
pub(super) fn value_of(
    ev: &mut Evaluator,
    spec: &registry::Key,
    s: Option<&Setting>,
    file: FileId,
) -> Option<Value> {
    match s {
        Some(s) => ev.eval(&s.value, file),
        None => {
            let text = spec.default?;
            let e = super::parse::parse_expr(text).expect("registry defaults parse");
            ev.eval(&e, file)
        }
    }
}

pub(super) fn numbers(
    ev: &mut Evaluator,
    spec: &registry::Key,
    v: &Value,
    span: Span,
) -> Option<Vec<f64>> {
    let (Kind::Quantities(dim) | Kind::Vector3(dim)) = spec.kind else {
        unreachable!()
    };
    let items = match v {
        Value::List(items) => items.clone(),
        q @ Value::Quantity(_) if matches!(spec.kind, Kind::Quantities(_)) => vec![q.clone()],
        other => {
            ev.error(
                0,
                span,
                format!(
                    "expected {} for `{}`, found {}",
                    spec.kind.describe(),
                    spec.name,
                    other.describe()
                ),
            );
            return None;
        }
    };
    if let Kind::Vector3(_) = spec.kind
        && items.len() != 3
    {
        ev.error(
            0,
            span,
            format!("`{}` needs 3 components, found {}", spec.name, items.len()),
        );
        return None;
    }
    if items.is_empty() {
        ev.error(0, span, format!("`{}` is an empty list", spec.name));
        return None;
    }
    let mut out = Vec::new();
    for it in &items {
        let x = ev.expect_dim(spec.name, dim, it, span.clone(), 0)?;
        out.push(ev.expect_range(spec, x, span.clone(), 0)?);
    }
    Some(out)
}

/// Reads a key of a block (or measure) as a typed value.
pub(super) struct Reader<'b> {
    pub keys: &'b [registry::Key],
    pub settings: &'b [Setting],
    /// Where a missing key's problems are reported (the block's or measurement's keyword).
    pub head: Span,
}

impl Reader<'_> {
    /// Every parameter read by its kind (given, else its default; an absent optional one is
    /// left out), for a registry row's constructor. `None` if any is invalid or a required
    /// one is missing (each reported where it was found).
    pub(super) fn args(&self, ev: &mut Evaluator, pair: Option<PairScale>) -> Option<Args> {
        let mut values = Vec::new();
        let mut ok = true;
        for key in self.keys {
            if self.setting(key.name).is_none() && key.default.is_none() {
                // A missing required key is reported by the structure check.
                ok &= !key.required;
                continue;
            }
            let arg = match key.kind {
                Kind::Quantity(_) => self.scalar(ev, key.name).map(Arg::Number),
                Kind::Quantities(_) | Kind::Vector3(_) => self.list(ev, key.name).map(Arg::Numbers),
                Kind::Integer => self.integer(ev, key.name).map(Arg::Count),
                Kind::Words(_) => self.exports(ev, key.name).map(Arg::Exports),
                other => panic!(
                    "registry bug: a constructor parameter `{}` of kind {}",
                    key.name,
                    other.describe()
                ),
            };
            match arg {
                Some(a) => values.push((key.name, a)),
                None => ok = false,
            }
        }
        ok.then(|| Args::new(values, pair))
    }
    pub(super) fn spec(&self, key: &str) -> &registry::Key {
        self.keys
            .iter()
            .find(|k| k.name == key)
            .expect("registry key")
    }
    pub(super) fn setting(&self, key: &str) -> Option<&Setting> {
        self.settings.iter().find(|s| s.key.name == key)
    }
    pub(super) fn span(&self, key: &str) -> Span {
        self.setting(key)
            .map_or(self.head.clone(), |s| s.value.span.clone())
    }
    pub(super) fn scalar(&self, ev: &mut Evaluator, key: &str) -> Option<f64> {
        let spec = self.spec(key);
        let v = value_of(ev, spec, self.setting(key), 0)?;
        ev.expect_scalar(spec, &v, self.span(key), 0)
    }
    pub(super) fn list(&self, ev: &mut Evaluator, key: &str) -> Option<Vec<f64>> {
        let spec = self.spec(key);
        let v = value_of(ev, spec, self.setting(key), 0)?;
        numbers(ev, spec, &v, self.span(key))
    }
    pub(super) fn integer(&self, ev: &mut Evaluator, key: &str) -> Option<u64> {
        let spec = self.spec(key);
        let v = value_of(ev, spec, self.setting(key), 0)?;
        let span = self.span(key);
        let x = ev.expect_dim(key, DIMENSIONLESS, &v, span.clone(), 0)?;
        if x.fract() != 0.0 || x < 0.0 {
            ev.error(
                0,
                span,
                format!("`{key}` must be a whole number, found {x}"),
            );
            return None;
        }
        if x >= MAX_EXACT_INTEGER {
            let hint = if key == "seed" {
                "write the seed as a plain integer literal (`seed = 12345678901234567890`): it is read exactly, up to 2^64 − 1".to_string()
            } else {
                format!("`{key}` is {}", spec.range_text())
            };
            ev.error_with(
                0,
                span,
                format!("`{key}` must be below 2^53 = 9007199254740992 when computed (larger whole numbers are not exact), found {x}"),
                vec![hint],
            );
            return None;
        }
        ev.expect_range(spec, x, span, 0).map(|x| x as u64)
    }
    /// `export = vtk` or `export = [vtk, xyz]` (default none).
    pub(super) fn exports(&self, ev: &mut Evaluator, key: &str) -> Option<Vec<Export>> {
        let spec = self.spec(key);
        let Kind::Words(words) = spec.kind else {
            unreachable!()
        };
        let Some(s) = self.setting(key) else {
            return Some(Vec::new());
        };
        let items: Vec<&crate::dsl::syntax::Expr> = match &s.value.kind {
            ExprKind::List(items) => items.iter().collect(),
            _ => vec![&s.value],
        };
        let mut out = Vec::new();
        let mut ok = true;
        for item in items {
            match &item.kind {
                ExprKind::Name(n) if n == "vtk" => out.push(Export::Vtk),
                ExprKind::Name(n) if n == "xyz" => out.push(Export::Xyz),
                other => {
                    let hint = match other {
                        ExprKind::Name(n) => did_you_mean(n, words.iter().copied()),
                        _ => None,
                    };
                    ev.error_with(
                        0,
                        item.span.clone(),
                        format!("expected {} for `{key}`", spec.kind.describe()),
                        hint.into_iter().collect(),
                    );
                    ok = false;
                }
            }
        }
        out.dedup();
        ok.then_some(out)
    }
    pub(super) fn choice(&self, ev: &mut Evaluator, key: &str) -> Option<String> {
        let spec = self.spec(key);
        let Kind::Choice(words) = spec.kind else {
            unreachable!()
        };
        let Some(s) = self.setting(key) else {
            return spec.default.map(String::from);
        };
        match &s.value.kind {
            ExprKind::Name(n) if words.contains(&n.as_str()) => Some(n.clone()),
            _ => {
                let text = s.value.span.clone();
                let hint = match &s.value.kind {
                    ExprKind::Name(n) => did_you_mean(n, words.iter().copied()),
                    _ => None,
                };
                ev.error_with(
                    0,
                    text,
                    format!("expected {} for `{key}`", spec.kind.describe()),
                    hint.into_iter().collect(),
                );
                None
            }
        }
    }
}
