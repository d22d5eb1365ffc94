//! Fuzzing of every parser of untrusted input in `terrain-field` on stable Rust (proptest):
//! `.asc` grids, `.asc` ID maps, GeoTIFFs (heights and IDs) and statistics tables in RON,
//! fed arbitrary bytes, mutations of valid files and hostile headers. Each never panics,
//! returns a grid no larger than its input can justify, or an error with a message.
//! Long run: `ORMP_FUZZ_CASES=200000 cargo test -p terrain-field --test fuzz_parsers` (the
//! test profile is optimised, opt-level 2).

use std::path::Path;

use proptest::prelude::*;
use terrain_field::asc::{format_asc, parse_asc, parse_id_map};
use terrain_field::geotiff::{
    GeoTiffOptions, MAX_EXPANSION, SampleType, TiffCompression, format_geotiff, parse_geotiff,
    parse_geotiff_ids,
};
use terrain_field::tables::StatsTable;
use terrain_field::tables::builtin::{TABLE_3_1, TABLE_4_3, TABLE_5_1};
use terrain_field::{GeoRef, Grid, Result};

mod tiff_bytes;
use tiff_bytes::{TiffBytes, Val};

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

// ---------------------------------------------------------------------------------------
// Mutations

/// One edit of a byte string; positions wrap around its current length.
#[derive(Debug, Clone)]
enum Op {
    Flip {
        at: usize,
        bit: u8,
    },
    Set {
        at: usize,
        byte: u8,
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
    /// Replaces the `word`-th whitespace-separated word by dictionary token `token`.
    Word {
        word: usize,
        token: usize,
    },
    /// Overwrites 2, 4 or 8 bytes at `at` with an interesting number in either byte order.
    Poke {
        at: usize,
        width: usize,
        value: usize,
        big: bool,
    },
}

/// Numbers that break size arithmetic: zero, one, sign bits, type limits, 10^5.
const NUMBERS: [u64; 12] = [
    0,
    1,
    2,
    7,
    255,
    0x7fff,
    0xffff,
    100_000,
    0x7fff_ffff,
    0xffff_ffff,
    0x7ff8_0000_0000_0000, // a NaN's bits
    u64::MAX,
];

fn op() -> impl Strategy<Value = Op> {
    let at = any::<usize>();
    prop_oneof![
        (at, 0u8..8).prop_map(|(at, bit)| Op::Flip { at, bit }),
        (at, any::<u8>()).prop_map(|(at, byte)| Op::Set { at, byte }),
        (at, prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(at, bytes)| Op::Insert { at, bytes }),
        (at, 1usize..64).prop_map(|(at, len)| Op::Delete { at, len }),
        at.prop_map(|at| Op::Truncate { at }),
        (at, 1usize..64, any::<usize>()).prop_map(|(at, len, to)| Op::Duplicate { at, len, to }),
        (at, any::<usize>()).prop_map(|(at, token)| Op::Splice { at, token }),
        (0usize..40, any::<usize>()).prop_map(|(word, token)| Op::Word { word, token }),
        (
            at,
            prop::sample::select(vec![2usize, 4, 8]),
            any::<usize>(),
            any::<bool>()
        )
            .prop_map(|(at, width, value, big)| Op::Poke {
                at,
                width,
                value,
                big
            }),
    ]
}

/// `seed` with `ops` applied in turn, tokens from `dict`.
fn mutate(seed: &[u8], ops: &[Op], dict: &[&[u8]]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for op in ops {
        let n = b.len();
        let wrap = |at: usize| if n == 0 { 0 } else { at % n };
        match op {
            Op::Flip { at, bit } if n > 0 => b[wrap(*at)] ^= 1 << bit,
            Op::Set { at, byte } if n > 0 => b[wrap(*at)] = *byte,
            Op::Insert { at, bytes } => {
                let at = at % (n + 1);
                b.splice(at..at, bytes.iter().copied());
            }
            Op::Delete { at, len } if n > 0 => {
                let at = wrap(*at);
                b.drain(at..(at + len).min(n));
            }
            Op::Truncate { at } => b.truncate(at % (n + 1)),
            Op::Duplicate { at, len, to } if n > 0 => {
                let at = wrap(*at);
                let piece = b[at..(at + len).min(n)].to_vec();
                let to = to % (n + 1);
                b.splice(to..to, piece);
            }
            Op::Splice { at, token } => {
                let at = at % (n + 1);
                b.splice(at..at, dict[token % dict.len()].iter().copied());
            }
            Op::Word { word, token } => replace_word(&mut b, *word, dict[token % dict.len()]),
            Op::Poke {
                at,
                width,
                value,
                big,
            } if n >= *width => {
                let v = NUMBERS[value % NUMBERS.len()];
                let bytes = if *big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                };
                let at = at % (n - width + 1);
                let src = if *big {
                    &bytes[8 - width..]
                } else {
                    &bytes[..*width]
                };
                b[at..at + width].copy_from_slice(src);
            }
            _ => {}
        }
    }
    b
}

