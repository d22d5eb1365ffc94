//! Criterion benchmarks of the reliability layer's targets: AK-MCS on the four-branch
//! series system with a 10^6 population (<= 30 s); AK-MCS from a 10^4 population grown to
//! COV 5 % with geometric refits and the bounded screen on the three-branch series system
//! and the kinked problem (issue 16: <= 10 s each outside the limit-state calls, which are
//! negligible here) and on the parabolic small-Pf problem (its population grows to about
//! 4.4 x 10^6 rows); and the SMR map of the 60 x 60 six-ID map of Table 4.3 with 10^4
//! samples per cell (<= 1 s); the MMR of a 400-point path with 10^4 samples on Eq. 3.42
//! (issue 12: <= 0.2 s) and its extension by a 10-point segment (<= 5 ms). The per-iteration time on a 10^6 population is measured by
//! `cargo xtask bench akmcs`, the whole benchmark set against plain Monte Carlo by
//! `examples/akmcs_benchmarks.rs`.

use criterion::{Criterion, criterion_group, criterion_main};
use mobility_sim::{MaxSpeedSimulator, Simulator, SpeedMethod, Vehicle};
use ormp_core::streams::{Streams, domains};
use reliability::akmcs::START_POPULATION;
use reliability::benchmarks::{FourBranch, Kinked, Parabolic, Series};
use reliability::mmr::{Eq342, PathMmr, PathPoint};
use reliability::smr::{GpSpeedModel, SmrOptions, smr_map_by_id};
use reliability::{AkMcs, AkMcsOptions, LimitState, Population, Refit};
use std::hint::black_box;
use surrogate_gp::{Gp, GpParams, Surrogate, Target};
use terrain_field::synth::{argmax_classes, quantise, smooth_field};
use terrain_field::{GeoRef, Grid};

fn bench_akmcs(c: &mut Criterion) {
    let pop = Population::sample(&FourBranch::marginals(), 1_000_000, 1).expect("population");
    let mut g = c.benchmark_group("akmcs");
    g.sample_size(10);
    g.bench_function("four_branch_1e6_U", |b| {
        b.iter(|| {
            let mut p = pop.clone();
            let ak = AkMcs::new(AkMcsOptions {
                seed: 1,
                ..AkMcsOptions::default()
            });
            black_box(ak.run(&FourBranch::K6, &mut p, &mut |_| {}).expect("akmcs"))
        })
    });
    let growing = |seed| AkMcsOptions {
        seed,
        refit: Refit::Geometric { ratio: 1.1 },
        cov_target: Some(0.05),
        max_calls: 500,
        ..AkMcsOptions::default()
    };
    let problems: [(&str, &dyn LimitState, Vec<surrogate_gp::Marginal>); 3] = [
        (
            "series3_growing_U",
            &Series::THREE,
            Series::THREE.marginals(),
        ),
        ("kinked_growing_U", &Kinked::STANDARD, Kinked::marginals()),
        (
            "parabolic_growing_U",
            &Parabolic::STANDARD,
            Parabolic::marginals(),
        ),
    ];
    for (name, ls, m) in problems {
        let start = Population::sample(&m, START_POPULATION, 1).expect("population");
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut p = start.clone();
                black_box(
                    AkMcs::new(growing(1))
                        .run(ls, &mut p, &mut |_| {})
                        .expect("akmcs"),
                )
            })
        });
    }
    g.finish();
}

fn bench_smr_map(c: &mut Criterion) {
    // A speed surrogate from 200 simulator runs over Table 4.2 (log k_phi, k_c).
    let sim = MaxSpeedSimulator::new(Vehicle::hmmwv().expect("hmmwv"), SpeedMethod::QuasiStatic)
        .expect("sim");
    let schema = mobility_sim::inputs::table_4_2();
    let pts = schema.latin_hypercube(200, &mut Streams::new(3).domain(domains::SWEEP).stream(0));
    // One output per row: the flat batch is the speed vector.
    let y: Vec<f64> = sim.eval_batch(&pts).expect("simulate");
    let x = schema.to_coords(&pts);
    let gp = Gp::fit(
        &x,
        200,
        7,
        &y,
        &GpParams::default().check().expect("params"),
    )
    .expect("fit");
    let target = Target {
        name: "max_speed".into(),
        unit: "m/s".into(),
        offset: 0.0,
    };
    let surrogate = Surrogate::new(gp, &schema.inputs, target).expect("surrogate");
    let model = GpSpeedModel::new(surrogate, &schema).expect("model");
    // 60 x 60 six-ID slope and soil maps of the size of the Ch. 4 maps (xtask's former
    // `ch4_maps(1.0, 4)`, before they were laid out as a planning problem): slope IDs quantise
    // one smooth field (stream 0), soil IDs are the argmax of six independent smooth fields
    // (streams 1-6); regions of about 12 cells.
    let (n, cellsize, length, seed) = (60, 1.0, 12.0, 4);
    let geo = GeoRef::with_cellsize(cellsize);
    let field = |stream| smooth_field(n, n, cellsize, length, seed, stream).expect("field");
    let slope = quantise(&field(0), 6, 1).expect("slope IDs");
    let soils: Vec<Vec<f64>> = (1..=6).map(field).collect();
    let soil = argmax_classes(&soils, 1).expect("soil IDs");
    let slope_ids: Grid<i32> = Grid::from_vec(n, n, geo, slope).expect("slope grid");
    let soil_ids: Grid<i32> = Grid::from_vec(n, n, geo, soil).expect("soil grid");
    let table = terrain_field::tables::builtin::table_4_3();
    let opts = SmrOptions {
        n_mcs: 10_000,
        seed: 5,
        ..SmrOptions::default()
    };
    let mut g = c.benchmark_group("smr");
    g.sample_size(10);
    g.bench_function("smr_map_60x60_1e4_n200", |b| {
        b.iter(|| {
            black_box(smr_map_by_id(&model, &slope_ids, &soil_ids, &table, &opts).expect("smr map"))
        })
    });
    g.finish();
}

