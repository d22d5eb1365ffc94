//! Bad input never panics, aborts or hangs, and every failure names its cause (issue #9):
//! malformed `.asc` headers and cells, and dense solvers or samplers whose memory would
//! exceed the budget (refused before anything is allocated, with the estimate).

use std::path::Path;
use std::time::{Duration, Instant};

use ormp_core::CoreError;
use terrain_field::FieldError;
use terrain_field::asc::{parse_asc, read_asc, read_id_map, write_asc};
use terrain_field::conditional::{ConditionOptions, ConditionalField};
use terrain_field::kernel::Kernel;
use terrain_field::kl::{KlExpansion, KlOptions};
use terrain_field::sampler::{GridMethod, GridSampler, KroneckerSampler};
use terrain_field::{GeoRef, Grid};

const TAIL: &str = "xllcorner 0\nyllcorner 0\ncellsize 1\n";

/// `(line, message)` of the parse error of `text`, which must be one.
fn parse_err(text: &str) -> (usize, String) {
    match parse_asc(text, Path::new("bad.asc")) {
        Err(FieldError::Parse { line, message, .. }) => (line, message),
        other => panic!("expected a parse error for {text:?}, got {other:?}"),
    }
}

/// Asserts that `f` returns quickly (no allocation of the requested size happened).
fn quickly<T>(f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = f();
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    out
}

#[test]
fn overflowing_cell_counts_are_refused() {
    let text = format!("ncols 4294967296\nnrows 4294967296\n{TAIL}1 2\n");
    let (line, msg) = quickly(|| parse_err(&text));
    assert_eq!(line, 2);
    assert!(
        msg.contains("ncols 4294967296 x nrows 4294967296") && msg.contains("overflows"),
        "{msg}"
    );
}

#[test]
fn headers_claiming_more_cells_than_the_file_holds_name_fields_and_size() {
    for (ncols, nrows) in [("4294967296", "1"), ("999999999", "1"), ("3", "1000")] {
        let text = format!("ncols {ncols}\nnrows {nrows}\n{TAIL}1 2 3\n4 5 6\n");
        let (line, msg) = quickly(|| parse_err(&text));
        assert_eq!(line, 2, "{msg}");
        assert!(
            msg.contains(&format!("ncols {ncols} x nrows {nrows}"))
                && msg.contains(&format!("the file is only {} bytes", text.len()))
                && msg.contains("a digit and a separator"),
            "{msg}"
        );
    }
    // A file short of less than one row names the short row instead.
    let (line, msg) = parse_err(&format!("ncols 3\nnrows 2\n{TAIL}1 2 3\n4 5\n"));
    assert_eq!(line, 7);
    assert!(msg.contains("data row 2 has 2 values"), "{msg}");
}

#[test]
fn bad_counts_are_clear_errors() {
    for bad in ["0", "-3", "2.5", "1e3", "many", ""] {
        let text = format!("ncols {bad}\nnrows 2\n{TAIL}1 2\n3 4\n");
        if bad.is_empty() {
            let (_, msg) = parse_err(&text);
            assert!(msg.contains("`ncols` has no value"), "{msg}");
            continue;
        }
        let (line, msg) = parse_err(&text);
        assert_eq!(line, 1);
        assert!(
            msg.contains(&format!("`ncols` value `{bad}` is not a positive integer")),
            "{msg}"
        );
        let text = format!("ncols 2\nnrows {bad}\n{TAIL}1 2\n3 4\n");
        let (line, msg) = parse_err(&text);
        assert_eq!(line, 2);
        assert!(msg.contains("`nrows`"), "{msg}");
    }
}

#[test]
fn bad_cellsize_and_corners_are_clear_errors() {
    for bad in ["0", "-1", "-0.5"] {
        let text = format!("ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize {bad}\n1 2\n");
        let (line, msg) = parse_err(&text);
        assert_eq!(line, 5);
        assert!(msg.contains("`cellsize` must be positive"), "{msg}");
    }
    for bad in ["nan", "inf", "-inf", "1e999"] {
        let text = format!("ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize {bad}\n1 2\n");
        let (_, msg) = parse_err(&text);
        assert!(
            msg.contains("`cellsize`") && msg.contains("not a finite"),
            "{msg}"
        );
        let text = format!("ncols 2\nnrows 1\nxllcorner {bad}\nyllcorner 0\ncellsize 1\n1 2\n");
        let (line, msg) = parse_err(&text);
        assert_eq!(line, 3);
        assert!(
            msg.contains("`xllcorner`") && msg.contains("not a finite"),
            "{msg}"
        );
        let text = format!("ncols 2\nnrows 1\nxllcorner 0\nyllcenter {bad}\ncellsize 1\n1 2\n");
        let (line, msg) = parse_err(&text);
        assert_eq!(line, 4);
        assert!(msg.contains("`yllcenter`"), "{msg}");
        let text = format!("ncols 2\nnrows 1\n{TAIL}NODATA_value {bad}\n1 2\n");
        let (_, msg) = parse_err(&text);
        assert!(msg.contains("`NODATA_value`"), "{msg}");
    }
    // Finite corner and cell size whose extent overflows.
    let text = "ncols 2\nnrows 1\nxllcorner 1e308\nyllcorner 0\ncellsize 1e308\n1 2\n";
    let (_, msg) = parse_err(text);
    assert!(msg.contains("extent is not finite"), "{msg}");
}

