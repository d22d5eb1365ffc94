//! Acceptance tests of the KL expansion (Eqs. 2.2, 3.6, 5.6): spectrum and trace, retained
//! energy, agreement of the Full / Krylov / Kronecker solvers, and Monte Carlo covariance.

#![allow(clippy::unwrap_used)] // In tests a panic is the failure report.

mod common;

use common::*;
use ormp_core::CoreError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use terrain_field::FieldError;
use terrain_field::kernel::Kernel;
use terrain_field::kl::{KlExpansion, KlMethod, KlOptions};

fn kernels() -> [Kernel; 5] {
    [
        Kernel::SquaredExponential { lx: 3.0, ly: 1.5 },
        Kernel::Exponential { lx: 2.0, ly: 4.0 },
        Kernel::ExponentialRadial { lx: 2.5, ly: 2.5 },
        Kernel::Matern32 { lx: 1.0, ly: 3.0 },
        Kernel::Matern52 { lx: 2.0, ly: 2.0 },
    ]
}

fn full(energy: f64) -> KlOptions {
    KlOptions {
        energy,
        method: KlMethod::Full,
        max_terms: None,
    }
}

#[test]
fn eigenvalue_sum_equals_trace() {
    let pts = scattered_points(150, 12.0, 9.0);
    for k in kernels() {
        let kl = KlExpansion::new(&pts, &k, &full(1.0)).unwrap();
        let spectrum = kl.full_spectrum().expect("Full keeps the spectrum");
        assert_eq!(spectrum.len(), 150);
        assert!(
            (kl.trace() - 150.0).abs() < 1e-12,
            "trace of a correlation matrix is n"
        );
        let sum: f64 = spectrum.iter().sum();
        assert!(
            (sum - kl.trace()).abs() < 1e-9,
            "{}: sum {sum} vs trace {}",
            k.name(),
            kl.trace()
        );
        assert!(spectrum.windows(2).all(|w| w[0] >= w[1]), "descending");
        // Energy 1 keeps every positive eigenvalue, so it retains the whole trace.
        assert!((kl.energy_fraction() - 1.0).abs() < 1e-9);
    }
    // The Kronecker spectrum of a grid obeys the same identity.
    let kl = KlExpansion::on_grid(
        14,
        11,
        0.7,
        &Kernel::SquaredExponential { lx: 2.0, ly: 1.0 },
        &full(1.0),
    )
    .unwrap();
    let sum: f64 = kl.full_spectrum().unwrap().iter().sum();
    assert!((sum - 154.0).abs() < 1e-9, "{sum}");
}

#[test]
fn retained_energy_meets_requested_fraction() {
    let pts = scattered_points(300, 20.0, 15.0);
    for k in [
        Kernel::SquaredExponential { lx: 4.0, ly: 3.0 },
        Kernel::Matern52 { lx: 3.0, ly: 3.0 },
    ] {
        for energy in [0.5, 0.8, 0.9, 0.95, 0.99] {
            let kl = KlExpansion::new(&pts, &k, &full(energy)).unwrap();
            let e = kl.energy_fraction();
            assert!(e >= energy, "{} energy {energy}: retained {e}", k.name());
            // Minimal: one term fewer falls short.
            let ev = kl.eigenvalues();
            let short = ev[..ev.len() - 1].iter().sum::<f64>() / kl.trace();
            assert!(
                short < energy,
                "{} energy {energy}: {short} already enough",
                k.name()
            );
            // The same count comes out of the full spectrum directly.
            let spectrum = kl.full_spectrum().unwrap();
            let mut acc = 0.0;
            let want = spectrum.iter().position(|v| {
                acc += v;
                acc >= energy * kl.trace()
            });
            assert_eq!(Some(kl.n_terms() - 1), want);
        }
    }
    // The Krylov and Kronecker paths meet the fraction too.
    let k = Kernel::SquaredExponential { lx: 5.0, ly: 5.0 };
    let grid = grid_points(30, 25, 1.0);
    for energy in [0.8, 0.95, 0.99] {
        let kr = KlExpansion::new(
            &grid,
            &k,
            &KlOptions {
                energy,
                method: KlMethod::Krylov,
                max_terms: None,
            },
        )
        .unwrap();
        assert!(
            kr.energy_fraction() >= energy,
            "Krylov {energy}: {}",
            kr.energy_fraction()
        );
        let kg = KlExpansion::on_grid(30, 25, 1.0, &k, &KlOptions::with_energy(energy)).unwrap();
        assert!(
            kg.energy_fraction() >= energy,
            "Kronecker {energy}: {}",
            kg.energy_fraction()
        );
        assert_eq!(
            kr.n_terms(),
            kg.n_terms(),
            "same spectrum, same count at {energy}"
        );
    }
}

