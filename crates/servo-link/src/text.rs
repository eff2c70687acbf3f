//! Text for people: numbers in `%g` style, and the nearest known name for a misspelt key.

use core::fmt;

/// Formats a number as C's `%g` does (six significant digits, exponent outside 1e-4..1e6), so
/// that a message never prints a 300-digit decimal.
///
/// # Examples
/// ```
/// use servo_link::text::G;
/// assert_eq!(G(1e300).to_string(), "1e+300");
/// assert_eq!(G(1500.25).to_string(), "1500.25");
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
        let exponent = x.abs().log10().floor() as i32;
        if (-4..6).contains(&exponent) {
            let decimals = usize::try_from(5 - exponent).unwrap_or(0);
            let s = format!("{x:.decimals$}");
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.')
            } else {
                &s
            };
            f.write_str(s)
        } else {
            let s = format!("{x:.5e}");
            let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            let exp: i32 = exp.parse().unwrap_or(0);
            write!(
                f,
                "{mantissa}e{}{:02}",
                if exp < 0 { '-' } else { '+' },
                exp.abs()
            )
        }
    }
}

/// Adds "did you mean `x`?" to a serde "unknown field `y`, expected one of ..." message, with
/// the known name nearest to the unknown one (edit distance at most a third of its length,
/// at least 2). Other messages come back unchanged.
///
/// # Examples
/// ```
/// use servo_link::text::did_you_mean;
/// let m = "unknown field `revresed`, expected one of `channel`, `reversed`, `offset_deg`";
/// assert!(did_you_mean(m).ends_with("did you mean `reversed`?"));
/// ```
pub fn did_you_mean(message: &str) -> String {
    let Some(rest) = message.split_once("unknown field `").map(|(_, r)| r) else {
        return message.to_string();
    };
    let Some((unknown, rest)) = rest.split_once('`') else {
        return message.to_string();
    };
    let known = rest.split('`').skip(1).step_by(2);
    let nearest = known
        .map(|k| (strsim::levenshtein(unknown, k), k))
        .min_by_key(|(d, _)| *d)
        .filter(|(d, _)| *d <= (unknown.chars().count() / 3).max(2));
    match nearest {
        Some((_, name)) => format!("{}; did you mean `{name}`?", message.trim_end()),
        None => message.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g_matches_c_printf() {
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
            (f64::NAN, "NaN"),
        ] {
            assert_eq!(G(x).to_string(), s, "{x}");
        }
    }

    #[test]
    fn suggestions_only_for_near_names() {
        let m = "unknown field `min_dge`, expected one of `min_us`, `max_us`, `min_deg`, `max_deg`";
        assert!(did_you_mean(m).ends_with("did you mean `min_deg`?"));
        let far = "unknown field `colour`, expected one of `min_us`, `max_us`";
        assert_eq!(did_you_mean(far), far);
        assert_eq!(
            did_you_mean("missing field `channel`"),
            "missing field `channel`"
        );
    }
}
