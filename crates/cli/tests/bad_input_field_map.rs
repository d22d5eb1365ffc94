//! Bad input to `ormp field` and `ormp map` (issue #9): every case exits with code 1 (2 for
//! a clap usage error) within seconds, stderr starts with `error:` and names the cause, and
//! nothing panics, aborts or hangs.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod common;
use common::{json, ormp};

/// Runs `ormp args`, which must fail with `code` quickly, and returns its stderr after
/// checking that it starts with `error:`, contains every `needle` and shows no panic or
/// backend debug dump.
fn fails(args: &[&str], code: i32, needles: &[&str]) -> String {
    let t = Instant::now();
    let out = ormp(args);
    let took = t.elapsed();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert!(took < Duration::from_secs(10), "{args:?} took {took:?}");
    assert!(err.starts_with("error:"), "{args:?}: {err}");
    for bad in [
        "panicked",
        "RUST_BACKTRACE",
        "Os {",
        "IoError",
        "DrawingError",
    ] {
        assert!(!err.contains(bad), "{args:?}: {err}");
    }
    for n in needles {
        assert!(err.contains(n), "{args:?}: missing {n:?} in {err}");
    }
    err
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

/// Writes `text` as `name` in `dir`.
fn file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

const TAIL: &str = "xllcorner 0\nyllcorner 0\ncellsize 1\n";

#[test]
fn malformed_raster_headers_are_refused_before_allocating() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("o.asc");
    let png = dir.path().join("o.png");
    for (name, header, needles) in [
        (
            "wrap.asc",
            "ncols 4294967296\nnrows 1\n",
            &[
                "wrap.asc:2:",
                "ncols 4294967296 x nrows 1",
                "the file is only",
            ][..],
        ),
        (
            "ovf.asc",
            "ncols 4294967296\nnrows 4294967296\n",
            &["ovf.asc:2:", "number of cells overflows"][..],
        ),
        (
            "huge.asc",
            "ncols 999999999\nnrows 1\n",
            &["huge.asc:2:", "ncols 999999999 x nrows 1", "bytes"][..],
        ),
        (
            "zero.asc",
            "ncols 0\nnrows 1\n",
            &["zero.asc:1:", "`ncols` value `0` is not a positive integer"][..],
        ),
        (
            "neg.asc",
            "ncols 2\nnrows -3\n",
            &["neg.asc:2:", "`nrows` value `-3` is not a positive integer"][..],
        ),
        (
            "frac.asc",
            "ncols 2.5\nnrows 1\n",
            &["frac.asc:1:", "`ncols` value `2.5`"][..],
        ),
    ] {
        let h = file(dir.path(), name, &format!("{header}{TAIL}1 2\n"));
        fails(
            &["map", "slope", "--height", s(&h), "--max", "--out", s(&out)],
            1,
            needles,
        );
        fails(&["map", "render", s(&h), "--out", s(&png)], 1, needles);
    }
    let h = file(
        dir.path(),
        "cs.asc",
        "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 0\n1 2\n",
    );
    fails(
        &["map", "render", s(&h), "--out", s(&png)],
        1,
        &["cs.asc:5:", "`cellsize` must be positive"],
    );
    let h = file(
        dir.path(),
        "corner.asc",
        "ncols 2\nnrows 1\nxllcorner inf\nyllcorner 0\ncellsize 1\n1 2\n",
    );
    fails(
        &["map", "render", s(&h), "--out", s(&png)],
        1,
        &[
            "corner.asc:3:",
            "`xllcorner` value `inf` is not a finite number",
        ],
    );
    assert!(!out.exists() && !png.exists(), "nothing written");
}

#[test]
fn non_finite_cells_name_the_cell() {
    let dir = tempfile::tempdir().expect("tmp");
    for bad in ["inf", "nan", "-inf"] {
        let h = file(
            dir.path(),
            "h.asc",
            &format!("ncols 3\nnrows 2\n{TAIL}1 2 3\n4 {bad} 6\n"),
        );
        fails(
            &[
                "map",
                "slope",
                "--height",
                s(&h),
                "--heading",
                "-45",
                "--out",
                s(&dir.path().join("o.asc")),
            ],
            1,
            &[
                "h.asc:7:",
                "data row 2 (from the north), column 2",
                &format!("`{bad}` is not a finite number"),
            ],
        );
    }
}

#[test]
fn field_kl_refuses_huge_dense_solves_with_the_estimate() {
    fails(
        &[
            "field",
            "kl",
            "--lengths",
            "10,10",
            "--grid",
            "100000x100000",
        ],
        1,
        &[
            "100000 x 100000 grid",
            "would need",
            "GiB",
            "ORMP_MAX_MEMORY",
        ],
    );
    fails(
        &[
            "field",
            "kl",
            "--kernel",
            "exp-radial",
            "--lengths",
            "10,10",
            "--grid",
            "300x300",
        ],
        1,
        &["90000 points", "would need", "301.8 GiB"],
    );
    fails(
        &[
            "field",
            "kl",
            "--lengths",
            "10,10",
            "--grid",
            "1000x1000",
            "--solver",
            "dense",
        ],
        1,
        &["1000000 points", "would need"],
    );
    fails(
        &[
            "field",
            "kl",
            "--lengths",
            "10,10",
            "--grid",
            "4294967296x4294967296",
            "--solver",
            "full",
        ],
        1,
        &["number of points overflows"],
    );
}

