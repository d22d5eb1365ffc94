//! The rows of the bad-input table (see `main.rs` for what a row asserts).

use crate::harness::Body::{Gen, Text};
use crate::harness::{Body, Case, F, Need, c, read_root};

/// An ESRI ASCII grid: the `ncols`/`nrows` lines, the usual corner and cell size, the data.
macro_rules! asc {
    ($head:literal, $data:literal) => {
        concat!($head, "xllcorner 0\nyllcorner 0\ncellsize 1\n", $data)
    };
}

const H2X2: F = (
    "h.asc",
    Text("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n0 0\n0 0\n"),
);
const PATH: F = ("p.csv", Text("x,y\n2,5\n18,5\n"));
const FAR_PATH: F = ("far.csv", Text("x,y\n2,5\n900,5\n"));
/// A path on the cells of [`IDS`], and one that leaves them at its second row.
const ON_IDS: F = ("on.csv", Text("x,y\n0.5,0.5\n1.5,0.5\n"));
const OFF_IDS: F = ("off.csv", Text("x,y\n0.5,0.5\n9,0.5\n"));
const NAN_PATH: F = ("nan.csv", Text("x,y\n0.5,0.5\nNaN,0.5\n"));
/// Observations along [`ON_IDS`]: good, without `speed`, with NaN, off the path, out of
/// order, an unknown column, and none.
const OBS: F = (
    "obs.csv",
    Text("point,speed,slope\n1,3.0,5.1\n2,3.1,10.2\n"),
);
const OBS_NO_SPEED: F = ("nospeed.csv", Text("point,slope\n1,5.1\n"));
const OBS_NAN: F = ("obsnan.csv", Text("point,speed\n1,3.0\n2,NaN\n"));
const OBS_OFF: F = ("obsoff.csv", Text("point,speed\n1,3.0\n3,3.0\n"));
const OBS_ORDER: F = ("obsorder.csv", Text("point,speed\n2,3.0\n1,3.0\n"));
const OBS_COLUMN: F = ("obscol.csv", Text("point,speed,moisture\n1,3.0,0.2\n"));
const OBS_EMPTY: F = ("obsempty.csv", Text("point,speed\n"));
/// Soil IDs with water (Table 3.1's ID 0) or NODATA in the second cell.
const WATER_IDS: F = (
    "water.asc",
    Text(asc!("ncols 2\nnrows 1\n", "NODATA_value -9999\n1 0\n")),
);
const HOLE_IDS: F = (
    "hole.asc",
    Text(asc!("ncols 2\nnrows 1\n", "NODATA_value -9999\n1 -9999\n")),
);
const IDS: F = (
    "ids.asc",
    Text(asc!("ncols 2\nnrows 1\n", "NODATA_value -9999\n1 2\n")),
);
const T43: F = (
    "t43.ron",
    Gen(|| read_root("fixtures/tables/table_4_3.ron")),
);
const SLOPE_IDS: F = (
    "slope.asc",
    Text(asc!("ncols 3\nnrows 2\n", "6 6 5\n6 1 5\n")),
);
const SOIL_2X2: F = ("soil.asc", Text(asc!("ncols 2\nnrows 2\n", "1 1\n1 4\n")));
const SOIL_ID9: F = (
    "soil.asc",
    Text(asc!("ncols 3\nnrows 2\n", "1 1 9\n1 4 2\n")),
);
const WRAP: F = (
    "wrap.asc",
    Text(asc!("ncols 4294967296\nnrows 1\n", "1 2\n")),
);
const OVF: F = (
    "ovf.asc",
    Text(asc!("ncols 4294967296\nnrows 4294967296\n", "1 2\n")),
);
const HUGE: F = (
    "huge.asc",
    Text(asc!("ncols 999999999\nnrows 1\n", "1 2\n")),
);
const ZERO: F = ("zero.asc", Text(asc!("ncols 0\nnrows 1\n", "1 2\n")));
const NEG: F = ("neg.asc", Text(asc!("ncols 2\nnrows -3\n", "1 2\n")));
const FRAC: F = ("frac.asc", Text(asc!("ncols 2.5\nnrows 1\n", "1 2\n")));
const CELL0: F = (
    "cs.asc",
    Text("ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 0\n1 2\n"),
);
const CORNER: F = (
    "corner.asc",
    Text("ncols 2\nnrows 1\nxllcorner inf\nyllcorner 0\ncellsize 1\n1 2\n"),
);
const INF: F = (
    "h.asc",
    Text(asc!("ncols 3\nnrows 2\n", "1 2 3\n4 inf 6\n")),
);
const NAN: F = (
    "h.asc",
    Text(asc!("ncols 3\nnrows 2\n", "1 2 3\n4 nan 6\n")),
);
const NEG_INF: F = (
    "h.asc",
    Text(asc!("ncols 3\nnrows 2\n", "1 2 3\n4 -inf 6\n")),
);
const OOPS: F = ("bad.asc", Text(asc!("ncols 2\nnrows 2\n", "1 2\n3 oops\n")));
const CONT: F = (
    "height.asc",
    Text(asc!("ncols 3\nnrows 2\n", "1.5 2 3\n4 5 6.25\n")),
);
const SPEC_SMALL: F = (
    "small.ron",
    Text(
        "(grid: (ncols: 8, nrows: 6, cellsize: 1.0), mean: 1.3, std: 0.4, kernel: SquaredExponential(lx: 3.0, ly: 3.0), quantity: \"height\", unit: \"m\")",
    ),
);
const SPEC_BIG: F = (
    "big.ron",
    Text(
        "(grid: (ncols: 100000, nrows: 100000, cellsize: 1.0), mean: 0.0, std: 1.0, kernel: Matern32(lx: 3.0, ly: 3.0))",
    ),
);
const SPEC_LX: F = (
    "bad.ron",
    Text(
        "(grid: (ncols: 4, nrows: 4, cellsize: 1.0),\n mean: 0.0, std: 1.0,\n kernel: SquaredExponential(lx: -1.0, ly: 1.0))",
    ),
);
const VEHICLE_BAD: F = ("v.ron", Text("(name: \"tank\",\n mass: oops)"));
const VEHICLE_SHIFTS: F = (
    "v.ron",
    Gen(|| {
        read_root("fixtures/vehicles/hmmwv_chrono.ron")
            .replace("upshift_rpm: 2500.0", "upshift_rpm: 1000.0")
    }),
);
const LETE: F = (
    "lete.ron",
    Gen(|| read_root("fixtures/soils/lete_sand.ron")),
);
const T: F = (
    "t.csv",
    Text("a,b,y\n0,0,1\n0.5,1,2\n1,0.25,0\n0.2,0.7,3\n"),
);
const EMPTY: F = ("empty.csv", Text(""));
const ONLY_Y: F = ("only.csv", Text("y\n1\n2\n3\n"));
const DUPCOL: F = ("dupcol.csv", Text("a,a,y\n0,0,1\n0.5,1,2\n1,0.25,0\n"));
const BAD_CELL: F = ("bad.csv", Text("a,b,y\n0,0,1\n0.5,oops,2\n1,0.25,0\n"));
const HOLE: F = ("hole.csv", Text("a,b,y\n0,0,1\n0.5,1,2\n1,0.25,\n"));
const NAN_Y: F = ("nan.csv", Text("a,b,y\n0,0,1\n0.5,1,NaN\n1,0.25,0\n"));
const INF_B: F = ("inf.csv", Text("a,b,y\n0,0,1\n0.5,1,2\n1,-inf,0\n"));
const RAGGED: F = ("ragged.csv", Text("a,b,y\n0,0,1\n0.5,2\n"));
const ONE: F = ("one.csv", Text("a,b,y\n0,0,1\n"));
const THREE: F = ("three.csv", Text("a,b,y\n0,0,1\n0.5,1,2\n1,0.25,0\n"));
/// NARX data tables: one path of 30 rows, one without `u`, one of text only.
const NARX_DATA: F = (
    "d.csv",
    Gen(|| {
        (0..30).fold("path,s,u,a\n".into(), |t: String, k| {
            t + &format!("0,{k},{},{}\n", k % 7, k % 5)
        })
    }),
);
const NARX_NO_U: F = ("nou.csv", Text("path,a\n0,1\n0,2\n"));
const TEXT_ONLY: F = ("t.csv", Text("name\nfoo\nbar\n"));
const NOT_A_MODEL: F = (
    "m.ron",
    Text("(format: \"ormp-narx\", version: 1, method: Oops)"),
);
const HEADER: F = ("header.csv", Text("a,b,y\n"));
const FLAT: F = ("flat.csv", Text("a,b,y\n0,0,2\n0.5,1,2\n1,0.25,2\n"));
const ROWS_40K: F = (
    "t.csv",
    Body::Rows {
        header: "x0,x1,y",
        rows: 40_000,
    },
);
const XQ: F = ("xq.csv", Text("x0,x1\n0.1,0.2\n"));
const JUNK: F = (
    "junk.ron",
    Text("(format: \"ormp-surrogate\",\n version: x)"),
);
const SHORT: F = ("short.csv", Text("x0,z\n0.1,0.2\n"));
const BADX: F = (
    "badx.csv",
    Text("x0,x1,note\n0.1,0.2,ok\n0.3,0.4,fine\n0.5,x,bad\n"),
);
const NANX: F = ("nanx.csv", Text("x0,x1\n0.1,0.2\nnan,0.4\n"));
const POP_ABC: F = ("pop.csv", Text("x1,x2\n0.5,1.0\n0.1,abc\n"));
const WIDE: F = ("wide.csv", Text("a,b,c\n1,2,3\n"));
const POP7: F = ("pop.csv", Gen(pop7));
/// One disc obstacle for RRT*.
const DISC: F = ("o.csv", Text("cx,cy,r\n50,50,10\n"));

