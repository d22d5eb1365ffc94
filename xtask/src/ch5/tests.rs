//! Tests of the `ch5` study (tiny sizes).

use super::*;
use terrain_field::{GeoRef, Grid};

/// The straight START-GOAL line sampled every metre.
fn line_points(map: &Ch5Map) -> Vec<[f64; 2]> {
    let len = map.straight_length();
    let n = len.floor() as usize;
    (0..=n)
        .map(|k| {
            let f = k as f64 / n as f64;
            [
                map.start[0] + f * (map.goal[0] - map.start[0]),
                map.start[1] + f * (map.goal[1] - map.start[1]),
            ]
        })
        .collect()
}

#[test]
fn the_map_has_its_features_where_the_docs_say() {
    let cfg = Ch5Config::tiny(7);
    let map = build_map(&cfg).expect("map");
    let k = &map.knoll;
    // Steep enough to stop the HMMWV often, not always.
    assert!((20.0..=28.0).contains(&k.max_grade_deg), "{k:?}");
    assert!(
        (k.line_grade_deg - cfg.knoll.line_grade_deg).abs() < 0.05,
        "{k:?}"
    );
    assert!(k.max_grade_deg >= k.line_grade_deg - 0.5, "{k:?}");
    // The straight line crosses the knoll: it passes close to its centre, its steepest point
    // is on the knoll, and the line itself is not rough.
    let pts = line_points(&map);
    let top = pts.iter().map(|p| k.unit(*p)).fold(0.0, f64::max);
    assert!(
        top > 0.8,
        "the line passes the knoll at {top} of its height"
    );
    assert_eq!(map.region(k.line_grade_at), Region::Knoll);
    assert!(pts.iter().all(|p| map.rough.weight(*p) == 0.0));
    // The knoll lies south-east of the line (its centre is below the diagonal y = x).
    assert!(k.centre[1] < k.centre[0], "{:?}", k.centre);
    // North-west of the knoll the patch is full, from beside the line to the map's edge;
    // south-east of it there is none.
    let nw = [
        -std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    ];
    for d in [8.0, 20.0, 60.0, 120.0] {
        let p = [100.0 + d * nw[0], 100.0 + d * nw[1]];
        assert_eq!(map.rough.weight(p), 1.0, "{d} m north-west");
        let q = [100.0 - d * nw[0], 100.0 - d * nw[1]];
        assert_eq!(map.rough.weight(q), 0.0, "{d} m south-east");
    }
    // The patch is rough: its relief has the configured sd and its grades exceed the
    // smooth terrain's.
    assert!(
        (map.rough.rms_m - cfg.rough.sd_m).abs() < 0.05,
        "{:?}",
        map.rough
    );
    assert!(map.grades.smooth_max_deg < 8.0, "{:?}", map.grades);
    assert!(
        map.grades.rough_max_deg > 2.0 * map.grades.smooth_max_deg,
        "{:?}",
        map.grades
    );
    assert_eq!(map.region(map.start), Region::Smooth);
    assert_eq!(map.region(k.centre), Region::Knoll);
    let ids: std::collections::BTreeSet<i32> = map.soil_ids.data().iter().copied().collect();
    assert_eq!(ids.into_iter().collect::<Vec<_>>(), vec![1, 2, 3, 4, 5]);
    // Deterministic in the seed.
    let again = build_map(&cfg).expect("map");
    assert_eq!(again.height_mean, map.height_mean);
}

#[test]
fn uphill_grades_read_downhill_as_level() {
    let ramp =
        Grid::from_fn(50, 50, GeoRef::with_cellsize(1.0), |c, _| 0.1 * c as f64).expect("grid");
    let h = |p: [f64; 2]| ramp.sample_bilinear(p[0], p[1]);
    let up = map::uphill_grade_deg(h, [25.0, 25.0], [1.0, 0.0], 2.0).expect("on map");
    assert!((up - 0.1f64.atan().to_degrees()).abs() < 1e-9, "{up}");
    let down = map::uphill_grade_deg(h, [25.0, 25.0], [-1.0, 0.0], 2.0).expect("on map");
    assert_eq!(down, 0.0);
    let g = map::max_grade_grid(&ramp, 2.0).expect("grades");
    assert!((g.data()[g.index(20, 20)] - up).abs() < 1e-9);
}

