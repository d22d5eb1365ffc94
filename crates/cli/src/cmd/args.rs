//! Value parsers shared by the numeric flags: seeds and counts read negative numbers and
//! scientific notation, and a refused value says what the flag accepts (clap prefixes the
//! message with the flag and the value, e.g. ``invalid value '-1' for '--seed <SEED>'``).

/// The range of a seed, as the messages state it.
const SEED_RANGE: &str = "0 to 18446744073709551615 (2^64 - 1)";

/// A whole number written as an integer (`100000`) or in scientific notation that is
/// exactly an integer (`1e8`, `2.5e3`); `None` for anything else, negatives included.
fn whole_number(text: &str) -> Option<u64> {
    let t = text.trim();
    if let Ok(v) = t.parse::<u64>() {
        return Some(v);
    }
    // Scientific notation only: a plain decimal like `2.5` is not a count.
    if !t.contains(['e', 'E']) {
        return None;
    }
    let v: f64 = t.parse().ok()?;
    // 2^64 as f64 is the first value out of range.
    (v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < 18_446_744_073_709_551_616.0)
        .then_some(v as u64)
}

/// `--seed`: a non-negative integer below 2^64.
pub fn seed(text: &str) -> Result<u64, String> {
    text.trim()
        .parse::<u64>()
        .map_err(|_| format!("the seed must be a non-negative integer, {SEED_RANGE}"))
}

/// A count (`--n`, `--population`, ...): a non-negative whole number, `1e6` allowed.
pub fn count(text: &str) -> Result<usize, String> {
    whole_number(text)
        .and_then(|v| usize::try_from(v).ok())
        .ok_or_else(|| "must be a non-negative whole number, e.g. 1000 or 1e6".to_string())
}

/// A count of at least 1.
pub fn positive_count(text: &str) -> Result<usize, String> {
    match count(text) {
        Ok(0) => Err("must be at least 1".into()),
        Ok(v) => Ok(v),
        Err(_) => Err("must be a whole number of at least 1, e.g. 1000 or 1e6".into()),
    }
}

/// Two positive lengths `L1,L2` (`--default-lengths`).
pub fn length_pair(text: &str) -> Result<(f64, f64), String> {
    let msg = || "must be two positive lengths L1,L2, e.g. 20,20".to_string();
    let (a, b) = text.split_once(',').ok_or_else(msg)?;
    let parse = |t: &str| {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    Ok((parse(a).ok_or_else(msg)?, parse(b).ok_or_else(msg)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_and_counts_read_what_they_promise() {
        assert_eq!(seed("0"), Ok(0));
        assert_eq!(seed("18446744073709551615"), Ok(u64::MAX));
        for bad in ["-1", "18446744073709551616", "1.5", "x", ""] {
            let e = seed(bad).expect_err(bad);
            assert!(
                e.contains("non-negative integer") && e.contains("2^64 - 1"),
                "{e}"
            );
        }
        assert_eq!(count("100000000"), Ok(100_000_000));
        assert_eq!(count("1e8"), Ok(100_000_000));
        assert_eq!(count("2.5E3"), Ok(2500));
        assert_eq!(count("0"), Ok(0));
        for bad in ["-3", "2.5", "1e-3", "1e30", "inf", "nan", "-0.0e0x"] {
            let e = count(bad).expect_err(bad);
            assert!(e.contains("non-negative whole number"), "{bad}: {e}");
        }
        assert_eq!(length_pair("20,12.5"), Ok((20.0, 12.5)));
        for bad in ["20", "0,1", "-1,2", "a,b", "1,inf", ""] {
            assert!(length_pair(bad).expect_err(bad).contains("L1,L2"), "{bad}");
        }
        assert_eq!(positive_count("1"), Ok(1));
        assert_eq!(positive_count("0"), Err("must be at least 1".into()));
        assert!(
            positive_count("-5")
                .expect_err("neg")
                .contains("at least 1")
        );
    }
}
