//! Every mission in `fixtures/missions/` parses, passes its checks and reads its maps and
//! table (`Inputs::load`), so that none of the examples the README and the tutorial point
//! to can rot; and each example is the kind it says it is.

use std::path::Path;

use mission::inputs::Inputs;
use mission::spec::{Mission, PlannerKind};

#[test]
fn every_fixture_mission_loads_with_its_inputs() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/missions");
    let mut seen = Vec::new();
    for e in std::fs::read_dir(&dir).expect("fixtures/missions") {
        let p = e.expect("entry").path();
        if p.extension().and_then(|x| x.to_str()) != Some("ron") {
            continue;
        }
        let m = Mission::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let i = Inputs::load(&m).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let name = p
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
            .to_string();
        seen.push((name, m.spec.planner.kind, i.slope_ids.is_some()));
    }
    seen.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(
        seen,
        [
            ("jacksboro.ron".to_string(), PlannerKind::RRrtStar, false),
            ("jacksboro_ids.ron".to_string(), PlannerKind::AStar, true),
            (
                "jacksboro_mc.ron".to_string(),
                PlannerKind::McRrtStar2,
                false
            ),
        ]
    );
}