#[test]
fn the_models_read_height_increments() {
    let h = [1.0, 3.0, 2.0, 2.5];
    assert_eq!(rides::increments(&h), vec![0.0, 2.0, -1.0, 0.5]);
    // A terrain lifted by a constant gives the same input.
    let lifted: Vec<f64> = h.iter().map(|x| x + 7.25).collect();
    assert_eq!(rides::increments(&lifted), rides::increments(&h));
    assert_eq!(rides::increments(&[4.0]), vec![0.0]);
    assert!(rides::increments(&[]).is_empty());
    assert_eq!(accel::INPUT, narx_ensemble::Exogenous::Increments);
}

#[test]
fn a_delayed_series_pairs_each_window_with_an_earlier_acceleration() {
    let s = narx_ensemble::Series {
        u: vec![0.0, 0.1, 0.2, 0.3, 0.4],
        a: vec![1.0, 2.0, 3.0, 4.0, 5.0],
    };
    let d = rides::delayed(&s, 2);
    assert_eq!(d.u, s.u);
    assert_eq!(d.a, vec![0.0, 0.0, 1.0, 2.0, 3.0]);
    assert_eq!(rides::delayed(&s, 0).a, s.a);
    assert_eq!(rides::delayed(&s, 9).a, vec![0.0; 5]);
    // Re-aligned, step k's output belongs to point k - 2.
    assert_eq!(rides::aligned(&d.a, 2), vec![1.0, 2.0, 3.0]);
    assert!(rides::aligned(&d.a, 7).is_empty());
}

#[test]
fn the_population_comes_from_the_map() {
    let cfg = Ch5Config::tiny(3);
    let map = build_map(&cfg).expect("map");
    let schema = speed::schema().expect("schema");
    assert_eq!(
        schema.names(),
        mobility_sim::inputs::TABLE_4_2_INPUTS
            .map(String::from)
            .to_vec()
    );
    let pop = speed::draw_population(&cfg, &map, &schema).expect("population");
    assert_eq!(pop.coords.len(), cfg.population());
    let table = map.table();
    let d = schema.dim();
    let mut level = 0;
    for (i, p) in pop.points.iter().enumerate() {
        let id = *map
            .soil_ids
            .get(
                (p[0] / map.soil_ids.cellsize()) as usize,
                (p[1] / map.soil_ids.cellsize()) as usize,
            )
            .expect("on map");
        let stats = table.soil.ids.iter().find(|s| s.id == id).expect("soil");
        for s in 0..pop.samples {
            let row = &pop.raw[(i * pop.samples + s) * d..][..d];
            assert!(row[0] >= 0.0 && row[0] < 35.0, "{row:?}");
            level += usize::from(row[0] == 0.0);
            for (v, st) in row[1..].iter().zip(&stats.values) {
                assert!((v - st.mean).abs() <= 6.0 * st.std, "soil {id}: {row:?}");
            }
        }
    }
    // About half the headings go downhill (read as level).
    let share = level as f64 / pop.coords.len() as f64;
    assert!((0.3..0.7).contains(&share), "{share}");
    assert_eq!(schema.outside(&pop.raw).0, 0);
}

#[test]
fn tiny_akmcs_stops_by_its_rule_and_repeats_itself() {
    let cfg = Ch5Config::tiny(11);
    let map = build_map(&cfg).expect("map");
    let run = || {
        let dir = tempfile::tempdir().expect("tmp");
        let mut outputs = Vec::new();
        let st = build_speed_model(&cfg, &map, dir.path(), &mut outputs).expect("AK-MCS");
        assert!(dir.path().join("speed_surrogate.ron").exists());
        st
    };
    let (a, b) = (run(), run());
    let s = &a.summary;
    match s.stop {
        reliability::StopReason::Converged => {
            assert!(s.final_min_u.is_some_and(|u| u >= cfg.u_stop), "{s:?}")
        }
        reliability::StopReason::MaxCalls => assert_eq!(s.calls, cfg.max_calls),
        other => panic!("unexpected stop {other:?}"),
    }
    assert!(s.calls >= cfg.initial && s.calls <= cfg.max_calls);
    assert_eq!(a.history, b.history);
    assert_eq!(s.calls, b.summary.calls);
    // The model predicts speeds on raw rows in the schema's order.
    use reliability::smr::model::SpeedModel;
    assert_eq!(a.model.dim(), 7);
    let rows = [
        0.0, 1e7, 5e6, 2.0, 450.0, 27.5, 0.029, //
        30.0, 1e7, 5e6, 2.0, 450.0, 27.5, 0.029,
    ];
    let mut v = [0.0; 2];
    a.model.predict(&rows, &mut v, None).expect("predict");
    assert!(v[0] > v[1] + 5.0, "{v:?}");
}

