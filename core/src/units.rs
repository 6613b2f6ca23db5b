//! Physical quantities in case files.
//!
//! Inside dusty every number is an `f64` in SI units. In a case file a quantity is either a
//! plain number (read as SI) or a string with a unit: `"10 um"`, `"3 cm"`, `"10 km"`,
//! `"1796.8 m/s"`, `"223.15 K"`, `"3987 kg/m3"`, `"753 J/(kg K)"`, `"30 deg"`. The unit must
//! have the dimension the key expects; a resolved case is written back in plain SI.
//!
//! Unit expressions: symbols joined by spaces, `*` or `.` multiply, `/` divides by
//! everything after it (`J/kg/K` = `J/(kg K)`), exponents as `m3`, `m^3`, `s^-1`, and
//! parentheses group. Decimal prefixes are applied to the number's text, so `"10 um"` is
//! exactly the double nearest to `1e-5`.
//!
//! Known symbols: length `m km cm mm um µm nm`; mass `kg g mg`; time `s ms us µs ns min h`;
//! temperature `K` (and `degC`/`°C` for a bare temperature, offset by 273.15 K); angle
//! `rad deg °`; pressure `Pa hPa kPa MPa GPa bar mbar atm`; force `N kN`; energy `J kJ MJ`;
//! power `W kW MW`; frequency `Hz kHz MHz`; `%` (1e-2).

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::marker::PhantomData;

/// Exponents of the base dimensions: metre, kilogram, second, kelvin, radian.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Dim(pub [i8; 5]);

impl Dim {
    const fn mul(self, o: Dim) -> Dim {
        let (a, b) = (self.0, o.0);
        Dim([
            a[0] + b[0],
            a[1] + b[1],
            a[2] + b[2],
            a[3] + b[3],
            a[4] + b[4],
        ])
    }
    const fn powi(self, p: i8) -> Dim {
        let a = self.0;
        Dim([a[0] * p, a[1] * p, a[2] * p, a[3] * p, a[4] * p])
    }
    /// Writes the dimension in SI base units, e.g. `kg m^-3`.
    pub fn si_units(&self) -> String {
        let names = ["m", "kg", "s", "K", "rad"];
        let mut out = Vec::new();
        for (k, &e) in self.0.iter().enumerate() {
            match e {
                0 => {}
                1 => out.push(names[k].to_string()),
                e => out.push(format!("{}^{}", names[k], e)),
            }
        }
        if out.is_empty() {
            "1".to_string()
        } else {
            out.join(" ")
        }
    }
}

/// A physical dimension that a case-file key expects.
pub trait Dimension: Copy + Default + fmt::Debug + Send + Sync + 'static {
    /// Its exponents.
    const DIM: Dim;
    /// What it is called in error messages ("length").
    const NAME: &'static str;
    /// Its SI unit as users write it ("m/s").
    const SI: &'static str;
}

