//! The memory budget: work that would allocate more than a limit is refused before it
//! allocates, with the estimate in the error ([`CoreError::TooLarge`]).
//!
//! Every place that sizes an allocation from user input (a raster header, a grid size, a
//! number of samples or training rows) estimates the bytes with checked arithmetic
//! ([`bytes_for`]) and asks [`check`]. The limit is [`DEFAULT_LIMIT`] unless the environment
//! variable [`LIMIT_VAR`] holds another (bytes, or with a `K`/`M`/`G`/`T` suffix, powers of
//! 1024): the default leaves room on a 16 GiB machine; raise it on a big one.
//!
//! ```
//! use ormp_core::budget;
//! // A 100 000 x 100 000 dense matrix of f64 is 80 GB: refused.
//! let bytes = budget::bytes_for::<f64>(&[100_000, 100_000]);
//! let err = budget::check_with("a dense covariance", bytes, 8 << 30).unwrap_err();
//! assert!(err.to_string().contains("74.5 GiB"));
//! // An overflowing size is refused too (no wrap-around to a small number).
//! assert!(budget::bytes_for::<f64>(&[1 << 40, 1 << 40]).is_none());
//! ```

use crate::error::{CoreError, Result};

/// Environment variable overriding the limit.
pub const LIMIT_VAR: &str = "ORMP_MAX_MEMORY";

/// The default limit: 8 GiB.
pub const DEFAULT_LIMIT: u64 = 8 << 30;

/// Bytes of `dims[0] * dims[1] * ...` values of `T`, or `None` on overflow.
pub fn bytes_for<T>(dims: &[usize]) -> Option<u64> {
    let mut n = std::mem::size_of::<T>() as u64;
    for &d in dims {
        n = n.checked_mul(u64::try_from(d).ok()?)?;
    }
    Some(n)
}

/// The limit in force: [`LIMIT_VAR`] if set and readable, else [`DEFAULT_LIMIT`].
pub fn limit() -> Result<u64> {
    match std::env::var(LIMIT_VAR) {
        Ok(v) => parse_size(&v).ok_or_else(|| {
            CoreError::invalid(
                LIMIT_VAR,
                &v,
                "expected bytes, optionally with a K, M, G or T suffix (e.g. 16G)",
            )
        }),
        Err(_) => Ok(DEFAULT_LIMIT),
    }
}

/// Errors unless `bytes` fits the limit in force ([`limit`]).
pub fn check(what: impl Into<String>, bytes: Option<u64>) -> Result<()> {
    check_with(what, bytes, limit()?)
}

/// Errors unless `bytes` fits `limit`.
pub fn check_with(what: impl Into<String>, bytes: Option<u64>, limit: u64) -> Result<()> {
    match bytes {
        Some(b) if b <= limit => Ok(()),
        _ => Err(CoreError::TooLarge {
            what: what.into(),
            bytes,
            limit,
        }),
    }
}

/// `"1.5 GiB"`; `"more than 16 EiB"` for `None`.
pub fn human_bytes(bytes: Option<u64>) -> String {
    let Some(b) = bytes else {
        return "more than 16 EiB".into();
    };
    const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// Parses `123`, `512M`, `16G`, `1.5T` (powers of 1024).
fn parse_size(s: &str) -> Option<u64> {
    let s = s.trim();
    let (num, mult) = match s.chars().last()?.to_ascii_uppercase() {
        'K' => (&s[..s.len() - 1], 1u64 << 10),
        'M' => (&s[..s.len() - 1], 1 << 20),
        'G' => (&s[..s.len() - 1], 1 << 30),
        'T' => (&s[..s.len() - 1], 1 << 40),
        _ => (s, 1),
    };
    let v: f64 = num.trim().parse().ok()?;
    let bytes = v * mult as f64;
    (v.is_finite() && v > 0.0 && bytes < u64::MAX as f64).then_some(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_multiply_with_overflow_checked() {
        assert_eq!(bytes_for::<f64>(&[3, 4]), Some(96));
        assert_eq!(bytes_for::<u8>(&[]), Some(1));
        // 2^32 x 2^32 cells of f64 overflow u64: refused rather than wrapped.
        assert_eq!(bytes_for::<f64>(&[1 << 32, 1 << 32]), None);
        let e = check_with("a grid", None, 1 << 30)
            .expect_err("refused")
            .to_string();
        assert!(
            e.contains("more than 16 EiB") && e.contains("1.0 GiB"),
            "{e}"
        );
    }

    #[test]
    fn limit_is_inclusive_and_names_the_variable() {
        assert!(check_with("x", Some(1024), 1024).is_ok());
        let e = check_with("a 10 x 10 matrix", Some(1025), 1024).expect_err("refused");
        let msg = e.to_string();
        assert!(
            msg.contains("a 10 x 10 matrix") && msg.contains("1.0 KiB") && msg.contains(LIMIT_VAR),
            "{msg}"
        );
    }

    #[test]
    fn sizes_parse_with_binary_suffixes() {
        assert_eq!(parse_size("123"), Some(123));
        assert_eq!(parse_size("512M"), Some(512 << 20));
        assert_eq!(parse_size("16g"), Some(16 << 30));
        assert_eq!(parse_size("1.5K"), Some(1536));
        assert_eq!(parse_size("-1G"), None);
        assert_eq!(parse_size("lots"), None);
        assert_eq!(human_bytes(Some(1536)), "1.5 KiB");
        assert_eq!(human_bytes(Some(80_000_000_000)), "74.5 GiB");
    }
}
