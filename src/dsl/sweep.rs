//! Sweep expansion: several `sweep` lines are crossed (the first declared is the outermost
//! loop); `sweep (A, B) = [(a, b), …]` is zipped.

use super::eval::Evaluator;
use super::program::Program;
use super::syntax::ExprKind;
use super::value::Value;
use crate::diag::Diagnostics;

/// Number of elements of each sweep. A literal list is counted as written; any other list
/// expression is evaluated with every `let` at its own value.
pub fn counts(prog: &Program, d: &mut Diagnostics) -> Option<Vec<usize>> {
    let mut out = Vec::new();
    let before = d.items.len();
    let mut ev = Evaluator::new(prog, &[], d);
    for sw in &prog.sweeps {
        let n = sw.names.len();
        let elements: Option<Vec<Option<usize>>> = match &sw.value.kind {
            ExprKind::List(items) => Some(
                items
                    .iter()
                    .map(|i| match &i.kind {
                        ExprKind::Tuple(parts) => Some(parts.len()),
                        _ if !sw.zipped => Some(1),
                        _ => match ev.eval(i, 0) {
                            Some(Value::Tuple(t)) => Some(t.len()),
                            _ => None,
                        },
                    })
                    .collect(),
            ),
            _ => match ev.eval(&sw.value, 0) {
                Some(Value::List(items)) => Some(
                    items
                        .iter()
                        .map(|v| match v {
                            Value::Tuple(t) => Some(t.len()),
                            _ => Some(1),
                        })
                        .collect(),
                ),
                Some(other) => {
                    let msg = format!("a sweep needs a list, found {}", other.describe());
                    ev.error(0, sw.value.span.clone(), msg);
                    None
                }
                None => None,
            },
        };
        let elements = elements?;
        if elements.is_empty() {
            ev.error(0, sw.value.span.clone(), "a sweep over an empty list");
            return None;
        }
        if sw.zipped {
            let items: Vec<_> = match &sw.value.kind {
                ExprKind::List(items) => items.iter().map(|i| i.span.clone()).collect(),
                _ => vec![sw.value.span.clone(); elements.len()],
            };
            for (e, span) in elements.iter().zip(items) {
                if *e != Some(n) {
                    let msg = format!(
                        "each element of this sweep must be a tuple of {n} values, like `(a, b)`"
                    );
                    ev.error(0, span, msg);
                }
            }
        }
        out.push(elements.len());
    }
    (ev.diags.items.len() == before).then_some(out)
}

/// Every combination of indices, the first sweep varying slowest.
pub fn cartesian(counts: &[usize]) -> Vec<Vec<usize>> {
    let mut points = vec![Vec::new()];
    for &n in counts {
        points = points
            .into_iter()
            .flat_map(|p| {
                (0..n).map(move |i| {
                    let mut q = p.clone();
                    q.push(i);
                    q
                })
            })
            .collect();
    }
    points
}

#[cfg(test)]
mod tests {
    #[test]
    fn first_sweep_is_outermost() {
        assert_eq!(
            super::cartesian(&[2, 3])[..4],
            [vec![0, 0], vec![0, 1], vec![0, 2], vec![1, 0]]
        );
        assert_eq!(super::cartesian(&[]), vec![Vec::<usize>::new()]);
    }
}
