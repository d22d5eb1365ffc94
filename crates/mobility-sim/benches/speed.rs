//! Criterion benchmarks of the maximum-speed simulators: one evaluation of the quasi-static
//! and of the time-domain model, cycling through Latin-hypercube samples of the Table 4.2
//! domain (all of it, and its mobile part only), with the default HMMWV (SCM wheels since
//! issue 10; the quasi-static <= 50 us target of the first issues was set on Wong-Reece
//! wheels) and the Chrono-equivalent HMMWV (`fixtures/vehicles/hmmwv_chrono.ron`, target
//! <= 200 us per quasi-static solve, issue 10). Time-domain target <= 20 ms (median).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use mobility_sim::inputs::sweep_rows;
use mobility_sim::speed::time_domain::TimeDomainOptions;
use mobility_sim::{MaxSpeedSimulator, Simulator, SpeedMethod, Vehicle};

fn simulators() -> Option<(MaxSpeedSimulator, MaxSpeedSimulator)> {
    let v = Vehicle::hmmwv().ok()?;
    let qs = MaxSpeedSimulator::new(v, SpeedMethod::QuasiStatic).ok()?;
    let td = qs.with_method(SpeedMethod::TimeDomain(TimeDomainOptions::default()));
    Some((qs, td))
}

/// Benchmarks `sim` cycling through `xs`, one evaluation per iteration.
fn cycle(c: &mut Criterion, name: &str, sim: &MaxSpeedSimulator, xs: &[Vec<f64>]) {
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let x = &xs[k % xs.len()];
            k += 1;
            black_box(sim.eval(black_box(x)).map(|y| y[0]).unwrap_or(f64::NAN))
        })
    });
}

fn speed(c: &mut Criterion) {
    let Some((qs, td)) = simulators() else {
        eprintln!("cannot build the HMMWV simulators");
        return;
    };
    let all = sweep_rows(256, 2024);
    let mobile: Vec<Vec<f64>> = all
        .iter()
        .filter(|x| qs.eval(x).is_ok_and(|y| y[0] > 0.0))
        .cloned()
        .collect();
    eprintln!("{} of {} samples mobile", mobile.len(), all.len());
    let scm_path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/vehicles/hmmwv_chrono.ron");
    let Some(scm) = Vehicle::from_ron_file(scm_path)
        .ok()
        .and_then(|v| MaxSpeedSimulator::new(v, SpeedMethod::QuasiStatic).ok())
    else {
        eprintln!("cannot build the Chrono-equivalent HMMWV");
        return;
    };
    let scm_mobile: Vec<Vec<f64>> = all
        .iter()
        .filter(|x| scm.eval(x).is_ok_and(|y| y[0] > 0.0))
        .cloned()
        .collect();
    // Per-evaluation medians over the inputs (fastest of a few repeats per input, to keep
    // scheduler noise on a shared machine out), next to Criterion's means over the cycle.
    for (name, sim, xs, reps) in [
        ("quasi_static/table_4_2_lhs", &qs, &all, 9),
        ("quasi_static/mobile_only", &qs, &mobile, 9),
        ("quasi_static_scm/table_4_2_lhs", &scm, &all, 9),
        ("quasi_static_scm/mobile_only", &scm, &scm_mobile, 9),
        ("time_domain/table_4_2_lhs", &td, &all, 3),
        ("time_domain/mobile_only", &td, &mobile, 3),
    ] {
        let mut t: Vec<f64> = xs
            .iter()
            .map(|x| {
                (0..reps)
                    .map(|_| {
                        let t0 = std::time::Instant::now();
                        black_box(sim.eval(x).ok());
                        t0.elapsed().as_secs_f64()
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        t.sort_by(f64::total_cmp);
        let mean = t.iter().sum::<f64>() / t.len().max(1) as f64;
        eprintln!(
            "{name}: per-input median {:.1} us, p90 {:.1} us, mean {:.1} us over {} inputs",
            1e6 * t[t.len() / 2],
            1e6 * t[t.len() * 9 / 10],
            1e6 * mean,
            t.len()
        );
    }
    cycle(c, "quasi_static/table_4_2_lhs", &qs, &all);
    cycle(c, "quasi_static/mobile_only", &qs, &mobile);
    cycle(c, "quasi_static_scm/table_4_2_lhs", &scm, &all);
    cycle(c, "quasi_static_scm/mobile_only", &scm, &scm_mobile);
    cycle(c, "time_domain/table_4_2_lhs", &td, &all);
    cycle(c, "time_domain/mobile_only", &td, &mobile);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(Duration::from_secs(8)).warm_up_time(Duration::from_secs(2));
    targets = speed
}
criterion_main!(benches);
