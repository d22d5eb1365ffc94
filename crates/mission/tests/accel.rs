//! The mission's acceleration model (`mission::accel`) on a small synthetic map: training is
//! deterministic (also across thread counts), the model beats "predict 0" on the held-out
//! ride, the cache hits and misses as it should, and model files load with their `ds`
//! checked. Two ignored probes print numbers: the three methods here, and the Jacksboro DEM.

use std::path::Path;

use mission::MissionError;
use mission::accel::{
    AccelInputs, AccelMethod, AccelSource, AccelStage, AccelTrainSpec, chords, delayed,
    load_accel_file, rides, train_accel,
};
use mission::spec::RideSpec;
use mobility_sim::Vehicle;
use narx_ensemble::{Lags, ModelFile};
use terrain_field::tables::{FieldStat, StatsTable};
use terrain_field::{GeoRef, Grid};

/// 30 x 30 cells of 20 m: two Gaussian hills and a sinusoidal ripple.
fn map() -> Grid<f64> {
    let geo = GeoRef {
        xll: 1000.0,
        yll: 2000.0,
        cellsize: 20.0,
        nodata: -9999.0,
    };
    Grid::from_fn(30, 30, geo, |c, r| {
        let (x, y) = ((c as f64 + 0.5) * 20.0, (r as f64 + 0.5) * 20.0);
        let hill = |cx: f64, cy: f64, a: f64, s: f64| {
            a * (-((x - cx).powi(2) + (y - cy).powi(2)) / (2.0 * s * s)).exp()
        };
        300.0
            + hill(200.0, 250.0, 8.0, 70.0)
            + hill(420.0, 380.0, 5.0, 50.0)
            + 0.6
                * (std::f64::consts::TAU * x / 90.0).sin()
                * (std::f64::consts::TAU * y / 130.0).cos()
    })
    .expect("grid")
}

fn table() -> StatsTable {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/missions/jacksboro");
    let mut t = StatsTable::load(root.join("table.ron")).expect("table");
    t.height = Some(FieldStat {
        mean: 0.0,
        std: 0.3,
        lengths: Some((40.0, 40.0)),
    });
    t
}

struct World {
    height: Grid<f64>,
    table: StatsTable,
    vehicle: Vehicle,
}

fn world() -> World {
    World {
        height: map(),
        table: table(),
        vehicle: Vehicle::hmmwv().expect("hmmwv"),
    }
}

fn inputs(w: &World, ds: f64) -> AccelInputs<'_> {
    AccelInputs {
        height: &w.height,
        table: &w.table,
        vehicle: &w.vehicle,
        ride: RideSpec {
            top_speed: 10.0,
            lateral_accel: 3.0,
            ds,
        },
        ds,
    }
}

/// The test ride's delayed series and the stage's recursion from rest along it.
fn test_prediction(inp: &AccelInputs<'_>, spec: &AccelTrainSpec, st: &AccelStage) -> Vec<f64> {
    let all = rides(inp, spec.rides, spec.seed).expect("rides");
    let s = delayed(&all[spec.rides - 1].series, spec.output_delay);
    let w = st.model.first_step();
    st.model
        .predict_mean(&s.u, &vec![0.0; w])
        .expect("prediction")
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn training_is_deterministic_across_thread_counts_and_learns() {
    let w = world();
    let inp = inputs(&w, 5.0);
    let spec = AccelTrainSpec::default();
    let a = train_accel(&inp, &spec, None).expect("training");
    let b = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool")
        .install(|| train_accel(&inp, &spec, None))
        .expect("training on one thread");
    assert_eq!(a.score, b.score);
    let (pa, pb) = (
        test_prediction(&inp, &spec, &a),
        test_prediction(&inp, &spec, &b),
    );
    assert_eq!(bits(&pa), bits(&pb));
    let s = &a.score;
    eprintln!("score {s:?}, trained in {:.1} s", a.train_s);
    assert_eq!(s.method, "DENA-Net");
    assert_eq!(s.training_rides, 7);
    assert_eq!(s.source, "trained on 7 rides");
    assert!(s.training_rows > 300, "{} training rows", s.training_rows);
    assert!(s.test_samples > 30, "{} test samples", s.test_samples);
    assert_eq!(s.rides_completed, 8);
    assert!(
        s.test_rms_true > 0.05,
        "a flat test ride: rms {}",
        s.test_rms_true
    );
    assert!(
        s.test_rmse_from_rest < s.test_rms_true,
        "no better than predicting 0: rmse {} vs rms {}",
        s.test_rmse_from_rest,
        s.test_rms_true
    );
    assert!(s.test_max_predicted.is_finite() && s.test_max_predicted > 0.0);
    assert_eq!(a.output_delay, 1);
    assert_eq!(a.ds, 5.0);
    assert!(
        !a.cached
            && a.key_name
                .as_deref()
                .is_some_and(|k| k.starts_with("accel-"))
    );
    a.model.step_history().expect("steppable");
    // Another seed: other chords and terrains, another model and score.
    let c = train_accel(&inp, &AccelTrainSpec { seed: 2, ..spec }, None).expect("seed 2");
    assert_ne!(c.score, a.score);
    assert_ne!(c.key_name, a.key_name);
}

/// The mission's own map (80 x 80 cells of 90 m, height sd 1.5 m over 400 m) with the
/// mission's default ride settings: a probe of time and numbers, not run by default.
#[test]
#[ignore = "minutes: eight rides of a few km over the Jacksboro DEM"]
fn jacksboro_probe() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/missions/jacksboro");
    let w = World {
        height: terrain_field::asc::read_asc(root.join("height.asc")).expect("height"),
        table: StatsTable::load(root.join("table.ron")).expect("table"),
        vehicle: Vehicle::hmmwv().expect("hmmwv"),
    };
    for ds in [10.0, 5.0] {
        let inp = AccelInputs {
            ride: RideSpec::default(),
            ..inputs(&w, ds)
        };
        let st = train_accel(&inp, &AccelTrainSpec::default(), None).expect("training");
        eprintln!("ds {ds}: {:?}, {:.1} s", st.score, st.train_s);
        assert!(st.score.test_rmse_from_rest < st.score.test_rms_true);
    }
}