/// A 400-point path from (250, 150) to (900, 450) cells as in the Ch. 3 case study, its IDs
/// changing every 40 points (slope IDs 1-9, soil IDs 1-9 of Table 3.1).
fn ch3_like_path() -> Vec<PathPoint> {
    (0..400i32)
        .map(|k| {
            let t = k as f64 / 399.0;
            PathPoint {
                x: 250.0 + 650.0 * t,
                y: 150.0 + 300.0 * t,
                slope_id: Some(1 + (k / 40) % 9),
                soil_id: 1 + (k / 40 + 4) % 9,
            }
        })
        .collect()
}

/// MMR of a 400-point path with 10^4 samples on Eq. 3.42 (issue 12 target <= 0.2 s), and
/// its extension by one 10-point segment (target <= 5 ms).
fn bench_mmr(c: &mut Criterion) {
    let table = terrain_field::tables::builtin::table_3_1();
    let path = ch3_like_path();
    let mut g = c.benchmark_group("mmr");
    g.sample_size(10);
    g.bench_function("path_400_points_1e4_eq342", |b| {
        b.iter(|| {
            let mut m = PathMmr::new(&table, 2.0, 10_000, 3).expect("mmr");
            m.extend(&Eq342, &path).expect("extend");
            black_box(m.estimate())
        })
    });
    let mut base = PathMmr::new(&table, 2.0, 10_000, 3).expect("mmr");
    base.extend(&Eq342, &path[..390]).expect("extend");
    g.bench_function("extend_by_10_points_1e4_eq342", |b| {
        b.iter_batched(
            || base.clone(),
            // Returned, so that freeing the path's normals (about 100 MB) is not timed.
            |mut m| {
                m.extend(&Eq342, &path[390..]).expect("extend");
                black_box(m.estimate());
                m
            },
            criterion::BatchSize::LargeInput,
        )
    });
    // A Kriging surrogate of Eq. 3.42 on 40 training points (SILK's initial design on this
    // path, so a fixed size).
    let mut fields = reliability::mmr::PathFields::new(&table, 10_000, 3).expect("fields");
    fields.push(&path).expect("push");
    let sr = reliability::mmr::silk(
        &fields,
        2.6,
        &Eq342,
        &reliability::mmr::SilkOptions {
            initial: 40,
            max_calls: 40,
            ..Default::default()
        },
    )
    .expect("silk");
    let gp = sr.model();
    g.bench_function("path_400_points_1e4_gp", |b| {
        b.iter(|| {
            let mut m = PathMmr::new(&table, 2.6, 10_000, 3).expect("mmr");
            m.extend(&gp, &path).expect("extend");
            black_box(m.estimate())
        })
    });
    println!("(the GP has {} training points)", sr.calls);
    g.finish();
}

/// Batch reads of the map samples as MC-RRT* makes them on the Ch. 5 map (Table 5.1, 200 m
/// square, 5000 samples at 99.9 % energy): the heights at the 5 acceleration steps of a 5 m
/// edge, and one soil parameter at 2 speed points.
fn bench_map_samples(c: &mut Criterion) {
    use reliability::mmr::{MapSamples, MapSamplesOptions};
    let geo = GeoRef::with_cellsize(2.0);
    let h = Grid::from_fn(100, 100, geo, |c, r| {
        1.3 + 0.01 * c as f64 - 0.005 * r as f64
    })
    .expect("heights");
    let ids = Grid::from_fn(100, 100, geo, |c, r| 1 + ((c / 20 + r / 25) % 5) as i32).expect("ids");
    let opts = MapSamplesOptions {
        n: 5000,
        seed: 2024,
        energy: 0.999,
        node_spacing: 0.5,
    };
    let table = terrain_field::tables::builtin::table_5_1();
    let ms = MapSamples::new(&table, Some(&h), &ids, &opts).expect("samples");
    println!("(KL terms per expansion: {:?})", ms.expansion_terms());
    let pts: Vec<[f64; 2]> = (1..=5).map(|k| [50.0 + k as f64, 60.0]).collect();
    let mut bt = ms.batch_terms();
    ms.load_batch(&pts, &mut bt);
    let mut out = vec![0.0; pts.len() * ms.samples()];
    let mut g = c.benchmark_group("map_samples");
    g.bench_function("heights_batch_5_points_5000_samples", |b| {
        b.iter(|| {
            ms.heights_batch(&bt, &mut out).expect("heights");
            black_box(out[0])
        })
    });
    let mut bt1 = ms.batch_terms();
    ms.load_batch(&pts[..1], &mut bt1);
    g.bench_function("heights_batch_1_point_5000_samples", |b| {
        b.iter(|| {
            ms.heights_batch(&bt1, &mut out).expect("heights");
            black_box(out[0])
        })
    });
    let id = ms.soil_at(pts[0]).expect("soil");
    g.bench_function("soil_values_batch_2_points_5000_samples", |b| {
        b.iter(|| {
            ms.soil_values_batch(id, 0, &bt, &[0, 2], &mut out)
                .expect("soil");
            black_box(out[0])
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    bench_akmcs,
    bench_smr_map,
    bench_mmr,
    bench_map_samples
);
criterion_main!(benches);
