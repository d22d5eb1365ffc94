//! The table of bad inputs (issue #9): each row is a command line, the files it reads, the
//! exit code it must end with and a fragment of the message that names the cause. A row
//! fails the suite if the run takes over 10 s, panics, aborts (exit 101 / 134 / a signal)
//! or prints something else. `{dir}` in an argument is the row's scratch directory.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// One bad invocation.
struct Case {
    /// What is wrong, for the failure message.
    what: &'static str,
    /// Arguments after `ormp` (`{dir}` is replaced by the scratch directory).
    args: &'static [&'static str],
    /// Files to create in the scratch directory first: `(name, content)`.
    files: &'static [(&'static str, FileBody)],
    /// Environment variables to set.
    env: &'static [(&'static str, &'static str)],
    /// Expected exit code: 1 for a refused input, 2 for a usage error.
    code: i32,
    /// A fragment of stderr (case-sensitive).
    says: &'static str,
}

/// A file's content.
#[derive(Clone, Copy)]
enum FileBody {
    /// Literal text.
    Text(&'static str),
    /// A CSV with `header` and `rows` rows of `value` repeated per column.
    Rows { header: &'static str, rows: usize },
}

const HEIGHT_2X2: &str =
    "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n0 0\n0 0\n";
const PATH_CSV: &str = "x,y\n2,5\n18,5\n";
const IDS_2X1: &str =
    "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n6 6\n";

const WRAP_ASC: &str =
    "ncols 4294967296\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n1\n";
const INF_ASC: &str =
    "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n1 2\n3 inf\n";

const CASES: &[Case] = &[
    // Rasters whose header lies or whose cells are not numbers.
    Case {
        what: "a raster header whose cell count wraps 32 bits",
        args: &[
            "map",
            "slope",
            "--height",
            "{dir}/w.asc",
            "--max",
            "--out",
            "{dir}/s.asc",
        ],
        files: &[("w.asc", FileBody::Text(WRAP_ASC))],
        env: &[],
        code: 1,
        says: "header ncols 4294967296 x nrows 1 = 4294967296 cells needs at least",
    },
    Case {
        what: "an infinite height",
        args: &["map", "render", "{dir}/i.asc", "--out", "{dir}/i.png"],
        files: &[("i.asc", FileBody::Text(INF_ASC))],
        env: &[],
        code: 1,
        says: "`inf` is not a finite number",
    },
    Case {
        what: "a figure of size 0",
        args: &[
            "map",
            "render",
            "{dir}/h.asc",
            "--size",
            "0",
            "--out",
            "{dir}/h.png",
        ],
        files: &[("h.asc", FileBody::Text(HEIGHT_2X2))],
        env: &[],
        code: 1,
        says: "--size 0: the map's longest side must be between 16 and 10000 px",
    },
    // Dense solvers.
    Case {
        what: "a dense KL of 90 000 points",
        args: &[
            "field",
            "kl",
            "--kernel",
            "exp-radial",
            "--lengths",
            "10,10",
            "--grid",
            "300x300",
            "--spacing",
            "1",
            "--energy",
            "0.95",
        ],
        files: &[],
        env: &[],
        code: 1,
        says: "a dense KL expansion of 90000 points",
    },
    Case {
        what: "a negative energy fraction",
        args: &[
            "field",
            "kl",
            "--kernel",
            "se",
            "--lengths",
            "10,10",
            "--grid",
            "10x10",
            "--spacing",
            "1",
            "--energy",
            "-0.5",
        ],
        files: &[],
        env: &[],
        code: 1,
        says: "--energy -0.5: the retained energy fraction must lie in (0, 1]",
    },
    // sim sweep: its box and its size.
    Case {
        what: "sweep bounds with lower > upper",
        args: &[
            "sim",
            "sweep",
            "--n",
            "5",
            "--bounds",
            "n=3:1",
            "--out",
            "{dir}/s.csv",
        ],
        files: &[],
        env: &[],
        code: 1,
        says: "`n.upper` = 1: must be finite and greater than the lower bound",
    },
    Case {
        what: "sweep bounds on an unknown input",
        args: &[
            "sim",
            "sweep",
            "--n",
            "5",
            "--bounds",
            "foo=1:2",
            "--out",
            "{dir}/s.csv",
        ],
        files: &[],
        env: &[],
        code: 1,
        says: "not an input of Table 4.2 (slope_deg, k_phi",
    },
    Case {
        what: "sweep bounds without a range",
        args: &[
            "sim",
            "sweep",
            "--n",
            "5",
            "--bounds",
            "n=0.8",
            "--out",
            "{dir}/s.csv",
        ],
        files: &[],
        env: &[],
        code: 1,
        says: "expected NAME=LO:HI",
    },
    Case {
        what: "sweep bounds of a log input from zero",
        args: &[
            "sim",
            "sweep",
            "--n",
            "5",
            "--bounds",
            "k_phi=0:1e9",
            "--out",
            "{dir}/s.csv",
        ],
        files: &[],
        env: &[],
        code: 1,
        says: "positive on a log10 scale",
    },
    Case {
        what: "a sweep design larger than memory",
        args: &["sim", "sweep", "--n", "4000000000", "--out", "{dir}/s.csv"],
        files: &[],
        env: &[],
        code: 1,
        says: "a sweep design of 4000000000 rows would need",
    },
    Case {
        what: "an unreadable memory limit",
        args: &["sim", "sweep", "--n", "4000000000", "--out", "{dir}/s.csv"],
        files: &[],
        env: &[("ORMP_MAX_MEMORY", "lots")],
        code: 1,
        says: "ORMP_MAX_MEMORY",
    },
    // sim ride: step counts.
    Case {
        what: "a ride time step of 1 ns",
        args: &[
            "sim",
            "ride",
            "--height",
            "{dir}/h.asc",
            "--path",
            "{dir}/p.csv",
            "--throttle",
            "1",
            "--dt",
            "1e-9",
            "--out",
            "{dir}/r.csv",
        ],
        files: &[
            ("h.asc", FileBody::Text(HEIGHT_2X2)),
            ("p.csv", FileBody::Text(PATH_CSV)),
        ],
        env: &[],
        code: 1,
        says: "t_end / dt = 6.000e10 steps, over the limit",
    },
    Case {
        what: "a standing ride of 1e9 s",
        args: &[
            "sim",
            "ride",
            "--height",
            "{dir}/h.asc",
            "--path",
            "{dir}/p.csv",
            "--speed",
            "0",
            "--t-end",
            "1e9",
            "--out",
            "{dir}/r.csv",
        ],
        files: &[
            ("h.asc", FileBody::Text(HEIGHT_2X2)),
            ("p.csv", FileBody::Text(PATH_CSV)),
        ],
        env: &[],
        code: 1,
        says: "over the limit of 1e8",
    },
    // Monte Carlo and GP sizes.
    Case {
        what: "10^9 SMR samples per combination",
        args: &[
            "smr-map",
            "--simulator",
            "hmmwv",
            "--slope-ids",
            "{dir}/ids.asc",
            "--soil-ids",
            "{dir}/ids.asc",
            "--n-mcs",
            "1000000000",
            "--out",
            "{dir}/smr",
        ],
        files: &[("ids.asc", FileBody::Text(IDS_2X1))],
        env: &[],
        code: 1,
        says: "1000000000 Monte Carlo samples of 7 inputs would need",
    },
    Case {
        what: "a GP fit on 40 000 rows",
        args: &[
            "gp",
            "fit",
            "--train",
            "{dir}/t.csv",
            "--target",
            "y",
            "--out",
            "{dir}/gp.ron",
        ],
        files: &[(
            "t.csv",
            FileBody::Rows {
                header: "x0,x1,y",
                rows: 40_000,
            },
        )],
        env: &[],
        code: 1,
        says: "a GP fit on 40000 training points",
    },
];

/// Runs `ormp` with a deadline; `None` if it had to be killed.
fn run(args: &[String], env: &[(&str, &str)], deadline: Duration) -> Option<(i32, String)> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ormp"));
    cmd.args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .stdin(Stdio::null());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().expect("spawn ormp");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                use std::io::Read as _;
                let _ = e.read_to_string(&mut err);
            }
            // A signal (abort, out-of-memory kill) has no code: report it as -1.
            return Some((status.code().unwrap_or(-1), err));
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn write_files(dir: &Path, files: &[(&str, FileBody)]) {
    for (name, body) in files {
        let text = match *body {
            FileBody::Text(t) => t.to_string(),
            FileBody::Rows { header, rows } => {
                let cols = header.split(',').count();
                let mut s = format!("{header}\n");
                for i in 0..rows {
                    let v = i as f64 / rows as f64;
                    let row: Vec<String> = (0..cols).map(|c| format!("{}", v + c as f64)).collect();
                    s.push_str(&row.join(","));
                    s.push('\n');
                }
                s
            }
        };
        std::fs::write(dir.join(name), text).expect("write input");
    }
}

#[test]
fn every_bad_input_ends_quickly_with_its_cause() {
    let mut failures = Vec::new();
    for case in CASES {
        let tmp = tempfile::tempdir().expect("tmp");
        write_files(tmp.path(), case.files);
        let dir = tmp.path().to_str().expect("utf8");
        let args: Vec<String> = case.args.iter().map(|a| a.replace("{dir}", dir)).collect();
        let t = Instant::now();
        match run(&args, case.env, Duration::from_secs(10)) {
            None => failures.push(format!("{}: still running after 10 s", case.what)),
            Some((code, err)) => {
                let secs = t.elapsed().as_secs_f64();
                let ok = code == case.code
                    && err.contains(case.says)
                    && !err.contains("panicked")
                    && err.starts_with(if code == 1 { "error: " } else { "" });
                if !ok {
                    failures.push(format!(
                        "{}: exit {code} (want {}) after {secs:.1} s, stderr:\n{err}",
                        case.what, case.code
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        CASES.len(),
        failures.join("\n")
    );
}
