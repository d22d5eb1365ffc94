//! The workspace tidy test: no `.rs` file over 800 lines, no `fn` over 150 lines, every `.rs`
//! file opening with a `//!` doc line (see `xtask::tidy`).

use std::path::Path;

/// Known offenders awaiting a split (the speed solvers' long integration loops), by path and
/// function name. The test fails if one of them is no longer an offender (remove it here),
/// so this list can only shrink.
const PENDING_SPLIT: [(&str, &str); 3] = [
    ("crates/mobility-sim/src/speed/joint.rs", "`solve_joint`"),
    ("crates/mobility-sim/src/speed/quasi_static.rs", "`launch`"),
    ("crates/mobility-sim/src/speed/time_domain.rs", "`simulate`"),
];

#[test]
fn workspace_is_tidy() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives inside the workspace");
    let violations = xtask::tidy::check_tree(root);
    let listing: Vec<String> = violations.iter().map(ToString::to_string).collect();
    let pending = |v: &String| {
        PENDING_SPLIT
            .iter()
            .any(|(p, f)| v.starts_with(p) && v.contains(&format!("fn {f}")))
    };
    let new: Vec<&String> = listing.iter().filter(|v| !pending(v)).collect();
    assert!(
        new.is_empty(),
        "{} tidy violation(s):\n{}",
        new.len(),
        new.iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
    for (p, f) in PENDING_SPLIT {
        assert!(
            listing
                .iter()
                .any(|v| v.starts_with(p) && v.contains(&format!("fn {f}"))),
            "{p} {f} is tidy now: remove it from PENDING_SPLIT"
        );
    }
}
