//! Fuzzing of the mission-file parser on stable Rust (proptest): arbitrary bytes, and
//! mutations of the annotated example (bytes flipped, inserted, deleted; numbers swapped
//! for hostile ones; truncation) into `Mission::from_str`. It never panics; a mission it
//! accepts passes its own `check()` again. Long run: `ORMP_FUZZ_CASES=200000 cargo test
//! -p mission --test fuzz_mission`.

use std::path::Path;

use mission::spec::Mission;
use proptest::prelude::*;

const EXAMPLE: &str = include_str!("../../../fixtures/missions/jacksboro.ron");

fn config() -> ProptestConfig {
    let cases = std::env::var("ORMP_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn parse(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    match Mission::from_str(&text, Path::new("fuzz.ron")) {
        Ok(m) => assert!(m.spec.check().is_ok()),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

/// Tokens a hostile editor might put in place of a number.
const TOKENS: [&str; 12] = [
    "NaN",
    "inf",
    "-inf",
    "-1.0",
    "0",
    "1e308",
    "-1e308",
    "18446744073709551615",
    "1e-320",
    "()",
    "None",
    "Some(",
];

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..2000)) {
        parse(&bytes);
    }

    #[test]
    fn mutations_of_the_example(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>(), 0u8..4), 1..8),
        token in 0usize..TOKENS.len(),
        cut in any::<usize>(),
    ) {
        let mut b = EXAMPLE.as_bytes().to_vec();
        for (at, byte, kind) in edits {
            let at = at % b.len().max(1);
            match kind {
                0 => b[at] ^= 1 << (byte % 8),
                1 => b.insert(at, byte),
                2 if !b.is_empty() => { b.remove(at); }
                _ => {
                    // Replace the number that starts at or after `at` by a token (on bytes:
                    // earlier edits may have broken the UTF-8).
                    if let Some(k) = b[at..].iter().position(u8::is_ascii_digit) {
                        let start = at + k;
                        let end = b[start..]
                            .iter()
                            .position(|c| !(c.is_ascii_digit() || *c == b'.' || *c == b'e'))
                            .map_or(b.len(), |e| start + e);
                        b.splice(start..end, TOKENS[token].bytes());
                    }
                }
            }
        }
        if cut % 3 == 0 {
            b.truncate(cut % (b.len() + 1));
        }
        parse(&b);
    }
}

#[test]
fn the_example_parses() {
    let m = Mission::from_str(EXAMPLE, Path::new("fixtures/missions/jacksboro.ron"))
        .expect("the example mission");
    assert_eq!(m.spec.name, "jacksboro");
    assert_eq!(m.base, Path::new("fixtures/missions"));
}
