//! The path filter (Eqs. 3.30-3.41) against the exact Gaussian-process posterior of a
//! linear-Gaussian case, and its bookkeeping.

use bayes_update::{PathFilter, PathFilterOptions, PointObservation};
use ormp_core::normal::cdf as phi;
use reliability::ReliabilityError;
use reliability::mmr::{Eq342, PathPoint};
use reliability::smr::SpeedModel;
use terrain_field::tables::builtin::table_3_1;

/// `V = cohesion` (column 1 of Table 3.1's inputs): a linear observation of one field.
struct Cohesion;

impl SpeedModel for Cohesion {
    fn dim(&self) -> usize {
        4
    }
    fn predict(
        &self,
        x: &[f64],
        mean: &mut [f64],
        std: Option<&mut [f64]>,
    ) -> Result<(), ReliabilityError> {
        for (m, r) in mean.iter_mut().zip(x.chunks(4)) {
            *m = r[1];
        }
        if let Some(s) = std {
            s.fill(0.0);
        }
        Ok(())
    }
}

/// Soil ID 3 of Table 3.1 (cohesion 5 / 0.4, lengths 41 x 41 cells), points 12 cells apart.
fn path(n: usize) -> Vec<PathPoint> {
    (0..n)
        .map(|k| PathPoint {
            x: 12.0 * k as f64,
            y: 0.0,
            slope_id: Some(3),
            soil_id: 3,
        })
        .collect()
}