/// Marker types for the dimensions that case files use.
pub mod dim {
    use super::{Dim, Dimension};
    macro_rules! dimension {
        ($(#[$doc:meta])* $ty:ident, $name:literal, $si:literal, $e:expr) => {
            $(#[$doc])*
            #[derive(Clone, Copy, Debug, Default, PartialEq)]
            pub struct $ty;
            impl Dimension for $ty {
                const DIM: Dim = Dim($e);
                const NAME: &'static str = $name;
                const SI: &'static str = $si;
            }
        };
    }
    dimension!(/// A pure number.
        One, "pure number", "1", [0, 0, 0, 0, 0]);
    dimension!(/// Metres.
        Length, "length", "m", [1, 0, 0, 0, 0]);
    dimension!(/// Square metres.
        Area, "area", "m^2", [2, 0, 0, 0, 0]);
    dimension!(/// Kilograms.
        Mass, "mass", "kg", [0, 1, 0, 0, 0]);
    dimension!(/// Seconds.
        Time, "time", "s", [0, 0, 1, 0, 0]);
    dimension!(/// Kelvin.
        Temperature, "temperature", "K", [0, 0, 0, 1, 0]);
    dimension!(/// Radians.
        Angle, "angle", "rad", [0, 0, 0, 0, 1]);
    dimension!(/// Metres per second.
        Speed, "speed", "m/s", [1, 0, -1, 0, 0]);
    dimension!(/// Metres per second squared.
        Acceleration, "acceleration", "m/s^2", [1, 0, -2, 0, 0]);
    dimension!(/// Kilograms per cubic metre.
        Density, "density", "kg/m^3", [-3, 1, 0, 0, 0]);
    dimension!(/// Pascals.
        Pressure, "pressure", "Pa", [-1, 1, -2, 0, 0]);
    dimension!(/// Joules per kilogram and kelvin (heat capacity, gas constant).
        SpecificHeat, "specific heat", "J/(kg K)", [2, 0, -2, -1, 0]);
    dimension!(/// Pascal seconds (dynamic viscosity).
        Viscosity, "dynamic viscosity", "Pa s", [-1, 1, -1, 0, 0]);
    dimension!(/// Watts per metre and kelvin (thermal conductivity).
        Conductivity, "thermal conductivity", "W/(m K)", [1, 1, -3, -1, 0]);
    dimension!(/// Per second.
        Rate, "rate", "1/s", [0, 0, -1, 0, 0]);
}

/// A quantity of dimension `D`, held in SI units.
///
/// Deserializes from a number (SI) or a string with a unit of dimension `D`; rejects NaN
/// and infinities. Serializes as the plain SI number.
///
/// ```
/// use dusty_core::units::Length;
/// let d: Length = serde_json::from_str("\"10 um\"").unwrap();
/// assert_eq!(d.si(), 1e-5);
/// let r: Length = serde_json::from_str("0.03").unwrap();
/// assert_eq!(r.si(), 0.03);
/// assert!(serde_json::from_str::<Length>("\"10 m/s\"").is_err());
/// ```
#[derive(Clone, Copy, PartialEq, PartialOrd, Default)]
pub struct Q<D: Dimension> {
    si: f64,
    _dim: PhantomData<D>,
}

impl<D: Dimension> Q<D> {
    /// A quantity from its SI value.
    pub const fn new(si: f64) -> Self {
        Self {
            si,
            _dim: PhantomData,
        }
    }
    /// The SI value.
    #[inline]
    pub fn si(&self) -> f64 {
        self.si
    }
}

impl<D: Dimension> fmt::Debug for Q<D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.si, D::SI)
    }
}

/// A pure number (also accepts `"5 %"`).
pub type Ratio = Q<dim::One>;
/// Metres.
pub type Length = Q<dim::Length>;
/// Square metres.
pub type Area = Q<dim::Area>;
/// Kilograms.
pub type Mass = Q<dim::Mass>;
/// Seconds.
pub type Time = Q<dim::Time>;
/// Kelvin.
pub type Temperature = Q<dim::Temperature>;
/// Radians.
pub type Angle = Q<dim::Angle>;
/// Metres per second.
pub type Speed = Q<dim::Speed>;
/// Metres per second squared.
pub type Acceleration = Q<dim::Acceleration>;
/// Kilograms per cubic metre.
pub type Density = Q<dim::Density>;
/// Pascals.
pub type Pressure = Q<dim::Pressure>;
/// J/(kg K).
pub type SpecificHeat = Q<dim::SpecificHeat>;
/// Pa s.
pub type Viscosity = Q<dim::Viscosity>;
/// W/(m K).
pub type Conductivity = Q<dim::Conductivity>;
/// 1/s.
pub type Rate = Q<dim::Rate>;

impl<D: Dimension> Serialize for Q<D> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.si)
    }
}

