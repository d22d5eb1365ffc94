//! `docs/tutorial.md` runs as written: every line of its `sh` blocks, in order, in a scratch
//! copy of `fixtures/` (so that the tutorial's own edits never touch the repository), with
//! `cargo run --release -p ormp --` standing for the `ormp` binary under test and a cache of
//! its own. `cargo build` lines are skipped (the binary is built) and so are `cargo xtask`
//! lines (xtask's own tests run `check-html` on a mission report).

use std::path::Path;
use std::process::Command;

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for e in std::fs::read_dir(from).expect("read_dir") {
        let e = e.expect("entry");
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).expect("copy");
        }
    }
}

#[test]
fn every_command_of_the_tutorial_runs_as_written() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("root");
    let text = std::fs::read_to_string(root.join("docs/tutorial.md")).expect("tutorial");
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    copy_dir(&root.join("fixtures"), &dir.join("fixtures"));
    std::fs::create_dir_all(dir.join("out")).expect("out");
    let bin = env!("CARGO_BIN_EXE_ormp");
    let mut blocks = Vec::new();
    let mut cur: Option<Vec<String>> = None;
    for line in text.lines() {
        match (&mut cur, line.trim_end()) {
            (None, "```sh") => cur = Some(Vec::new()),
            (Some(b), "```") => {
                blocks.push(std::mem::take(b));
                cur = None;
            }
            (Some(b), l) => b.push(l.to_string()),
            _ => {}
        }
    }
    assert!(blocks.len() >= 8, "{} sh blocks", blocks.len());
    let mut ran = 0;
    for block in &blocks {
        let script: Vec<String> = block
            .iter()
            .filter(|l| !l.starts_with("cargo build") && !l.starts_with("cargo xtask"))
            .map(|l| l.replace("cargo run --release -p ormp --", bin))
            .collect();
        if script.is_empty() {
            continue;
        }
        assert!(
            script.iter().all(|l| !l.contains("cargo ")),
            "a cargo command the test cannot stand in for: {script:?}"
        );
        let t0 = std::time::Instant::now();
        let out = Command::new("bash")
            .args(["-euo", "pipefail", "-c", &script.join("\n")])
            .current_dir(dir)
            .env("ORMP_CACHE", dir.join("cache"))
            .output()
            .expect("bash");
        assert!(
            out.status.success(),
            "{script:?} failed:\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        eprintln!("{:>7.1} s  {}", t0.elapsed().as_secs_f64(), script[0]);
        ran += script.len();
    }
    assert!(ran >= 12, "{ran} commands ran");
    for f in [
        "plan/report.html",
        "plan/report.json",
        "astar/path.csv",
        "update/update.json",
        "update/rmd_cdf.png",
        "replan/report.json",
    ] {
        assert!(dir.join("out/tutorial").join(f).is_file(), "{f} missing");
    }
    // The bad mission was refused with its field named, exit code 3.
    assert!(!dir.join("out/tutorial/bad/report.json").exists());
    assert!(!dir.join("fixtures/missions/tutorial_astar.ron").exists());
}
