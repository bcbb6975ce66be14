//! Length units found in profile files, and their factors to the internal mm (heights) and m
//! (distances).

use std::fmt;
use std::str::FromStr;

/// Millimetres per inch (exact, international inch of 1959).
pub const MM_PER_IN: f64 = 25.4;
/// Millimetres per foot (exact).
pub const MM_PER_FT: f64 = 304.8;

/// A length unit of a column or channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthUnit {
    /// Millimetre.
    Mm,
    /// Metre.
    M,
    /// Inch.
    In,
    /// Foot.
    Ft,
    /// Mil, 0.001 in (some US profilers' height unit).
    Mil,
}

impl LengthUnit {
    /// Millimetres in one of this unit.
    #[must_use]
    pub fn mm(self) -> f64 {
        match self {
            LengthUnit::Mm => 1.0,
            LengthUnit::M => 1000.0,
            LengthUnit::In => MM_PER_IN,
            LengthUnit::Ft => MM_PER_FT,
            LengthUnit::Mil => MM_PER_IN / 1000.0,
        }
    }

    /// Metres in one of this unit.
    #[must_use]
    pub fn m(self) -> f64 {
        self.mm() / 1000.0
    }

    /// The short name used in column names and ERD headers.
    #[must_use]
    pub fn symbol(self) -> &'static str {
        match self {
            LengthUnit::Mm => "mm",
            LengthUnit::M => "m",
            LengthUnit::In => "in",
            LengthUnit::Ft => "ft",
            LengthUnit::Mil => "mils",
        }
    }
}

impl FromStr for LengthUnit {
    type Err = ();

    /// Accepts the usual spellings, case-insensitive: mm, m, metres/meters, in/inch, ft/feet, mils.
    fn from_str(s: &str) -> Result<Self, ()> {
        match s.trim().to_ascii_lowercase().as_str() {
            "mm" | "millimetre" | "millimetres" | "millimeter" | "millimeters" => Ok(Self::Mm),
            "m" | "metre" | "metres" | "meter" | "meters" => Ok(Self::M),
            "in" | "inch" | "inches" => Ok(Self::In),
            "ft" | "foot" | "feet" => Ok(Self::Ft),
            "mil" | "mils" => Ok(Self::Mil),
            _ => Err(()),
        }
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_parse_and_convert() {
        assert_eq!("Meters".parse::<LengthUnit>(), Ok(LengthUnit::M));
        assert_eq!("FT".parse::<LengthUnit>().map(LengthUnit::m), Ok(0.3048));
        assert_eq!(LengthUnit::Mil.mm(), 0.0254);
        assert!("furlong".parse::<LengthUnit>().is_err());
    }
}
