//! Text for people: numbers in `%g` style, and the nearest known name for a misspelt key.

/// Formats a number as C's `%g` does (six significant digits, exponent outside 1e-4..1e6), so
/// that a message never prints a 300-digit decimal: the core's, so that both crates' messages
/// print numbers alike.
///
/// # Examples
/// ```
/// use servo_link::text::G;
/// assert_eq!(G(1e300).to_string(), "1e+300");
/// assert_eq!(G(1500.25).to_string(), "1500.25");
/// assert_eq!(G(-0.000012345678).to_string(), "-1.23457e-05");
/// ```
pub use contikin::G;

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