#[test]
fn chords_are_seeded_long_and_inside_the_margin() {
    let g = map();
    let a = chords(&g, 8, 1).expect("chords");
    assert_eq!(a, chords(&g, 8, 1).expect("chords"));
    let b = chords(&g, 8, 2).expect("chords");
    assert!(a.iter().zip(&b).all(|(p, q)| p != q));
    let (lo, hi) = ([1040.0, 2040.0], [1560.0, 2560.0]);
    for [p, q] in a.iter().chain(&b) {
        let len = (q[0] - p[0]).hypot(q[1] - p[1]);
        assert!(len >= 200.0 - 1e-9, "chord of {len} m");
        for v in [p, q] {
            for k in 0..2 {
                assert!(v[k] >= lo[k] - 1e-9 && v[k] <= hi[k] + 1e-9, "{v:?}");
            }
        }
    }
}

#[test]
fn the_cache_hits_with_the_same_model_and_misses_on_other_settings() {
    let w = world();
    let dir = tempfile::tempdir().expect("tempdir");
    let inp = inputs(&w, 5.0);
    let spec = AccelTrainSpec {
        rides: 3,
        seed: 5,
        ..AccelTrainSpec::default()
    };
    let first = train_accel(&inp, &spec, Some(dir.path())).expect("training");
    assert!(!first.cached);
    let key = first.key_name.clone().expect("key");
    for f in ["key.json", "model.ron", "score.json"] {
        assert!(dir.path().join(&key).join(f).is_file(), "{f}");
    }
    let hit = train_accel(&inp, &spec, Some(dir.path())).expect("hit");
    assert!(hit.cached);
    assert_eq!(hit.key_name, first.key_name);
    assert_eq!(hit.score, first.score);
    assert_eq!(hit.train_s, 0.0);
    assert_eq!(
        bits(&test_prediction(&inp, &spec, &first)),
        bits(&test_prediction(&inp, &spec, &hit))
    );
    let other_ds = inputs(&w, 4.0);
    let miss = train_accel(&other_ds, &spec, Some(dir.path())).expect("other ds");
    assert!(!miss.cached);
    assert_ne!(miss.key_name, first.key_name);
    let more = AccelTrainSpec { rides: 4, ..spec };
    let miss = train_accel(&inp, &more, Some(dir.path())).expect("other rides");
    assert!(!miss.cached);
    assert_ne!(miss.key_name, first.key_name);
    // A stale entry (its key.json differs) is not used.
    let hit_dir = dir.path().join(&key);
    std::fs::write(hit_dir.join("key.json"), "{}").expect("write");
    assert!(
        !train_accel(&inp, &spec, Some(dir.path()))
            .expect("retrain")
            .cached
    );
}

