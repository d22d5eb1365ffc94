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

criterion_group!(benches, bench);
criterion_main!(benches);
