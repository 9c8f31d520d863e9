//! Quantities and dimensions of the scenario language.
//!
//! Every number in a `.scn` file carries a dimension, the exponents of mass, length and time
//! (M, L, T suffice for mechanics). Values are stored in SI, so a unit is just a factor and
//! a dimension: `4 mm` is `0.004` of dimension L.

use std::fmt;

/// Exponents of mass, length and time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dim {
    pub mass: i8,
    pub length: i8,
    pub time: i8,
}

impl Dim {
    pub const fn new(mass: i8, length: i8, time: i8) -> Self {
        Dim { mass, length, time }
    }
    pub fn is_dimensionless(self) -> bool {
        self == DIMENSIONLESS
    }
    pub fn times(self, o: Dim) -> Dim {
        Dim::new(
            self.mass + o.mass,
            self.length + o.length,
            self.time + o.time,
        )
    }
    pub fn per(self, o: Dim) -> Dim {
        Dim::new(
            self.mass - o.mass,
            self.length - o.length,
            self.time - o.time,
        )
    }
    pub fn powi(self, n: i32) -> Dim {
        let n = n as i8;
        Dim::new(self.mass * n, self.length * n, self.time * n)
    }
    /// [`Dim::times`], `None` if an exponent leaves the `i8` range.
    pub fn checked_times(self, o: Dim) -> Option<Dim> {
        Some(Dim::new(
            self.mass.checked_add(o.mass)?,
            self.length.checked_add(o.length)?,
            self.time.checked_add(o.time)?,
        ))
    }
    /// [`Dim::per`], `None` if an exponent leaves the `i8` range.
    pub fn checked_per(self, o: Dim) -> Option<Dim> {
        Some(Dim::new(
            self.mass.checked_sub(o.mass)?,
            self.length.checked_sub(o.length)?,
            self.time.checked_sub(o.time)?,
        ))
    }
    /// [`Dim::powi`], `None` if an exponent leaves the `i8` range.
    pub fn checked_powi(self, n: i32) -> Option<Dim> {
        let n = i8::try_from(n).ok()?;
        Some(Dim::new(
            self.mass.checked_mul(n)?,
            self.length.checked_mul(n)?,
            self.time.checked_mul(n)?,
        ))
    }
    /// Square root of the dimension, if every exponent is even.
    pub fn sqrt(self) -> Option<Dim> {
        let even = |e: i8| e % 2 == 0;
        (even(self.mass) && even(self.length) && even(self.time))
            .then(|| Dim::new(self.mass / 2, self.length / 2, self.time / 2))
    }
    /// The SI unit of this dimension, e.g. `kg/m^3`, `m/s^2`, `kg m^2 s^-1`.
    pub fn si_unit(self) -> String {
        if let Some(named) = NAMED.iter().find(|n| n.dim == self) {
            return named.unit.to_string();
        }
        let mut parts = Vec::new();
        for (symbol, e) in [("kg", self.mass), ("m", self.length), ("s", self.time)] {
            match e {
                0 => {}
                1 => parts.push(symbol.to_string()),
                _ => parts.push(format!("{symbol}^{e}")),
            }
        }
        parts.join(" ")
    }
    /// Words for messages: "a pressure (Pa)", "a length (m)", "a number".
    pub fn describe(self) -> String {
        match NAMED.iter().find(|n| n.dim == self) {
            Some(n) if self.is_dimensionless() => n.what.to_string(),
            Some(n) => format!("{} ({})", n.what, n.unit),
            None => format!("a quantity in {}", self.si_unit()),
        }
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.si_unit())
    }
}

pub const DIMENSIONLESS: Dim = Dim::new(0, 0, 0);
pub const MASS: Dim = Dim::new(1, 0, 0);
pub const LENGTH: Dim = Dim::new(0, 1, 0);
pub const TIME: Dim = Dim::new(0, 0, 1);
pub const VELOCITY: Dim = Dim::new(0, 1, -1);
pub const ACCELERATION: Dim = Dim::new(0, 1, -2);
pub const FORCE: Dim = Dim::new(1, 1, -2);
pub const PRESSURE: Dim = Dim::new(1, -1, -2);
pub const ENERGY: Dim = Dim::new(1, 2, -2);
/// J/m² = N/m = kg s⁻²: also a spring stiffness.
pub const SURFACE_ENERGY: Dim = Dim::new(1, 0, -2);
pub const DENSITY: Dim = Dim::new(1, -3, 0);
pub const FREQUENCY: Dim = Dim::new(0, 0, -1);
/// Dashpot coefficient, N s/m.
pub const DAMPING_COEFFICIENT: Dim = Dim::new(1, 0, -1);

struct Named {
    dim: Dim,
    what: &'static str,
    unit: &'static str,
}

