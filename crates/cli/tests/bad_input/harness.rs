//! The runner of the bad-input table: a row's type, its files, and the check that it ends
//! quickly, with its exit code and its cause, leaving no file behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// One bad invocation.
#[derive(Clone, Copy)]
pub(crate) struct Case {
    /// What is wrong, for the failure message.
    pub(crate) what: &'static str,
    /// The command line after `ormp`.
    pub(crate) cmd: &'static str,
    /// Files to create in the scratch directory first.
    pub(crate) files: &'static [F],
    /// Expected exit code.
    pub(crate) code: i32,
    /// Fragments stderr must contain (case-sensitive).
    pub(crate) says: &'static [&'static str],
    /// Environment variables to set.
    pub(crate) env: &'static [(&'static str, &'static str)],
    /// What the row needs beyond the `ormp` binary.
    pub(crate) needs: Need,
}

/// A prerequisite of a row; rows whose tool is missing are skipped (and counted).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Need {
    Nothing,
    /// The `echo-sim` binary of mobility-sim next to `ormp`.
    EchoSim,
    /// `python3` on the PATH.
    Python3,
    /// `{dir}/m.ron` (a `gp fit` model of `x0,x1 -> y`) and `{dir}/bare.ron` (its bare GP).
    Model,
}

pub(crate) const fn c(
    what: &'static str,
    cmd: &'static str,
    files: &'static [F],
    code: i32,
    says: &'static [&'static str],
) -> Case {
    Case {
        what,
        cmd,
        files,
        code,
        says,
        env: &[],
        needs: Need::Nothing,
    }
}

impl Case {
    pub(crate) const fn env(self, env: &'static [(&'static str, &'static str)]) -> Case {
        Case { env, ..self }
    }
    pub(crate) const fn needs(self, needs: Need) -> Case {
        Case { needs, ..self }
    }
}

/// A file of a row: its name and content.
pub(crate) type F = (&'static str, Body);

/// A file's content.
#[derive(Clone, Copy)]
pub(crate) enum Body {
    /// Literal text.
    Text(&'static str),
    /// A CSV with `header` and `rows` numeric rows.
    Rows { header: &'static str, rows: usize },
    /// Generated text.
    Gen(fn() -> String),
}

/// The workspace root.
pub(crate) fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("the workspace root")
        .to_path_buf()
}

pub(crate) fn read_root(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).expect("fixture")
}

/// The `echo-sim` test binary of mobility-sim, when it was built next to `ormp`.
pub(crate) fn echo_sim() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_BIN_EXE_ormp")).parent()?;
    let p = dir.join(format!("echo-sim{}", std::env::consts::EXE_SUFFIX));
    p.is_file().then_some(p)
}

pub(crate) fn have_python3() -> bool {
    Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// A directory holding `m.ron` (`gp fit` of a smooth `y(x0, x1)` on 40 points) and
/// `bare.ron` (its GP saved without the surrogate wrapper), made once per test run.
pub(crate) fn model_dir() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let tmp = tempfile::tempdir().expect("tmp");
        let mut text = String::from("x0,x1,y\n");
        for i in 0..40 {
            let j = (17 * i + 5) % 40;
            let x0 = (i as f64 + 0.5 + 0.3 * (i as f64 * 1.7).sin()) / 40.0;
            let x1 = (j as f64 + 0.5 + 0.3 * (i as f64 * 2.3).cos()) / 40.0;
            text.push_str(&format!("{x0},{x1},{}\n", (3.0 * x0).sin() + x1 * x1));
        }
        let train = tmp.path().join("train.csv");
        std::fs::write(&train, text).expect("write");
        let model = tmp.path().join("m.ron");
        let out = Command::new(env!("CARGO_BIN_EXE_ormp"))
            .args(["gp", "fit", "--train"])
            .arg(&train)
            .args(["--target", "y", "--restarts", "2", "--seed", "7", "--out"])
            .arg(&model)
            .output()
            .expect("run ormp gp fit");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let m = surrogate_gp::Surrogate::load(&model).expect("model");
        m.gp()
            .save(&tmp.path().join("bare.ron"))
            .expect("save bare");
        tmp
    })
    .path()
}

