//! The mission rows of the bad-input table (issue #15): `ormp plan --mission` on a small
//! valid mission (a 12 x 12 map of 10 m cells, the Jacksboro soil table, A*, tiny Monte
//! Carlo sizes) with one thing broken per row. Exit codes: 3 for an input that cannot be
//! used, 4 when no path exists, 5 when the external simulator fails.

use crate::harness::Body::{Gen, Text};
use crate::harness::{Case, F, c, read_root};

/// A grid of 10 m cells, 12 rows of `ncols`, rows north first, cell `(c, r)` (r from the
/// south) `f`.
fn grid_n(ncols: usize, f: fn(usize, usize) -> String) -> String {
    let head = HEAD.replace("ncols 12", &format!("ncols {ncols}"));
    let mut s = format!("{head}NODATA_value -9999\n");
    for r in (0..12).rev() {
        let row: Vec<String> = (0..ncols).map(|c| f(c, r)).collect();
        s.push_str(&row.join(" "));
        s.push('\n');
    }
    s
}

/// A 12 x 12 grid ([`grid_n`]).
fn grid(f: fn(usize, usize) -> String, _head: &str) -> String {
    grid_n(12, f)
}

const HEAD: &str = "ncols 12\nnrows 12\nxllcorner 0\nyllcorner 0\ncellsize 10\n";

fn height() -> String {
    grid(|c, _| format!("{:.2}", 0.2 * c as f64), HEAD)
}

fn soil() -> String {
    grid(|_, _| "1".into(), HEAD)
}

const MISSION: &str = r#"(
    name: "tiny",
    height: "h.asc",
    soil_ids: "s.asc",
    table: "t.ron",
    start: (25.0, 25.0),
    goal: (95.0, 95.0),
    thresholds: (speed: 2.0, accel: 5.0),
    targets: (speed: 0.9, accel: 0.9),
    planner: (kind: AStar),
    monte_carlo: (planning: 20, verification: 50, physics_terrains: 0),
    surrogate: (initial: 10, max_calls: 20, population_per_soil: 50),
)
"#;

/// The mission with each `(from, to)` replaced (each `from` must occur).
fn mission(edits: &[(&str, &str)]) -> String {
    let mut m = MISSION.to_string();
    for (a, b) in edits {
        assert!(m.contains(a), "the base mission has no `{a}`");
        m = m.replace(a, b);
    }
    m
}

fn table() -> String {
    read_root("fixtures/missions/jacksboro/table.ron")
}

fn table_ids() -> String {
    read_root("fixtures/missions/jacksboro/table_ids.ron")
}

fn slope_ids() -> String {
    grid(|c, _| if c < 6 { "1".into() } else { "2".into() }, HEAD)
}

/// A slope-ID map with an ID the table lacks.
fn slope_ids_unknown() -> String {
    grid(|c, _| if c == 3 { "9".into() } else { "1".into() }, HEAD)
}

const H: F = ("h.asc", Gen(height));
const SI: F = ("si.asc", Gen(slope_ids));
const TI: F = ("t.ron", Gen(table_ids));
const S: F = ("s.asc", Gen(soil));
const T: F = ("t.ron", Gen(table));
const RUN: &str = "plan --mission {dir}/m.ron --out {dir}/out --no-cache --quiet";

/// The mission on the slope-ID map `si.asc` (no height map).
const ID: (&str, &str) = ("height: \"h.asc\",", "slope_ids: \"si.asc\",");

macro_rules! m {
    ($($a:literal => $b:literal),* $(,)?) => {
        ("m.ron", Gen(|| mission(&[$(($a, $b)),*])))
    };
}