#[test]
fn tiny_data_half_writes_every_output() {
    let cfg = Ch5Config::tiny(5);
    let dir = tempfile::tempdir().expect("tmp");
    let summary = run(&cfg, dir.path()).expect("study runs");
    for o in summary
        .outputs
        .iter()
        .cloned()
        .chain(["manifest.json", "summary.json", "summary.txt", "README.md"].map(String::from))
    {
        let p = dir.path().join(&o);
        assert!(
            std::fs::metadata(&p).expect("exists").len() > 50,
            "{}",
            p.display()
        );
    }
    let a = &summary.accel;
    assert_eq!(a.models.len(), 3);
    assert_eq!(a.lags, (5, 5, 0));
    assert_eq!(a.output_delay, cfg.output_delay);
    for m in &a.models {
        assert!(m.rmse.is_finite() && m.step_batch_ms > 0.0, "{m:?}");
    }
    // Model files record the increments reading and load back.
    let f = narx_ensemble::ModelFile::load(&dir.path().join("accel_dena_gp.ron")).expect("file");
    assert_eq!(f.input, narx_ensemble::Exogenous::Increments);
    assert!(f.model.step_history().is_ok());
    // Every ride labels its samples; the smooth-only paths stay smooth.
    let smooth = a
        .regions
        .iter()
        .find(|r| r.region == Region::Smooth)
        .expect("smooth");
    assert!(smooth.samples > 0 && smooth.rms < cfg.a_th, "{smooth:?}");
}

#[test]
fn tiny_planners_keep_their_constraints_and_their_paths_join_start_and_goal() {
    let cfg = Ch5Config::tiny(11);
    let dir = tempfile::tempdir().expect("tmp");
    let data = super::run_data(&cfg, dir.path()).expect("data");
    let plan = super::planning::run_planning(&cfg, &data).expect("planning");
    let gonogo = plan.gonogo.as_ref().expect("GO/NO-GO map");
    // Fig. 5.15's per-sample extremes count the same failures as the table's MMRs.
    let (v, a) = &plan.rrt_extremes;
    let n = v.len() as f64;
    let share_v = v.iter().filter(|&&x| x < cfg.v_e).count() as f64 / n;
    let share_a = a.iter().filter(|&&x| !(x <= cfg.a_th)).count() as f64 / n;
    assert!(
        (share_v - (1.0 - plan.rows[0].mmr_v.0)).abs() < 1e-12,
        "{share_v}"
    );
    assert!(
        (share_a - (1.0 - plan.rows[0].mmr_a.0)).abs() < 1e-12,
        "{share_a}"
    );
    assert_eq!(plan.rows.len(), 4);
    eprintln!("{}", super::planning::table_text(&plan));
    for (k, r) in plan.rows.iter().enumerate() {
        if r.path.is_empty() {
            assert!(r.length.is_infinite(), "{}", r.planner);
            continue;
        }
        assert_eq!(r.path[0], data.map.start, "{}", r.planner);
        assert_eq!(*r.path.last().expect("end"), data.map.goal, "{}", r.planner);
        // RRT* and MC-RRT*-2 never cross NO-GO.
        if k == 0 || k == 3 {
            for w in r.path.windows(2) {
                assert!(!gonogo.segment_blocked(w[0], w[1], false), "{}", r.planner);
            }
        }
        // The reliability planners' paths meet their targets on the planning samples
        // (driven afresh, not read from the tree).
        if k >= 1 {
            assert!(
                r.planning_mmr[0] >= cfg.r_v,
                "{} {:?}",
                r.planner,
                r.planning_mmr
            );
        }
        if k >= 2 {
            assert!(
                r.planning_mmr[1] >= cfg.r_a,
                "{} {:?}",
                r.planner,
                r.planning_mmr
            );
        }
        for (v, lo, hi) in [r.mmr_v, r.mmr_a] {
            assert!(
                (0.0..=1.0).contains(&v) && lo <= v && v <= hi,
                "{}",
                r.planner
            );
        }
    }
}