impl<'de, D: Dimension> Deserialize<'de> for Q<D> {
    fn deserialize<De: Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        struct V<D>(PhantomData<D>);
        impl<D: Dimension> V<D> {
            fn finite<E: de::Error>(v: f64) -> Result<Q<D>, E> {
                if v.is_finite() {
                    Ok(Q::new(v))
                } else {
                    Err(E::custom(format!(
                        "{v} is not allowed; give a finite {} in {}",
                        D::NAME,
                        D::SI
                    )))
                }
            }
        }
        impl<D: Dimension> Visitor<'_> for V<D> {
            type Value = Q<D>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(
                    f,
                    "a {} as a number in {} or a string with a unit",
                    D::NAME,
                    D::SI
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Q<D>, E> {
                Self::finite(v)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Q<D>, E> {
                Self::finite(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Q<D>, E> {
                Self::finite(v as f64)
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Q<D>, E> {
                parse_as::<D>(s).map(Q::new).map_err(E::custom)
            }
        }
        d.deserialize_any(V::<D>(PhantomData))
    }
}

/// A unit's scale: `value_si = number * 10^pow10 * factor`.
#[derive(Clone, Copy, Debug)]
struct Scale {
    pow10: i32,
    factor: f64,
    dim: Dim,
}

impl Scale {
    fn mul(self, o: Scale) -> Scale {
        Scale {
            pow10: self.pow10 + o.pow10,
            factor: self.factor * o.factor,
            dim: self.dim.mul(o.dim),
        }
    }
    fn powi(self, p: i8) -> Scale {
        Scale {
            pow10: self.pow10 * p as i32,
            factor: self.factor.powi(p as i32),
            dim: self.dim.powi(p),
        }
    }
}

const M: Dim = Dim([1, 0, 0, 0, 0]);
const KG: Dim = Dim([0, 1, 0, 0, 0]);
const S: Dim = Dim([0, 0, 1, 0, 0]);
const K: Dim = Dim([0, 0, 0, 1, 0]);
const RAD: Dim = Dim([0, 0, 0, 0, 1]);
const ONE: Dim = Dim([0, 0, 0, 0, 0]);
const PA: Dim = Dim([-1, 1, -2, 0, 0]);
const N: Dim = Dim([1, 1, -2, 0, 0]);
const J: Dim = Dim([2, 1, -2, 0, 0]);
const W: Dim = Dim([2, 1, -3, 0, 0]);
const HZ: Dim = Dim([0, 0, -1, 0, 0]);

/// The known unit symbols: (symbol, power of ten, extra factor, dimension).
const UNITS: &[(&str, i32, f64, Dim)] = &[
    ("m", 0, 1.0, M),
    ("km", 3, 1.0, M),
    ("cm", -2, 1.0, M),
    ("mm", -3, 1.0, M),
    ("um", -6, 1.0, M),
    ("µm", -6, 1.0, M),
    ("μm", -6, 1.0, M),
    ("nm", -9, 1.0, M),
    ("kg", 0, 1.0, KG),
    ("g", -3, 1.0, KG),
    ("mg", -6, 1.0, KG),
    ("s", 0, 1.0, S),
    ("ms", -3, 1.0, S),
    ("us", -6, 1.0, S),
    ("µs", -6, 1.0, S),
    ("μs", -6, 1.0, S),
    ("ns", -9, 1.0, S),
    ("min", 0, 60.0, S),
    ("h", 0, 3600.0, S),
    ("K", 0, 1.0, K),
    ("rad", 0, 1.0, RAD),
    ("deg", 0, std::f64::consts::PI / 180.0, RAD),
    ("°", 0, std::f64::consts::PI / 180.0, RAD),
    ("Pa", 0, 1.0, PA),
    ("hPa", 2, 1.0, PA),
    ("kPa", 3, 1.0, PA),
    ("MPa", 6, 1.0, PA),
    ("GPa", 9, 1.0, PA),
    ("bar", 5, 1.0, PA),
    ("mbar", 2, 1.0, PA),
    ("atm", 0, 101_325.0, PA),
    ("N", 0, 1.0, N),
    ("kN", 3, 1.0, N),
    ("J", 0, 1.0, J),
    ("kJ", 3, 1.0, J),
    ("MJ", 6, 1.0, J),
    ("W", 0, 1.0, W),
    ("kW", 3, 1.0, W),
    ("MW", 6, 1.0, W),
    ("Hz", 0, 1.0, HZ),
    ("kHz", 3, 1.0, HZ),
    ("MHz", 6, 1.0, HZ),
    ("%", -2, 1.0, ONE),
];

/// Parses `"<number> <unit>"` as a quantity of dimension `D` and returns its SI value.
///
/// ```
/// use dusty_core::units::{parse_as, dim};
/// assert_eq!(parse_as::<dim::Speed>("1796.8 m/s").unwrap(), 1796.8);
/// assert_eq!(parse_as::<dim::Length>("10 km").unwrap(), 1e4);
/// assert_eq!(parse_as::<dim::Density>("3.987 g/cm3").unwrap(), 3987.0);
/// assert_eq!(parse_as::<dim::Temperature>("25 degC").unwrap(), 298.15);
/// assert!(parse_as::<dim::Length>("3 furlong").unwrap_err().contains("unknown unit `furlong`"));
/// ```
pub fn parse_as<D: Dimension>(text: &str) -> Result<f64, String> {
    if text.len() > 200 {
        return Err(format!(
            "`{}` is not a {}: a quantity is a number (in {}) or a number and a unit, like \"10 um\"",
            clipped(text),
            D::NAME,
            D::SI
        ));
    }
    let t = text.trim();
    let (num, unit) = split_number(t).ok_or_else(|| {
        if D::DIM == Dim([0; 5]) {
            format!("`{text}` is not a pure number: write a finite number, or a percentage like \"5 %\"")
        } else {
            format!(
                "`{text}` is not a {}: write a number (in {}) or a number and a unit, like \"10 um\"",
                D::NAME,
                D::SI
            )
        }
    })?;
    let unit = unit.trim();
    if unit.is_empty() {
        return finite::<D>(num.parse::<f64>().map_err(|e| e.to_string())?, text);
    }
    if D::DIM == Dim([0, 0, 0, 1, 0]) && matches!(unit, "degC" | "°C") {
        return finite::<D>(
            num.parse::<f64>().map_err(|e| e.to_string())? + 273.15,
            text,
        );
    }
    let scale =
        parse_unit(unit).map_err(|e| e.replace(&format!("in `{unit}`"), &format!("in `{t}`")))?;
    if scale.dim != D::DIM {
        let what = UNIT_NAMES
            .iter()
            .find(|(d, _)| *d == scale.dim)
            .map(|(_, n)| format!("a {n}"))
            .unwrap_or_else(|| format!("in {}", scale.dim.si_units()));
        return Err(format!(
            "`{text}` is {what}, but this key takes a {} (in {})",
            D::NAME,
            D::SI
        ));
    }
    // Apply the decimal prefix to the number's text: "1.8e-5" with 10^3 reads "1.8e-2".
    let (mantissa, exp) = match num.find(['e', 'E']) {
        Some(k) => (
            &num[..k],
            num[k + 1..].parse::<i32>().map_err(|e| e.to_string())?,
        ),
        None => (num, 0),
    };
    let v: f64 = format!("{mantissa}e{}", exp + scale.pow10)
        .parse()
        .map_err(|e: std::num::ParseFloatError| e.to_string())?;
    finite::<D>(v * scale.factor, text)
}

const UNIT_NAMES: &[(Dim, &str)] = &[
    (ONE, "pure number"),
    (M, "length"),
    (KG, "mass"),
    (S, "time"),
    (K, "temperature"),
    (RAD, "angle"),
    (Dim([1, 0, -1, 0, 0]), "speed"),
    (Dim([1, 0, -2, 0, 0]), "acceleration"),
    (Dim([-3, 1, 0, 0, 0]), "density"),
    (PA, "pressure"),
    (Dim([2, 0, -2, -1, 0]), "specific heat"),
    (Dim([-1, 1, -1, 0, 0]), "dynamic viscosity"),
    (Dim([1, 1, -3, -1, 0]), "thermal conductivity"),
    (HZ, "rate"),
];

fn finite<D: Dimension>(v: f64, text: &str) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!(
            "`{text}` is not a finite {}; give a finite number",
            D::NAME
        ))
    }
}