#[test]
fn field_kl_reads_negative_numbers_and_states_the_range() {
    let kl = |extra: &[&str]| {
        let mut a = vec!["field", "kl", "--lengths", "10,10", "--grid", "10x10"];
        a.extend_from_slice(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let run = |extra: &[&str], needles: &[&str]| {
        let a = kl(extra);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        fails(&a, 1, needles)
    };
    run(
        &["--energy", "-0.5"],
        &["--energy -0.5", "must lie in (0, 1]"],
    );
    run(&["--energy", "1.5"], &["--energy 1.5", "(0, 1]"]);
    run(&["--energy", "nan"], &["--energy NaN", "(0, 1]"]);
    run(
        &["--spacing", "-1"],
        &["--spacing -1", "positive and finite"],
    );
    fails(
        &["field", "kl", "--lengths", "-1,10", "--grid", "10x10"],
        1,
        &["--lengths `-1,10`", "positive and finite"],
    );
    fails(
        &["field", "kl", "--lengths", "10,10", "--grid", "-5x10"],
        1,
        &["--grid `-5x10`", "at least 1"],
    );
    fails(
        &["field", "kl", "--lengths", "10,10", "--grid", "0x10"],
        1,
        &["--grid `0x10`", "at least 1 cell"],
    );
    // A clap usage error (a missing value) is exit code 2.
    fails(
        &[
            "field",
            "kl",
            "--lengths",
            "10,10",
            "--grid",
            "10x10",
            "--energy",
        ],
        2,
        &["--energy"],
    );
    // The values in range still work.
    let v = json(&ormp(
        &kl(&["--energy", "0.5"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    ));
    assert!(v["energy"].as_f64().expect("energy") >= 0.5);
}

#[test]
fn field_sample_checks_the_count_and_the_grid() {
    let dir = tempfile::tempdir().expect("tmp");
    let small = file(
        dir.path(),
        "small.ron",
        "(grid: (ncols: 8, nrows: 6, cellsize: 1.0), mean: 1.3, std: 0.4, \
         kernel: SquaredExponential(lx: 3.0, ly: 3.0), quantity: \"height\", unit: \"m\")",
    );
    let big = file(
        dir.path(),
        "big.ron",
        "(grid: (ncols: 100000, nrows: 100000, cellsize: 1.0), mean: 0.0, std: 1.0, \
         kernel: Matern32(lx: 3.0, ly: 3.0))",
    );
    let out = dir.path().join("out");
    let sample = |spec: &Path, extra: &[&str], code: i32, needles: &[&str]| {
        let mut a = vec!["field", "sample", "--spec", s(spec), "--out", s(&out)];
        a.extend_from_slice(extra);
        fails(&a, code, needles)
    };
    sample(&small, &["--n", "0"], 1, &["--n 0", "at least 1"]);
    sample(&small, &["--n", "-3"], 1, &["--n -3", "at least 1"]);
    sample(
        &small,
        &["--n", "9223372036854775807"],
        1,
        &["9223372036854775807 realizations", "would need"],
    );
    sample(&big, &[], 1, &["100000 x 100000 grid", "would need", "TiB"]);
    sample(
        &small,
        &["--seed", "-1"],
        2,
        &["invalid value '-1' for '--seed"],
    );
    // A good spec with a quantity and unit still samples.
    let v = json(&ormp(&[
        "field",
        "sample",
        "--spec",
        s(&small),
        "--out",
        s(&out),
        "--n",
        "2",
        "--png",
    ]));
    assert_eq!(v["files"].as_array().expect("files").len(), 4);
}

#[test]
fn map_render_refuses_bad_sizes_names_and_legends() {
    let dir = tempfile::tempdir().expect("tmp");
    let cont = file(
        dir.path(),
        "height.asc",
        &format!("ncols 3\nnrows 2\n{TAIL}1.5 2 3\n4 5 6.25\n"),
    );
    let png = dir.path().join("h.png");
    let render = |extra: &[&str], needles: &[&str]| {
        let mut a = vec!["map", "render", s(&cont), "--out", s(&png)];
        a.extend_from_slice(extra);
        fails(&a, 1, needles)
    };
    for size in ["0", "1", "15", "100000", "-5"] {
        render(
            &["--size", size],
            &[&format!("--size {size}"), "between 16 and 10000 px"],
        );
    }
    render(
        &["--legend", "categorical"],
        &["--legend categorical", "continuous map", "holds 6.25"],
    );
    render(&["--range", "-inf,5"], &["--range `-inf,5`", "finite"]);
    render(
        &["--range", "-1,-5"],
        &["--range `-1,-5`", "MIN must be below MAX"],
    );
    fails(
        &[
            "map",
            "render",
            s(&cont),
            "--out",
            s(&dir.path().join("h.jpg")),
        ],
        1,
        &["h.jpg", "must end in `.png`"],
    );
    fails(
        &["map", "render", s(&cont), "--out", s(&dir.path().join("h"))],
        1,
        &["must end in `.png`"],
    );
    let nowhere = dir.path().join("no/such/dir/h.png");
    fails(
        &["map", "render", s(&cont), "--out", s(&nowhere)],
        1,
        &["cannot write the figure", "no/such/dir", "does not exist"],
    );
    assert!(!png.exists(), "nothing written");
    // In range, with negative colour-bar ends, it draws.
    let v = json(&ormp(&[
        "map",
        "render",
        s(&cont),
        "--out",
        s(&png),
        "--size",
        "16",
        "--legend",
        "continuous",
        "--range",
        "-1,10",
    ]));
    assert_eq!(v["ncols"].as_u64(), Some(3));
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.contains(".tmp")),
        "no temporary left: {names:?}"
    );
}