/// Splits a command on spaces, keeping `'...'` as one word.
pub(crate) fn split_words(cmd: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut rest = cmd.trim();
    while !rest.is_empty() {
        let (word, tail) = match rest.strip_prefix('\'') {
            Some(q) => q.split_once('\'').expect("closing quote"),
            None => rest.split_once(' ').unwrap_or((rest, "")),
        };
        words.push(word.to_string());
        rest = tail.trim_start();
    }
    words
}

pub(crate) fn write_files(dir: &Path, files: &[F]) {
    for (name, body) in files {
        let text = match *body {
            Body::Text(t) => t.to_string(),
            Body::Gen(f) => f(),
            Body::Rows { header, rows } => {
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

/// Runs `ormp` with a deadline; `None` if it had to be killed.
pub(crate) fn run(
    args: &[String],
    env: &[(&str, &str)],
    deadline: Duration,
) -> Option<(i32, String)> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ormp"));
    cmd.args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .stdin(Stdio::null());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().expect("spawn ormp");
    // Read stderr on a thread, so that a long message cannot block the child.
    let mut pipe = child.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut err = String::new();
        use std::io::Read as _;
        let _ = pipe.read_to_string(&mut err);
        err
    });
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let err = reader.join().unwrap_or_default();
            // A signal (abort, out-of-memory kill) has no code: report it as -1.
            return Some((status.code().unwrap_or(-1), err));
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// What a failed run must not leave behind: a file at its `--out` (an empty directory is
/// fine) or a temporary file in the scratch directory.
pub(crate) fn leftovers(dir: &Path, args: &[String]) -> Option<String> {
    let out = args
        .iter()
        .position(|a| a == "--out")
        .and_then(|k| args.get(k + 1));
    if let Some(out) = out
        .map(Path::new)
        .filter(|p| p.starts_with(dir) && p != &dir)
    {
        let empty_dir = std::fs::read_dir(out).is_ok_and(|mut d| d.next().is_none());
        if out.exists() && !empty_dir {
            return Some(format!("{} was written", out.display()));
        }
    }
    let names: Vec<String> = std::fs::read_dir(dir)
        .expect("scratch dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    (!names.is_empty()).then(|| format!("temporary files left: {names:?}"))
}

/// Runs one row; `Ok(None)` when skipped, else `Ok(Some(seconds))`; `Err` with the reason
/// when it fails.
pub(crate) fn check(case: &Case) -> Result<Option<f64>, String> {
    let echo = echo_sim();
    match case.needs {
        Need::EchoSim if echo.is_none() => return Ok(None),
        Need::Python3 if !have_python3() => return Ok(None),
        _ => {}
    }
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    if case.needs == Need::Model {
        for f in ["m.ron", "bare.ron"] {
            std::fs::copy(model_dir().join(f), dir.join(f)).expect("copy model");
        }
    }
    write_files(dir, case.files);
    let subst = |w: String| {
        let echo = echo
            .as_deref()
            .map_or(String::new(), |p| p.display().to_string());
        w.replace("{dir}", &dir.display().to_string())
            .replace("{root}", &root().display().to_string())
            .replace("{echo}", &echo)
    };
    let args: Vec<String> = split_words(case.cmd).into_iter().map(subst).collect();
    let t = Instant::now();
    let Some((code, err)) = run(&args, case.env, Duration::from_secs(10)) else {
        return Err("still running after 10 s".into());
    };
    let secs = t.elapsed().as_secs_f64();
    let bad = [
        "panicked",
        "RUST_BACKTRACE",
        "Os {",
        "IoError",
        "DrawingError",
    ];
    let missing: Vec<&&str> = case.says.iter().filter(|s| !err.contains(**s)).collect();
    if code != case.code
        || !missing.is_empty()
        || bad.iter().any(|b| err.contains(b))
        || !(err.starts_with("error: ") || err.contains("\nerror: "))
    {
        return Err(format!(
            "exit {code} (want {}) after {secs:.1} s, missing {missing:?}, stderr:\n{err}",
            case.code
        ));
    }
    leftovers(dir, &args).map_or(Ok(Some(secs)), Err)
}