#[test]
fn max_terms_caps_the_expansion() {
    let pts = scattered_points(80, 10.0, 10.0);
    let k = Kernel::Exponential { lx: 1.0, ly: 1.0 };
    let kl = KlExpansion::new(
        &pts,
        &k,
        &KlOptions {
            energy: 0.99,
            method: KlMethod::Full,
            max_terms: Some(7),
        },
    )
    .unwrap();
    assert_eq!(kl.n_terms(), 7);
    assert!(kl.energy_fraction() < 0.99);
}

#[test]
fn krylov_matches_full_on_scattered_points() {
    let pts = scattered_points(900, 40.0, 30.0);
    let k = Kernel::SquaredExponential { lx: 6.0, ly: 4.0 };
    let f = KlExpansion::new(&pts, &k, &full(0.95)).unwrap();
    let kr = KlExpansion::new(
        &pts,
        &k,
        &KlOptions {
            energy: 0.95,
            method: KlMethod::Krylov,
            max_terms: None,
        },
    )
    .unwrap();
    assert!(kr.full_spectrum().is_none(), "the Krylov path really ran");
    assert_eq!(f.n_terms(), kr.n_terms());
    let l1 = f.eigenvalues()[0];
    for (i, (a, b)) in f.eigenvalues().iter().zip(kr.eigenvalues()).enumerate() {
        assert!(
            (a - b).abs() <= 1e-9 * l1,
            "eigenvalue {i}: full {a} krylov {b}"
        );
    }
    // The truncated covariances (projector onto the retained space) agree as well.
    for (a, b) in [(0, 0), (0, 1), (17, 400), (899, 3), (450, 451)] {
        let (x, y) = (f.truncated_covariance(a, b), kr.truncated_covariance(a, b));
        assert!((x - y).abs() < 1e-7, "({a},{b}): {x} vs {y}");
    }
}

#[test]
fn kronecker_matches_dense_spectrum() {
    let (nx, ny, h) = (13, 9, 0.6);
    for k in [
        Kernel::SquaredExponential { lx: 1.1, ly: 2.0 },
        Kernel::Exponential { lx: 3.0, ly: 1.0 },
    ] {
        let dense = KlExpansion::new(&grid_points(nx, ny, h), &k, &full(1.0)).unwrap();
        let kron = KlExpansion::on_grid(nx, ny, h, &k, &full(1.0)).unwrap();
        let (d, g) = (
            dense.full_spectrum().unwrap(),
            kron.full_spectrum().unwrap(),
        );
        for i in 0..nx * ny {
            assert!(
                (d[i] - g[i]).abs() < 1e-9,
                "{} eigenvalue {i}: dense {} kron {}",
                k.name(),
                d[i],
                g[i]
            );
        }
        // With all terms both reproduce the kernel exactly.
        for (a, b) in [(0, 0), (0, 1), (5, 5 + nx), (20, 44), (116, 0)] {
            let want = k.corr_points(grid_points(nx, ny, h)[a], grid_points(nx, ny, h)[b]);
            assert!((kron.truncated_covariance(a, b) - want).abs() < 1e-10);
            assert!((dense.truncated_covariance(a, b) - want).abs() < 1e-10);
        }
    }
}

