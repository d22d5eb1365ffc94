//! MMR of a path against independent references: per-point SMR bounds, the fully
//! correlated and the independent limits (against a plain Monte Carlo SMR of one point of
//! Eq. 3.42), the sampler's covariance against the kernel, extension against a fresh
//! computation, and bad points.

use super::fields::Field;
use super::*;
use ormp_core::streams::{Streams, domains};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use terrain_field::tables::builtin::table_3_1;

/// A plain Monte Carlo SMR of one point with independent Gaussian inputs `(mean, std)`.
fn point_smr_mc(stats: &[(f64, f64); 4], threshold: f64, n: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pass = 0usize;
    for _ in 0..n {
        let mut y = [0.0; 4];
        for (v, (m, s)) in y.iter_mut().zip(stats) {
            let z: f64 = StandardNormal.sample(&mut rng);
            *v = m + s * z;
        }
        pass += usize::from(Eq342::speed(&y) >= threshold);
    }
    pass as f64 / n as f64
}

/// Table 3.1's statistics of slope ID `a`, soil ID `b` as `(mean, std)` in Eq. 3.42's order.
fn stats(table: &StatsTable, a: i32, b: i32) -> [(f64, f64); 4] {
    let s = table
        .slope
        .as_ref()
        .expect("slope")
        .id(a)
        .expect("slope id")
        .values[0];
    let g = &table.soil.id(b).expect("soil id").values;
    [
        (s.mean, s.std),
        (g[0].mean, g[0].std),
        (g[1].mean, g[1].std),
        (g[2].mean, g[2].std),
    ]
}

fn point(x: f64, y: f64, slope: i32, soil: i32) -> PathPoint {
    PathPoint {
        x,
        y,
        slope_id: Some(slope),
        soil_id: soil,
    }
}

/// A threshold at Eq. 3.42's speed at the means of `(a, b)` (SMR near one half).
fn median_threshold(table: &StatsTable, a: i32, b: i32) -> f64 {
    let st = stats(table, a, b);
    Eq342::speed(&[st[0].0, st[1].0, st[2].0, st[3].0])
}

/// A path crossing several IDs of Table 3.1, points 1.5 cells apart; soil 1 (speed about
/// 2.01 m/s at its means, with a small spread) makes failures at 2.01 m/s common.
fn mixed_path(n: usize) -> Vec<PathPoint> {
    (0..n)
        .map(|k| {
            let t = k as f64;
            point(
                1.5 * t,
                0.7 * t,
                3 + (k / 15) as i32 % 4,
                1 + (k / 25) as i32 % 3,
            )
        })
        .collect()
}

#[test]
fn mmr_never_exceeds_the_smallest_point_smr() {
    let table = table_3_1();
    let e = 2.01;
    let mut m = PathMmr::new(&table, e, 4000, 3).expect("mmr");
    m.extend(&Eq342, &mixed_path(80)).expect("extend");
    let est = m.estimate();
    let smr = m.point_smr();
    assert_eq!(est.points, 80);
    assert!(est.mmr <= est.smr_min, "{est:?}");
    assert_eq!(est.smr_min, smr.iter().copied().fold(1.0, f64::min));
    assert!(
        est.mmr > 0.0 && est.smr_min < 1.0,
        "a test that can fail: {est:?}"
    );
    // Sample by sample: a sample that survives the path passes every point.
    let survivors = m.first_failures().filter(Option::is_none).count();
    assert_eq!(survivors as f64 / 4000.0, est.mmr);
}

