//! Arithmetic with dimensional analysis: `+ - * / ^` on quantities, broadcast over lists.

use super::eval::Evaluator;
use super::program::FileId;
use super::syntax::*;
use super::value::Value;
use crate::units::{DIMENSIONLESS, Dim, Quantity};

impl Evaluator<'_> {
    /// `l op r` with lists broadcast element-wise.
    pub(super) fn binary(
        &mut self,
        op: BinOp,
        l: &Value,
        r: &Value,
        span: Span,
        file: FileId,
    ) -> Option<Value> {
        match (l, r) {
            (Value::Quantity(a), Value::Quantity(b)) => match arith(op, *a, *b) {
                Ok(q) => Some(Value::Quantity(q)),
                Err(msg) => {
                    self.error(file, span, msg);
                    None
                }
            },
            (Value::List(a), Value::List(b)) => {
                if a.len() != b.len() {
                    self.error(
                        file,
                        span,
                        format!("lists of different lengths ({} and {})", a.len(), b.len()),
                    );
                    return None;
                }
                self.spend(a.len(), &span, file)?;
                let mut out = Vec::new();
                for (x, y) in a.iter().zip(b) {
                    out.push(self.binary(op, x, y, span.clone(), file)?);
                }
                Some(Value::List(out))
            }
            (Value::List(a), b @ Value::Quantity(_)) => {
                self.spend(a.len(), &span, file)?;
                let mut out = Vec::new();
                for x in a {
                    out.push(self.binary(op, x, b, span.clone(), file)?);
                }
                Some(Value::List(out))
            }
            (a @ Value::Quantity(_), Value::List(b)) => {
                self.spend(b.len(), &span, file)?;
                let mut out = Vec::new();
                for y in b {
                    out.push(self.binary(op, a, y, span.clone(), file)?);
                }
                Some(Value::List(out))
            }
            (a, b) => {
                let bad = if matches!(a, Value::Quantity(_) | Value::List(_)) {
                    b
                } else {
                    a
                };
                self.error(
                    file,
                    span,
                    format!("cannot compute with {}", bad.describe()),
                );
                None
            }
        }
    }
}

/// Arithmetic on quantities: `+ -` need equal dimensions, `^` a plain-number exponent
/// (a whole one unless the base is a plain number).
fn arith(op: BinOp, a: Quantity, b: Quantity) -> Result<Quantity, String> {
    let q = arith_unchecked(op, a, b)?;
    // Every value of the language is finite: an overflow or a division by zero is an error
    // here, at the expression that made it, not later at a key computed from it.
    if q.value.is_finite() {
        Ok(q)
    } else {
        let what = match op {
            BinOp::Div if b.value == 0.0 => "a division by zero",
            _ if q.value.is_nan() => "not a number",
            _ => "beyond the range of 64-bit floats (|x| < 1.8e308)",
        };
        Err(format!(
            "this {} of {} and {} is {what}",
            match op {
                BinOp::Add => "sum",
                BinOp::Sub => "difference",
                BinOp::Mul => "product",
                BinOp::Div => "quotient",
                BinOp::Pow => "power",
            },
            super::registry::number_text(a.value),
            super::registry::number_text(b.value)
        ))
    }
}

fn arith_unchecked(op: BinOp, a: Quantity, b: Quantity) -> Result<Quantity, String> {
    Ok(match op {
        BinOp::Add | BinOp::Sub => {
            if a.dim != b.dim {
                return Err(format!(
                    "cannot {} {} and {}",
                    if op == BinOp::Add { "add" } else { "subtract" },
                    a.dim.describe(),
                    b.dim.describe()
                ));
            }
            let v = if op == BinOp::Add {
                a.value + b.value
            } else {
                a.value - b.value
            };
            Quantity::new(v, a.dim)
        }
        BinOp::Mul => Quantity::new(a.value * b.value, checked(a.dim.checked_times(b.dim))?),
        BinOp::Div => Quantity::new(a.value / b.value, checked(a.dim.checked_per(b.dim))?),
        BinOp::Pow => {
            if !b.dim.is_dimensionless() {
                return Err(format!(
                    "an exponent must be a number, found {}",
                    b.dim.describe()
                ));
            }
            if a.dim == DIMENSIONLESS {
                Quantity::number(a.value.powf(b.value))
            } else if b.value.fract() == 0.0 && b.value.abs() <= 12.0 {
                let dim = checked(a.dim.checked_powi(b.value as i32))?;
                Quantity::new(a.value.powi(b.value as i32), dim)
            } else {
                return Err(format!(
                    "{} can only be raised to a whole power",
                    a.dim.describe()
                ));
            }
        }
    })
}

/// A dimension whose exponents left the representable range (|exponent| > 127).
fn checked(dim: Option<Dim>) -> Result<Dim, String> {
    dim.ok_or_else(|| {
        "the dimension's exponents grow beyond ±127 (no physical quantity has them)".into()
    })
}
