//! Multi-pass on SCM soil: a wheel in the rut of the wheel ahead, single-wheel and vehicle.
//!
//! * Single wheel (the vertical balance found here by bisection on `theta1`, independent of
//!   the crate's solver): at equal load the second pass sinks less below the rut floor than
//!   the first sank and has less motion resistance (`T / r - DP`) at the same slip; with
//!   `Ke -> infinity` it reloads at the first pass's peak pressure (closed form).
//! * Vehicle (Chrono-equivalent HMMWV on the demo soil): the steady state with the rear
//!   wheels in the front wheels' ruts has less motion resistance than four single passes
//!   and a higher speed, and the two solvers agree on it though they reach it differently
//!   (quasi-static: a fixed point of the rut of the same steady state; time domain: the rut
//!   recorded along the way and met a wheelbase later).

mod common;

use mobility_sim::numeric::quadrature::adaptive_simpson;
use mobility_sim::powertrain::Powertrain;
use mobility_sim::speed::Immobility;
use mobility_sim::speed::SpeedProblem;
use mobility_sim::speed::quasi_static;
use mobility_sim::speed::time_domain::{TimeDomainOptions, simulate};
use mobility_sim::terramechanics::scm::{ScmOptions, ScmWheel, Strip};
use mobility_sim::terramechanics::wheel::WheelSolve;
use mobility_sim::terramechanics::wong_reece::WongReeceOptions;
use mobility_sim::{Soil, Vehicle};

const R: f64 = 0.467;
const B: f64 = 0.254;

