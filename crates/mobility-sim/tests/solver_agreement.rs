//! The quasi-static and time-domain speed solvers against each other over the whole input
//! domain (issue #9, item 3: solver failures are not silent verdicts): no input errors, and
//! the two agree within 2 % (or are both exactly 0) on 10^4 Latin-hypercube points of the
//! Table 4.2 box and on every Table 4.3 soil at every slope-ID mean; the sweep that used to
//! stop on a solver failure completes; and every failure names its input vector.

use std::time::Instant;

use mobility_sim::inputs::sweep_rows;
use mobility_sim::simulator::SpeedReport;
use mobility_sim::speed::time_domain::TimeDomainOptions;
use mobility_sim::{MaxSpeedSimulator, SimError, Simulator, Soil, SpeedMethod, Vehicle};

/// Largest relative speed difference accepted between the two solvers.
const REL_TOL: f64 = 0.02;

fn simulators() -> (MaxSpeedSimulator, MaxSpeedSimulator) {
    let qs = MaxSpeedSimulator::new(Vehicle::hmmwv().expect("fixture"), SpeedMethod::QuasiStatic)
        .expect("simulator");
    let td = qs.with_method(SpeedMethod::TimeDomain(TimeDomainOptions::default()));
    (qs, td)
}

/// Relative difference of two speeds; 0 when both are exactly 0, 1 when only one is.
fn rel_diff(a: f64, b: f64) -> f64 {
    if a == 0.0 && b == 0.0 {
        0.0
    } else {
        (a - b).abs() / a.max(b)
    }
}

/// 10^4 Latin-hypercube points of the Table 4.2 box (the `sweep` design, seed 9) through
/// both solvers: every point evaluates without error, and the speeds agree within 2 % or
/// are both 0, including the few time-domain runs that reach the end of the simulated hour
/// without certifying a steady state (`converged == false`: slow creeping climbs, counted
/// and printed). Measured in the test profile: a
/// time-domain run takes about 2 ms of one core on average (the few that never become
/// steady simulate the full hour, about 3 s each), 20 s of wall time on 2 cores; the
/// quasi-static batch under 1 s.
///
/// Before issue #9 item 3 the quasi-static launch held the driven wheels exactly at the
/// best-traction torque, at the peak of the weakest wheel's torque-slip curve; at 2 points
/// of the old design the time-domain launch spun that wheel up (the load transfer of the
/// launch acceleration alone lowers its peak below the held torque) and stayed at rest,
/// while the quasi-static solver reported 5.61 and 4.81 m/s. The launch now keeps
/// `mobility_sim::speed::quasi_static::LAUNCH_TORQUE_RESERVE` and is checked under its own acceleration.
#[test]
fn time_domain_and_quasi_static_agree_on_10k_lhs_points() {
    const N: usize = 10_000;
    let (qs, td) = simulators();
    let rows = sweep_rows(N, 9);
    let flat = rows.concat();
    let t0 = Instant::now();
    let a = qs.run_batch(&flat).expect("quasi-static: no point errors");
    let t_qs = t0.elapsed();
    let t0 = Instant::now();
    let b = td.run_batch(&flat).expect("time domain: no point errors");
    let t_td = t0.elapsed();
    let (mut max_rel, mut mobile, mut unsteady, mut worst) = (0.0f64, 0, 0, 0);
    let mut failures = Vec::new();
    for (k, x) in rows.iter().enumerate() {
        let (vq, vt) = (a[k].speed(), b[k].speed());
        assert!(
            vq.is_finite() && vt.is_finite() && vq >= 0.0 && vt >= 0.0,
            "row {k} {x:?}: {vq} {vt}"
        );
        mobile += usize::from(vq > 0.0 || vt > 0.0);
        let SpeedReport::TimeDomain(t) = &b[k] else {
            panic!("time-domain report expected")
        };
        unsteady += usize::from(!t.converged);
        let rel = rel_diff(vq, vt);
        if rel > REL_TOL {
            failures.push(format!(
                "row {k} {x:?}: quasi-static {vq} ({:?}), time domain {vt} ({:?}, converged \
                 {}), {rel:.4}",
                a[k].immobility(),
                b[k].immobility(),
                t.converged
            ));
        } else if rel > max_rel {
            (max_rel, worst) = (rel, k);
        }
    }
    assert!(
        failures.is_empty(),
        "{} points:\n{}",
        failures.len(),
        failures.join("\n")
    );
    println!(
        "{N} LHS points: {mobile} mobile; max relative difference {max_rel:.2e} (row {worst}); \
         {unsteady} time-domain runs without a steady state; quasi-static {t_qs:.2?}, time \
         domain {t_td:.2?} ({:.1} ms per point, wall)",
        1e3 * t_td.as_secs_f64() / N as f64
    );
    assert!(mobile >= 2000, "{mobile}");
}

