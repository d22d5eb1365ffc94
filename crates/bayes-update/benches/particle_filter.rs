//! Criterion benchmark of one particle-filter step (issue 12 target: <= 20 ms with 2000
//! particles): Table 3.1's four parameters, the likelihood of one observed speed under Eq.
//! 3.42 with a surrogate standard deviation, resampling and rejuvenation forced every step.

use std::hint::black_box;

use bayes_update::{ParticleSet, gaussian_log_likelihood};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// Eq. 3.42 at `y = [slope, cohesive strength, friction coefficient, bulk density]`.
fn eq342(y: &[f64]) -> f64 {
    use std::f64::consts::PI;
    (0.013 * y[1] * y[1]
        + 0.8 * (PI * (0.5 * y[0] - 1.5 * y[2]) / 180.0).cos()
        + (PI * y[3] / 45.0).sin())
    .exp()
        + y[2] * y[3]
        - 0.207
}

fn bench(c: &mut Criterion) {
    // Slope ID 4 and soil ID 2 of Table 3.1 as the prior.
    let (mean, sd) = ([14.0, 2.0, 0.4, 1.2], [1.0, 0.2, 0.05, 0.1]);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let x: Vec<f64> = (0..2000 * 4)
        .map(|k| {
            let z: f64 = StandardNormal.sample(&mut rng);
            mean[k % 4] + sd[k % 4] * z
        })
        .collect();
    let set = ParticleSet::new(4, x, 2).expect("particles");
    c.bench_function("particle_filter/step_2000_eq342_resample", |b| {
        b.iter_batched(
            || set.clone(),
            |mut pf| {
                pf.step(
                    |y| gaussian_log_likelihood(&[2.9], eq342(y), 0.05, 0.1),
                    1.0,
                    0.98,
                )
                .expect("step");
                black_box(pf.mean())
            },
            BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, bench, bench_path);
criterion_main!(benches);

/// The path filter on a 400-point path over Table 3.1's IDs (40-point runs) with 2000
/// particles: one step at point 230 (31 points into a run of one soil ID, so a move
/// revisits 31 observations) with and without the resample-move remedy, and a forecast of
/// the 170 unfinished points.
fn bench_path(c: &mut Criterion) {
    use bayes_update::{PathFilter, PathFilterOptions, PointObservation};
    use reliability::mmr::{Eq342, PathPoint};
    let table = terrain_field::tables::builtin::table_3_1();
    let path: Vec<PathPoint> = (0..400i32)
        .map(|k| {
            let t = f64::from(k) / 399.0;
            PathPoint {
                x: 250.0 + 650.0 * t,
                y: 150.0 + 300.0 * t,
                slope_id: Some(1 + (k / 40) % 9),
                soil_id: 1 + (k / 40 + 4) % 9,
            }
        })
        .collect();
    let obs = |k: usize| PointObservation {
        speeds: vec![3.0 + 0.001 * k as f64],
        inputs: vec![1.0 + 3.0 * (k / 40 % 9) as f64],
    };
    let build = |threshold: f64| {
        let options = PathFilterOptions {
            particles: 2000,
            ess_threshold: threshold,
            seed: 1,
            ..PathFilterOptions::default()
        };
        let mut pf = PathFilter::new(&table, &path, &Eq342, 2.0, options).expect("filter");
        for k in 0..230 {
            pf.step(&obs(k)).expect("step");
        }
        pf
    };
    let mut g = c.benchmark_group("path_filter");
    g.sample_size(10);
    for (name, threshold) in [
        ("step_2000_at_230_no_resampling", 0.0),
        ("step_2000_at_230_resample_move", 1.0),
    ] {
        let pf = build(threshold);
        g.bench_function(name, |b| {
            b.iter_batched(
                || pf.clone(),
                |mut pf| {
                    black_box(pf.step(&obs(230)).expect("step"));
                    pf
                },
                BatchSize::LargeInput,
            )
        });
    }
    let pf = build(0.5);
    g.bench_function("forecast_2000_170_unfinished", |b| {
        b.iter(|| black_box(pf.forecast().expect("forecast")))
    });
    g.finish();
}
