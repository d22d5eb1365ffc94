//! Acceptance tests of piecewise fields per slope/soil ID (Eqs. 3.10-3.16): per-region
//! moments and correlation, independence across regions, NaN / error for IDs without
//! parameters, dense-KL vs masked-grid equivalence, paths, multi-parameter sets, seeds.

#![allow(clippy::unwrap_used)] // In tests a panic is the failure report.

mod common;

use common::*;
use ormp_core::CoreError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use terrain_field::kernel::Kernel;
use terrain_field::piecewise::{
    MissingId, PiecewiseField, PiecewiseOptions, PiecewiseSet, RegionMethod, RegionParams,
    sample_all_maps,
};
use terrain_field::sampler::GridMethod;
use terrain_field::{FieldError, GeoRef, Grid};

const H: f64 = 2.0;

/// 30 x 20 cells of 2 m: ID 1 in columns 0-9, ID 2 in 10-19 (with a 5 x 6 "water" block of
/// ID 0 at its top), ID 3 in 20-29.
fn id_map() -> Grid<i32> {
    Grid::from_fn(30, 20, GeoRef::with_cellsize(H), |c, r| {
        if (12..17).contains(&c) && r >= 14 {
            0
        } else {
            1 + (c / 10) as i32
        }
    })
    .unwrap()
}

fn params() -> Vec<(i32, RegionParams)> {
    vec![
        (
            1,
            RegionParams {
                mean: 10.0,
                std: 2.0,
                kernel: Kernel::SquaredExponential { lx: 6.0, ly: 4.0 },
            },
        ),
        (
            2,
            RegionParams {
                mean: -1.0,
                std: 0.5,
                kernel: Kernel::Matern32 { lx: 5.0, ly: 5.0 },
            },
        ),
        (
            3,
            RegionParams {
                mean: 3.0,
                std: 1.0,
                kernel: Kernel::Exponential { lx: 5.0, ly: 8.0 },
            },
        ),
    ]
}

fn opts(dense_max_points: usize) -> PiecewiseOptions {
    PiecewiseOptions {
        missing: MissingId::Nan,
        dense_max_points,
        energy: 1.0,
        grid_method: GridMethod::Auto,
    }
}

#[test]
fn map_regions_have_their_own_moments_and_are_independent() {
    let map = id_map();
    let field = PiecewiseField::new(params(), opts(190)).unwrap();
    let prepared = field.prepare_map(&map).unwrap();
    let methods = prepared.methods();
    assert_eq!(methods.len(), 3, "no field for the water ID");
    assert!(
        matches!(
            methods[0],
            (
                1,
                RegionMethod::MaskedGrid {
                    method: GridMethod::Kronecker,
                    bbox: (10, 20)
                }
            )
        ),
        "{methods:?}"
    );
    assert!(
        matches!(methods[1], (2, RegionMethod::DenseKl { .. })),
        "{methods:?}"
    );
    assert!(
        matches!(
            methods[2],
            (3, RegionMethod::MaskedGrid { bbox: (10, 20), .. })
        ),
        "{methods:?}"
    );

    let nx = 30;
    let pairs = [
        (at(nx, 4, 8), at(nx, 4, 8)),   // region 1 variance
        (at(nx, 4, 8), at(nx, 5, 8)),   // region 1, dx = 2 m
        (at(nx, 4, 8), at(nx, 4, 10)),  // region 1, dy = 4 m
        (at(nx, 14, 5), at(nx, 14, 5)), // region 2 variance
        (at(nx, 14, 5), at(nx, 15, 6)), // region 2, diagonal
        (at(nx, 25, 3), at(nx, 25, 3)), // region 3 variance
        (at(nx, 25, 3), at(nx, 26, 3)), // region 3, dx = 2 m
        (at(nx, 9, 8), at(nx, 10, 8)),  // across the 1|2 boundary
        (at(nx, 19, 2), at(nx, 20, 2)), // across the 2|3 boundary
    ];
    let mut acc = PairMoments::new(&pairs);
    let mut rng = ChaCha8Rng::seed_from_u64(315);
    let n = 10_000;
    for s in 0..n {
        let g = prepared.sample(&mut rng);
        if s == 0 {
            for (k, v) in g.data().iter().enumerate() {
                assert_eq!(v.is_nan(), map.data()[k] == 0, "cell {k}");
            }
        }
        acc.add(g.data());
    }
    let p = params();
    let region = |k: usize| &p[(k % nx) / 10].1;
    for (i, &(a, b)) in pairs.iter().enumerate() {
        let s = acc.stats(i);
        let (ra, rb) = (region(a), region(b));
        assert_within(
            &format!("mean at {a}"),
            s.mean_a,
            ra.mean,
            se_mean(ra.std * ra.std, n),
        );
        if a == b {
            assert_within(
                &format!("variance at {a}"),
                s.var_a,
                ra.std * ra.std,
                se_var(ra.std * ra.std, n),
            );
        } else if (a % nx) / 10 != (b % nx) / 10 {
            assert_within(
                &format!("cross-region corr {a}-{b}"),
                s.corr,
                0.0,
                se_corr(0.0, n),
            );
        } else {
            let (dx, dy) = (
                ((b % nx) as f64 - (a % nx) as f64) * H,
                ((b / nx) as f64 - (a / nx) as f64) * H,
            );
            let rho = ra.kernel.corr(dx, dy);
            assert_within(&format!("corr {a}-{b}"), s.corr, rho, se_corr(rho, n));
            let _ = rb;
        }
    }
}