#[test]
fn perfectly_correlated_points_have_the_smr_of_one_point() {
    // One slope ID and one soil ID with correlation lengths 1e6 cells over a 60-cell path:
    // every point carries the same realization, so MMR = SMR of one point.
    let mut table = table_3_1();
    let (a, b) = (5, 3);
    for v in &mut table.slope.as_mut().expect("slope").ids[(a - 1) as usize].values {
        v.lengths = Some((1e6, 1e6));
    }
    for v in &mut table
        .soil
        .ids
        .iter_mut()
        .find(|s| s.id == b)
        .expect("soil")
        .values
    {
        v.lengths = Some((1e6, 1e6));
    }
    let e = median_threshold(&table, a, b);
    let n = 20_000;
    let mut m = PathMmr::new(&table, e, n, 11).expect("mmr");
    let path: Vec<_> = (0..40).map(|k| point(1.5 * k as f64, 0.0, a, b)).collect();
    m.extend(&Eq342, &path).expect("extend");
    let mmr = m.estimate().mmr;
    let reference = point_smr_mc(&stats(&table, a, b), e, 400_000, 5);
    let se = (reference * (1.0 - reference) / n as f64).sqrt();
    println!("MMR {mmr:.4}, one-point SMR {reference:.4} (se {se:.4})");
    assert!((0.2..0.8).contains(&reference), "{reference}");
    assert!((mmr - reference).abs() <= 3.0 * se, "{mmr} vs {reference}");
}

#[test]
fn independent_points_multiply_their_smrs() {
    // Points 1e4 cells apart (correlation exp(-1e6) = 0): MMR = prod SMR_i.
    let table = table_3_1();
    let ids = [(3, 1), (4, 2), (5, 1), (6, 3), (4, 1)];
    let e = 2.01;
    let n = 20_000;
    let mut m = PathMmr::new(&table, e, n, 12).expect("mmr");
    let path: Vec<_> = ids
        .iter()
        .enumerate()
        .map(|(k, &(a, b))| point(1e4 * k as f64, 0.0, a, b))
        .collect();
    m.extend(&Eq342, &path).expect("extend");
    let mmr = m.estimate().mmr;
    let product: f64 = ids
        .iter()
        .enumerate()
        .map(|(k, &(a, b))| point_smr_mc(&stats(&table, a, b), e, 400_000, 100 + k as u64))
        .product();
    let se = (product * (1.0 - product) / n as f64).sqrt();
    println!("MMR {mmr:.4}, product of SMRs {product:.4} (se {se:.4})");
    assert!((0.05..0.95).contains(&product), "{product}");
    assert!((mmr - product).abs() <= 3.0 * se, "{mmr} vs {product}");
}

