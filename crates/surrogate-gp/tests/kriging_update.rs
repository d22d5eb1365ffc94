//! The Kriging update identities that AK-MCS's bounded screen rests on
//! (`reliability::akmcs::screen`), checked on a fitted model grown by `Gp::add_point`: in
//! units of the unit-variance process (`w = sigma / sigma_p`), one added point moves the
//! mean by exactly `t' sqrt(w^2 - w'^2)` with `t' = |e*| sigma_p / s*`, and over many
//! points the mean moves by at most `sqrt(sum t'^2) w_then`.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use surrogate_gp::{AddOutcome, Gp, GpParams, KernelKind, Noise, Trend, lhs};

const D: usize = 2;

fn g(p: &[f64]) -> f64 {
    3.0 - p[0] - 0.8 * (4.0 * p[1]).sin() + 0.5 * p[0] * p[1]
}

/// Means and unit standard deviations at the query points.
fn mean_w(gp: &Gp, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let p = gp.predict(q).expect("predict");
    let sp2 = gp.process_variance();
    let w = p.variance.iter().map(|v| (v / sp2).sqrt()).collect();
    (p.mean, w)
}

#[test]
fn one_update_moves_the_mean_by_the_standardised_innovation_times_the_variance_drop() {
    for (trend, noise) in [
        (Trend::Constant, Noise::Fixed(1e-6)),
        (Trend::Linear, Noise::Fixed(1e-4)),
    ] {
        let x = lhs(15, D, &mut ChaCha8Rng::seed_from_u64(21));
        let y: Vec<f64> = x.chunks(D).map(g).collect();
        let params = GpParams {
            kernel: KernelKind::Matern52Ard,
            trend,
            noise,
            ..GpParams::default()
        };
        let mut gp = params.fit(&x, 15, D, &y).expect("fit");
        let q = lhs(500, D, &mut ChaCha8Rng::seed_from_u64(22));
        let extra = lhs(20, D, &mut ChaCha8Rng::seed_from_u64(23));
        let mut worst = 0.0f64;
        for xs in extra.chunks(D) {
            let (mu, w) = mean_w(&gp, &q);
            let (m_star, v_star) = gp.predict_one(xs).expect("one");
            let sp2 = gp.process_variance();
            let h = gp.hyperparameters();
            let s_star = (v_star + sp2 * (h.noise + gp.jitter())).sqrt();
            let t = (g(xs) - m_star).abs() * sp2.sqrt() / s_star;
            assert_eq!(
                gp.add_point(xs, g(xs)).expect("add"),
                AddOutcome::Incremental
            );
            let (mu2, w2) = mean_w(&gp, &q);
            for k in 0..mu.len() {
                let moved = (mu2[k] - mu[k]).abs();
                let predicted = t * (w[k] * w[k] - w2[k] * w2[k]).max(0.0).sqrt();
                // Relative to the mean's own scale (the output's standard deviation).
                worst = worst.max((moved - predicted).abs() / sp2.sqrt());
            }
        }
        assert!(worst < 1e-6, "{trend:?}: identity off by {worst:e}");
    }
}

#[test]
fn many_updates_move_the_mean_by_at_most_the_root_sum_of_squares_bound() {
    let x = lhs(12, D, &mut ChaCha8Rng::seed_from_u64(31));
    let y: Vec<f64> = x.chunks(D).map(g).collect();
    let params = GpParams {
        kernel: KernelKind::SquaredExponentialArd,
        noise: Noise::Fixed(1e-6),
        ..GpParams::default()
    };
    let mut gp = params.fit(&x, 12, D, &y).expect("fit");
    let q = lhs(800, D, &mut ChaCha8Rng::seed_from_u64(32));
    let (mu0, w0) = mean_w(&gp, &q);
    let (mut s, mut lin) = (0.0f64, 0.0f64);
    let mut tightest = f64::INFINITY;
    for xs in lhs(40, D, &mut ChaCha8Rng::seed_from_u64(33)).chunks(D) {
        let (m_star, v_star) = gp.predict_one(xs).expect("one");
        let sp2 = gp.process_variance();
        let s_star = (v_star + sp2 * (gp.hyperparameters().noise + gp.jitter())).sqrt();
        let t = (g(xs) - m_star).abs() * sp2.sqrt() / s_star;
        s += t * t;
        lin += t;
        gp.add_point(xs, g(xs)).expect("add");
        let (mu, _) = mean_w(&gp, &q);
        for k in 0..mu.len() {
            let moved = (mu[k] - mu0[k]).abs();
            let bound = s.sqrt() * w0[k];
            assert!(
                moved <= bound * (1.0 + 1e-9) + 1e-12,
                "row {k}: moved {moved} above the bound {bound}"
            );
            if bound > 0.0 {
                tightest = tightest.min(bound - moved);
            }
        }
    }
    // The root sum of squares is far below the plain sum the screen used before.
    assert!(s.sqrt() < 0.5 * lin, "sqrt(S) {} vs sum {}", s.sqrt(), lin);
    assert!(tightest.is_finite());
}