#[test]
fn eigenvectors_are_orthonormal() {
    let kl = KlExpansion::on_grid(
        10,
        8,
        1.0,
        &Kernel::SquaredExponential { lx: 2.0, ly: 2.0 },
        &KlOptions::with_energy(0.9),
    )
    .unwrap();
    let vs: Vec<Vec<f64>> = (0..kl.n_terms())
        .map(|j| kl.eigenvector(j).unwrap())
        .collect();
    for i in 0..vs.len() {
        for j in 0..vs.len() {
            let d: f64 = vs[i].iter().zip(&vs[j]).map(|(a, b)| a * b).sum();
            assert!((d - if i == j { 1.0 } else { 0.0 }).abs() < 1e-10);
        }
    }
    assert!(kl.eigenvector(kl.n_terms()).is_none());
}

/// 20,000 realizations of an untruncated dense KL reproduce the kernel: variances and
/// correlations along x, y and the diagonal, within 5 Monte Carlo standard errors.
#[test]
fn dense_kl_empirical_covariance_matches_kernel() {
    let (nx, ny) = (8, 6);
    let pts = grid_points(nx, ny, 1.0);
    let k = Kernel::SquaredExponential { lx: 3.0, ly: 2.0 };
    let kl = KlExpansion::new(&pts, &k, &full(1.0)).unwrap();
    let c = at(nx, 2, 2);
    let pairs = [
        (c, c),
        (at(nx, 0, 0), at(nx, 0, 0)),
        (at(nx, 7, 5), at(nx, 7, 5)),
        (c, at(nx, 3, 2)),
        (c, at(nx, 4, 2)),
        (c, at(nx, 5, 2)),
        (c, at(nx, 2, 3)),
        (c, at(nx, 2, 4)),
        (c, at(nx, 3, 3)),
        (c, at(nx, 4, 3)),
        (c, at(nx, 5, 5)),
    ];
    let mut acc = PairMoments::new(&pairs);
    let mut rng = ChaCha8Rng::seed_from_u64(20_000);
    let mut buf = vec![0.0; nx * ny];
    let n = 20_000;
    for _ in 0..n {
        kl.sample_into(&mut rng, &mut buf).unwrap();
        acc.add(&buf);
    }
    for (i, &(a, b)) in pairs.iter().enumerate() {
        let s = acc.stats(i);
        assert_within(&format!("mean at {a}"), s.mean_a, 0.0, se_mean(1.0, n));
        if a == b {
            assert_within(&format!("variance at {a}"), s.var_a, 1.0, se_var(1.0, n));
        } else {
            let rho = k.corr_points(pts[a], pts[b]);
            assert_within(&format!("corr {a}-{b}"), s.corr, rho, se_corr(rho, n));
        }
    }
}

/// With truncation the realizations follow the truncated covariance
/// `sum_j lambda_j eta_j(a) eta_j(b)` (variance below 1), again within 5 standard errors.
#[test]
fn truncated_kl_empirical_covariance_matches_truncated_covariance() {
    let pts = scattered_points(120, 15.0, 10.0);
    let k = Kernel::Matern52 { lx: 4.0, ly: 3.0 };
    let kl = KlExpansion::new(&pts, &k, &full(0.9)).unwrap();
    assert!(kl.energy_fraction() >= 0.9 && kl.energy_fraction() < 0.95);
    let pairs = [(0, 0), (5, 5), (0, 1), (3, 40), (10, 11), (77, 78)];
    let mut acc = PairMoments::new(&pairs);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = 20_000;
    let mut buf = vec![0.0; 120];
    for _ in 0..n {
        let xi: Vec<f64> = (0..kl.n_terms())
            .map(|_| rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng))
            .collect();
        kl.realize_into(&xi, &mut buf).unwrap();
        acc.add(&buf);
    }
    for (i, &(a, b)) in pairs.iter().enumerate() {
        let s = acc.stats(i);
        let (va, vb, c) = (
            kl.truncated_covariance(a, a),
            kl.truncated_covariance(b, b),
            kl.truncated_covariance(a, b),
        );
        assert!(va < 1.0 + 1e-12);
        assert_within(&format!("cov {a}-{b}"), s.cov, c, se_cov(va, vb, c, n));
    }
}