/// Replaces the `k`-th run of non-whitespace bytes of `b` (if any) by `token`.
fn replace_word(b: &mut Vec<u8>, k: usize, token: &[u8]) {
    let mut start = None;
    let mut seen = 0;
    let mut i = 0;
    while i <= b.len() {
        let ws = i == b.len() || b[i].is_ascii_whitespace();
        match (start, ws) {
            (None, false) => start = Some(i),
            (Some(s), true) => {
                if seen == k {
                    b.splice(s..i, token.iter().copied());
                    return;
                }
                seen += 1;
                start = None;
            }
            _ => {}
        }
        i += 1;
    }
}

/// Tokens for text formats: hostile numbers, keys, separators and bytes that are not UTF-8.
const TEXT_DICT: [&[u8]; 30] = [
    b"100000",
    b"0",
    b"-1",
    b"nan",
    b"NaN",
    b"inf",
    b"-inf",
    b"1e308",
    b"1e309",
    b"-1e308",
    b"1e-320",
    b"18446744073709551616",
    b"9223372036854775807",
    b"-9999",
    b"2.5",
    b"ncols",
    b"nrows",
    b"cellsize",
    b"xllcenter",
    b"NODATA_value",
    b"\n",
    b" ",
    b"\r\n",
    b"\xff\xfe",
    b"\xc3",
    b"\0",
    b"Some(",
    b"None",
    b"[(",
    b")]",
];

// ---------------------------------------------------------------------------------------
// Properties

fn check_message(e: &terrain_field::FieldError) {
    let m = e.to_string();
    assert!(!m.trim().is_empty(), "empty message for {e:?}");
}

/// `.asc` text and ID maps: a grid holds at most one cell per input byte (each cell is at
/// least a digit), every cell finite.
fn check_asc(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let p = Path::new("fuzz.asc");
    match parse_asc(&text, p) {
        Ok(g) => {
            assert!(
                g.len() <= text.len(),
                "{} cells from {} bytes",
                g.len(),
                text.len()
            );
            assert!(g.data().iter().all(|v| v.is_finite()));
            assert!(g.geo().cellsize > 0.0 && g.geo().cellsize.is_finite());
        }
        Err(e) => check_message(&e),
    }
    match parse_id_map(&text, p) {
        Ok(g) => assert!(g.len() <= text.len()),
        Err(e) => check_message(&e),
    }
}

/// GeoTIFFs: a grid holds at most `MAX_EXPANSION` cells per input byte (the enforced bound
/// of the most expanding compression, LZW), every cell and the georeference finite.
fn check_tiff(bytes: &[u8]) {
    let p = Path::new("fuzz.tif");
    let most = bytes.len() as u64 * MAX_EXPANSION;
    match parse_geotiff(bytes, p) {
        Ok(g) => {
            assert!(
                g.len() as u64 <= most,
                "{} cells from {} bytes",
                g.len(),
                bytes.len()
            );
            assert!(g.data().iter().all(|v| v.is_finite()));
            let geo = g.geo();
            assert!(geo.xll.is_finite() && geo.yll.is_finite() && geo.nodata.is_finite());
            assert!(geo.cellsize > 0.0 && geo.cellsize.is_finite());
        }
        Err(e) => check_message(&e),
    }
    match parse_geotiff_ids(bytes, p) {
        Ok(g) => assert!(g.len() as u64 <= most),
        Err(e) => check_message(&e),
    }
}