#[test]
fn model_files_load_with_their_ds_checked() {
    let w = world();
    let dir = tempfile::tempdir().expect("tempdir");
    let inp = inputs(&w, 5.0);
    let spec = AccelTrainSpec {
        rides: 3,
        output_delay: 0,
        seed: 3,
        ..AccelTrainSpec::default()
    };
    let st = train_accel(&inp, &spec, None).expect("training");
    let save = |ds: Option<f64>, name: &str| {
        let p = dir.path().join(name);
        ModelFile::new(
            spec.method.method(),
            Lags::new(5, 5),
            ds,
            2,
            st.model.clone(),
        )
        .with_input(st.input)
        .save(&p)
        .expect("save");
        p
    };
    let good = save(Some(5.0), "good.ron");
    let f = load_accel_file(&inp, &good, 3).expect("load");
    assert_eq!(f.output_delay, 0);
    assert_eq!(f.input, st.input);
    assert_eq!(f.score.source, good.display().to_string());
    assert_eq!(f.score.training_rides, 2);
    // A file's identity is a hash of its bytes (for the results cache).
    let bytes = std::fs::read(&good).expect("read");
    assert_eq!(
        f.key_name,
        Some(format!("file-{:016x}", mission::cache::fnv1a(&bytes)))
    );
    assert!(!f.cached);
    assert!(f.score.test_samples > 0 && f.score.test_rms_true > 0.0);
    // The same model: the same recursion along any input.
    let u: Vec<f64> = (0..80).map(|k| 0.05 * (k as f64 * 0.3).sin()).collect();
    let a0 = vec![0.0; st.model.first_step()];
    assert_eq!(
        bits(&st.model.predict_mean(&u, &a0).expect("p")),
        bits(&f.model.predict_mean(&u, &a0).expect("p"))
    );
    for (ds, name, needle) in [
        (Some(4.0), "ds4.ron", "ds = 4 m"),
        (None, "nods.ron", "no sample spacing"),
    ] {
        let p = save(ds, name);
        let e = load_accel_file(&inp, &p, 3).expect_err("wrong ds");
        let msg = e.to_string();
        assert!(
            matches!(&e, MissionError::Invalid { name, .. } if name == "accel.model"),
            "{msg}"
        );
        assert!(msg.contains(needle) && msg.contains("5 m"), "{msg}");
        assert_eq!(e.exit_code(), 3);
    }
    let missing = load_accel_file(&inp, Path::new("/nonexistent/m.ron"), 3).expect_err("none");
    assert!(missing.to_string().contains("accel.model"), "{missing}");
}

#[test]
fn spec_ranges_name_the_field_and_defaults_round_trip() {
    assert!(AccelTrainSpec::default().check().is_ok());
    for (s, field) in [
        (
            AccelTrainSpec {
                rides: 1,
                ..Default::default()
            },
            "accel.rides",
        ),
        (
            AccelTrainSpec {
                rides: 65,
                ..Default::default()
            },
            "accel.rides",
        ),
        (
            AccelTrainSpec {
                lags: 0,
                ..Default::default()
            },
            "accel.lags",
        ),
        (
            AccelTrainSpec {
                lags: 21,
                ..Default::default()
            },
            "accel.lags",
        ),
        (
            AccelTrainSpec {
                output_delay: 11,
                ..Default::default()
            },
            "accel.output_delay",
        ),
    ] {
        let e = s.check().expect_err("out of range");
        assert!(e.to_string().contains(field), "{e}");
    }
    assert_eq!(
        AccelSource::default(),
        AccelSource::Train(AccelTrainSpec::default())
    );
    let text = serde_json::to_string(&AccelTrainSpec {
        method: AccelMethod::GpNarx,
        ..Default::default()
    })
    .expect("json");
    let back: AccelTrainSpec = serde_json::from_str(&text).expect("parse");
    assert_eq!(back.method, AccelMethod::GpNarx);
    let partial: AccelTrainSpec = serde_json::from_str(r#"{"rides": 4}"#).expect("defaults");
    assert_eq!(
        partial,
        AccelTrainSpec {
            rides: 4,
            ..Default::default()
        }
    );
    assert!(serde_json::from_str::<AccelTrainSpec>(r#"{"ridez": 4}"#).is_err());
}

/// The three methods on the synthetic map: numbers for the record, not run by default.
#[test]
#[ignore = "a probe: prints each method's test numbers"]
fn methods_probe() {
    let w = world();
    let inp = inputs(&w, 5.0);
    for method in [
        AccelMethod::DenaNet,
        AccelMethod::DenaGp,
        AccelMethod::GpNarx,
    ] {
        let spec = AccelTrainSpec {
            method,
            ..AccelTrainSpec::default()
        };
        let st = train_accel(&inp, &spec, None).expect("training");
        eprintln!("{method:?}: {:?}, {:.1} s", st.score, st.train_s);
    }
}
