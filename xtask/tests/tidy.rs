//! The workspace tidy test: no `.rs` file over 800 lines, no `fn` over 150 lines, every `.rs`
//! file opening with a `//!` doc line (see `xtask::tidy`).

use std::path::Path;

#[test]
fn workspace_is_tidy() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives inside the workspace");
    let violations = xtask::tidy::check_tree(root);
    assert!(
        violations.is_empty(),
        "{} tidy violation(s):\n{}",
        violations.len(),
        violations
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("\n")
    );
}