/// The masked grid field and the dense KL of Eq. 3.16 on the same (non-rectangular) region
/// have the same distribution: both match the kernel within Monte Carlo error.
#[test]
fn masked_grid_equals_dense_kl_in_distribution() {
    // An L-shaped region 7 inside a 14 x 12 map of ID 9.
    let map = Grid::from_fn(14, 12, GeoRef::with_cellsize(1.0), |c, r| {
        if c < 6 || r < 4 { 7 } else { 9 }
    })
    .unwrap();
    let k = Kernel::Matern52 { lx: 3.0, ly: 2.0 };
    let regions = vec![(
        7,
        RegionParams {
            mean: 0.0,
            std: 1.0,
            kernel: k,
        },
    )];
    let nx = 14;
    let pairs = [
        (at(nx, 2, 2), at(nx, 2, 2)),
        (at(nx, 2, 2), at(nx, 3, 2)),
        (at(nx, 2, 2), at(nx, 2, 4)),
        (at(nx, 5, 8), at(nx, 5, 10)),
        (at(nx, 10, 1), at(nx, 12, 2)),
        (at(nx, 5, 3), at(nx, 6, 3)),
    ];
    let n = 10_000;
    for (label, dense_max) in [("dense", 10_000), ("masked", 0)] {
        let f = PiecewiseField::new(regions.clone(), opts(dense_max)).unwrap();
        let prepared = f.prepare_map(&map).unwrap();
        let m = prepared.methods()[0].1;
        match label {
            "dense" => assert!(matches!(m, RegionMethod::DenseKl { .. }), "{m:?}"),
            _ => assert!(
                matches!(
                    m,
                    RegionMethod::MaskedGrid {
                        method: GridMethod::Circulant,
                        bbox: (14, 12)
                    }
                ),
                "{m:?}"
            ),
        }
        let mut acc = PairMoments::new(&pairs);
        let mut rng = ChaCha8Rng::seed_from_u64(77);
        for _ in 0..n {
            acc.add(prepared.sample(&mut rng).data());
        }
        for (i, &(a, b)) in pairs.iter().enumerate() {
            let s = acc.stats(i);
            let (dx, dy) = (
                (b % nx) as f64 - (a % nx) as f64,
                (b / nx) as f64 - (a / nx) as f64,
            );
            let rho = k.corr(dx, dy);
            if a == b {
                assert_within(
                    &format!("{label}: variance at {a}"),
                    s.var_a,
                    1.0,
                    se_var(1.0, n),
                );
            } else {
                assert_within(
                    &format!("{label}: corr {a}-{b}"),
                    s.corr,
                    rho,
                    se_corr(rho, n),
                );
            }
        }
    }
}