#[test]
fn scaling_helpers_apply_mean_and_std() {
    let pts = scattered_points(20, 5.0, 5.0);
    let kl = KlExpansion::new(&pts, &Kernel::Exponential { lx: 1.0, ly: 1.0 }, &full(1.0)).unwrap();
    let xi: Vec<f64> = (0..kl.n_terms()).map(|i| (i as f64 * 0.37).sin()).collect();
    let z = kl.realize(&xi).unwrap();
    let y = kl.realize_scaled(&xi, 4.0, 0.5).unwrap();
    for (a, b) in z.iter().zip(&y) {
        assert!((b - (4.0 + 0.5 * a)).abs() < 1e-12);
    }
    let mut w = z.clone();
    terrain_field::kl::scale_pointwise(&mut w, &[1.0; 20], &[2.0; 20]).unwrap();
    assert!((w[3] - (1.0 + 2.0 * z[3])).abs() < 1e-12);
    assert!(matches!(
        terrain_field::kl::scale_pointwise(&mut w, &[1.0], &[2.0; 20]),
        Err(FieldError::Core(CoreError::DimensionMismatch {
            expected: 20,
            got: 1,
            ..
        }))
    ));
    let a = kl.sample_scaled(&mut ChaCha8Rng::seed_from_u64(1), 4.0, 0.5);
    let b = kl.sample(&mut ChaCha8Rng::seed_from_u64(1));
    assert!((a[0] - (4.0 + 0.5 * b[0])).abs() < 1e-12);
}

#[test]
fn invalid_input_is_reported() {
    let pts = scattered_points(10, 1.0, 1.0);
    let k = Kernel::SquaredExponential { lx: 1.0, ly: 1.0 };
    let bad_k = Kernel::Matern32 {
        lx: 1.0,
        ly: f64::NAN,
    };
    assert!(
        matches!(KlExpansion::new(&pts, &bad_k, &KlOptions::default()), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "ly")
    );
    for e in [0.0, -0.1, 1.5, f64::NAN] {
        assert!(
            matches!(KlExpansion::new(&pts, &k, &KlOptions::with_energy(e)), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "energy")
        );
    }
    let opts = KlOptions {
        max_terms: Some(0),
        ..KlOptions::default()
    };
    assert!(
        matches!(KlExpansion::new(&pts, &k, &opts), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "max_terms")
    );
    assert!(
        matches!(KlExpansion::new(&[], &k, &KlOptions::default()), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "points")
    );
    let mut p = pts.clone();
    p[4][1] = f64::INFINITY;
    assert!(
        matches!(KlExpansion::new(&p, &k, &KlOptions::default()), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "points[4]")
    );
    let kl = KlExpansion::new(&pts, &k, &KlOptions::default()).unwrap();
    assert!(matches!(
        kl.realize(&[0.0; 1000]),
        Err(FieldError::Core(CoreError::DimensionMismatch {
            got: 1000,
            ..
        }))
    ));
    assert!(
        matches!(KlExpansion::on_grid(3, 0, 1.0, &k, &KlOptions::default()), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "ny")
    );
}

#[test]
fn duplicate_points_are_handled() {
    // A repeated point makes the correlation matrix singular; the KL simply has a zero
    // eigenvalue and both copies get identical values.
    let mut pts = scattered_points(30, 6.0, 6.0);
    pts.push(pts[3]);
    let kl = KlExpansion::new(
        &pts,
        &Kernel::SquaredExponential { lx: 2.0, ly: 2.0 },
        &full(1.0),
    )
    .unwrap();
    let z = kl.sample(&mut ChaCha8Rng::seed_from_u64(9));
    assert!((z[3] - z[30]).abs() < 1e-6, "{} vs {}", z[3], z[30]);
    let sum: f64 = kl.full_spectrum().unwrap().iter().sum();
    assert!((sum - 31.0).abs() < 1e-9);
}