/// Twenty points of the seven Table 4.2 inputs that echo-sim evaluates (slope = row).
fn pop7() -> String {
    let mut pop = String::from("slope,k_phi,k_c,n,c,phi,k\n");
    for k in 0..20 {
        pop.push_str(&format!("{},1000000,1000000,1,100,30,0.01\n", k % 15));
    }
    pop
}

#[rustfmt::skip]
/// A 4 x 3 GO/NO-GO map with a NO-GO wall in column 2 (rows from the north), one with a gap
/// in the wall, one holding 0.5, and edge lists: good, with a repeated edge, with a word.
const WALL: F = (
    "wall.asc",
    Text(asc!("ncols 4\nnrows 3\n", "NODATA_value -9999\n1 1 0 1\n1 1 0 1\n1 1 0 1\n")),
);
const GAP: F = (
    "gap.asc",
    Text(asc!(
        "ncols 4\nnrows 3\n",
        "NODATA_value -9999\n1 1 0 1\n1 1 1 1\n1 1 0 1\n"
    )),
);
const HALF: F = (
    "half.asc",
    Text(asc!("ncols 2\nnrows 1\n", "NODATA_value -9999\n1 0.5\n")),
);
const EDGES: F = ("e.csv", Text("u,v,length\n1,2,1.5\n2,3,1\n7,8,1\n"));
const EDGES_DUP: F = ("dup.csv", Text("u,v,length\n1,2,1.5\n2,1,3\n"));
const EDGES_WORD: F = ("word.csv", Text("u,v,length\n1,2,x\n"));