#[test]
fn realizations_have_the_kernel_mean_variance_and_correlation() {
    let n = 40_000;
    let streams = Streams::new(4).domain(domains::MMR_PATH);
    let mut f = Field::new(1, 2.0, 0.5, (4.0, 2.0), 0.0);
    let pts = [[0.0, 0.0], [3.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
    let ys: Vec<Vec<f64>> = pts.iter().map(|p| f.push(*p, n, &streams)).collect();
    let mean = |y: &[f64]| y.iter().sum::<f64>() / n as f64;
    for y in &ys {
        let m = mean(y);
        let v = y.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n as f64;
        assert!((m - 2.0).abs() < 4.0 * 0.5 / (n as f64).sqrt(), "mean {m}");
        assert!(
            (v / 0.25 - 1.0).abs() < 4.0 * (2.0 / n as f64).sqrt(),
            "variance {v}"
        );
    }
    // The sample correlation coefficient, whose standard error is (1 - rho^2) / sqrt(n).
    let sd =
        |y: &[f64], m: f64| (y.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n as f64).sqrt();
    for i in 0..pts.len() {
        for j in 0..i {
            let (mi, mj) = (mean(&ys[i]), mean(&ys[j]));
            let c = ys[i]
                .iter()
                .zip(&ys[j])
                .map(|(a, b)| (a - mi) * (b - mj))
                .sum::<f64>()
                / n as f64
                / (sd(&ys[i], mi) * sd(&ys[j], mj));
            let (dx, dy) = ((pts[i][0] - pts[j][0]) / 4.0, (pts[i][1] - pts[j][1]) / 2.0);
            let rho = (-(dx * dx) - dy * dy).exp();
            let se = (1.0 - rho * rho) / (n as f64).sqrt();
            assert!(
                (c - rho).abs() < 4.0 * se + 1e-6,
                "corr({i}, {j}) {c} vs {rho}"
            );
        }
    }
}

#[test]
fn extending_a_path_equals_computing_it_afresh() {
    let table = table_3_1();
    let e = 2.01;
    let path = mixed_path(70);
    let mut fresh = PathMmr::new(&table, e, 3000, 21).expect("mmr");
    fresh.extend(&Eq342, &path).expect("fresh");
    let mut parts = PathMmr::new(&table, e, 3000, 21).expect("mmr");
    for chunk in [&path[..40], &path[40..41], &path[41..60], &path[60..]] {
        parts.extend(&Eq342, chunk).expect("part");
    }
    assert_eq!(parts.estimate(), fresh.estimate());
    assert_eq!(parts.point_smr(), fresh.point_smr());
    assert!(parts.first_failures().eq(fresh.first_failures()));
    // A different seed gives a different course (the test can fail).
    let mut other = PathMmr::new(&table, e, 3000, 22).expect("mmr");
    other.extend(&Eq342, &path).expect("other");
    assert!(!other.first_failures().eq(fresh.first_failures()));
}

#[test]
fn bad_points_name_the_point_and_leave_the_path_unchanged() {
    let table = table_3_1();
    let mut m = PathMmr::new(&table, 2.0, 100, 1).expect("mmr");
    m.extend(&Eq342, &mixed_path(5)).expect("good");
    let before = m.estimate();
    let cases = [
        (point(0.0, 0.0, 3, 0), "water"),
        (point(0.0, 0.0, 99, 2), "not in the table"),
        (
            PathPoint {
                slope_id: None,
                ..point(0.0, 0.0, 3, 2)
            },
            "no slope ID",
        ),
        (point(f64::NAN, 0.0, 3, 2), "not finite"),
    ];
    for (bad, what) in cases {
        let seg = [point(1.0, 1.0, 3, 2), bad];
        match m.extend(&Eq342, &seg) {
            Err(ReliabilityError::Path { point, message }) => {
                assert_eq!(point, 6, "{message}");
                assert!(message.contains(what), "{message}");
            }
            other => panic!("{what}: {other:?}"),
        }
        assert_eq!(m.estimate(), before);
    }
    assert!(PathMmr::new(&table, f64::NAN, 10, 1).is_err());
    assert!(PathMmr::new(&table, 2.0, 0, 1).is_err());
}

#[test]
fn same_seed_same_result_whatever_the_thread_count() {
    let table = table_3_1();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let mut m = PathMmr::new(&table, 2.01, 9000, 5).expect("mmr");
            m.extend(&Eq342, &mixed_path(40)).expect("extend");
            (m.estimate(), m.first_failures().collect::<Vec<_>>())
        })
    };
    let one = run(1);
    assert_eq!(one, run(3));
    assert!(one.0.mmr < 1.0 && one.0.mmr > 0.0, "{:?}", one.0);
}

#[test]
fn a_truncated_factor_keeps_the_kernel_with_few_columns() {
    // 60 points 1.5 apart on a field of length 40: most points are within 1e-6 of their
    // conditional mean given the earlier ones.
    let n = 40_000;
    let streams = Streams::new(5).domain(domains::MMR_PATH);
    let mut f = Field::new(1, 0.0, 1.0, (40.0, 40.0), super::DEFAULT_TRUNCATION);
    let pts: Vec<[f64; 2]> = (0..60).map(|k| [1.5 * k as f64, 0.3 * k as f64]).collect();
    let ys: Vec<Vec<f64>> = pts.iter().map(|p| f.push(*p, n, &streams)).collect();
    println!("{} columns for {} points", f.pivots.len(), pts.len());
    assert!(f.pivots.len() < pts.len() / 2, "{} columns", f.pivots.len());
    // Variance 1 and the kernel's correlation at a few pairs, within Monte Carlo error.
    let pairs = (0..60)
        .map(|i| (i, i))
        .chain([(0, 59), (10, 40), (30, 31), (5, 12)]);
    for (i, j) in pairs {
        let c = ys[i].iter().zip(&ys[j]).map(|(a, b)| a * b).sum::<f64>() / n as f64;
        let (dx, dy) = (
            (pts[i][0] - pts[j][0]) / 40.0,
            (pts[i][1] - pts[j][1]) / 40.0,
        );
        let rho = (-(dx * dx) - dy * dy).exp();
        // The standard error of a product moment of unit normals is sqrt(1 + rho^2) / sqrt(n).
        let se = ((1.0 + rho * rho) / n as f64).sqrt();
        assert!((c - rho).abs() < 4.0 * se, "cov({i}, {j}) {c} vs {rho}");
    }
}

