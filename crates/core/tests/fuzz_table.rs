//! Fuzzing of the CSV table reader (`NumTable::parse`, the one every command's tables go
//! through) on stable Rust (proptest): arbitrary bytes, mutations of valid tables and hostile
//! cells. It never panics, holds no more rows than the input has bytes, and every error has
//! a message naming the file. Long run:
//! `ORMP_FUZZ_CASES=200000 cargo test -p ormp-core --test fuzz_table` (the test profile is
//! optimised, opt-level 2).

use std::path::Path;

use ormp_core::table::NumTable;
use proptest::prelude::*;

/// Cases per target: `ORMP_FUZZ_CASES`, else 256 (enough for CI, seconds in all).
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

/// One edit of a byte string; positions wrap around its current length.
#[derive(Debug, Clone)]
enum Op {
    Flip {
        at: usize,
        bit: u8,
    },
    Insert {
        at: usize,
        bytes: Vec<u8>,
    },
    Delete {
        at: usize,
        len: usize,
    },
    Truncate {
        at: usize,
    },
    Duplicate {
        at: usize,
        len: usize,
        to: usize,
    },
    /// Inserts dictionary token `token` at `at`.
    Splice {
        at: usize,
        token: usize,
    },
}

/// Separators, quotes, hostile numbers and bytes that are not UTF-8.
const DICT: [&[u8]; 20] = [
    b",",
    b"\"",
    b"\"\"",
    b"\n",
    b"\r\n",
    b"\r",
    b"nan",
    b"inf",
    b"-inf",
    b"1e309",
    b"-0",
    b"1e-320",
    b"18446744073709551616",
    b"\xff\xfe",
    b"\xef\xbb\xbf",
    b"\xc3",
    b"\0",
    b"x",
    b"a",
    b" ",
];

fn op() -> impl Strategy<Value = Op> {
    let at = any::<usize>();
    prop_oneof![
        (at, 0u8..8).prop_map(|(at, bit)| Op::Flip { at, bit }),
        (at, prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(at, bytes)| Op::Insert { at, bytes }),
        (at, 1usize..16).prop_map(|(at, len)| Op::Delete { at, len }),
        at.prop_map(|at| Op::Truncate { at }),
        (at, 1usize..32, any::<usize>()).prop_map(|(at, len, to)| Op::Duplicate { at, len, to }),
        (at, any::<usize>()).prop_map(|(at, token)| Op::Splice { at, token }),
    ]
}

fn mutate(seed: &[u8], ops: &[Op]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for op in ops {
        let n = b.len();
        match op {
            Op::Flip { at, bit } if n > 0 => b[at % n] ^= 1 << bit,
            Op::Insert { at, bytes } => {
                let at = at % (n + 1);
                b.splice(at..at, bytes.iter().copied());
            }
            Op::Delete { at, len } if n > 0 => {
                let at = at % n;
                b.drain(at..(at + len).min(n));
            }
            Op::Truncate { at } => b.truncate(at % (n + 1)),
            Op::Duplicate { at, len, to } if n > 0 => {
                let at = at % n;
                let piece = b[at..(at + len).min(n)].to_vec();
                let to = to % (n + 1);
                b.splice(to..to, piece);
            }
            Op::Splice { at, token } => {
                let at = at % (n + 1);
                b.splice(at..at, DICT[token % DICT.len()].iter().copied());
            }
            _ => {}
        }
    }
    b
}

const SEEDS: [&[u8]; 4] = [
    b"a,b\n1,2\n3,4\n",
    b"x, note ,y\n1.5,\"a, quoted\",2e-3\n-0,,inf\n",
    b"s,u,a\r\n0,1.25,-9.81\r\n0.5,1.5,0.0\r\n",
    b"k\n1\n2\n3\n4\n5\n6\n7\n8\n9\n10\n",
];

/// Parses `bytes` and, when it parses, asks every column for numbers and text-ness: no
/// panic, at most one row per input byte, numbers row-major and finite.
fn check(bytes: &[u8]) {
    let p = Path::new("fuzz.csv");
    match NumTable::parse(bytes, p) {
        Ok(t) => {
            assert!(t.len() <= bytes.len() && !t.is_empty());
            assert!(!t.headers().is_empty());
            let all: Vec<usize> = (0..t.headers().len()).collect();
            match t.numbers(&all) {
                Ok(v) => {
                    assert_eq!(v.len(), t.len() * all.len());
                    assert!(v.iter().all(|x| x.is_finite()));
                }
                Err(e) => assert!(e.to_string().starts_with("fuzz.csv:"), "{e}"),
            }
            for c in all {
                let _ = t.is_text_column(c);
            }
            let names: Vec<&str> = t.headers().iter().map(String::as_str).collect();
            assert_eq!(
                t.columns(&names).expect("own headers"),
                (0..names.len()).collect::<Vec<_>>()
            );
            assert!(t.column("\u{0}no such column").is_err());
        }
        Err(e) => {
            let m = e.to_string();
            assert!(
                m.starts_with("fuzz.csv:") && m.len() > "fuzz.csv:".len(),
                "{m}"
            );
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn csv_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        check(&bytes);
    }

    #[test]
    fn csv_mutations(k in 0..SEEDS.len(), ops in prop::collection::vec(op(), 1..8)) {
        check(&mutate(SEEDS[k], &ops));
    }

    #[test]
    fn csv_hostile_cells(
        header in prop::collection::vec("[a-z]{0,3}", 1..5),
        rows in prop::collection::vec(
            prop::collection::vec(
                prop_oneof![
                    "[-+0-9.eE]{0,8}",
                    prop::sample::select(vec!["nan", "inf", "1e309", "\"1\"", "\"", "\"a\"\"b\""])
                        .prop_map(str::to_string),
                ],
                0..6,
            ),
            0..6,
        ),
    ) {
        let mut text = header.join(",");
        text.push('\n');
        for r in rows {
            text.push_str(&r.join(","));
            text.push('\n');
        }
        check(text.as_bytes());
    }
}

/// Every prefix of every seed (truncation at each length), exhaustively.
#[test]
fn every_truncation_of_every_seed_is_refused_or_read() {
    for seed in SEEDS {
        for n in 0..=seed.len() {
            check(&seed[..n]);
        }
        assert!(NumTable::parse(seed, Path::new("s.csv")).is_ok());
    }
}