/// Every soil of Table 4.3 (its means) at every slope-ID mean of the table (36 points):
/// no errors, and the two solvers agree within 2 % or both give 0.
#[test]
fn time_domain_and_quasi_static_agree_on_every_table_4_3_soil_and_slope() {
    let (qs, td) = simulators();
    let table = terrain_field::tables::builtin::table_4_3();
    let slopes = table.slope.as_ref().expect("Table 4.3 has slope IDs");
    // The soil inputs, in the simulator's order.
    let names = &mobility_sim::inputs::TABLE_4_2_INPUTS[1..];
    let (mut points, mut mobile, mut max_rel) = (0, 0, 0.0f64);
    for slope_id in slopes.id_list() {
        let slope = slopes.stat(slope_id, "slope").expect("slope").mean;
        for soil_id in table.soil.id_list() {
            let mut x = vec![slope];
            x.extend(
                names
                    .iter()
                    .map(|n| table.soil.stat(soil_id, n).expect("soil stat").mean),
            );
            let vq = qs.eval(&x).expect("quasi-static")[0];
            let vt = td.eval(&x).expect("time domain")[0];
            let rel = rel_diff(vq, vt);
            assert!(
                rel <= REL_TOL,
                "slope ID {slope_id}, soil ID {soil_id} {x:?}: quasi-static {vq}, time domain {vt}"
            );
            max_rel = max_rel.max(rel);
            points += 1;
            mobile += usize::from(vq > 0.0);
        }
    }
    println!("Table 4.3: {points} points, {mobile} mobile, max relative difference {max_rel:.2e}");
    assert_eq!(points, 36);
    assert!(mobile >= 1, "{mobile}");
}

/// `ormp sim sweep --n 5000 --seed 5` through the quasi-static solver (about 1 s): every row
/// gives a finite, non-negative speed and no error (the sweep once stopped near row 4544 on
/// "no convergence on torque in [0, 2.8e-21]").
#[test]
fn the_5000_row_sweep_of_seed_5_completes() {
    let (qs, _) = simulators();
    let rows = sweep_rows(5000, 5);
    let t0 = Instant::now();
    let reports = qs.run_batch(&rows.concat()).expect("every row evaluates");
    let elapsed = t0.elapsed();
    assert_eq!(reports.len(), 5000);
    let mobile = reports.iter().filter(|r| r.speed() > 0.0).count();
    for (x, r) in rows.iter().zip(&reports) {
        let v = r.speed();
        assert!(v.is_finite() && v >= 0.0, "{x:?}: {v}");
        assert_eq!(v == 0.0, r.immobility().is_some(), "{x:?}: {r:?}");
    }
    println!("sweep 5000 / seed 5: {mobile} mobile, {elapsed:.2?}");
}

/// An error at one input names the whole input vector (names and full-precision values),
/// singly, in a batch (the failing row, not its neighbours) and through `run`.
#[test]
fn every_failure_names_its_input_vector() {
    let (qs, td) = simulators();
    let bad = [10.0, 1e6, 1e6, 1.0, 100.0, f64::NAN, 0.012345678901234567];
    for sim in [&qs, &td] {
        let e = sim.eval(&bad).expect_err("NaN phi");
        let text = e.to_string();
        assert!(
            text.starts_with(
                "at input [slope_deg = 10.0, k_phi = 1000000.0, k_c = 1000000.0, n = 1.0, \
                 cohesion = 100.0, friction_angle = NaN, janosi_k = 0.012345678901234567]: "
            ) && text.contains("friction_angle"),
            "{text}"
        );
        assert!(matches!(&e, SimError::AtInput { source, .. }
            if matches!(**source, SimError::InvalidInput { index: 5, .. })));
        let named = e.input().expect("names its input");
        assert_eq!(named.len(), 7);
        assert!(named[5].is_nan() && named[6] == bad[6]);
    }
    // In a batch: the failing row, not the first one.
    let mut rows = sweep_rows(3, 1);
    rows[1][0] = -1.0;
    let e = qs.eval_batch(&rows.concat()).expect_err("negative slope");
    assert_eq!(e.input(), Some(&rows[1][..]), "{e}");
    assert!(e.to_string().contains("slope_deg"), "{e}");
    let e = qs.run_batch(&rows.concat()).expect_err("negative slope");
    assert_eq!(e.input(), Some(&rows[1][..]), "{e}");
    // Through `run` (slope and soil given apart) too.
    let soil = Soil::from_inputs(&[1e6, 1e6, 1.0, 100.0, 30.0, 0.01], 1).expect("valid");
    let e = qs.run(95.0, &soil).expect_err("slope beyond 90 deg");
    assert_eq!(
        e.input(),
        Some(&[95.0, 1e6, 1e6, 1.0, 100.0, 30.0, 0.01][..]),
        "{e}"
    );
    // A solver failure wrapped at its input keeps its own message, and is wrapped once.
    let inner = SimError::Numerical {
        what: "traction balance".into(),
        message: "no balance".into(),
    };
    let names = mobility_sim::inputs::TABLE_4_2_INPUTS;
    let e = inner.at_input(&names, &bad).at_input(&names, &[0.0; 7]);
    assert_eq!(e.input().map(|x| x[0]), Some(10.0));
    assert!(
        e.to_string()
            .ends_with("]: numerical failure in traction balance: no balance"),
        "{e}"
    );
}
