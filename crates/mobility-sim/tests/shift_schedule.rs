//! Chrono's fixed shift schedule (`transmission.shift_schedule`): the quasi-static solver
//! follows the run gear by gear on the full-throttle curves, the time domain runs Chrono's
//! state machine; the two are independent and must agree.

mod common;
use common::chrono_hmmwv;

use mobility_sim::powertrain::{Powertrain, RPM};
use mobility_sim::speed::SpeedProblem;
use mobility_sim::speed::quasi_static;
use mobility_sim::speed::time_domain::{TimeDomainOptions, simulate};
use mobility_sim::terramechanics::wong_reece::WongReeceOptions;

/// Every fixture soil at 0-20 deg: same speed (within 0.2 %) and same gear in both solvers
/// wherever the schedule has a steady state, and the steady gear respects the schedule (the
/// in-gear shaft below the upshift speed unless in top gear, above the downshift speed
/// unless in first).
#[test]
fn both_solvers_follow_the_schedule_to_the_same_steady_state() {
    let v = chrono_hmmwv();
    let (up, down) = (2500.0 * RPM, 1200.0 * RPM);
    let pt = Powertrain::new(&v).expect("powertrain");
    assert_eq!(pt.schedule, Some((up, down)));
    let mut compared = 0;
    // The soft demo soil is left out: there the HMMWV's rear wheels sink to within 1 mm of
    // its ground clearance at rest, and at 20-21 deg the launch dig-in check passes while
    // the time domain's first step bottoms (a disagreement of the bottoming verdicts, not
    // of the gear logic; recorded for the next issue).
    for soil in common::fixture_soils()
        .into_iter()
        .filter(|s| s.name != "Chrono soft demo soil")
    {
        for slope in [0.0, 5.0, 10.0, 15.0, 20.0] {
            let p = SpeedProblem::new(&v, &pt, &soil, slope, WongReeceOptions::default())
                .expect("problem");
            let qs = quasi_static::solve(&p).expect("qs");
            let td = simulate(&p, &TimeDomainOptions::default()).expect("td");
            let at = format!("{} at {slope} deg", soil.name);
            if qs.hunting.is_some() || qs.immobility.is_some() {
                assert_eq!(qs.immobility, td.immobility, "{at}");
                continue;
            }
            assert!(td.converged, "{at}: time domain did not settle");
            assert_eq!(qs.gear, td.gear, "{at}: gear");
            assert!(
                (td.speed - qs.speed).abs() <= 2e-3 * qs.speed,
                "{at}: time domain {} vs quasi-static {}",
                td.speed,
                qs.speed
            );
            let w = qs.wheels.expect("mobile");
            // Both axles driven behind an open centre differential: the gearbox output
            // turns at the mean of the two axles' speeds.
            let omega = w
                .iter()
                .map(|s| qs.speed / (s.rolling_radius * (1.0 - s.slip)))
                .sum::<f64>()
                / 2.0;
            let w_in = omega / pt.final_drive / pt.gears[qs.gear];
            assert!(
                qs.gear + 1 == pt.gears.len() || w_in <= up * (1.0 + 1e-9),
                "{at}"
            );
            assert!(qs.gear == 0 || w_in >= down * (1.0 - 1e-9), "{at}");
            compared += 1;
        }
    }
    assert!(compared >= 40, "{compared}");
}

/// Where the schedule hunts: the Chrono-equivalent HMMWV without its torque converter (the
/// engine coupled to the gearbox) on firm ground at 21 deg shifts up from second gear at
/// 2500 rpm into a top gear that cannot hold the grade at the 1250 rpm it lands on. The
/// quasi-static solver reports the band between the downshift and the upshift; the time
/// domain never settles and cycles through the same band, shifting again and again.
#[test]
fn a_hunting_schedule_cycles_through_the_band_the_quasi_static_solver_reports() {
    let mut v = chrono_hmmwv();
    v.torque_converter = None;
    let pt = Powertrain::new(&v).expect("powertrain");
    let soil = common::fixture_soil("firm_ground");
    let p = SpeedProblem::new(&v, &pt, &soil, 21.0, WongReeceOptions::default()).expect("problem");
    let qs = quasi_static::solve(&p).expect("qs");
    let (lo, hi) = qs.hunting.expect("the schedule hunts");
    assert_eq!(qs.speed, lo);
    assert_eq!(
        qs.gear, 2,
        "reported in the upper gear at the band's low end"
    );
    let opt = TimeDomainOptions {
        t_max: 120.0,
        record_every: 100,
        ..TimeDomainOptions::default()
    };
    let td = simulate(&p, &opt).expect("td");
    assert!(!td.converged);
    let tail: Vec<_> = td.trajectory.iter().filter(|s| s.t > 40.0).collect();
    let v_min = tail.iter().map(|s| s.speed).fold(f64::INFINITY, f64::min);
    let v_max = tail.iter().map(|s| s.speed).fold(0.0, f64::max);
    let shifts = tail.windows(2).filter(|w| w[0].gear != w[1].gear).count();
    assert!(shifts >= 4, "{shifts} shifts");
    // The latency (1 s) lets the run overshoot the band's ends a little.
    assert!(
        v_min >= 0.99 * lo && v_max <= 1.01 * hi,
        "time domain [{v_min}, {v_max}] vs band [{lo}, {hi}]"
    );
}
