//! Checked arguments of a registry row: what its constructor receives.
//!
//! The checker reads every parameter of a model or measurement by its registry
//! [`Kind`](super::Kind) (given, else its default), and only when all are valid
//! hands them to the row's constructor. A constructor therefore never sees a missing
//! required or defaulted parameter; asking for one is a registry bug and panics with the
//! parameter's name (the registry tests build every row from its defaults).

use crate::scene::Export;

/// One checked argument: the scene's parameter value.
pub use crate::scene::Param as Arg;

/// The fine–large pair a normal model's Bond number refers to (docs/physics.md §2.3, §2.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairScale {
    /// Weight of the fine, m_f g, N.
    pub weight: f64,
    /// r_eff = R_l R_f/(R_l + R_f), m.
    pub effective_radius: f64,
}

/// The checked arguments of one model or measurement, by parameter name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Args {
    values: Vec<(&'static str, Arg)>,
    /// The contact's pair (set for contact models only).
    pub pair: Option<PairScale>,
}

impl Args {
    pub fn new(values: Vec<(&'static str, Arg)>, pair: Option<PairScale>) -> Self {
        Args { values, pair }
    }

    /// The checked values, in row order (a measurement keeps them as its parameters).
    pub fn into_values(self) -> Vec<(&'static str, Arg)> {
        self.values
    }

    fn get(&self, name: &str) -> Option<&Arg> {
        self.values.iter().find(|(n, _)| *n == name).map(|(_, a)| a)
    }

    fn missing(&self, name: &str, what: &str) -> ! {
        panic!("registry bug: constructor asked for {what} `{name}`, which was not checked")
    }

    /// An optional quantity (no default): `None` when not given.
    pub fn optional_number(&self, name: &str) -> Option<f64> {
        match self.get(name) {
            Some(Arg::Number(x)) => Some(*x),
            None => None,
            Some(_) => self.missing(name, "the quantity"),
        }
    }

    /// A required or defaulted quantity.
    pub fn number(&self, name: &str) -> f64 {
        match self.get(name) {
            Some(Arg::Number(x)) => *x,
            _ => self.missing(name, "the quantity"),
        }
    }

    /// A required or defaulted list of quantities.
    pub fn numbers(&self, name: &str) -> Vec<f64> {
        match self.get(name) {
            Some(Arg::Numbers(x)) => x.clone(),
            _ => self.missing(name, "the list"),
        }
    }

    /// A required or defaulted whole number.
    pub fn count(&self, name: &str) -> u64 {
        match self.get(name) {
            Some(Arg::Count(x)) => *x,
            _ => self.missing(name, "the whole number"),
        }
    }

    /// A required or defaulted flag.
    pub fn flag(&self, name: &str) -> bool {
        match self.get(name) {
            Some(Arg::Flag(x)) => *x,
            _ => self.missing(name, "the flag"),
        }
    }

    /// A required or defaulted list of particle-file formats.
    pub fn exports(&self, name: &str) -> Vec<Export> {
        match self.get(name) {
            Some(Arg::Exports(x)) => x.clone(),
            _ => self.missing(name, "the export list"),
        }
    }

    /// The pair of a contact model's constructor.
    pub fn pair(&self) -> PairScale {
        self.pair
            .unwrap_or_else(|| panic!("registry bug: a contact model built without its pair"))
    }
}