/// Splits a leading decimal number (sign, digits, point, exponent) from the rest.
fn split_number(t: &str) -> Option<(&str, &str)> {
    let b = t.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let digits_start = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    let mut n_digits = i - digits_start;
    if i < b.len() && b[i] == b'.' {
        i += 1;
        let f = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        n_digits += i - f;
    }
    if n_digits == 0 {
        return None;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        let e = j;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        if j > e {
            i = j;
        }
    }
    Some((&t[..i], &t[i..]))
}

/// Parses a unit expression into its scale and dimension.
fn parse_unit(u: &str) -> Result<Scale, String> {
    let chars: Vec<char> = u.chars().collect();
    let mut p = UnitParser {
        c: &chars,
        i: 0,
        text: u,
    };
    let s = p.expr()?;
    p.skip_ws();
    if p.i != chars.len() {
        return Err(format!("cannot read the unit `{u}`"));
    }
    Ok(s)
}

struct UnitParser<'a> {
    c: &'a [char],
    i: usize,
    text: &'a str,
}

impl UnitParser<'_> {
    fn skip_ws(&mut self) {
        while self.i < self.c.len() && self.c[self.i] == ' ' {
            self.i += 1;
        }
    }
    fn peek(&mut self) -> Option<char> {
        self.skip_ws();
        self.c.get(self.i).copied()
    }
    /// expr := term ('/' term)*   (a / b / c = a / (b c))
    fn expr(&mut self) -> Result<Scale, String> {
        let mut s = self.term()?;
        while self.peek() == Some('/') {
            self.i += 1;
            let d = self.term()?;
            s = s.mul(d.powi(-1));
        }
        Ok(s)
    }
    /// term := factor (('*' | '.' | '·' | ' ') factor)*
    fn term(&mut self) -> Result<Scale, String> {
        let mut s = self.factor()?;
        loop {
            match self.peek() {
                Some('*' | '.' | '·') => {
                    self.i += 1;
                    s = s.mul(self.factor()?);
                }
                Some(c) if c == '(' || is_symbol_char(c) || c == '1' => {
                    s = s.mul(self.factor()?);
                }
                _ => return Ok(s),
            }
        }
    }
    /// factor := '(' expr ')' exponent? | symbol exponent? | '1'
    fn factor(&mut self) -> Result<Scale, String> {
        let base = match self.peek() {
            Some('(') => {
                self.i += 1;
                let s = self.expr()?;
                if self.peek() != Some(')') {
                    return Err(format!(
                        "unbalanced parenthesis in the unit `{}`",
                        self.text
                    ));
                }
                self.i += 1;
                s
            }
            Some('1') => {
                self.i += 1;
                Scale {
                    pow10: 0,
                    factor: 1.0,
                    dim: ONE,
                }
            }
            Some(c) if is_symbol_char(c) => {
                let start = self.i;
                while self.i < self.c.len() && is_symbol_char(self.c[self.i]) {
                    self.i += 1;
                }
                let sym: String = self.c[start..self.i].iter().collect();
                let (_, p, f, d) = UNITS.iter().find(|(s, ..)| *s == sym).ok_or_else(|| {
                    let known: Vec<&str> = UNITS.iter().map(|u| u.0).collect();
                    let near = crate::math::nearest(&sym, known.iter().copied())
                        .map(|n| format!("did you mean `{n}`? "))
                        .unwrap_or_default();
                    format!(
                        "unknown unit `{sym}` in `{}`; {near}known units: {}",
                        self.text,
                        known.join(" ")
                    )
                })?;
                Scale {
                    pow10: *p,
                    factor: *f,
                    dim: *d,
                }
            }
            _ => return Err(format!("cannot read the unit `{}`", self.text)),
        };
        // exponent: '^'? '-'? digits
        let save = self.i;
        let mut j = self.i;
        if j < self.c.len() && self.c[j] == '^' {
            j += 1;
        }
        let neg = j < self.c.len() && self.c[j] == '-';
        if neg {
            j += 1;
        }
        let ds = j;
        while j < self.c.len() && self.c[j].is_ascii_digit() {
            j += 1;
        }
        if j > ds {
            let e: i8 = self.c[ds..j]
                .iter()
                .collect::<String>()
                .parse()
                .map_err(|_| format!("bad exponent in the unit `{}`", self.text))?;
            self.i = j;
            Ok(base.powi(if neg { -e } else { e }))
        } else {
            self.i = save;
            Ok(base)
        }
    }
}