/// The mission rows.
pub(crate) const MISSION_CASES: &[Case] = &[
    c(
        "mission: no such file",
        "plan --mission {dir}/none.ron --out {dir}/out",
        &[],
        3,
        &["none.ron", "cannot read"],
    ),
    c(
        "mission: not RON",
        RUN,
        &[("m.ron", Text("garbage {{"))],
        3,
        &["m.ron:1:1", "MissionSpec"],
    ),
    c(
        "mission: a missing field",
        RUN,
        &[m!("    goal: (95.0, 95.0),\n" => ""), H, S, T],
        3,
        &["missing field", "`goal`"],
    ),
    c(
        "mission: an unknown field",
        RUN,
        &[
            m!("name: \"tiny\"," => "name: \"tiny\", colour: 3,"),
            H,
            S,
            T,
        ],
        3,
        &["`colour`", "expected one of"],
    ),
    c(
        "mission: empty name",
        RUN,
        &[m!("\"tiny\"" => "\" \""), H, S, T],
        3,
        &["`name`"],
    ),
    c(
        "mission: target 0",
        RUN,
        &[m!("(speed: 0.9, accel" => "(speed: 0.0, accel"), H, S, T],
        3,
        &["targets.speed", "between 0 and 1"],
    ),
    c(
        "mission: target above 1",
        RUN,
        &[m!("accel: 0.9)" => "accel: 1.5)"), H, S, T],
        3,
        &["targets.accel", "between 0 and 1"],
    ),
    c(
        "mission: negative threshold",
        RUN,
        &[m!("(speed: 2.0," => "(speed: -2.0,"), H, S, T],
        3,
        &["thresholds.speed", "positive"],
    ),
    c(
        "mission: NaN start",
        RUN,
        &[m!("start: (25.0" => "start: (NaN"), H, S, T],
        3,
        &["`start`", "finite"],
    ),
    c(
        "mission: goal at the start",
        RUN,
        &[m!("goal: (95.0, 95.0)" => "goal: (25.0, 25.0)"), H, S, T],
        3,
        &["the goal is the start"],
    ),
    c(
        "mission: zero iterations",
        RUN,
        &[
            m!("(kind: AStar)" => "(kind: AStar, iterations: 0)"),
            H,
            S,
            T,
        ],
        3,
        &["planner.iterations"],
    ),
    c(
        "mission: zero planning samples",
        RUN,
        &[m!("planning: 20" => "planning: 0"), H, S, T],
        3,
        &["monte_carlo.planning"],
    ),
    c(
        "mission: KL energy 0",
        RUN,
        &[
            m!("physics_terrains: 0" => "physics_terrains: 0, energy: 0.0"),
            H,
            S,
            T,
        ],
        3,
        &["monte_carlo.energy"],
    ),
    c(
        "mission: fewer calls than the design",
        RUN,
        &[m!("max_calls: 20" => "max_calls: 5"), H, S, T],
        3,
        &["surrogate.max_calls"],
    ),
    c(
        "mission: empty simulator command",
        RUN,
        &[
            m!("(kind: AStar)," => "(kind: AStar), simulator: Some((command: [])),"),
            H,
            S,
            T,
        ],
        3,
        &["simulator.command"],
    ),
    c(
        "mission: zero ride speed",
        RUN,
        &[
            m!("(kind: AStar)," => "(kind: AStar), ride: (top_speed: 0.0),"),
            H,
            S,
            T,
        ],
        3,
        &["ride.top_speed"],
    ),
    c(
        "mission: no height map",
        RUN,
        &[m!(), S, T],
        3,
        &["h.asc", "No such file"],
    ),
    c(
        "mission: soil map of another size",
        RUN,
        &[m!(), H, ("s.asc", Gen(|| grid_n(11, |_, _| "1".into()))), T],
        3,
        &["does not match", "11 x 12 cells against 12 x 12"],
    ),
    c(
        "mission: soil map shifted",
        RUN,
        &[
            m!(),
            H,
            (
                "s.asc",
                Gen(|| soil().replace("xllcorner 0", "xllcorner 5")),
            ),
            T,
        ],
        3,
        &["lower-left corner"],
    ),
    c(
        "mission: soil map of another cell size",
        RUN,
        &[
            m!(),
            H,
            (
                "s.asc",
                Gen(|| soil().replace("cellsize 10", "cellsize 20")),
            ),
            T,
        ],
        3,
        &["cell size 20"],
    ),
    c(
        "mission: NaN in the height map",
        RUN,
        &[
            m!(),
            ("h.asc", Gen(|| height().replacen(" 0.20", " nan", 1))),
            S,
            T,
        ],
        3,
        &["`nan` is not a finite number"],
    ),
    c(
        "mission: truncated height map",
        RUN,
        &[m!(), ("h.asc", Gen(|| height()[..300].to_string())), S, T],
        3,
        &["h.asc", "needs at least"],
    ),
    c(
        "mission: a header claiming 10^10 cells",
        RUN,
        &[
            m!(),
            (
                "h.asc",
                Text(
                    "ncols 100000\nnrows 100000\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n1 2 3\n",
                ),
            ),
            S,
            T,
        ],
        3,
        &["10000000000 cells"],
    ),
    c(
        "mission: negative standard deviation",
        RUN,
        &[
            m!(),
            H,
            S,
            ("t.ron", Gen(|| table().replace("std: 1.5,", "std: -1.5,"))),
        ],
        3,
        &["height.std", ">= 0"],
    ),
    c(
        "mission: a soil ID without statistics",
        RUN,
        &[
            m!(),
            H,
            (
                "s.asc",
                Gen(|| grid(|c, _| if c == 7 { "9".into() } else { "1".into() }, HEAD)),
            ),
            T,
        ],
        3,
        &["soil IDs without statistics", "9 (12 cells)"],
    ),
    c(
        "mission: table without height statistics",
        RUN,
        &[
            m!(),
            H,
            S,
            (
                "t.ron",
                Gen(|| {
                    table().replace(
                        "height: Some((mean: 0.0, std: 1.5, lengths: Some((400.0, 400.0)))),",
                        "height: None,",
                    )
                }),
            ),
        ],
        3,
        &["no height statistics"],
    ),
    c(
        "mission: soil parameters the simulator does not read",
        RUN,
        &[
            m!(),
            H,
            S,
            (
                "t.ron",
                Gen(|| table().replace("name: \"cohesion\"", "name: \"c\"")),
            ),
        ],
        3,
        &["built-in simulator reads"],
    ),
    c(
        "mission: start outside the map",
        RUN,
        &[m!("start: (25.0, 25.0)" => "start: (250.0, 25.0)"), H, S, T],
        3,
        &["`start`", "outside the map"],
    ),
    c(
        "mission: goal on the map's edge",
        RUN,
        &[m!("goal: (95.0, 95.0)" => "goal: (119.0, 95.0)"), H, S, T],
        3,
        &["`goal`", "heights on both sides"],
    ),
    c(
        "mission: start in water",
        RUN,
        &[
            m!(),
            H,
            (
                "s.asc",
                Gen(|| {
                    grid(
                        |c, r| {
                            if c < 4 && r < 4 {
                                "0".into()
                            } else {
                                "1".into()
                            }
                        },
                        HEAD,
                    )
                }),
            ),
            (
                "t.ron",
                Gen(|| table().replace("water_id: None", "water_id: Some(0)")),
            ),
        ],
        3,
        &["`start`", "in water"],
    ),
    c(
        "mission: start on NODATA soil",
        RUN,
        &[
            m!(),
            H,
            (
                "s.asc",
                Gen(|| {
                    grid(
                        |c, r| {
                            if c < 4 && r < 4 {
                                "-9999".into()
                            } else {
                                "1".into()
                            }
                        },
                        HEAD,
                    )
                }),
            ),
            T,
        ],
        3,
        &["`start`", "NODATA"],
    ),
    c(
        "mission: goal on NODATA height",
        RUN,
        &[
            m!(),
            (
                "h.asc",
                Gen(|| {
                    grid(
                        |c, r| {
                            if c > 7 && r > 7 {
                                "-9999".into()
                            } else {
                                format!("{:.2}", 0.2 * c as f64)
                            }
                        },
                        HEAD,
                    )
                }),
            ),
            S,
            T,
        ],
        3,
        &["`goal`", "NODATA"],
    ),
    c(
        "mission: no passable cell",
        RUN,
        &[
            m!(),
            H,
            ("s.asc", Gen(|| grid(|_, _| "-9999".into(), HEAD))),
            T,
        ],
        3,
        &["no cell of the map is passable"],
    ),
    c(
        "mission: vehicle file missing",
        RUN,
        &[
            m!("name: \"tiny\"," => "name: \"tiny\", vehicle: File(\"truck.ron\"),"),
            H,
            S,
            T,
        ],
        3,
        &["`vehicle`", "truck.ron"],
    ),
    c(
        "mission: file over 1 MB",
        RUN,
        &[
            (
                "m.ron",
                Gen(|| format!("{}//{}\n", MISSION, "x".repeat(1 << 20))),
            ),
            H,
            S,
            T,
        ],
        3,
        &["at most 1048576 bytes"],
    ),
    c(
        "mission: external simulator crashes",
        RUN,
        &[
            m!("(kind: AStar)," => "(kind: AStar), simulator: Some((command: [\"sh\", \"-c\", \"exit 3\"])),"),
            H,
            S,
            T,
        ],
        5,
        &["external simulator", "exit 3"],
    ),
    c(
        "mission: external simulator hangs",
        RUN,
        &[
            m!("(kind: AStar)," => "(kind: AStar), simulator: Some((command: [\"sh\", \"-c\", \"sleep 30\"], timeout_s: 1.0)),"),
            H,
            S,
            T,
        ],
        5,
        &["external simulator", "no reply"],
    ),
    c(
        "mission: external simulator prints garbage",
        RUN,
        &[
            m!("(kind: AStar)," => "(kind: AStar), simulator: Some((command: [\"sh\", \"-c\", \"while read l; do echo garbage; done\"])),"),
            H,
            S,
            T,
        ],
        5,
        &["external simulator", "garbage"],
    ),
    c(
        "mission: both a height map and a slope-ID map",
        RUN,
        &[
            m!("height: \"h.asc\"," => "height: \"h.asc\", slope_ids: \"si.asc\","),
            H,
            SI,
            S,
            T,
        ],
        3,
        &["slope_ids", "not both"],
    ),
    c(
        "mission: neither a height map nor a slope-ID map",
        RUN,
        &[m!("height: \"h.asc\"," => ""), S, T],
        3,
        &["`height`", "slope-ID map"],
    ),
    c(
        "mission: R-RRT* on a slope-ID map",
        RUN,
        &[
            (
                "m.ron",
                Gen(|| mission(&[ID, ("(kind: AStar)", "(kind: RRrtStar)")])),
            ),
            SI,
            S,
            TI,
        ],
        3,
        &["planner.kind", "AStar, Dijkstra or RrtStar"],
    ),
    c(
        "mission: slope-ID map with a table without slope statistics",
        RUN,
        &[("m.ron", Gen(|| mission(&[ID]))), SI, S, T],
        3,
        &["slope statistics", "t.ron"],
    ),
    c(
        "mission: slope ID without statistics",
        RUN,
        &[
            ("m.ron", Gen(|| mission(&[ID]))),
            ("si.asc", Gen(slope_ids_unknown)),
            S,
            TI,
        ],
        3,
        &["slope IDs without statistics", "9 (12 cells)"],
    ),
    c(
        "mission: slope-ID map of another size",
        RUN,
        &[
            ("m.ron", Gen(|| mission(&[ID]))),
            ("si.asc", Gen(|| grid_n(11, |_, _| "1".into()))),
            S,
            TI,
        ],
        3,
        &["slope-ID map", "against 11 x 12", "share one grid"],
    ),
    c(
        "mission: slope IDs steeper than the surrogate's box",
        RUN,
        &[
            (
                "m.ron",
                Gen(|| {
                    mission(&[
                        ID,
                        (
                            "population_per_soil: 50",
                            "population_per_soil: 50, max_slope_deg: 20.0",
                        ),
                    ])
                }),
            ),
            SI,
            S,
            TI,
        ],
        3,
        &["surrogate.max_slope_deg", "slope ID 5", "21.3 deg"],
    ),
    c(
        "mission: a GO/NO-GO cell on a slope-ID map",
        RUN,
        &[
            (
                "m.ron",
                Gen(|| {
                    mission(&[
                        ID,
                        ("(kind: AStar)", "(kind: AStar, gonogo_cell: Some(20.0))"),
                    ])
                }),
            ),
            SI,
            S,
            TI,
        ],
        3,
        &["planner.gonogo_cell", "ID grid"],
    ),
    c(
        "mission: MC-RRT* with a missing acceleration model file",
        RUN,
        &[
            m!("(kind: AStar)," => "(kind: McRrtStar2), accel: File(\"none.ron\"),"),
            H,
            S,
            T,
        ],
        3,
        &["accel.model", "none.ron"],
    ),
    c(
        "mission: accel training on one ride",
        RUN,
        &[
            m!("(kind: AStar)," => "(kind: McRrtStar), accel: Train((rides: 1)),"),
            H,
            S,
            T,
        ],
        3,
        &["accel.rides", "2..=64"],
    ),
    c(
        "mission: ride.ds zero",
        RUN,
        &[
            m!("(kind: AStar)," => "(kind: AStar), ride: (ds: 0.0),"),
            H,
            S,
            T,
        ],
        3,
        &["ride.ds", "positive"],
    ),
    c(
        "mission: MC-RRT* on a slope-ID map",
        RUN,
        &[
            (
                "m.ron",
                Gen(|| mission(&[ID, ("(kind: AStar)", "(kind: McRrtStar)")])),
            ),
            SI,
            S,
            TI,
        ],
        3,
        &["planner.kind", "MC-RRT*"],
    ),
];
