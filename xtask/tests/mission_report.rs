//! The report of a real mission (the Jacksboro example, made small: A*, fewer samples) in
//! headless Chromium: `report.html` opens from disk with all five figures loaded and a
//! screenshot that is not blank (`xtask::check_html`). Without Chromium the test prints the
//! skip message and passes.

use std::path::Path;

use mission::pipeline::{RunOptions, Silent, run_mission};
use mission::spec::Mission;
use xtask::check_html::{self, Outcome};

#[test]
fn the_example_missions_report_renders_in_chromium_with_every_figure() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let file = root.join("fixtures/missions/jacksboro.ron");
    let text = std::fs::read_to_string(&file)
        .expect("example")
        .replace("kind: RRrtStar", "kind: AStar")
        .replace("verification: 2000", "verification: 300")
        .replace("physics_terrains: 10", "physics_terrains: 2");
    let m = Mission::from_str(&text, &file).expect("mission");
    let o = run_mission(&m, &RunOptions::default(), &Silent).expect("run");
    let tmp = tempfile::tempdir().expect("tmp");
    mission::outputs::write_all(&o, tmp.path()).expect("write");
    let html = tmp.path().join("report.html");
    let shot = tmp.path().join("shot.png");
    match check_html::run(&html, Some(&shot)).expect("the report passes the check") {
        Outcome::Skipped(message) => eprintln!("{message}"),
        Outcome::Checked(c) => {
            assert_eq!((c.images_loaded, c.images_total), (5, 5), "{c:?}");
            assert!(shot.is_file());
        }
    }
}
