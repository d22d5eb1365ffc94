//! SILK (Eqs. 3.21-3.27) against brute-force Monte Carlo on the same realizations.

use reliability::mmr::silk::eps_max;
use reliability::mmr::{Eq342, PathMmr, PathPoint, SilkOptions, silk};
use terrain_field::tables::builtin::table_3_1;

/// A path over several IDs of Table 3.1 (soil 1 is slow: speed about 2.0 m/s at its means).
fn path(n: usize) -> Vec<PathPoint> {
    (0..n)
        .map(|k| PathPoint {
            x: 1.5 * k as f64,
            y: 0.7 * k as f64,
            slope_id: Some(3 + (k / 15) as i32 % 4),
            soil_id: 1 + (k / 25) as i32 % 3,
        })
        .collect()
}

#[test]
fn eps_max_is_the_larger_end_of_eq_3_27() {
    // Brute force over every N*_f2 in [0, N_2].
    for (nf1, nf2, n2) in [
        (10usize, 3usize, 7usize),
        (0, 2, 5),
        (5, 0, 0),
        (0, 0, 4),
        (100, 50, 50),
    ] {
        let brute = (0..=n2)
            .map(|x: usize| {
                let num = nf2.abs_diff(x) as f64;
                if num == 0.0 {
                    0.0
                } else {
                    num / (nf1 + x) as f64
                }
            })
            .fold(0.0, f64::max);
        assert_eq!(eps_max(nf1, nf2, n2), brute, "{nf1} {nf2} {n2}");
    }
}

#[test]
fn silk_pf_agrees_with_brute_force_mcs() {
    let table = table_3_1();
    let e = 2.01;
    let pts = path(60);
    let n = 4000;
    let mut mcs = PathMmr::new(&table, e, n, 5).expect("mmr");
    mcs.extend(&Eq342, &pts).expect("mcs");
    let truth = mcs.estimate().failure;
    let r = silk(mcs.fields(), e, &Eq342, &SilkOptions::default()).expect("silk");
    let se = (truth.pf * (1.0 - truth.pf) / n as f64).sqrt();
    println!(
        "MCS pf {:.4} (se {se:.4}), SILK pf {:.4} with {} calls, converged {}",
        truth.pf, r.failure.pf, r.calls, r.converged
    );
    for h in &r.history {
        println!(
            "  calls {} pf {:.4} eps {:.4} N2 {}",
            h.calls, h.pf, h.eps_max, h.uncertain
        );
    }
    assert!(r.converged);
    assert!(
        truth.pf > 0.05 && truth.pf < 0.95,
        "a mid-range Pf: {}",
        truth.pf
    );
    assert!((r.failure.pf - truth.pf).abs() <= 3.0 * se);
    assert!(r.history.last().expect("history").eps_max < 0.05);
    assert_eq!(r.calls, r.train_y.len());
    // Far fewer calls than the MCS's 4000 x 60.
    assert!(r.calls < 100, "{} calls", r.calls);
}

#[test]
fn silk_is_the_same_whatever_the_thread_count() {
    let table = table_3_1();
    let mut mcs = PathMmr::new(&table, 2.01, 1500, 9).expect("mmr");
    mcs.extend(&Eq342, &path(40)).expect("mcs");
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| silk(mcs.fields(), 2.01, &Eq342, &SilkOptions::default()).expect("silk"))
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.history, b.history);
    assert_eq!(a.train_y, b.train_y);
    // A different design seed changes the course (the comparison can fail).
    let other = silk(
        mcs.fields(),
        2.01,
        &Eq342,
        &SilkOptions {
            seed: 1,
            ..SilkOptions::default()
        },
    )
    .expect("silk");
    assert_ne!(other.train_y, a.train_y);
}

#[test]
fn silk_refuses_bad_options() {
    let table = table_3_1();
    let mut mcs = PathMmr::new(&table, 2.01, 100, 9).expect("mmr");
    mcs.extend(&Eq342, &path(5)).expect("mcs");
    let bad = [
        SilkOptions {
            initial: 1,
            ..SilkOptions::default()
        },
        SilkOptions {
            eps_stop: 0.0,
            ..SilkOptions::default()
        },
        SilkOptions {
            interval_sigmas: f64::NAN,
            ..SilkOptions::default()
        },
        SilkOptions {
            initial: 20,
            max_calls: 10,
            ..SilkOptions::default()
        },
    ];
    for o in bad {
        let err = silk(mcs.fields(), 2.01, &Eq342, &o).expect_err("refused");
        assert!(err.to_string().contains("SILK"), "{err}");
    }
    assert!(silk(mcs.fields(), f64::NAN, &Eq342, &SilkOptions::default()).is_err());
}