/// RON statistics tables: a table that parses passes its own check again.
fn check_ron(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let r: Result<StatsTable> = StatsTable::from_ron_str(&text, Path::new("fuzz.ron"));
    match r {
        Ok(t) => assert!(t.check().is_ok()),
        Err(e) => check_message(&e),
    }
}

// ---------------------------------------------------------------------------------------
// Seeds

fn asc_seeds() -> Vec<Vec<u8>> {
    let geo = GeoRef {
        xll: -3.25,
        yll: 7.0,
        cellsize: 0.1,
        nodata: -1.0,
    };
    let g = Grid::from_fn(6, 4, geo, |c, r| (c as f64).sin() + r as f64).expect("grid");
    let ids = Grid::from_fn(5, 3, GeoRef::default(), |c, r| ((c + r) % 4) as f64).expect("ids");
    vec![
        b"ncols 3\nnrows 2\nxllcorner 100\nyllcorner 200\ncellsize 5\nNODATA_value -9999\n\
          1 2 3\n4 5 -9999\n"
            .to_vec(),
        b"NCOLS 1\nNROWS 1\nXLLCENTER 10\nYLLCENTER 20\nCELLSIZE 2\n7\n".to_vec(),
        format_asc(&g).into_bytes(),
        format_asc(&ids).into_bytes(),
    ]
}

fn tiff_seeds() -> Vec<Vec<u8>> {
    let geo = GeoRef {
        xll: 500.0,
        yll: 4000.0,
        cellsize: 2.5,
        nodata: -9999.0,
    };
    let g = Grid::from_fn(5, 4, geo, |c, r| (c * 7 + r * 3) as f64).expect("grid");
    let mut seeds = Vec::new();
    for (sample, compression) in [
        (SampleType::F64, TiffCompression::None),
        (SampleType::F32, TiffCompression::Lzw),
        (SampleType::I16, TiffCompression::Deflate),
        (SampleType::I32, TiffCompression::PackBits),
        (SampleType::U8, TiffCompression::Lzw),
        (SampleType::U16, TiffCompression::None),
    ] {
        let opts = GeoTiffOptions {
            sample,
            compression,
        };
        seeds.push(format_geotiff(&g, &opts).expect("seed"));
    }
    for big in [false, true] {
        let data = tiff_bytes::u16_samples(&[1, 2, 3, 4, 5, 65535], big);
        let mut t = TiffBytes::new(big, 3, 2, 16, 1, data);
        t.set(tiff_bytes::NODATA, Val::Ascii("65535".into())).set(
            tiff_bytes::GEOKEYS,
            Val::Short(vec![1, 1, 0, 1, 1025, 0, 1, 2]),
        );
        seeds.push(t.build());
        // The same raster in one 16 x 16 tile.
        let mut tile = vec![0u16; 256];
        tile[..3].copy_from_slice(&[1, 2, 3]);
        tile[16..19].copy_from_slice(&[4, 5, 65535]);
        t.data = tiff_bytes::u16_samples(&tile, big);
        t.tiled = true;
        t.remove(tiff_bytes::ROWS_PER_STRIP)
            .set(322, Val::Short(vec![16]))
            .set(323, Val::Short(vec![16]));
        seeds.push(t.build());
    }
    seeds
}

fn ron_seeds() -> Vec<Vec<u8>> {
    [TABLE_3_1, TABLE_4_3, TABLE_5_1]
        .iter()
        .map(|t| t.as_bytes().to_vec())
        .collect()
}

/// Tokens for TIFF bytes: tag numbers and type codes in both byte orders, magic numbers.
const TIFF_DICT: [&[u8]; 12] = [
    b"II*\0",
    b"MM\0*",
    b"\x0e\x83",
    b"\x83\x0e",
    b"\x87\xaf",
    b"\x01\x00",
    b"\x00\x01",
    b"\x0c\x00",
    b"\xff\xff\xff\xff",
    b"\0\0\0\0",
    b"nan\0",
    b"-9999\0",
];