#[test]
fn path_points_get_piecewise_fields() {
    // 121 points along y = 5 m; IDs by x; two points in water (ID 0).
    let pts: Vec<[f64; 2]> = (0..121).map(|i| [i as f64 * 0.5, 5.0]).collect();
    let ids: Vec<i32> = pts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if i == 60 || i == 61 {
                0
            } else {
                1 + (p[0] / 20.0).min(2.0) as i32
            }
        })
        .collect();
    let field = PiecewiseField::new(params(), opts(1500)).unwrap();
    let prepared = field.prepare_points(&pts, &ids).unwrap();
    assert_eq!(prepared.len(), 121);
    let pairs = [
        (10, 10),
        (10, 11),
        (10, 14),
        (39, 40),
        (50, 50),
        (50, 51),
        (100, 100),
        (100, 102),
        (79, 80),
    ];
    let mut acc = PairMoments::new(&pairs);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let n = 10_000;
    for s in 0..n {
        let z = prepared.sample(&mut rng);
        if s == 0 {
            assert!(z[60].is_nan() && z[61].is_nan() && z[59].is_finite());
        }
        acc.add(&z);
    }
    let p = params();
    for (i, &(a, b)) in pairs.iter().enumerate() {
        let s = acc.stats(i);
        let (ia, ib) = (ids[a], ids[b]);
        let r = &p[(ia - 1) as usize].1;
        assert_within(
            &format!("path mean at {a}"),
            s.mean_a,
            r.mean,
            se_mean(r.std * r.std, n),
        );
        if a == b {
            assert_within(
                &format!("path variance at {a}"),
                s.var_a,
                r.std * r.std,
                se_var(r.std * r.std, n),
            );
        } else if ia != ib {
            assert_within(
                &format!("path cross-region corr {a}-{b}"),
                s.corr,
                0.0,
                se_corr(0.0, n),
            );
        } else {
            let rho = r.kernel.corr(pts[b][0] - pts[a][0], 0.0);
            assert_within(&format!("path corr {a}-{b}"), s.corr, rho, se_corr(rho, n));
        }
    }
}

#[test]
fn missing_ids_give_nan_or_a_named_error() {
    let map = id_map();
    let strict = PiecewiseOptions {
        missing: MissingId::Error,
        ..PiecewiseOptions::default()
    };
    let field = PiecewiseField::new(params(), strict).unwrap();
    match field.prepare_map(&map) {
        Err(FieldError::Core(CoreError::InvalidParameter { name, value, .. })) => {
            assert_eq!(name, "ids cell (col 12, row 14)");
            assert_eq!(value, "0");
        }
        other => panic!("{other:?}"),
    }
    let pts = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
    match field.prepare_points(&pts, &[1, 5, 1]) {
        Err(FieldError::Core(CoreError::InvalidParameter { name, .. })) => {
            assert_eq!(name, "ids[1]")
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        field.prepare_points(&pts, &[1, 1]),
        Err(FieldError::Core(CoreError::DimensionMismatch {
            expected: 3,
            got: 2,
            ..
        }))
    ));
    // With the default policy the same inputs work and give NaN.
    let lenient = PiecewiseField::new(params(), PiecewiseOptions::default()).unwrap();
    let z = lenient
        .prepare_points(&pts, &[1, 5, 1])
        .unwrap()
        .sample(&mut ChaCha8Rng::seed_from_u64(0));
    assert!(z[1].is_nan() && z[0].is_finite() && z[2].is_finite());
}

#[test]
fn invalid_region_parameters_are_named() {
    let k = Kernel::SquaredExponential { lx: 1.0, ly: 1.0 };
    let bad_std = vec![(
        2,
        RegionParams {
            mean: 0.0,
            std: -1.0,
            kernel: k,
        },
    )];
    assert!(
        matches!(PiecewiseField::new(bad_std, PiecewiseOptions::default()), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "regions[2].std")
    );
    let bad_mean = vec![(
        4,
        RegionParams {
            mean: f64::NAN,
            std: 1.0,
            kernel: k,
        },
    )];
    assert!(
        matches!(PiecewiseField::new(bad_mean, PiecewiseOptions::default()), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "regions[4].mean")
    );
    let bad_k = vec![(
        1,
        RegionParams {
            mean: 0.0,
            std: 1.0,
            kernel: Kernel::Matern32 { lx: 0.0, ly: 1.0 },
        },
    )];
    assert!(
        matches!(PiecewiseField::new(bad_k, PiecewiseOptions::default()), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "regions[1].kernel.lx")
    );
    let dup = vec![
        (
            1,
            RegionParams {
                mean: 0.0,
                std: 1.0,
                kernel: k,
            },
        ),
        (
            1,
            RegionParams {
                mean: 1.0,
                std: 1.0,
                kernel: k,
            },
        ),
    ];
    assert!(
        matches!(PiecewiseField::new(dup, PiecewiseOptions::default()), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "regions")
    );
    let bad_e = PiecewiseOptions {
        energy: 0.0,
        ..PiecewiseOptions::default()
    };
    assert!(
        matches!(PiecewiseField::new(params(), bad_e), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "energy")
    );
}