/// Dimensions with a name, for messages. The first match wins, so J/m² (= N/m) reads as a
/// surface energy, the usage in this language.
const NAMED: &[Named] = &[
    Named {
        dim: DIMENSIONLESS,
        what: "a number",
        unit: "1",
    },
    Named {
        dim: MASS,
        what: "a mass",
        unit: "kg",
    },
    Named {
        dim: LENGTH,
        what: "a length",
        unit: "m",
    },
    Named {
        dim: TIME,
        what: "a time",
        unit: "s",
    },
    Named {
        dim: VELOCITY,
        what: "a velocity",
        unit: "m/s",
    },
    Named {
        dim: ACCELERATION,
        what: "an acceleration",
        unit: "m/s^2",
    },
    Named {
        dim: FORCE,
        what: "a force",
        unit: "N",
    },
    Named {
        dim: PRESSURE,
        what: "a pressure",
        unit: "Pa",
    },
    Named {
        dim: ENERGY,
        what: "an energy",
        unit: "J",
    },
    Named {
        dim: SURFACE_ENERGY,
        // One dimension, kg s⁻²: σ in J/m², and a spring stiffness such as k_r in N/m.
        what: "a surface energy or spring stiffness",
        unit: "J/m^2",
    },
    Named {
        dim: DENSITY,
        what: "a density",
        unit: "kg/m^3",
    },
    Named {
        dim: FREQUENCY,
        what: "a frequency",
        unit: "Hz",
    },
    Named {
        dim: DAMPING_COEFFICIENT,
        what: "a damping coefficient",
        unit: "N s/m",
    },
];

/// A number with a dimension, value in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    pub value: f64,
    pub dim: Dim,
}

impl Quantity {
    pub const fn new(value: f64, dim: Dim) -> Self {
        Quantity { value, dim }
    }
    pub const fn number(value: f64) -> Self {
        Quantity {
            value,
            dim: DIMENSIONLESS,
        }
    }
}

/// A unit symbol of the language: factor to SI and dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub symbol: &'static str,
    pub factor: f64,
    pub dim: Dim,
}

/// Every unit symbol. Grams are deliberately absent: the bare name `g` is gravity.
pub const UNITS: &[Unit] = &[
    Unit {
        symbol: "m",
        factor: 1.0,
        dim: LENGTH,
    },
    Unit {
        symbol: "km",
        factor: 1e3,
        dim: LENGTH,
    },
    Unit {
        symbol: "cm",
        factor: 1e-2,
        dim: LENGTH,
    },
    Unit {
        symbol: "mm",
        factor: 1e-3,
        dim: LENGTH,
    },
    Unit {
        symbol: "um",
        factor: 1e-6,
        dim: LENGTH,
    },
    Unit {
        symbol: "µm",
        factor: 1e-6,
        dim: LENGTH,
    },
    Unit {
        symbol: "μm",
        factor: 1e-6,
        dim: LENGTH,
    },
    Unit {
        symbol: "nm",
        factor: 1e-9,
        dim: LENGTH,
    },
    Unit {
        symbol: "s",
        factor: 1.0,
        dim: TIME,
    },
    Unit {
        symbol: "ms",
        factor: 1e-3,
        dim: TIME,
    },
    Unit {
        symbol: "us",
        factor: 1e-6,
        dim: TIME,
    },
    Unit {
        symbol: "µs",
        factor: 1e-6,
        dim: TIME,
    },
    Unit {
        symbol: "μs",
        factor: 1e-6,
        dim: TIME,
    },
    Unit {
        symbol: "Hz",
        factor: 1.0,
        dim: FREQUENCY,
    },
    Unit {
        symbol: "kHz",
        factor: 1e3,
        dim: FREQUENCY,
    },
    Unit {
        symbol: "kg",
        factor: 1.0,
        dim: MASS,
    },
    Unit {
        symbol: "N",
        factor: 1.0,
        dim: FORCE,
    },
    Unit {
        symbol: "Pa",
        factor: 1.0,
        dim: PRESSURE,
    },
    Unit {
        symbol: "kPa",
        factor: 1e3,
        dim: PRESSURE,
    },
    Unit {
        symbol: "MPa",
        factor: 1e6,
        dim: PRESSURE,
    },
    Unit {
        symbol: "GPa",
        factor: 1e9,
        dim: PRESSURE,
    },
    Unit {
        symbol: "J",
        factor: 1.0,
        dim: ENERGY,
    },
    Unit {
        symbol: "rad",
        factor: 1.0,
        dim: DIMENSIONLESS,
    },
    Unit {
        symbol: "deg",
        factor: std::f64::consts::PI / 180.0,
        dim: DIMENSIONLESS,
    },
];

/// The unit called `symbol`, if any.
pub fn unit(symbol: &str) -> Option<Unit> {
    UNITS.iter().copied().find(|u| u.symbol == symbol)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_dimensions_read_as_words() {
        assert_eq!(PRESSURE.describe(), "a pressure (Pa)");
        assert_eq!(LENGTH.describe(), "a length (m)");
        assert_eq!(DIMENSIONLESS.describe(), "a number");
        assert_eq!(Dim::new(1, 2, -1).describe(), "a quantity in kg m^2 s^-1");
    }

    #[test]
    fn sqrt_needs_even_exponents() {
        assert_eq!(Dim::new(0, 2, -2).sqrt(), Some(VELOCITY));
        assert_eq!(LENGTH.sqrt(), None);
    }
}