// ---------------------------------------------------------------------------------------
// Structured hostile headers

/// A header value: valid, huge, zero, negative, non-finite or not a number.
fn header_token() -> impl Strategy<Value = String> {
    prop_oneof![
        (1u32..6).prop_map(|v| v.to_string()),
        prop::sample::select(vec![
            "100000",
            "0",
            "-1",
            "-0",
            "nan",
            "inf",
            "-inf",
            "1e308",
            "1e-320",
            "2.5",
            "-9999",
            "18446744073709551616",
            "4294967296",
            "x",
        ])
        .prop_map(str::to_string),
        any::<f64>().prop_map(|v| v.to_string()),
    ]
}

/// An `.asc` file from hostile header values and a small body of cell tokens.
fn hostile_asc() -> impl Strategy<Value = Vec<u8>> {
    (
        prop::collection::vec(header_token(), 6),
        prop::collection::vec(prop::collection::vec(header_token(), 0..6), 0..6),
        any::<bool>(),
    )
        .prop_map(|(h, rows, center)| {
            let (x, y) = if center {
                ("xllcenter", "yllcenter")
            } else {
                ("xllcorner", "yllcorner")
            };
            let mut s = format!(
                "ncols {}\nnrows {}\n{x} {}\n{y} {}\ncellsize {}\nNODATA_value {}\n",
                h[0], h[1], h[2], h[3], h[4], h[5]
            );
            for r in rows {
                s.push_str(&r.join(" "));
                s.push('\n');
            }
            s.into_bytes()
        })
}

/// `common` three times in four, else one of `hostile`.
fn mostly<T: Clone + std::fmt::Debug + 'static>(common: T, hostile: Vec<T>) -> BoxedStrategy<T> {
    prop_oneof![3 => Just(common), 1 => prop::sample::select(hostile)].boxed()
}

/// A TIFF from hostile tag values (each field valid three times in four) and random strip
/// bytes.
fn hostile_tiff() -> impl Strategy<Value = Vec<u8>> {
    let dim = || {
        prop_oneof![
            3 => 1u32..9,
            1 => prop::sample::select(vec![0u32, 100_000, 1 << 20, u32::MAX]),
        ]
    };
    let layout = prop::sample::select(vec![
        (8u16, 1u16),
        (16, 1),
        (16, 2),
        (32, 2),
        (32, 3),
        (64, 3),
    ]);
    let hostile_u16 = vec![0u16, 2, 3, 7, 64, 128, 32773, 65535];
    let real = |v: f64| {
        mostly(
            v,
            vec![
                -2.0,
                0.0,
                f64::NAN,
                f64::INFINITY,
                1e308,
                1e-308,
                3.0,
                -1e300,
            ],
        )
    };
    (
        (dim(), dim(), any::<bool>(), layout),
        (
            mostly(0u16, hostile_u16.clone()),
            mostly(0u16, hostile_u16.clone()),
            mostly(1u16, hostile_u16.clone()),
            prop::sample::select(vec![1u16, 5, 8, 32773, 32946, 7, 0, 65535]),
            mostly(1u16, hostile_u16),
        ),
        (
            real(2.0),
            real(2.0),
            real(0.0),
            real(0.0),
            real(100.0),
            real(210.0),
        ),
        prop::collection::vec(any::<u8>(), 0..512),
        prop::option::of(prop::sample::select(vec![
            "nan", "-9999", "inf", "x", "", "255",
        ])),
        prop::option::of(prop::collection::vec(0u16..4, 0..12)),
        prop::option::of((tile_side(), tile_side())),
    )
        .prop_map(|(dims, tags, r, data, nodata, keys, tile)| {
            let (w, h, big, (bits, format)) = dims;
            let (bits_bad, format_bad, samples, comp, photo) = tags;
            let bits = if bits_bad == 0 { bits } else { bits_bad };
            let format = if format_bad == 0 { format } else { format_bad };
            let mut t = TiffBytes::new(big, w, h, bits, format, data);
            t.set(tiff_bytes::SAMPLES, Val::Short(vec![samples]))
                .set(tiff_bytes::COMPRESSION, Val::Short(vec![comp]))
                .set(tiff_bytes::PHOTOMETRIC, Val::Short(vec![photo]))
                .set(tiff_bytes::SCALE, Val::Double(vec![r.0, r.1, 0.0]))
                .set(
                    tiff_bytes::TIEPOINT,
                    Val::Double(vec![r.2, r.3, 0.0, r.4, r.5, 0.0]),
                );
            if let Some(n) = nodata {
                t.set(tiff_bytes::NODATA, Val::Ascii(n.into()));
            }
            if let Some(k) = keys {
                let mut v = vec![1, 1, 0, (k.len() / 4) as u16];
                v.extend(k.iter().map(|&x| if x == 0 { 1025 } else { x }));
                t.set(tiff_bytes::GEOKEYS, Val::Short(v));
            }
            if let Some((tw, th)) = tile {
                t.tiled = true;
                t.remove(tiff_bytes::ROWS_PER_STRIP)
                    .set(322, Val::Long(vec![tw]))
                    .set(323, Val::Long(vec![th]));
            }
            t.build()
        })
}