/// Solves `a x = b` (dense, symmetric positive definite) by Gaussian elimination.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for i in 0..n {
        for r in i + 1..n {
            let f = a[r][i] / a[i][i];
            let pivot = a[i].clone();
            for (x, p) in a[r][i..].iter_mut().zip(&pivot[i..]) {
                *x -= f * p;
            }
            b[r] -= f * b[i];
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|c| a[i][c] * x[c]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

/// GP regression of the cohesion field at point `t` given noisy observations `v` at points
/// `0..v.len()`: mean and standard deviation.
fn exact(v: &[f64], t: usize, noise: f64) -> (f64, f64) {
    let (mu, sd, l) = (5.0, 0.4, 41.0);
    let k = |i: usize, j: usize| {
        let d = 12.0 * (i as f64 - j as f64) / l;
        sd * sd * (-(d * d)).exp()
    };
    let c = v.len();
    let a: Vec<Vec<f64>> = (0..c)
        .map(|i| {
            (0..c)
                .map(|j| k(i, j) + if i == j { noise * noise } else { 0.0 })
                .collect()
        })
        .collect();
    let kt: Vec<f64> = (0..c).map(|i| k(i, t)).collect();
    let alpha = solve(a.clone(), v.iter().map(|x| x - mu).collect());
    let beta = solve(a, kt.clone());
    let m = mu + kt.iter().zip(&alpha).map(|(a, b)| a * b).sum::<f64>();
    let var = sd * sd - kt.iter().zip(&beta).map(|(a, b)| a * b).sum::<f64>();
    (m, var.sqrt())
}

#[test]
fn posterior_and_forecast_match_the_exact_gaussian_process() {
    let table = table_3_1();
    let noise = 0.2;
    let n = 20_000;
    let pts = path(6);
    let options = PathFilterOptions {
        particles: n,
        noise_std: noise,
        seed: 4,
        ..PathFilterOptions::default()
    };
    let mut pf = PathFilter::new(&table, &pts, &Cohesion, 4.9, options).expect("filter");
    // Observed speeds (cohesion plus noise) well off the prior mean.
    let v = [5.5, 5.62, 5.4, 5.71, 5.58];
    for (c, &vc) in v.iter().enumerate() {
        let post = pf
            .step(&PointObservation {
                speeds: vec![vc],
                inputs: vec![12.0],
            })
            .expect("step");
        let (m, s) = exact(&v[..=c], c, noise);
        println!(
            "point {c}: posterior mean {:.4} vs exact {m:.4} (sd {s:.4}), ESS {:.0}",
            post.mean[1], post.ess
        );
        // Monte Carlo error of a weighted mean: s / sqrt(ESS); resampling adds some.
        let tol = 5.0 * s / post.ess.min(n as f64 * 0.5).sqrt();
        assert!(
            (post.mean[1] - m).abs() < tol,
            "point {c}: {} vs exact {m} (tol {tol})",
            post.mean[1]
        );
        assert!(
            (post.mean[0] - 12.0).abs() < 1e-9,
            "the slope is observed exactly"
        );
        assert!(post.ci95[1].0 < m && m < post.ci95[1].1);
        // The interval's width is that of the exact posterior (its quantiles' Monte Carlo
        // error is a few per cent at this ESS).
        let width = (post.ci95[1].1 - post.ci95[1].0) / (2.0 * 1.959_964);
        assert!(
            (width / s - 1.0).abs() < 0.06,
            "point {c}: sd {width} vs {s}"
        );
    }
    // The one unfinished point: Pf = Pr{cohesion < 4.9 | v} in closed form.
    let f = pf.forecast().expect("forecast");
    let (m, s) = exact(&v, 5, noise);
    let want = phi((4.9 - m) / s);
    assert_eq!(f.rmd_cdf.len(), 1);
    let se = (want * (1.0 - want) / (0.5 * n as f64)).sqrt();
    println!("forecast pf {:.4} vs exact {want:.4}", f.pf);
    assert!(
        (f.pf - want).abs() < 5.0 * se + 1e-3,
        "pf {} vs exact {want}",
        f.pf
    );
    // Far above the prior's 5 % quantile: the data moved it (the test can fail).
    let prior = phi((4.9 - 5.0) / 0.4);
    assert!(
        (f.pf - prior).abs() > 10.0 * se,
        "{} vs prior {prior}",
        f.pf
    );
}

#[test]
fn the_prior_forecast_is_the_mmr_of_the_path() {
    // Before any step the forecast is Monte Carlo on the fields: with the same seed and
    // particles as samples it is exactly PathMmr's failure probability.
    let table = table_3_1();
    let pts: Vec<PathPoint> = (0..50usize)
        .map(|k| PathPoint {
            x: 1.5 * k as f64,
            y: 0.7 * k as f64,
            slope_id: Some(3 + (k / 15) as i32 % 4),
            soil_id: 1 + (k / 25) as i32 % 3,
        })
        .collect();
    let options = PathFilterOptions {
        particles: 3000,
        seed: 8,
        ..PathFilterOptions::default()
    };
    let pf = PathFilter::new(&table, &pts, &Eq342, 2.01, options).expect("filter");
    let f = pf.forecast().expect("forecast");
    let mut mmr =
        reliability::mmr::PathMmr::with_truncation(&table, 2.01, 3000, 8, 0.0).expect("mmr");
    mmr.extend(&Eq342, &pts).expect("mmr");
    assert!((f.pf - mmr.estimate().failure.pf).abs() < 1e-12);
    assert!(f.pf > 0.01);
    // The RMD CDF is the distribution of the first failure.
    let mut counts = vec![0usize; pts.len()];
    for k in mmr.first_failures().flatten() {
        counts[k] += 1;
    }
    let mut cum = 0usize;
    for (k, c) in counts.iter().enumerate() {
        cum += c;
        assert!((f.rmd_cdf[k] - cum as f64 / 3000.0).abs() < 1e-12);
    }
}

#[test]
fn histories_stay_consistent_and_runs_are_thread_count_independent() {
    let table = table_3_1();
    let pts = path(8);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| {
                let options = PathFilterOptions {
                    particles: 1500,
                    seed: 2,
                    ..PathFilterOptions::default()
                };
                let mut pf = PathFilter::new(&table, &pts, &Eq342, 2.0, options).expect("filter");
                let mut out = Vec::new();
                for k in 0..5 {
                    let post = pf
                        .step(&PointObservation {
                            speeds: vec![3.0 + 0.05 * k as f64],
                            inputs: vec![12.2],
                        })
                        .expect("step");
                    out.push(post);
                }
                // Every particle's slope history is the observations.
                for j in [0, 700, 1499] {
                    for k in 0..5 {
                        let y = pf.inputs_at(j, k).expect("inputs");
                        assert!((y[0] - 12.2).abs() < 1e-9, "particle {j} point {k}: {y:?}");
                    }
                }
                (out, pf.forecast().expect("forecast"))
            })
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a, b);
    assert!(a.0.iter().any(|p| p.resampled));
}

#[test]
fn bad_observations_are_refused() {
    let table = table_3_1();
    let pts = path(2);
    let mut pf = PathFilter::new(
        &table,
        &pts,
        &Eq342,
        2.0,
        PathFilterOptions {
            particles: 100,
            ..PathFilterOptions::default()
        },
    )
    .expect("filter");
    let bad = [
        PointObservation {
            speeds: vec![],
            inputs: vec![12.0],
        },
        PointObservation {
            speeds: vec![3.0],
            inputs: vec![],
        },
        PointObservation {
            speeds: vec![f64::NAN],
            inputs: vec![12.0],
        },
    ];
    for o in &bad {
        assert!(pf.step(o).is_err(), "{o:?}");
    }
    assert_eq!(pf.finished(), 0);
    let good = PointObservation {
        speeds: vec![3.0],
        inputs: vec![12.0],
    };
    pf.step(&good).expect("1");
    pf.step(&good).expect("2");
    let err = pf.step(&good).expect_err("past the end");
    assert!(err.to_string().contains("finished"), "{err}");
    // Observed columns must exist and be distinct.
    for observed in [vec![4], vec![1, 1]] {
        let o = PathFilterOptions {
            observed,
            ..PathFilterOptions::default()
        };
        assert!(PathFilter::new(&table, &pts, &Eq342, 2.0, o).is_err());
    }
}