#[test]
fn seeds_and_region_streams_are_deterministic() {
    let map = id_map();
    let all = PiecewiseField::new(params(), opts(190))
        .unwrap()
        .prepare_map(&map)
        .unwrap();
    let a = all.sample(&mut ChaCha8Rng::seed_from_u64(5));
    let b = all.sample(&mut ChaCha8Rng::seed_from_u64(5));
    let c = all.sample(&mut ChaCha8Rng::seed_from_u64(6));
    let bits = |g: &Grid<f64>| g.data().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
    // Each region has its own stream: dropping region 2's parameters leaves regions 1 and 3
    // bit-for-bit unchanged.
    let without_2: Vec<_> = params().into_iter().filter(|(id, _)| *id != 2).collect();
    let partial = PiecewiseField::new(without_2, opts(190))
        .unwrap()
        .prepare_map(&map)
        .unwrap();
    let d = partial.sample(&mut ChaCha8Rng::seed_from_u64(5));
    for (k, id) in map.data().iter().enumerate() {
        match id {
            1 | 3 => assert_eq!(a.data()[k].to_bits(), d.data()[k].to_bits(), "cell {k}"),
            _ => assert!(d.data()[k].is_nan()),
        }
    }
}

#[test]
fn multi_parameter_soils_share_the_id_map() {
    let map = id_map();
    let cohesion = PiecewiseField::new(params(), opts(190)).unwrap();
    let friction = PiecewiseField::new(
        params().into_iter().map(|(id, p)| {
            (
                id,
                RegionParams {
                    mean: 30.0 + id as f64,
                    std: 2.0,
                    ..p
                },
            )
        }),
        opts(190),
    )
    .unwrap();
    let set = PiecewiseSet::new(vec![
        ("c".into(), cohesion.clone()),
        ("phi".into(), friction),
    ])
    .unwrap();
    assert_eq!(set.names(), ["c", "phi"]);
    let prepared = set.prepare_map(&map).unwrap();
    let cell = at(30, 4, 8);
    let mut acc = PairMoments::new(&[(0, 1)]);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let n = 5_000;
    for _ in 0..n {
        let gs = sample_all_maps(&prepared, &mut rng);
        assert_eq!(gs.len(), 2);
        acc.add(&[gs[0].data()[cell], gs[1].data()[cell]]);
    }
    let s = acc.stats(0);
    assert_within("phi mean in region 1", s.mean_b, 31.0, se_mean(4.0, n));
    assert_within("independence of parameters", s.corr, 0.0, se_corr(0.0, n));
    assert!(matches!(
        PiecewiseSet::new(vec![("c".into(), cohesion.clone()), ("c".into(), cohesion)]),
        Err(FieldError::Core(CoreError::InvalidParameter { .. }))
    ));
    // Paths work through the set as well.
    let pts = [[1.0, 1.0], [30.0, 1.0], [55.0, 1.0]];
    let fields = set.prepare_points(&pts, &[1, 2, 3]).unwrap();
    let zs = terrain_field::piecewise::sample_all_points(&fields, &mut rng);
    assert_eq!((zs.len(), zs[1].len()), (2, 3));
}

#[test]
fn ten_region_map_smoke() {
    // 400 x 300 cells, 10 IDs of 80 x 150 cells each: every region takes the masked path.
    let map = Grid::from_fn(400, 300, GeoRef::with_cellsize(1.0), |c, r| {
        (c / 80 + 5 * (r / 150)) as i32 + 1
    })
    .unwrap();
    let regions = (1..=10).map(|id| {
        let l = 5.0 + id as f64;
        (
            id,
            RegionParams {
                mean: id as f64 * 10.0,
                std: 1.0,
                kernel: Kernel::SquaredExponential { lx: l, ly: l },
            },
        )
    });
    let field = PiecewiseField::new(regions, PiecewiseOptions::default()).unwrap();
    let prepared = field.prepare_map(&map).unwrap();
    assert!(prepared.methods().iter().all(|(_, m)| matches!(
        m,
        RegionMethod::MaskedGrid {
            bbox: (80, 150),
            ..
        }
    )));
    let g = prepared.sample(&mut ChaCha8Rng::seed_from_u64(1));
    assert!(g.data().iter().all(|v| v.is_finite()));
    // Cells of region id lie near 10 id (std 1).
    for (k, id) in map.data().iter().enumerate().step_by(997) {
        assert!((g.data()[k] - 10.0 * *id as f64).abs() < 6.0, "cell {k}");
    }
}