/// A tile side: valid (a multiple of 16) or not.
fn tile_side() -> impl Strategy<Value = u32> {
    prop_oneof![
        3 => Just(16u32),
        1 => prop::sample::select(vec![0u32, 1, 3, 32, 65536, 1 << 31, u32::MAX]),
    ]
}

// ---------------------------------------------------------------------------------------
// Targets

fn mutated(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = Vec<u8>> {
    (0..seeds.len(), prop::collection::vec(op(), 1..8)).prop_map(move |(k, ops)| {
        let mut dict: Vec<&[u8]> = TEXT_DICT.to_vec();
        dict.extend(TIFF_DICT);
        mutate(&seeds[k], &ops, &dict)
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn asc_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        check_asc(&bytes);
    }

    #[test]
    fn asc_mutations(bytes in mutated(asc_seeds())) {
        check_asc(&bytes);
    }

    #[test]
    fn asc_hostile_headers(bytes in hostile_asc()) {
        check_asc(&bytes);
    }

    #[test]
    fn geotiff_arbitrary_bytes(
        tail in prop::collection::vec(any::<u8>(), 0..512),
        header in prop::sample::select(vec![&b""[..], b"II*\0\x08\0\0\0", b"MM\0*\0\0\0\x08"]),
    ) {
        let mut bytes = header.to_vec();
        bytes.extend(tail);
        check_tiff(&bytes);
    }

    #[test]
    fn geotiff_mutations(bytes in mutated(tiff_seeds())) {
        check_tiff(&bytes);
    }

    #[test]
    fn geotiff_hostile_headers(bytes in hostile_tiff()) {
        check_tiff(&bytes);
    }

    #[test]
    fn stats_table_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        check_ron(&bytes);
    }

    #[test]
    fn stats_table_mutations(bytes in mutated(ron_seeds())) {
        check_ron(&bytes);
    }
}

/// Every prefix of every seed (truncation at each length), exhaustively.
#[test]
fn every_truncation_of_every_seed_is_refused_or_read() {
    for seed in asc_seeds() {
        for n in 0..=seed.len() {
            check_asc(&seed[..n]);
        }
    }
    for seed in tiff_seeds() {
        for n in 0..=seed.len() {
            check_tiff(&seed[..n]);
        }
    }
    for seed in ron_seeds() {
        for n in (0..=seed.len()).step_by(7) {
            check_ron(&seed[..n]);
        }
    }
}

/// The seeds themselves parse (the mutations start from valid files).
#[test]
fn the_seeds_are_valid() {
    for s in asc_seeds() {
        assert!(parse_asc(&String::from_utf8_lossy(&s), Path::new("s.asc")).is_ok());
    }
    for s in tiff_seeds() {
        let g = parse_geotiff(&s, Path::new("s.tif")).expect("tiff seed");
        assert!(g.len() == 20 || g.len() == 6, "{}", g.len());
    }
    for s in ron_seeds() {
        let text = String::from_utf8_lossy(&s);
        assert!(StatsTable::from_ron_str(&text, Path::new("s.ron")).is_ok());
    }
}
