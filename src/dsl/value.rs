//! Values of the language: quantities, lists, tuples, text, booleans and model values.

use super::registry;
use crate::units::Quantity;

/// A value of the language.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Quantity(Quantity),
    List(Vec<Value>),
    Tuple(Vec<Value>),
    Text(String),
    Bool(bool),
    Model(ModelValue),
}

impl Value {
    /// Words for messages.
    pub fn describe(&self) -> String {
        match self {
            Value::Quantity(q) => q.dim.describe(),
            Value::List(_) => "a list".into(),
            Value::Tuple(_) => "a tuple".into(),
            Value::Text(_) => "a string".into(),
            Value::Bool(_) => "a boolean".into(),
            Value::Model(m) => format!("the model `{}`", m.name),
        }
    }

    /// Canonical text: SI numbers in shortest round-trip form, models as `jkr(bond_dmt = 8)`.
    pub fn canonical(&self) -> String {
        let join = |v: &[Value]| {
            v.iter()
                .map(Value::canonical)
                .collect::<Vec<_>>()
                .join(", ")
        };
        match self {
            Value::Quantity(q) => format!("{}", q.value),
            Value::List(v) => format!("[{}]", join(v)),
            Value::Tuple(v) => format!("({})", join(v)),
            Value::Text(s) => format!("{s:?}"),
            Value::Bool(b) => b.to_string(),
            Value::Model(m) => m.canonical(),
        }
    }
}

/// A model value, e.g. `dmt(bond = 8)`: the registry entry and its named arguments.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelValue {
    pub name: &'static str,
    /// Arguments as given (positional ones under their parameter name), in file order.
    pub args: Vec<(&'static str, Value)>,
    pub positional: bool,
}

impl ModelValue {
    pub fn spec(&self) -> &'static registry::Model {
        registry::model(self.name).expect("model values come from the registry")
    }
    pub fn canonical(&self) -> String {
        if self.args.is_empty() {
            return self.name.to_string();
        }
        let args: Vec<String> = self
            .args
            .iter()
            .map(|(n, v)| {
                if self.positional {
                    v.canonical()
                } else {
                    format!("{n} = {}", v.canonical())
                }
            })
            .collect();
        format!("{}({})", self.name, args.join(", "))
    }
    pub fn arg(&self, name: &str) -> Option<&Value> {
        self.args.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
    }
    pub fn number(&self, name: &str) -> Option<f64> {
        match self.arg(name) {
            Some(Value::Quantity(q)) => Some(q.value),
            _ => None,
        }
    }
}