/// `theta1` carrying `load` at slip `i`, by bisection on the wheel's own load integral.
fn theta_for_load(w: &ScmWheel, load: f64, i: f64) -> f64 {
    let (mut lo, mut hi) = (1e-6, w.theta_cap());
    assert!(w.integrate(hi, i).load > load, "the wheel bottoms out");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if w.integrate(mid, i).load < load {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// First pass on fresh soil and second pass in its rut, both at `load` and slip `i`:
/// `(front sinkage, rear sinkage, rut depth, front resistance, rear resistance)`, the
/// resistance being the torque not turned into pull, `T / r - DP`.
fn two_passes(soil: &Soil, load: f64, i: f64) -> (f64, f64, f64, f64, f64) {
    let front = ScmWheel::new(R, B, soil, R, ScmOptions::default());
    let t1 = theta_for_load(&front, load, i);
    let (c1, outs) = front.integrate_with_outcome(t1, i);
    let rut = outs[0].rut;
    let rear = front.with_strips(&[Strip { width: B, rut }]);
    let t2 = theta_for_load(&rear, load, i);
    let c2 = rear.integrate(t2, i);
    (
        front.sinkage_for_theta(t1),
        rear.sinkage_for_theta(t2),
        rut.depth,
        c1.torque / R - c1.drawbar_pull,
        c2.torque / R - c2.drawbar_pull,
    )
}

#[test]
fn the_second_pass_sinks_less_below_the_rut_floor_and_resists_less() {
    for name in ["hmmwv_demo", "demo_soft", "lete_sand", "table_4_3_soil_4"] {
        let soil = common::fixture_soil(name);
        for load in [3e3, 5e3] {
            let (z1, z2, zp, t1, t2) = two_passes(&soil, load, 0.1);
            assert!(
                zp > 0.0 && zp < z1,
                "{name} {load}: rut {zp} vs sinkage {z1}"
            );
            assert!(
                z2 - zp < z1,
                "{name} {load}: incremental sinkage {} not below the first {z1}",
                z2 - zp
            );
            assert!(t2 < t1, "{name} {load}: resistance {t2} not below {t1}");
        }
    }
}

/// With `Ke -> infinity` the first pass leaves its whole sinkage and every column its peak
/// pressure as yield stress; the second wheel then carries its load at
/// `p(d) = max(sigma_y, k d^n)` on the chord below the rut floor ahead of its lowest point
/// (and the vanishing elastic rebound behind it): the load integral by adaptive Simpson in `x` against the
/// wheel's. Its incremental sinkage is well below the first pass's, while its total sinkage
/// is larger, as in the repetitive-loading tests of Wong (TGV Sec. 2.5): a rolling wheel's
/// rut holds the peak pressure of one pass, a uniform pressure over a shorter chord.
#[test]
fn with_a_rigid_elastic_response_the_second_pass_reloads_at_the_first_pass_peak() {
    let mut soil = common::fixture_soil("hmmwv_demo");
    assert_eq!(soil.k_c, 0.0, "the closed form below takes k = k_phi");
    soil.elastic_k = Some(1e14);
    let load = 6e3;
    let i = 0.1;
    let front = ScmWheel::new(R, B, &soil, R, ScmOptions::default());
    let t1 = theta_for_load(&front, load, i);
    let z1 = front.sinkage_for_theta(t1);
    let rut = front.integrate_with_outcome(t1, i).1[0].rut;
    assert!(
        (z1 - rut.depth).abs() < 1e-6 * z1,
        "rut {} vs {z1}",
        rut.depth
    );
    let peak = soil.k_phi * z1.powf(soil.n);
    assert!((rut.yield_stress - peak).abs() < 1e-6 * peak);
    let rear = front.with_strips(&[Strip { width: B, rut }]);
    let t2 = theta_for_load(&rear, load, i);
    let z2 = rear.sinkage_for_theta(t2);
    let d = |x: f64| z2 - R + (R * R - x * x).sqrt();
    let xe = (R * R - (R - (z2 - rut.depth)).powi(2)).sqrt();
    let p = |x: f64| rut.yield_stress.max(soil.k_phi * d(x).powf(soil.n));
    // The elastic rebound behind the lowest point, `Ke (d - z_pf)`, over a chord that
    // shrinks like `Ke^(-1/2)` (2.4e-4 of the load at this `Ke`).
    let ke = rear.elastic_stiffness();
    let zpf = z2 - p(0.0) / ke;
    let xr = (R * R - (R - z2 + zpf).powi(2)).max(0.0).sqrt();
    let rebound = adaptive_simpson(-xr, 0.0, 1e-12, &|x| ke * (d(x) - zpf).max(0.0));
    let want = B * (adaptive_simpson(0.0, xe, 1e-10, &p) + rebound);
    let rel = (rear.integrate(t2, i).load - want).abs() / want;
    assert!(rel < 1e-6, "load {load} vs closed form {want} ({rel:e})");
    let dz = z2 - rut.depth;
    assert!(dz > 0.0 && dz < 0.5 * z1, "incremental {dz} vs first {z1}");
    assert!(z2 > z1);
}

fn chrono_hmmwv(multipass: bool) -> Vehicle {
    let mut v = common::chrono_hmmwv();
    v.multipass = multipass;
    v
}

#[test]
fn ruts_lower_the_motion_resistance_and_both_solvers_agree() {
    let soil = common::fixture_soil("hmmwv_demo");
    let mut speeds = Vec::new();
    for multipass in [false, true] {
        let v = chrono_hmmwv(multipass);
        let pt = Powertrain::new(&v).expect("powertrain");
        let p =
            SpeedProblem::new(&v, &pt, &soil, 0.0, WongReeceOptions::default()).expect("problem");
        let qs = quasi_static::solve(&p).expect("qs");
        let w = qs.wheels.expect("mobile");
        // Motion resistance: the soil torque of the four wheels as a force at the rim (on
        // level ground with neither drag nor rolling resistance the pulls sum to zero).
        let resistance: f64 = w.iter().map(|s| 2.0 * s.torque / R).sum();
        let pulls: f64 = w.iter().map(|s| 2.0 * s.drawbar_pull).sum();
        assert!(pulls.abs() < 1e-6 * v.mass, "{pulls}");
        let td = simulate(&p, &TimeDomainOptions::default()).expect("td");
        assert!(td.converged);
        assert!(
            (td.speed - qs.speed).abs() <= 2e-3 * qs.speed,
            "multipass {multipass}: time domain {} vs quasi-static {}",
            td.speed,
            qs.speed
        );
        speeds.push((qs.speed, resistance, w));
    }
    let (v1, r1, w1) = &speeds[0];
    let (v2, r2, w2) = &speeds[1];
    // Four single passes: each wheel at its load on fresh soil.
    assert!(
        r2 < r1,
        "multi-pass resistance {r2} not below single-pass {r1}"
    );
    assert!(v2 > v1, "multi-pass speed {v2} not above single-pass {v1}");
    // The front wheels do not see the rut: their state is the fresh-soil wheel's at the
    // multi-pass speed (the demo soil's damping makes the sinkage depend on the speed), load
    // and slip (up to the vertical solves from different starts). The rear ones sink less
    // below the rut floor than they sink on fresh soil.
    let v = chrono_hmmwv(true);
    let pt = Powertrain::new(&v).expect("powertrain");
    let p = SpeedProblem::new(&v, &pt, &soil, 0.0, WongReeceOptions::default()).expect("problem");
    match p.at_speed(*v2).wheels[0].at_slip(w2[0].load, w2[0].slip, None) {
        WheelSolve::State(fresh) => assert!(
            (w2[0].sinkage - fresh.sinkage).abs() < 1e-6 * fresh.sinkage,
            "front {} vs fresh soil {}",
            w2[0].sinkage,
            fresh.sinkage
        ),
        WheelSolve::Bottomed => panic!("the front wheel bottoms on fresh soil"),
    }
    let rut = p.wheels[0].rut_left(&w2[0]).expect("SCM rut");
    let incremental = w2[1].sinkage - rut.depth;
    assert!(
        incremental > 0.0 && incremental < w1[1].sinkage,
        "rear below the rut floor {incremental} vs on fresh soil {}",
        w1[1].sinkage
    );
}

/// Regression: where the front tyre's contact is flexible (no rut state) the rear wheels
/// must run on fresh soil in both solvers; the time domain used to keep a rut recorded while
/// the front was still rigid (default HMMWV on a Table 4.2 sample: at 23 deg 26 % above
/// the quasi-static speed; at 23.7 deg, before the flexible tyre's torque arm became its
/// rolling radius, 3.48 m/s against 0.544 m/s).
#[test]
fn a_front_tyre_that_leaves_no_rut_leaves_fresh_soil_in_both_solvers() {
    let soil = Soil {
        name: "Table 4.2 sample".into(),
        k_phi: 2460.3503837685766,
        k_c: 3_370_716.357_153_862,
        n: 1.5653692337718943,
        cohesion: 338.1519945594948,
        friction_angle: 29.240364403496514,
        janosi_k: 0.025922553291215147,
        elastic_k: None,
        damping: None,
    };
    let mut v = Vehicle::hmmwv().expect("vehicle");
    v.multipass = true;
    let pt = Powertrain::new(&v).expect("powertrain");
    let p = SpeedProblem::new(&v, &pt, &soil, 23.0, WongReeceOptions::default()).expect("problem");
    let qs = quasi_static::solve(&p).expect("qs");
    let td = simulate(&p, &TimeDomainOptions::default()).expect("td");
    assert!(qs.speed > 0.0, "{}", qs.speed);
    assert!(
        (td.speed - qs.speed).abs() <= 0.02 * qs.speed,
        "time domain {} vs quasi-static {}",
        td.speed,
        qs.speed
    );
}

/// Regression: on firm ground near the steepest slope the vehicle breaks away on fresh soil
/// but its rear wheels, once in the ruts, no longer carry it: that is an immobility verdict,
/// not a solver error (the quasi-static solver used to report an inconsistent bracket at 34
/// deg with multi-pass on).
#[test]
fn a_vehicle_that_breaks_away_on_fresh_soil_but_not_in_its_ruts_is_immobile() {
    let soil = common::fixture_soil("firm_ground");
    let v = chrono_hmmwv(true);
    let pt = Powertrain::new(&v).expect("powertrain");
    let p = SpeedProblem::new(&v, &pt, &soil, 34.0, WongReeceOptions::default()).expect("problem");
    let qs = quasi_static::solve(&p).expect("a verdict, not an error");
    assert_eq!(qs.immobility, Some(Immobility::NoBreakaway), "{qs:?}");
    // A little steeper the time domain agrees (between 33.95 and 34.0 deg it hunts between
    // first and second gear at about 0.5 m/s and never settles: see `Vehicle::multipass`).
    let p = SpeedProblem::new(&v, &pt, &soil, 34.1, WongReeceOptions::default()).expect("problem");
    let qs = quasi_static::solve(&p).expect("a verdict, not an error");
    assert_eq!(qs.immobility, Some(Immobility::NoBreakaway), "{qs:?}");
    let td = simulate(&p, &TimeDomainOptions::default()).expect("td");
    assert_eq!(
        td.immobility,
        Some(Immobility::NoBreakaway),
        "time domain {}",
        td.speed
    );
    // A little less steep it climbs, in both solvers (at 33.5 deg; at 33.0 and 33.9 deg the
    // time domain never settles: its rear slip wanders between the two self-consistent
    // states of `Vehicle::multipass`).
    let p = SpeedProblem::new(&v, &pt, &soil, 33.5, WongReeceOptions::default()).expect("problem");
    let qs = quasi_static::solve(&p).expect("qs");
    let td = simulate(&p, &TimeDomainOptions::default()).expect("td");
    assert!(qs.speed > 0.0);
    assert!(
        (td.speed - qs.speed).abs() <= 0.02 * qs.speed,
        "time domain {} vs quasi-static {}",
        td.speed,
        qs.speed
    );
}
