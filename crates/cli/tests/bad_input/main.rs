//! The one table of bad inputs (issue #9): every malformed input of `ormp` is a row here,
//! with its command line, the files it reads, the exit code it must end with (1 for a
//! refused input, 2 for a usage error) and fragments of the message that names the cause.
//! A row fails the suite if the run takes over 10 s, panics, aborts (exit 101 / 134 / a
//! signal), prints something else, shows a backend debug dump, or leaves a file (or a
//! temporary) at its `--out` path.
//!
//! In a command, `{dir}` is the row's scratch directory, `{root}` the workspace root and
//! `{echo}` the `echo-sim` test model; words are split on spaces, `'...'` keeps one word.
//!
//! Files: `harness` (the row type and the runner), `rows` (the table, by command).

mod harness;
mod mission_rows;
mod rows;

use harness::{Body, Case, check, split_words};
use mission_rows::MISSION_CASES;

/// Every row: the commands' table, then the missions'.
fn all() -> Vec<&'static Case> {
    rows::CASES.iter().chain(MISSION_CASES).collect()
}

#[test]
fn every_bad_input_ends_quickly_with_its_cause() {
    // Two workers: rows are independent processes.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<(usize, Result<Option<f64>, String>)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    let mut out = Vec::new();
                    let cases = all();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(case) = cases.get(k) else { break out };
                        out.push((k, check(case)));
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("worker"))
            .collect()
    });
    let skipped = results
        .iter()
        .filter(|(_, r)| matches!(r, Ok(None)))
        .count();
    let failures: Vec<String> = results
        .iter()
        .filter_map(|(k, r)| {
            r.as_ref()
                .err()
                .map(|e| format!("[{k}] {}: {e}", all()[*k].what))
        })
        .collect();
    let slowest = results
        .iter()
        .filter_map(|(k, r)| r.as_ref().ok().copied().flatten().map(|t| (t, *k)))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
    eprintln!(
        "{} bad-input cases, {skipped} skipped (tool missing); slowest {:.2} s: [{}] {}",
        all().len(),
        slowest.0,
        slowest.1,
        all()[slowest.1].what
    );
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        all().len(),
        failures.join("\n")
    );
}

#[test]
fn the_table_is_well_formed() {
    assert_eq!(split_words("a 'b c' d"), ["a", "b c", "d"]);
    assert_eq!(split_words("x  y "), ["x", "y"]);
    let mut keys = std::collections::HashSet::new();
    assert!(
        MISSION_CASES.len() >= 30,
        "issue #15 asks for 30 mission rows"
    );
    for (k, case) in all().into_iter().enumerate() {
        assert!(
            !case.says.is_empty(),
            "[{k}] {}: no message fragment",
            case.what
        );
        // 1 refused input, 2 usage; missions: 3 input, 4 no path, 5 simulator.
        let mission = case.cmd.contains("--mission");
        assert!(
            matches!((mission, case.code), (false, 1 | 2) | (true, 2..=5)),
            "[{k}] {}: exit code {}",
            case.what,
            case.code
        );
        let files: Vec<String> = case
            .files
            .iter()
            .map(|(name, body)| match body {
                Body::Text(t) => format!("{name}={t}"),
                Body::Gen(f) => format!("{name}={}", f()),
                _ => name.to_string(),
            })
            .collect();
        let key = format!("{} {files:?} {:?}", case.cmd, case.env);
        assert!(keys.insert(key), "[{k}] {}: the same row twice", case.what);
    }
}