#[test]
fn truncated_and_full_factors_give_the_same_mmr() {
    let table = table_3_1();
    let path = mixed_path(80);
    let n = 20_000;
    let mut full = PathMmr::with_truncation(&table, 2.01, n, 11, 0.0).expect("full");
    full.extend(&Eq342, &path).expect("full");
    let mut cut = PathMmr::new(&table, 2.01, n, 11).expect("cut");
    cut.extend(&Eq342, &path).expect("cut");
    let columns = |m: &PathMmr| {
        (0..m.fields().field_count())
            .map(|f| m.fields().columns(f))
            .sum::<usize>()
    };
    assert!(
        columns(&cut) < columns(&full),
        "{} vs {}",
        columns(&cut),
        columns(&full)
    );
    let (a, b) = (full.estimate().failure.pf, cut.estimate().failure.pf);
    let se = (a * (1.0 - a) / n as f64).sqrt();
    // Independent estimates (different normals): their difference has sd sqrt(2) se.
    assert!(
        (a - b).abs() < 4.0 * std::f64::consts::SQRT_2 * se,
        "{a} vs {b}"
    );
    assert!(a > 0.02, "a mid-range Pf: {a}");
}

#[test]
fn kl_fields_have_the_truncated_kl_covariance_and_extend_by_recomputing() {
    let table = table_3_1();
    let path = mixed_path(60);
    let n = 20_000;
    // At energy 1 every mode is kept: the MMR agrees with the Cholesky fields' within
    // Monte Carlo error (independent normals).
    let mut chol = PathMmr::with_truncation(&table, 2.01, n, 13, 0.0).expect("chol");
    chol.extend(&Eq342, &path).expect("chol");
    let mut kl = PathMmr::with_kl(&table, 2.01, n, 13, 1.0).expect("kl");
    kl.extend(&Eq342, &path).expect("kl");
    let (a, b) = (chol.estimate().failure.pf, kl.estimate().failure.pf);
    let se = (a * (1.0 - a) / n as f64).sqrt();
    assert!(
        (a - b).abs() < 4.0 * std::f64::consts::SQRT_2 * se,
        "{a} vs {b}"
    );
    // At 95 % a point's variance is its retained share: below 1, and the sample variance
    // matches sum_j lambda_j eta_j(q)^2, the squared norm of its row.
    let kl95 = {
        let mut m = PathMmr::with_kl(&table, 2.01, n, 13, 0.95).expect("kl");
        m.extend(&Eq342, &path).expect("kl");
        m
    };
    let fields = kl95.fields();
    for f in 0..fields.field_count() {
        let info = fields.field_info(f);
        if info.points < 5 {
            continue;
        }
        let q = info.points / 2;
        let retained: f64 = fields.factor_row(f, q).iter().map(|v| v * v).sum();
        assert!(
            retained < 1.0 + 1e-9 && retained > 0.5,
            "field {f}: {retained}"
        );
        let z: Vec<f64> = (0..n)
            .map(|s| {
                let row = fields.factor_row(f, q);
                row.iter()
                    .enumerate()
                    .map(|(j, l)| l * fields.normals(f, j)[s])
                    .sum()
            })
            .collect();
        let var = z.iter().map(|v| v * v).sum::<f64>() / n as f64;
        assert!(
            (var / retained - 1.0).abs() < 4.0 * (2.0 / n as f64).sqrt(),
            "field {f}: variance {var} vs {retained}"
        );
    }
    // Extending re-evaluates the whole path: the same as computing it at once.
    let mut parts = PathMmr::with_kl(&table, 2.01, n, 13, 0.95).expect("kl");
    parts.extend(&Eq342, &path[..30]).expect("a");
    parts.extend(&Eq342, &path[30..]).expect("b");
    assert_eq!(parts.estimate(), kl95.estimate());
    assert!(PathMmr::with_kl(&table, 2.0, 10, 1, 0.0).is_err());
}