fn is_symbol_char(c: char) -> bool {
    c.is_alphabetic() || c == '°' || c == '%' || c == 'µ'
}

/// A number as an error message shows it: Rust's shortest form where it is short, the
/// exponent form beyond it (|v| >= 1e16 or 0 < |v| < 1e-4), so that 1e300 is not written
/// out in 301 digits.
///
/// ```
/// use dusty_core::units::shown;
/// assert_eq!(shown(0.5), "0.5");
/// assert_eq!(shown(-1e300), "-1e300");
/// assert_eq!(shown(2.5e-7), "2.5e-7");
/// assert_eq!(shown(0.0), "0");
/// assert_eq!(shown(f64::NAN), "NaN");
/// ```
pub fn shown(v: f64) -> String {
    let a = v.abs();
    if a.is_finite() && a != 0.0 && !(1e-4..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `text` as an error message quotes it: whole up to 80 characters, else its first 60
/// and how long it was (a 50 MB value does not make a 50 MB message).
pub fn clipped(text: &str) -> String {
    if text.chars().count() <= 80 {
        text.to_string()
    } else {
        let head: String = text.chars().take(60).collect();
        format!("{head}... ({} bytes in all)", text.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_value_gives_a_short_message() {
        let big = "1".repeat(50_000_000) + " um";
        let e = parse_as::<dim::Length>(&big).unwrap_err();
        assert!(e.len() < 200, "{} bytes", e.len());
        assert!(e.contains("(50000003 bytes in all)"), "{e}");
    }

    #[test]
    fn prefixes_are_exact_in_decimal() {
        assert_eq!(parse_as::<dim::Length>("10 um").unwrap(), 1e-5);
        assert_eq!(parse_as::<dim::Length>("3 cm").unwrap(), 0.03);
        assert_eq!(parse_as::<dim::Length>("10um").unwrap(), 1e-5);
        assert_eq!(parse_as::<dim::Length>("1.5e-3 km").unwrap(), 1.5);
        assert_eq!(parse_as::<dim::Length>("1.5E+3 mm").unwrap(), 1.5);
        assert_eq!(parse_as::<dim::Viscosity>("1.8e-5 Pa s").unwrap(), 1.8e-5);
    }

    #[test]
    fn compound_units() {
        assert_eq!(parse_as::<dim::Speed>("1.7968 km/s").unwrap(), 1796.8);
        assert_eq!(parse_as::<dim::Speed>("-5 m s^-1").unwrap(), -5.0);
        assert_eq!(
            parse_as::<dim::SpecificHeat>("753 J/(kg K)").unwrap(),
            753.0
        );
        assert_eq!(parse_as::<dim::SpecificHeat>("753 J/kg/K").unwrap(), 753.0);
        assert_eq!(parse_as::<dim::Density>("3987 kg/m^3").unwrap(), 3987.0);
        assert_eq!(
            parse_as::<dim::Viscosity>("1.457e-5 Pa s").unwrap(),
            1.457e-5
        );
        assert_eq!(parse_as::<dim::Acceleration>("9.81 m/s2").unwrap(), 9.81);
        assert_eq!(parse_as::<dim::Rate>("5 1/s").unwrap(), 5.0);
        assert_eq!(parse_as::<dim::Pressure>("1 atm").unwrap(), 101_325.0);
        let a = parse_as::<dim::Angle>("180 deg").unwrap();
        assert!((a - std::f64::consts::PI).abs() < 1e-15);
        assert_eq!(parse_as::<dim::One>("5 %").unwrap(), 0.05);
    }

    #[test]
    fn wrong_dimension_says_what_it_is_and_what_is_wanted() {
        let e = parse_as::<dim::Speed>("10 km").unwrap_err();
        assert!(e.contains("is a length"), "{e}");
        assert!(e.contains("takes a speed (in m/s)"), "{e}");
    }

    #[test]
    fn bad_strings_are_errors() {
        assert!(parse_as::<dim::Length>("ten um").is_err());
        assert!(parse_as::<dim::Length>("1 (m").is_err());
        assert!(parse_as::<dim::Length>("").is_err());
        assert!(parse_as::<dim::Length>("1e999 m").is_err());
        let e = parse_as::<dim::Length>("3 mn").unwrap_err();
        assert!(e.contains("did you mean"), "{e}");
        // a pure number is not asked for "in 1"
        let e = parse_as::<dim::One>("nan").unwrap_err();
        assert!(
            e.starts_with("`nan` is not a pure number: write a finite number"),
            "{e}"
        );
        assert!(!e.contains("(in 1)"), "{e}");
        let e = parse_as::<dim::Length>("ten").unwrap_err();
        assert!(
            e.contains("write a number (in m) or a number and a unit"),
            "{e}"
        );
    }

    #[test]
    fn plain_numbers_are_si_and_nan_is_rejected() {
        let q: Length = serde_json::from_str("0.5").unwrap();
        assert_eq!(q.si(), 0.5);
        let q: Length = serde_json::from_str("2").unwrap();
        assert_eq!(q.si(), 2.0);
        let q: Length = serde_json::from_str("\"0.25\"").unwrap();
        assert_eq!(q.si(), 0.25);
        let q: Ratio = toml::from_str::<std::collections::BTreeMap<String, Ratio>>("x = nan")
            .map(|m| m["x"])
            .unwrap_or(Ratio::new(-1.0));
        assert_eq!(q.si(), -1.0);
    }
}
