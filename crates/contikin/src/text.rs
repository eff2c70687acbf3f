//! Numbers for people: C's `%g` style in every message, without a heap (no_std).

use core::fmt::{self, Write as _};

/// Formats a number as C's `%g` does (six significant digits, exponent outside 1e-4..1e6), so
/// that a message never prints a 300-digit decimal.
///
/// # Examples
/// ```
/// use contikin::G;
/// assert_eq!(G(1e300).to_string(), "1e+300");
/// assert_eq!(G(1.5707963).to_string(), "1.5708");
/// assert_eq!(G(-0.000012345678).to_string(), "-1.23457e-05");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct G(pub f64);

impl fmt::Display for G {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if !x.is_finite() || x == 0.0 {
            return write!(f, "{x}");
        }
        let exponent = libm::floor(libm::log10(x.abs())) as i32;
        let mut s = heapless::String::<48>::new();
        if (-4..6).contains(&exponent) {
            let decimals = usize::try_from(5 - exponent).unwrap_or(0);
            write!(s, "{x:.decimals$}")?;
            let t = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.')
            } else {
                &s
            };
            f.write_str(t)
        } else {
            write!(s, "{x:.5e}")?;
            let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            let exp: i32 = exp.parse().unwrap_or(0);
            let sign = if exp < 0 { '-' } else { '+' };
            write!(f, "{mantissa}e{sign}{:02}", exp.abs())
        }
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::G;
    use std::string::ToString;

    #[test]
    fn matches_c_printf() {
        for (x, s) in [
            (1.0, "1"),
            (0.1, "0.1"),
            (123456.0, "123456"),
            (1234567.0, "1.23457e+06"),
            (0.0001, "0.0001"),
            (0.00001, "1e-05"),
            (-190.0, "-190"),
            (1000.4, "1000.4"),
            (2.0 / 3.0, "0.666667"),
            (1e-300, "1e-300"),
            (f64::NAN, "NaN"),
        ] {
            assert_eq!(G(x).to_string(), s, "{x}");
        }
    }
}

/// A value outside [min, max] for a message: in `%g` style ([`G`]), unless that would round it
/// onto a bound ("180 is outside [0, 180]" for 180.0000001): then with every digit.
///
/// # Examples
/// ```
/// use contikin::Outside;
/// assert_eq!(Outside(180.0000001, 0.0, 180.0).to_string(), "180.0000001");
/// assert_eq!(Outside(250.123456789, 0.0, 180.0).to_string(), "250.123");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outside(pub f64, pub f64, pub f64);

impl fmt::Display for Outside {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Outside(value, min, max) = *self;
        let shown = |x: f64| {
            let mut s = heapless::String::<48>::new();
            let _ = write!(s, "{}", G(x));
            s
        };
        let text = shown(value);
        if (value != min && text == shown(min)) || (value != max && text == shown(max)) {
            write!(f, "{value}")
        } else {
            f.write_str(&text)
        }
    }
}