#[test]
fn non_finite_cells_name_the_cell_and_line() {
    for bad in ["inf", "-inf", "nan", "NaN", "infinity", "1e999"] {
        let text = format!("ncols 3\nnrows 2\n{TAIL}NODATA_value -9999\n1 2 3\n4 {bad} 6\n");
        let (line, msg) = parse_err(&text);
        assert_eq!(line, 8, "{msg}");
        assert!(
            msg.contains("data row 2 (from the north), column 2")
                && msg.contains(&format!("`{bad}` is not a finite number"))
                && msg.contains("NODATA_value (-9999)"),
            "{msg}"
        );
    }
    // NODATA itself is fine.
    let g = parse_asc(
        &format!("ncols 2\nnrows 1\n{TAIL}NODATA_value -9999\n1 -9999\n"),
        Path::new("ok.asc"),
    )
    .expect("valid");
    assert!(g.is_nodata(g.data()[1]));
}

#[test]
fn readers_refuse_bad_files_with_path_and_line() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("huge.asc");
    std::fs::write(&path, format!("ncols 999999999\nnrows 1\n{TAIL}1 2\n")).expect("write");
    for e in [
        quickly(|| read_asc(&path)).expect_err("huge").to_string(),
        quickly(|| read_id_map(&path))
            .expect_err("huge")
            .to_string(),
    ] {
        assert!(
            e.contains("huge.asc:2:") && e.contains("ncols 999999999 x nrows 1"),
            "{e}"
        );
    }
    std::fs::write(&path, format!("ncols 2\nnrows 1\n{TAIL}1 inf\n")).expect("write");
    let e = read_id_map(&path).expect_err("inf").to_string();
    assert!(e.contains("huge.asc:6:") && e.contains("column 2"), "{e}");
}

#[test]
fn writers_are_atomic_and_name_the_path() {
    let dir = tempfile::tempdir().expect("tmp");
    let g = Grid::from_fn(3, 2, GeoRef::default(), |c, r| (c + 10 * r) as f64).expect("grid");
    let e = write_asc(dir.path().join("no/such/dir/out.asc"), &g).expect_err("no dir");
    assert!(e.to_string().contains("no/such/dir/out.asc"), "{e}");
    let path = dir.path().join("out.asc");
    std::fs::write(&path, "old").expect("write");
    write_asc(&path, &g).expect("write");
    assert_eq!(read_asc(&path).expect("read back"), g);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(names, ["out.asc"], "no temporary left behind");
}

/// The error must be the budget's, naming `what` and the estimate.
fn assert_too_large<T: std::fmt::Debug>(r: terrain_field::Result<T>, what: &str) {
    match r {
        Err(FieldError::Core(e @ CoreError::TooLarge { .. })) => {
            let msg = e.to_string();
            assert!(
                msg.contains(what) && msg.contains("would need") && msg.contains("over the limit"),
                "{msg}"
            );
        }
        other => panic!("expected TooLarge naming {what:?}, got {other:?}"),
    }
}

#[test]
fn kl_on_a_huge_grid_is_refused_without_allocating() {
    let se = Kernel::SquaredExponential { lx: 10.0, ly: 10.0 };
    let opts = KlOptions::default();
    assert_too_large(
        quickly(|| KlExpansion::on_grid(100_000, 100_000, 1.0, &se, &opts)),
        "100000 x 100000 grid",
    );
    // A non-separable kernel on 300 x 300 cells needs a dense 90000 x 90000 matrix.
    let radial = Kernel::ExponentialRadial { lx: 10.0, ly: 10.0 };
    assert_too_large(
        quickly(|| KlExpansion::on_grid(300, 300, 1.0, &radial, &opts)),
        "90000 points",
    );
    // Overflowing shapes too.
    assert_too_large(
        quickly(|| KlExpansion::on_grid(usize::MAX, 2, 1.0, &radial, &opts)),
        "grid",
    );
    let pts: Vec<[f64; 2]> = (0..30_000).map(|i| [i as f64, 0.0]).collect();
    assert_too_large(
        quickly(|| KlExpansion::new(&pts, &radial, &opts)),
        "30000 points",
    );
}

#[test]
fn samplers_and_conditioning_are_budget_checked() {
    let se = Kernel::SquaredExponential { lx: 10.0, ly: 10.0 };
    let m32 = Kernel::Matern32 { lx: 10.0, ly: 10.0 };
    assert_too_large(
        quickly(|| KroneckerSampler::new(100_000, 100_000, 1.0, &se, 1.0)),
        "Kronecker sampler",
    );
    for method in [GridMethod::Auto, GridMethod::Circulant] {
        assert_too_large(
            quickly(|| GridSampler::new(100_000, 100_000, 1.0, m32, method)),
            "circulant embedding",
        );
    }
    assert_too_large(
        quickly(|| GridSampler::new(300, 300, 1.0, m32, GridMethod::DenseKl)),
        "dense KL",
    );
    let obs = [[0.0, 0.0]];
    let pred: Vec<[f64; 2]> = (0..40_000).map(|i| [i as f64, 1.0]).collect();
    assert_too_large(
        quickly(|| {
            ConditionalField::from_kernel(
                &se,
                0.0,
                1.0,
                &obs,
                &[1.0],
                &pred,
                &ConditionOptions::default(),
            )
        }),
        "conditioning 40000 points",
    );
}
