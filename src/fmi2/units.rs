//! The units the project's variables use, with their SI base-unit exponents, from which the
//! `UnitDefinitions` of every `modelDescription.xml` are written.

/// One unit: its name and exponents of the SI base units (kg, m, s, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    /// Unit name as used in the `unit` attribute.
    pub name: &'static str,
    /// Exponent of kg.
    pub kg: i32,
    /// Exponent of m.
    pub m: i32,
    /// Exponent of s.
    pub s: i32,
    /// Exponent of rad.
    pub rad: i32,
}

const fn u(name: &'static str, kg: i32, m: i32, s: i32, rad: i32) -> Unit {
    Unit {
        name,
        kg,
        m,
        s,
        rad,
    }
}

/// Every unit a variable may name. A test checks that each model only uses these.
pub const UNITS: &[Unit] = &[
    u("s", 0, 0, 1, 0),
    u("m", 0, 1, 0, 0),
    u("m/s", 0, 1, -1, 0),
    u("m/s2", 0, 1, -2, 0),
    u("m2/s2", 0, 2, -2, 0),
    u("rad", 0, 0, 0, 1),
    u("rad/s", 0, 0, -1, 1),
    u("rad/s2", 0, 0, -2, 1),
    u("1/s", 0, 0, -1, 0),
    u("1/rad", 0, 0, 0, -1),
    u("kg", 1, 0, 0, 0),
    u("kg.m2", 1, 2, 0, 0),
    u("kg/m3", 1, -3, 0, 0),
    u("N", 1, 1, -2, 0),
    u("N.m", 1, 2, -2, 0),
    u("1", 0, 0, 0, 0),
];

/// Looks a unit up by name.
pub fn find(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.name == name)
}

/// How a value's unit is appended in a message: nothing for the dimensionless `"1"` (so that a
/// cavitation number prints as `sigma = 0.036`, not `0.036 1`), else a space and the unit.
pub fn suffix(unit: &str) -> String {
    if unit.is_empty() || unit == "1" {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// The unit of a quantity's rate of change (per second), as written in messages: `1/s` for a
/// dimensionless quantity, `m/s2` for `m/s`, `rad/s2` for `rad/s`, else `<unit>/s`.
pub fn per_second(unit: &str) -> String {
    match unit {
        "" | "1" => "1/s".to_string(),
        "m" => "m/s".to_string(),
        "m/s" => "m/s2".to_string(),
        "rad" => "rad/s".to_string(),
        "rad/s" => "rad/s2".to_string(),
        u => format!("{u}/s"),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn messages_print_dimensionless_values_without_a_unit() {
        assert_eq!(
            format!("sigma = 0.036{}", super::suffix("1")),
            "sigma = 0.036"
        );
        assert_eq!(format!("V = 80{}", super::suffix("m/s")), "V = 80 m/s");
        assert_eq!(super::per_second("1"), "1/s");
        assert_eq!(super::per_second("m/s"), "m/s2");
    }
}