pub(crate) const CASES: &[Case] = &[
    // narx.
    c("an unknown NARX method", "narx train --data {dir}/d.csv --method arima --out {dir}/m.ron", &[NARX_DATA], 1, &["unknown method `arima`", "dena-diff-gp"]),
    c("NARX lags of zero", "narx train --data {dir}/d.csv --method gp-narx --lags 0,3 --out {dir}/m.ron", &[NARX_DATA], 1, &["--lags must be two whole numbers P,Q of at least 1", "`0,3`"]),
    c("NARX data without heights", "narx train --data {dir}/nou.csv --method gp-narx --out {dir}/m.ron", &[NARX_NO_U], 1, &["nou.csv", "no column `u`"]),
    c("NARX lags longer than the data", "narx train --data {dir}/d.csv --method dena-gp --lags 40,40 --out {dir}/m.ron", &[NARX_DATA], 1, &["the longest series has 30 samples", "lags 40,40"]),
    c("a negative learning rate", "narx train --data {dir}/d.csv --method narx-net --lags 3,3 --learning-rate -1 --out {dir}/m.ron", &[NARX_DATA], 1, &["learning_rate"]),
    c("an LSTM dropout of 1", "narx train --data {dir}/d.csv --method lstm --lags 3,3 --dropout 1 --out {dir}/m.ron", &[NARX_DATA], 1, &["dropout"]),
    c("a zero-width NARX-Net layer", "narx train --data {dir}/d.csv --method narx-net --lags 3,3 --hidden 8,0 --out {dir}/m.ron", &[NARX_DATA], 1, &["hidden"]),
    c("clustering a table of text", "narx cluster --data {dir}/t.csv", &[TEXT_ONLY], 1, &["t.csv", "no numeric column"]),
    c("a mixture of zero components", "narx cluster --data {dir}/d.csv --components 0", &[NARX_DATA], 2, &["--components", "must be at least 1"]),
    c("a NARX model file that is not one", "narx predict --model {dir}/m.ron --path-data {dir}/d.csv --out {dir}/a.csv", &[NOT_A_MODEL, NARX_DATA], 1, &["m.ron", "Oops"]),
    c("ride series with a zero spacing", "narx data --height {dir}/h.asc --paths {dir}/p.csv --ds 0 --out {dir}/d2.csv", &[H2X2, PATH], 1, &["--ds must be a positive spacing"]),
    c("a ride path off the map", "narx data --height {dir}/h.asc --paths {dir}/far.csv --out {dir}/d2.csv", &[H2X2, FAR_PATH], 1, &["riding", "far.csv", "path point 1"]),
    c("predicting without a path", "narx predict --model {dir}/m.ron --out {dir}/a.csv", &[NOT_A_MODEL], 1, &["m.ron"]),
    // plan.
    c("a malformed edge list (an edge twice)", "plan --graph {dir}/dup.csv --planner dijkstra --start 1 --goal 2 --out {dir}/p", &[EDGES_DUP], 1, &["dup.csv line 3", "repeats line 2"]),
    c("an edge list with a word for a length", "plan --graph {dir}/word.csv --planner physarum --start 1 --goal 2 --out {dir}/p", &[EDGES_WORD], 1, &["word.csv line 2", "length `x` is not a number"]),
    c("a start node not in the edge list", "plan --graph {dir}/e.csv --planner dijkstra --start 5 --goal 2 --out {dir}/p", &[EDGES], 1, &["--start 1", "node 5 is not in"]),
    c("a goal in another part of the graph", "plan --graph {dir}/e.csv --planner physarum --start 1 --goal 8 --out {dir}/p", &[EDGES], 1, &["no path from start 1 to goal 1"]),
    c("a start in NO-GO", "plan --gonogo {dir}/wall.asc --planner dijkstra --start 2.5,1.5 --goal 0.5,0.5 --out {dir}/p", &[WALL], 1, &["start 1", "(2.5, 1.5) lies in NO-GO"]),
    c("a goal off the map", "plan --gonogo {dir}/gap.asc --planner astar --start 0.5,0.5 --goal 9,0.5 --out {dir}/p", &[GAP], 1, &["goal 1", "(9, 0.5) is off the map"]),
    c("an unreachable goal", "plan --gonogo {dir}/wall.asc --planner dijkstra --start 0.5,0.5 --goal 3.5,0.5 --out {dir}/p", &[WALL], 1, &["no path from start 1 to goal 1"]),
    c("an unreachable goal (Physarum, navmesh)", "plan --gonogo {dir}/wall.asc --planner physarum --mesh navmesh --start 0.5,0.5 --goal 3.5,0.5 --out {dir}/p", &[WALL], 1, &["no path from start 1 to goal 1"]),
    c("two starts and one goal", "plan --gonogo {dir}/gap.asc --planner physarum --start 0.5,0.5 --start 0.5,2.5 --goal 3.5,0.5 --out {dir}/p", &[GAP], 1, &["2 --start and 1 --goal"]),
    c("a GO/NO-GO map holding 0.5", "plan --gonogo {dir}/half.asc --planner dijkstra --start 0.5,0.5 --goal 1.5,0.5 --out {dir}/p", &[HALF], 1, &["half.asc", "holds 0.5"]),
    c("connectivity 5", "plan --gonogo {dir}/gap.asc --planner dijkstra --connectivity 5 --start 0.5,0.5 --goal 3.5,0.5 --out {dir}/p", &[GAP], 1, &["connectivity 5: use 4, 8 or 16"]),
    c("a start that is not X,Y", "plan --gonogo {dir}/gap.asc --planner dijkstra --start 0.5 --goal 3.5,0.5 --out {dir}/p", &[GAP], 1, &["--start 1 `0.5`", "expected X,Y"]),
    c("an unknown planner", "plan --gonogo {dir}/gap.asc --planner rrt --start 0.5,0.5 --goal 3.5,0.5 --out {dir}/p", &[GAP], 2, &["'rrt'", "dijkstra"]),
    c("a zero Physarum threshold", "plan --gonogo {dir}/gap.asc --planner physarum --threshold 0 --start 0.5,0.5 --goal 3.5,0.5 --out {dir}/p", &[GAP], 1, &["--threshold 0 must be a positive number"]),
    // Raster headers that lie, cells that are not finite numbers.
    c("map slope: a cell count that wraps 32 bits", "map slope --height {dir}/wrap.asc --max --out {dir}/o.asc", &[WRAP], 1, &["wrap.asc:2:", "ncols 4294967296 x nrows 1", "the file is only"]),
    c("map render: a cell count that wraps 32 bits", "map render {dir}/wrap.asc --out {dir}/o.png", &[WRAP], 1, &["wrap.asc:2:", "ncols 4294967296 x nrows 1 = 4294967296 cells needs at least"]),
    c("map slope: a cell count that overflows 64 bits", "map slope --height {dir}/ovf.asc --max --out {dir}/o.asc", &[OVF], 1, &["ovf.asc:2:", "number of cells overflows"]),
    c("map render: a cell count that overflows 64 bits", "map render {dir}/ovf.asc --out {dir}/o.png", &[OVF], 1, &["ovf.asc:2:", "number of cells overflows"]),
    c("map slope: a billion cells in a small file", "map slope --height {dir}/huge.asc --max --out {dir}/o.asc", &[HUGE], 1, &["huge.asc:2:", "ncols 999999999 x nrows 1", "bytes"]),
    c("map render: a billion cells in a small file", "map render {dir}/huge.asc --out {dir}/o.png", &[HUGE], 1, &["huge.asc:2:", "ncols 999999999 x nrows 1", "bytes"]),
    c("map slope: ncols 0", "map slope --height {dir}/zero.asc --max --out {dir}/o.asc", &[ZERO], 1, &["zero.asc:1:", "`ncols` value `0` is not a positive integer"]),
    c("map render: ncols 0", "map render {dir}/zero.asc --out {dir}/o.png", &[ZERO], 1, &["zero.asc:1:", "`ncols` value `0` is not a positive integer"]),
    c("map slope: nrows -3", "map slope --height {dir}/neg.asc --max --out {dir}/o.asc", &[NEG], 1, &["neg.asc:2:", "`nrows` value `-3` is not a positive integer"]),
    c("map render: nrows -3", "map render {dir}/neg.asc --out {dir}/o.png", &[NEG], 1, &["neg.asc:2:", "`nrows` value `-3` is not a positive integer"]),
    c("map slope: ncols 2.5", "map slope --height {dir}/frac.asc --max --out {dir}/o.asc", &[FRAC], 1, &["frac.asc:1:", "`ncols` value `2.5`"]),
    c("map render: ncols 2.5", "map render {dir}/frac.asc --out {dir}/o.png", &[FRAC], 1, &["frac.asc:1:", "`ncols` value `2.5`"]),
    c("a cell size of 0", "map render {dir}/cs.asc --out {dir}/o.png", &[CELL0], 1, &["cs.asc:5:", "`cellsize` must be positive"]),
    c("an infinite corner", "map render {dir}/corner.asc --out {dir}/o.png", &[CORNER], 1, &["corner.asc:3:", "`xllcorner` value `inf` is not a finite number"]),
    c("an infinite height", "map slope --height {dir}/h.asc --heading -45 --out {dir}/o.asc", &[INF], 1, &["h.asc:7:", "data row 2 (from the north), column 2", "`inf` is not a finite number"]),
    c("a NaN height", "map slope --height {dir}/h.asc --heading -45 --out {dir}/o.asc", &[NAN], 1, &["h.asc:7:", "data row 2 (from the north), column 2", "`nan` is not a finite number"]),
    c("a -inf height", "map slope --height {dir}/h.asc --heading -45 --out {dir}/o.asc", &[NEG_INF], 1, &["h.asc:7:", "data row 2 (from the north), column 2", "`-inf` is not a finite number"]),
    c("map render: an infinite value", "map render {dir}/h.asc --out {dir}/o.png", &[INF], 1, &["`inf` is not a finite number"]),
    c("a word among the heights", "map slope --height {dir}/bad.asc --max --out /dev/null", &[OOPS], 1, &["bad.asc:7", "oops"]),
    // field kl: dense solvers, ranges, negative numbers.
    c("field kl on a 100000 x 100000 grid", "field kl --lengths 10,10 --grid 100000x100000", &[], 1, &["100000 x 100000 grid", "would need", "GiB", "ORMP_MAX_MEMORY"]),
    c("a dense exp-radial KL of 90000 points", "field kl --kernel exp-radial --lengths 10,10 --grid 300x300", &[], 1, &["90000 points", "would need", "301.8 GiB"]),
    c("--solver dense on a million points", "field kl --lengths 10,10 --grid 1000x1000 --solver dense", &[], 1, &["1000000 points", "would need"]),
    c("a grid whose point count overflows", "field kl --lengths 10,10 --grid 4294967296x4294967296 --solver full", &[], 1, &["number of points overflows"]),
    c("an unreadable memory limit", "field kl --lengths 10,10 --grid 300x300 --solver dense", &[], 1, &["ORMP_MAX_MEMORY", "lots"]).env(&[("ORMP_MAX_MEMORY", "lots")]),
    c("a negative energy fraction", "field kl --lengths 10,10 --grid 10x10 --energy -0.5", &[], 1, &["--energy -0.5", "must lie in (0, 1]"]),
    c("an energy fraction above 1", "field kl --lengths 10,10 --grid 10x10 --energy 1.5", &[], 1, &["--energy 1.5", "(0, 1]"]),
    c("a NaN energy fraction", "field kl --lengths 10,10 --grid 10x10 --energy nan", &[], 1, &["--energy NaN", "(0, 1]"]),
    c("a negative spacing", "field kl --lengths 10,10 --grid 10x10 --spacing -1", &[], 1, &["--spacing -1", "positive and finite"]),
    c("a negative correlation length", "field kl --lengths -1,10 --grid 10x10", &[], 1, &["--lengths `-1,10`", "positive and finite"]),
    c("one correlation length", "field kl --lengths 3 --grid 4x4", &[], 1, &["--lengths `3`", "expected two values"]),
    c("a negative grid side", "field kl --lengths 10,10 --grid -5x10", &[], 1, &["--grid `-5x10`", "at least 1"]),
    c("a grid side of 0", "field kl --lengths 10,10 --grid 0x10", &[], 1, &["--grid `0x10`", "at least 1 cell"]),
    c("a flag without its value", "field kl --lengths 10,10 --grid 10x10 --energy", &[], 2, &["--energy"]),
    // field sample.
    c("0 realizations", "field sample --spec {dir}/small.ron --out {dir}/out --n 0", &[SPEC_SMALL], 2, &["'0' for '--n <N>'", "at least 1"]),
    c("-3 realizations", "field sample --spec {dir}/small.ron --out {dir}/out --n -3", &[SPEC_SMALL], 2, &["'-3' for '--n <N>'", "at least 1"]),
    c("2^63 realizations", "field sample --spec {dir}/small.ron --out {dir}/out --n 9223372036854775807", &[SPEC_SMALL], 1, &["9223372036854775807 realizations", "would need"]),
    c("a 100000 x 100000 field", "field sample --spec {dir}/big.ron --out {dir}/out", &[SPEC_BIG], 1, &["100000 x 100000 grid", "would need", "TiB"]),
    c("field sample --seed -1", "field sample --spec {dir}/small.ron --out {dir}/out --seed -1", &[SPEC_SMALL], 2, &["'--seed <SEED>'", "non-negative integer, 0 to 18446744073709551615"]),
    c("a negative correlation length in a spec", "field sample --spec {dir}/bad.ron --out {dir}/out", &[SPEC_LX], 1, &["field spec ", "bad.ron: invalid parameter `lx` = -1"]),
    // map render: sizes, names, legends.
    c("a figure of size 0", "map render {dir}/height.asc --out {dir}/h.png --size 0", &[CONT], 1, &["--size 0", "between 16 and 10000 px"]),
    c("a figure of size 1", "map render {dir}/height.asc --out {dir}/h.png --size 1", &[CONT], 1, &["--size 1", "between 16 and 10000 px"]),
    c("a figure of size 15", "map render {dir}/height.asc --out {dir}/h.png --size 15", &[CONT], 1, &["--size 15", "between 16 and 10000 px"]),
    c("a figure of size 100000", "map render {dir}/height.asc --out {dir}/h.png --size 100000", &[CONT], 1, &["--size 100000", "between 16 and 10000 px"]),
    c("a figure of size -5", "map render {dir}/height.asc --out {dir}/h.png --size -5", &[CONT], 1, &["--size -5", "between 16 and 10000 px"]),
    c("a categorical legend on a continuous map", "map render {dir}/height.asc --out {dir}/h.png --legend categorical", &[CONT], 1, &["--legend categorical", "continuous map", "holds 6.25"]),
    c("an infinite colour-bar end", "map render {dir}/height.asc --out {dir}/h.png --range -inf,5", &[CONT], 1, &["--range `-inf,5`", "finite"]),
    c("a reversed colour-bar range", "map render {dir}/height.asc --out {dir}/h.png --range -1,-5", &[CONT], 1, &["--range `-1,-5`", "MIN must be below MAX"]),
    c("a figure named .jpg", "map render {dir}/height.asc --out {dir}/h.jpg", &[CONT], 1, &["h.jpg", "must end in `.png`"]),
    c("a figure name without .png", "map render {dir}/height.asc --out {dir}/h", &[CONT], 1, &["must end in `.png`"]),
    c("a figure in a missing directory", "map render {dir}/height.asc --out {dir}/no/such/dir/h.png", &[CONT], 1, &["cannot write the figure", "no/such/dir", "does not exist"]),
    // sim speed / sweep / ride: vehicles, ranges, sizes.
    c("an unknown vehicle (speed)", "sim speed --vehicle tank --slope 3 --soil {dir}/lete.ron", &[LETE], 1, &["unknown vehicle `tank`: not a built-in (hmmwv, gator) and no such file"]),
    c("an unknown vehicle (sweep)", "sim sweep --vehicle tank --n 5 --out {dir}/s.csv", &[], 1, &["unknown vehicle `tank`", "hmmwv, gator"]),
    c("an unknown vehicle (ride)", "sim ride --vehicle tank --height {dir}/h.asc --path {dir}/p.csv --out {dir}/r.csv", &[H2X2, PATH], 1, &["unknown vehicle `tank`", "hmmwv, gator"]),
    c("a missing vehicle file", "sim speed --vehicle {dir}/none.ron --slope 3 --soil {dir}/lete.ron", &[LETE], 1, &["unknown vehicle", "none.ron", "no such file"]),
    c("a shift schedule that shifts up below its downshift", "sim speed --vehicle {dir}/v.ron --slope 3 --soil {dir}/lete.ron", &[VEHICLE_SHIFTS, LETE], 1, &["v.ron", "transmission.shift_schedule.upshift_rpm", "must exceed downshift_rpm"]),
    c("a malformed vehicle file", "sim speed --vehicle {dir}/v.ron --slope 3 --soil {dir}/lete.ron", &[VEHICLE_BAD, LETE], 1, &["v.ron:2:"]),
    c("a downhill slope", "sim speed --slope -3 --soil {dir}/lete.ron", &[LETE], 1, &["slope_deg", "= -3", "must lie in [0, 90) degrees"]),
    c("a vertical slope", "sim speed --slope 90 --soil {dir}/lete.ron", &[LETE], 1, &["slope_deg", "must lie in [0, 90) degrees"]),
    c("a negative k_phi", "sim speed --slope 3 --kphi -1 --kc 1 --n 1 --c 1 --phi 30 --janosi 0.01", &[], 1, &["`k_phi`", "= -1", "must be >= 0"]),
    c("a sinkage exponent above 5", "sim speed --slope 3 --kphi 1e6 --kc 1 --n 6 --c 1 --phi 30 --janosi 0.01", &[], 1, &["`n`", "must lie in (0, 5]"]),
    c("soil parameters missing", "sim speed --slope 8 --kphi 1e7", &[], 1, &["missing --kc, --n, --c, --phi, --janosi"]),
    c("sweep --seed -1", "sim sweep --n 5 --seed -1 --out {dir}/s.csv", &[], 2, &["'--seed <SEED>'", "the seed must be a non-negative integer, 0 to 18446744073709551615"]),
    c("a sweep of 0 rows", "sim sweep --n 0 --out {dir}/s.csv", &[], 2, &["'--n <N>'", "must be at least 1"]),
    c("a sweep of -4 rows", "sim sweep --n -4 --out {dir}/s.csv", &[], 2, &["'-4' for '--n <N>'", "whole number of at least 1"]),
    c("a sweep of 2.5 rows", "sim sweep --n 2.5 --out {dir}/s.csv", &[], 2, &["'2.5' for '--n <N>'", "whole number of at least 1"]),
    c("sweep bounds with lower > upper", "sim sweep --n 5 --bounds n=3:1 --out {dir}/s.csv", &[], 1, &["`n.upper` = 1: must be finite and greater than the lower bound"]),
    c("sweep bounds on an unknown input", "sim sweep --n 5 --bounds foo=1:2 --out {dir}/s.csv", &[], 1, &["not an input of Table 4.2 (slope_deg, k_phi"]),
    c("sweep bounds without a range", "sim sweep --n 5 --bounds n=0.8 --out {dir}/s.csv", &[], 1, &["expected NAME=LO:HI"]),
    c("sweep bounds of a log input from zero", "sim sweep --n 5 --bounds k_phi=0:1e9 --out {dir}/s.csv", &[], 1, &["positive on a log10 scale"]),
    c("a sweep --out that is a directory", "sim sweep --n 5 --out {dir}", &[], 1, &["is a directory"]),
    c("a ride time step of 1 ns", "sim ride --height {dir}/h.asc --path {dir}/p.csv --throttle 1 --dt 1e-9 --out {dir}/r.csv", &[H2X2, PATH], 1, &["t_end / dt = 6.000e10 steps, over the limit"]),
    c("a standing ride of 1e9 s", "sim ride --height {dir}/h.asc --path {dir}/p.csv --speed 0 --t-end 1e9 --out {dir}/r.csv", &[H2X2, PATH], 1, &["over the limit of 1e8"]),
    c("a negative ride time step", "sim ride --height {dir}/h.asc --path {dir}/p.csv --dt -1 --out {dir}/r.csv", &[H2X2, PATH], 1, &["dt", "must be in (0, 0.01] s"]),
    c("a throttle of 2", "sim ride --height {dir}/h.asc --path {dir}/p.csv --throttle 2 --out {dir}/r.csv", &[H2X2, PATH], 1, &["throttle", "must be in [0, 1]"]),
    c("a negative target speed", "sim ride --height {dir}/h.asc --path {dir}/p.csv --speed -1 --out {dir}/r.csv", &[H2X2, PATH], 1, &["speed >= 0"]),
    c("recording every 0th step", "sim ride --height {dir}/h.asc --path {dir}/p.csv --record-every 0 --out {dir}/r.csv", &[H2X2, PATH], 2, &["'--record-every <RECORD_EVERY>'", "must be at least 1"]),
    c("a path leaving the height map", "sim ride --height {dir}/h.asc --path {dir}/far.csv --out {dir}/r.csv", &[H2X2, FAR_PATH], 1, &["outside the height field"]),
    // gp fit: files, columns, cells, sizes, options.
    c("a missing training file", "gp fit --train {dir}/nope.csv --target y --out {dir}/m.ron", &[], 1, &["nope.csv"]),
    c("an empty training file", "gp fit --train {dir}/empty.csv --target y --out {dir}/m.ron", &[EMPTY], 1, &["empty.csv", "header"]),
    c("a missing target column", "gp fit --train {dir}/t.csv --target speed --out {dir}/m.ron", &[T], 1, &["t.csv", "no column `speed`"]),
    c("a missing --inputs column", "gp fit --train {dir}/t.csv --target y --inputs a,c --out {dir}/m.ron", &[T], 1, &["t.csv", "no column `c`"]),
    c("the target among the inputs", "gp fit --train {dir}/t.csv --target y --inputs a,y --out {dir}/m.ron", &[T], 1, &["target column `y`"]),
    c("no input columns", "gp fit --train {dir}/only.csv --target y --out {dir}/m.ron", &[ONLY_Y], 1, &["no input columns"]),
    c("a column name twice", "gp fit --train {dir}/dupcol.csv --target y --out {dir}/m.ron", &[DUPCOL], 1, &["dupcol.csv:1", "`a` appears twice"]),
    c("a word in a training cell", "gp fit --train {dir}/bad.csv --target y --out {dir}/m.ron", &[BAD_CELL], 1, &["bad.csv:3", "`b`", "oops"]),
    c("an empty target cell", "gp fit --train {dir}/hole.csv --target y --out {dir}/m.ron", &[HOLE], 1, &["hole.csv:4", "`y`", "not a number"]),
    c("a NaN target", "gp fit --train {dir}/nan.csv --target y --out {dir}/m.ron", &[NAN_Y], 1, &["nan.csv:3", "`y`", "not a finite number"]),
    c("an infinite input", "gp fit --train {dir}/inf.csv --target y --out {dir}/m.ron", &[INF_B], 1, &["inf.csv:4", "`b`", "not a finite number"]),
    c("a ragged row", "gp fit --train {dir}/ragged.csv --target y --out {dir}/m.ron", &[RAGGED], 1, &["ragged.csv:3", "2 cells where the header has 3"]),
    c("one training point", "gp fit --train {dir}/one.csv --target y --out {dir}/m.ron", &[ONE], 1, &["one.csv", "1 training points given, at least 2 needed"]),
    c("three points for a linear trend in 2-D", "gp fit --train {dir}/three.csv --target y --trend linear --out {dir}/m.ron", &[THREE], 1, &["3 training points given, at least 4 needed"]),
    c("a header and no rows", "gp fit --train {dir}/header.csv --target y --out {dir}/m.ron", &[HEADER], 1, &["header.csv:1", "no data rows below the header"]),
    c("a constant target", "gp fit --train {dir}/flat.csv --target y --out {dir}/m.ron", &[FLAT], 1, &["flat.csv", "all 3 targets equal 2"]),
    c("zero optimiser starts", "gp fit --train {dir}/t.csv --target y --restarts 0 --out {dir}/m.ron", &[T], 1, &["restarts"]),
    c("an unknown kernel", "gp fit --train {dir}/t.csv --target y --kernel cubic --out {dir}/m.ron", &[T], 2, &["cubic", "matern52"]),
    c("gp fit --seed -1", "gp fit --train {dir}/t.csv --target y --seed -1 --out {dir}/m.ron", &[T], 2, &["'--seed <SEED>'", "non-negative integer"]),
    c("a GP fit on 40 000 rows", "gp fit --train {dir}/t.csv --target y --out {dir}/gp.ron", &[ROWS_40K], 1, &["a GP fit on 40000 training points"]),
    // gp predict (and smr-map) with a model.
    c("a missing model file", "gp predict --model {dir}/none.ron --x {dir}/xq.csv --out {dir}/p.csv", &[XQ], 1, &["none.ron"]).needs(Need::Model),
    c("a file that is not a model", "gp predict --model {dir}/junk.ron --x {dir}/xq.csv --out {dir}/p.csv", &[XQ, JUNK], 1, &["junk.ron:2:"]).needs(Need::Model),
    c("a bare library model", "gp predict --model {dir}/bare.ron --x {dir}/xq.csv --out {dir}/p.csv", &[XQ], 1, &["bare.ron", "not an ORMP surrogate file"]).needs(Need::Model),
    c("a missing query file", "gp predict --model {dir}/m.ron --x {dir}/nox.csv --out {dir}/p.csv", &[], 1, &["nox.csv"]).needs(Need::Model),
    c("a query without an input column", "gp predict --model {dir}/m.ron --x {dir}/short.csv --out {dir}/p.csv", &[SHORT], 1, &["short.csv", "no column `x1`", "x0,x1"]).needs(Need::Model),
    c("a word in a query cell", "gp predict --model {dir}/m.ron --x {dir}/badx.csv --out {dir}/p.csv", &[BADX], 1, &["badx.csv:4", "`x1`", "`x`"]).needs(Need::Model),
    c("a NaN query cell", "gp predict --model {dir}/m.ron --x {dir}/nanx.csv --out {dir}/p.csv", &[NANX], 1, &["nanx.csv:3", "`x0`", "not a finite number"]).needs(Need::Model),
    c("smr-map with a model of other inputs", "smr-map --model {dir}/m.ron --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --n-mcs 10 --out {dir}/smr", &[IDS], 1, &["inputs do not match", "first difference at input 0: expected `slope_deg`, got `x0`"]).needs(Need::Model),
    // mmr.
    c("an MMR path off the maps", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/off.csv", &[IDS, OFF_IDS], 1, &["path row 2", "lies off the maps"]),
    c("an MMR path without a slope-ID map", "mmr --soil-ids {dir}/ids.asc --path {dir}/on.csv", &[IDS, ON_IDS], 1, &["a slope-ID map is needed"]),
    c("an MMR path on water", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/water.asc --path {dir}/on.csv", &[IDS, WATER_IDS, ON_IDS], 1, &["path row 2", "lies on water"]),
    c("an MMR path on NODATA", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/hole.asc --path {dir}/on.csv", &[IDS, HOLE_IDS, ON_IDS], 1, &["path row 2", "NODATA of the soil-ID map"]),
    c("an MMR path with NaN", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/nan.csv", &[IDS, NAN_PATH], 1, &["nan.csv:3", "not a finite number"]),
    c("10^9 MMR samples", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --samples 1e9", &[IDS, ON_IDS], 1, &["the MMR of a 2-point path with 1000000000 samples of 4 inputs would need"]),
    c("0 MMR samples", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --samples 0", &[IDS, ON_IDS], 2, &["must be at least 1"]),
    c("a KL energy above 1", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --kl-energy 1.5", &[IDS, ON_IDS], 1, &["KL energy = 1.5", "(0, 1]"]),
    c("a negative truncation", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --truncation -0.1", &[IDS, ON_IDS], 1, &["truncation = -0.1", "[0, 1)"]),
    c("the simulator on Table 3.1's inputs", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --simulator hmmwv", &[IDS, ON_IDS], 1, &["--simulator", "Table 3.1", "lacks a soil parameter the simulator takes (k_phi"]),
    c("an MMR on a table without correlation lengths", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --table {dir}/t43.ron --simulator hmmwv", &[IDS, ON_IDS, T43], 1, &["Table 4.3: slope of ID 1 (path row 1) has no correlation lengths", "--default-lengths L1,L2"]),
    c("a zero default length", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --table {dir}/t43.ron --simulator hmmwv --default-lengths 0,3", &[IDS, ON_IDS, T43], 2, &["'--default-lengths <L1,L2>'", "two positive lengths L1,L2"]),
    c("both a surrogate and the simulator", "mmr --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --simulator hmmwv --model {dir}/m.ron", &[IDS, ON_IDS], 2, &["'--simulator <SIMULATOR>' cannot be used with '--model <M.ron>'"]),
    // update.
    c("observations without a speed column", "update --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --observations {dir}/nospeed.csv --out {dir}/u", &[IDS, ON_IDS, OBS_NO_SPEED], 1, &["nospeed.csv", "no column `speed`"]),
    c("a NaN observed speed", "update --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --observations {dir}/obsnan.csv --out {dir}/u", &[IDS, ON_IDS, OBS_NAN], 1, &["obsnan.csv:3", "not a finite number"]),
    c("an observation off the path", "update --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --observations {dir}/obsoff.csv --out {dir}/u", &[IDS, ON_IDS, OBS_OFF], 1, &["obsoff.csv", "data row 2", "point 3 is not a path row in 1..=2"]),
    c("observations out of order", "update --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --observations {dir}/obsorder.csv --out {dir}/u", &[IDS, ON_IDS, OBS_ORDER], 1, &["data row 1", "out of order"]),
    c("an observed column the table lacks", "update --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --observations {dir}/obscol.csv --out {dir}/u", &[IDS, ON_IDS, OBS_COLUMN], 1, &["column `moisture`", "cohesive_strength"]),
    c("an empty observation file", "update --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --observations {dir}/obsempty.csv --out {dir}/u", &[IDS, ON_IDS, OBS_EMPTY], 1, &["obsempty.csv:1", "no data rows"]),
    c("a negative observation noise", "update --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --observations {dir}/obs.csv --noise -0.1 --out {dir}/u", &[IDS, ON_IDS, OBS], 1, &["noise_std = -0.1"]),
    c("one particle", "update --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --path {dir}/on.csv --observations {dir}/obs.csv --particles 1 --out {dir}/u", &[IDS, ON_IDS, OBS], 1, &["particles = 1", "at least 2"]),
    // smr-map.
    c("10^9 SMR samples per combination", "smr-map --simulator hmmwv --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --n-mcs 1e9 --out {dir}/smr", &[IDS], 1, &["1000000000 Monte Carlo samples of 7 inputs would need"]),
    c("0 SMR samples", "smr-map --simulator hmmwv --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --n-mcs 0 --out {dir}/smr", &[IDS], 2, &["'--n-mcs <N_MCS>'", "must be at least 1"]),
    c("smr-map --seed -1", "smr-map --simulator hmmwv --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --seed -1 --out {dir}/smr", &[IDS], 2, &["'--seed <SEED>'", "non-negative integer"]),
    c("maps of different shapes", "smr-map --simulator hmmwv --n-mcs 10 --slope-ids {dir}/slope.asc --soil-ids {dir}/soil.asc --out {dir}/smr", &[SLOPE_IDS, SOIL_2X2], 1, &["soil.asc", "slope.asc", "2 x 2"]),
    c("a soil ID the table lacks", "smr-map --simulator hmmwv --n-mcs 10 --slope-ids {dir}/slope.asc --soil-ids {dir}/soil.asc --out {dir}/smr", &[SLOPE_IDS, SOIL_ID9], 1, &["soil_id", "9"]),
    c("a reliability target of 1.5", "smr-map --simulator hmmwv --slope-ids {dir}/slope.asc --soil-ids {dir}/soil.asc --rt 0.8,1.5 --out {dir}/smr", &[SLOPE_IDS, SOIL_ID9], 1, &["--rt `0.8,1.5`", "1.5 is not in [0, 1]"]),
    c("a negative reliability target", "smr-map --simulator hmmwv --slope-ids {dir}/slope.asc --soil-ids {dir}/soil.asc --rt -0.5 --out {dir}/smr", &[SLOPE_IDS, SOIL_ID9], 1, &["--rt `-0.5`", "is not in [0, 1]"]),
    c("a NaN mobility threshold", "smr-map --simulator hmmwv --slope-ids {dir}/ids.asc --soil-ids {dir}/ids.asc --threshold nan --out {dir}/smr", &[IDS], 1, &["threshold", "must be finite"]),
    // reliability: models, populations, options.
    c("an unknown built-in model", "reliability mcs --model nope --population 10", &[], 2, &["nope", "four-branch"]),
    c("--dim against a built-in model", "reliability akmcs --model oscillator --dim 2 --population 100", &[], 1, &["--dim 2", "6 inputs"]),
    c("a word in a population cell", "reliability mcs --model four-branch --population-file {dir}/pop.csv", &[POP_ABC], 1, &["pop.csv:3:2", "abc"]),
    c("a population of the wrong width", "reliability mcs --model four-branch --population-file {dir}/wide.csv", &[WIDE], 1, &["3 columns", "expected 2"]),
    c("a model command that does not exist", "reliability mcs --model-cmd '{dir}/no-such-simulator --fast' --dim 2 --population 10", &[], 1, &["cannot start", "no-such-simulator"]),
    c("a model command without --dim", "reliability mcs --model-cmd true --population 10", &[], 1, &["--dim"]),
    c("a population of -5", "reliability mcs --model four-branch --population -5", &[], 2, &["'-5' for '--population <N>'", "non-negative whole number"]),
    c("a population of 0", "reliability mcs --model four-branch --population 0", &[], 1, &["--population must be at least 1"]),
    c("a timeout for a built-in model", "reliability mcs --model four-branch --population 10 --timeout -1", &[], 1, &["--timeout are for --model-cmd only"]),
    c("reliability --seed -1", "reliability mcs --model four-branch --population 10 --seed -1", &[], 2, &["'--seed <SEED>'", "non-negative integer"]),
    c("a negative COV target", "reliability mcs --model four-branch --population 100 --cov-target -1", &[], 1, &["--cov-target -1", "positive and finite"]),
    c("an initial design of 0", "reliability akmcs --model four-branch --population 100 --initial 0", &[], 1, &["initial = 0", "need 2 <= initial <= population size"]),
    c("a batch of 0", "reliability akmcs --model four-branch --population 100 --batch 0", &[], 2, &["'0' for '--batch <K>'", "must be at least 1"]),
    // A misbehaving external model: its own words reach the user.
    c("mcs: the model's own error", "reliability mcs --model-cmd '{echo} --mode error --after 3' --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["refusing on purpose", "request 3", "input x = [3.0, 1000000.0"]).needs(Need::EchoSim),
    c("akmcs: the model's own error", "reliability akmcs --model-cmd '{echo} --mode error --after 3' --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["refusing on purpose", "request 3", "input x = [3.0, 1000000.0"]).needs(Need::EchoSim),
    c("a reply with one output too many", "reliability mcs --model-cmd '{echo} --mode long --after 2' --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["request 2", "has 2 outputs, expected 1 (as many as the first reply had)"]).needs(Need::EchoSim),
    c("fewer outputs than --n-outputs", "reliability mcs --model-cmd '{echo} --outputs 2' --n-outputs 3 --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["has 2 outputs, expected 3 (the configured number of outputs)"]).needs(Need::EchoSim),
    c("--output beyond the replies", "reliability mcs --model-cmd '{echo} --outputs 2' --output 2 --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["--output 2 does not exist", "answers with 2 outputs (numbered from 0: --output 0..1)"]).needs(Need::EchoSim),
    c("--output beyond --n-outputs", "reliability mcs --model-cmd {echo} --output 2 --n-outputs 2 --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["--output 2 is not an output of a model with --n-outputs 2"]).needs(Need::EchoSim),
    c("a model that exits early", "reliability mcs --model-cmd '{echo} --mode die --after 2' --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["exited early, exit status: 3", "echo-sim: exiting early on purpose at request 2"]).needs(Need::EchoSim),
    c("a model that never answers", "reliability mcs --model-cmd '{echo} --mode hang' --timeout 0.5 --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["gave no reply to request 0 within 0.5 s"]).needs(Need::EchoSim),
    c("a timeout of 0", "reliability mcs --model-cmd {echo} --timeout 0 --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["--timeout 0 is not a positive number of seconds"]).needs(Need::EchoSim),
    c("a negative timeout", "reliability mcs --model-cmd {echo} --timeout -1 --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["--timeout -1 is not a positive number of seconds"]).needs(Need::EchoSim),
    c("a reply that is not JSON", "reliability mcs --model-cmd '{echo} --mode garbage --after 1' --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["sent a bad reply \"this is not JSON {\"", "not a reply object"]).needs(Need::EchoSim),
    c("a reply without outputs", "reliability mcs --model-cmd '{echo} --mode short' --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["request 0", "no outputs"]).needs(Need::EchoSim),
    c("a reply to a request never sent", "reliability mcs --model-cmd '{echo} --mode wrong-id --after 2' --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["not asked for"]).needs(Need::EchoSim),
    c("a model that chatters blank lines", "reliability mcs --model-cmd '{echo} --mode chatter' --timeout 0.5 --dim 7 --population-file {dir}/pop.csv", &[POP7], 1, &["gave no reply to request 0 within 0.5 s"]).needs(Need::EchoSim),
    c("the README model given 3 inputs", "reliability akmcs --model-cmd 'python3 {root}/examples/my_model.py' --dim 3 --dist std-normal --population 1000 --seed 1", &[], 1, &["expected 2 inputs, got 3"]).needs(Need::Python3),
    // RRT* (`ormp plan --planner rrtstar ...`).
    c("an RRT* start inside a disc", "plan --planner rrtstar --obstacles {dir}/o.csv --bounds 0,0,100,100 --start 50,50 --goal 90,90 --out {dir}/out", &[DISC], 1, &["start (50, 50) lies inside disc 1"]),
    c("RRT* bounds that exclude the goal", "plan --planner rrtstar --obstacles {dir}/o.csv --bounds 0,0,100,100 --start 5,5 --goal 150,50 --out {dir}/out", &[DISC], 1, &["goal (150, 50) lies outside the workspace"]),
    c("an RRT* disc of negative radius", "plan --planner rrtstar --obstacles {dir}/o.csv --bounds 0,0,100,100 --start 5,5 --goal 90,90 --out {dir}/out", &[("o.csv", Text("cx,cy,r\n50,50,-3\n"))], 1, &["disc 1", "radius -3"]),
    c("an RRT* time limit of zero", "plan --planner rrtstar --bounds 0,0,100,100 --start 5,5 --goal 90,90 --time-limit 0 --out {dir}/out", &[], 1, &["time limit must be a finite number of seconds > 0 (got 0)"]),
    c("an RRT* range of zero", "plan --planner rrtstar --bounds 0,0,100,100 --start 5,5 --goal 90,90 --range 0 --out {dir}/out", &[], 1, &["range (longest step) must be a finite number > 0"]),
    c("an RRT* goal bias of one", "plan --planner rrtstar --bounds 0,0,100,100 --start 5,5 --goal 90,90 --goal-bias 1 --out {dir}/out", &[], 1, &["goal bias must lie in [0, 1)"]),
    c("RRT* obstacles without a radius column", "plan --planner rrtstar --obstacles {dir}/o.csv --bounds 0,0,100,100 --start 5,5 --goal 90,90 --out {dir}/out", &[("o.csv", Text("cx,cy\n50,50\n"))], 1, &["cx,cy,r", "no column `r`"]),
    c("RRT* bounds of three numbers", "plan --planner rrtstar --bounds 0,0,100 --start 5,5 --goal 90,90 --out {dir}/out", &[], 1, &["expected four finite numbers"]),
    c("RRT* bounds in the wrong order", "plan --planner rrtstar --bounds 100,0,0,100 --start 5,5 --goal 90,90 --out {dir}/out", &[], 1, &["xmin < xmax"]),
    c("RRT* without a workspace", "plan --planner rrtstar --start 5,5 --goal 90,90 --out {dir}/out", &[], 1, &["needs a workspace"]),
    c("an unknown RRT* neighbour set", "plan --planner rrtstar --bounds 0,0,100,100 --start 5,5 --goal 90,90 --neighbours nearest --out {dir}/out", &[], 2, &["'nearest'", "--neighbours", "[possible values: radius, k-nearest]"]),
    c("RRT* with two vehicles", "plan --planner rrtstar --bounds 0,0,100,100 --start 5,5 --goal 90,90 --start 6,6 --goal 80,80 --out {dir}/out", &[], 1, &["one vehicle"]),
    c("MC-RRT*-2 without a GO/NO-GO map", "plan --planner mc-rrtstar-2 --bounds 0,0,100,100 --start 5,5 --goal 90,90 --out {dir}/out", &[], 1, &["give --gonogo"]),
    c("a reliability planner without its table", "plan --planner r-rrtstar --bounds 0,0,100,100 --start 5,5 --goal 90,90 --out {dir}/out", &[], 1, &["need --table"]),
    c("a reliability target of 1.5", "plan --planner mc-rrtstar --bounds 0,0,100,100 --start 5,5 --goal 90,90 --target-v 1.5 --out {dir}/out", &[], 1, &["--target-v 1.5", "(0, 1)"]),
];
