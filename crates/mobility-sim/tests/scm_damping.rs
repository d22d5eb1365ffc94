//! SCM's speed-proportional damping (`sigma += -R v_n`, CH `SCMTerrain.cpp`) on the steady
//! rolling wheel ([`ScmWheel::with_travel_speed`]), against closed forms:
//!
//! * the column at `theta` carries `p_d sin theta` more, `p_d = R r omega = R V / q`, over
//!   the whole contact `[theta_r, theta_1]`, so the load grows by
//!   `p_d b r (sin^2 theta_1 - sin^2 theta_r) / 2` and, on a purely cohesive soil (shear
//!   strength independent of the pressure), the torque by
//!   `p_d b r^2 (sin^3 theta_1 - sin^3 theta_r) / 3` with the pull unchanged;
//! * at full slip the pull is still Coulomb's `c A + W tan(phi)` on the total load;
//! * the analytic slip derivatives (the load now depends on slip) against central
//!   differences, and the power balance `T omega >= DP V` with the damping's dissipation;
//! * both speed solvers agree on the damped demo soil, and the damping costs speed.

mod common;
use common::{chrono_hmmwv, fixture_soil, fixture_soils, scm_fresh_and_rutted, soil};

use mobility_sim::Soil;
use mobility_sim::powertrain::Powertrain;
use mobility_sim::speed::SpeedProblem;
use mobility_sim::speed::quasi_static;
use mobility_sim::speed::time_domain::{self, TimeDomainOptions};
use mobility_sim::terramechanics::scm::{ScmOptions, ScmWheel};
use mobility_sim::terramechanics::wong_reece::{WongReece, WongReeceOptions};

const R: f64 = 0.467;
const B: f64 = 0.254;
/// The PyChrono HMMWV demo's damping (Pa s/m).
const DAMPING: f64 = 3e4;

fn damped(mut s: Soil) -> Soil {
    s.damping = Some(DAMPING);
    s
}

fn wheel(s: &Soil) -> ScmWheel {
    ScmWheel::new(R, B, s, R, ScmOptions::default())
}

/// Rear end of the contact on fresh soil: where the elastic rebound from the peak
/// `k z0^n` ends, `cos theta_r = cos theta_1 + z_pf / r`, `z_pf = z0 - sigma_max / Ke`.
fn rear_angle(w: &ScmWheel, s: &Soil, theta1: f64) -> f64 {
    let c1 = theta1.cos();
    let z0 = R * (1.0 - c1);
    let sigma_max = w.modulus(theta1) * z0.powf(s.n);
    let zpf = (z0 - sigma_max / w.elastic_stiffness()).clamp(0.0, z0);
    -(c1 + zpf / R).min(1.0).acos()
}

#[test]
fn damping_adds_its_closed_form_load_and_on_cohesive_soil_its_torque() {
    let cohesive = soil(2e6, 0.0, 1.1, 4000.0, 0.0, 0.01);
    let mut soils = fixture_soils();
    soils.push(cohesive);
    let mut checked = 0;
    for s in soils.into_iter().map(damped) {
        let still = wheel(&s);
        for v in [0.5, 4.0, 12.0] {
            let moving = still.with_travel_speed(v);
            for theta1 in [0.05, 0.3, 0.6] {
                let tr = rear_angle(&still, &s, theta1);
                for i in [-0.3, 0.0, 0.2, 0.7] {
                    let q = WongReece::velocity_ratio(i);
                    let pd = DAMPING * v / q;
                    let (a, b) = (still.integrate(theta1, i), moving.integrate(theta1, i));
                    let dw = pd * B * R * (theta1.sin().powi(2) - tr.sin().powi(2)) / 2.0;
                    assert!(
                        (b.load - a.load - dw).abs() <= 1e-9 * b.load,
                        "{} V {v} theta1 {theta1} i {i}: load {} -> {}, closed form +{dw}",
                        s.name,
                        a.load,
                        b.load
                    );
                    if s.friction_angle == 0.0 {
                        let dt = pd * B * R * R * (theta1.sin().powi(3) - tr.sin().powi(3)) / 3.0;
                        assert!(
                            (b.torque - a.torque - dt).abs() <= 1e-9 * b.torque.abs().max(1.0),
                            "V {v} theta1 {theta1} i {i}: torque {} -> {}, closed form +{dt}",
                            a.torque,
                            b.torque
                        );
                        assert!((b.drawbar_pull - a.drawbar_pull).abs() <= 1e-9 * a.load);
                    }
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 400, "{checked}");
}

#[test]
fn full_slip_pull_is_coulomb_on_the_damped_load() {
    for s in fixture_soils().into_iter().map(damped) {
        let w = wheel(&s).with_travel_speed(3.0);
        for theta1 in [0.1, 0.4] {
            let c = w.integrate(theta1, 1.0);
            // Contact area: the chord from the rear end to the entry, times the width.
            let tr = rear_angle(&wheel(&s), &s, theta1);
            let area = B * R * (theta1.sin() - tr.sin());
            let coulomb = s.cohesion * area + c.load * s.tan_phi();
            assert!(
                (c.drawbar_pull - coulomb).abs() <= 1e-9 * coulomb.max(1.0),
                "{} theta1 {theta1}: DP {} vs c A + W tan(phi) {coulomb}",
                s.name,
                c.drawbar_pull
            );
        }
    }
}

#[test]
fn damped_slip_derivatives_match_central_differences() {
    let mut worst: f64 = 0.0;
    for s in fixture_soils().into_iter().map(damped) {
        for w in scm_fresh_and_rutted(&s) {
            let w = w.with_travel_speed(6.0);
            for theta1 in [0.1, 0.35, 0.7] {
                for i in [-0.4, -0.05, 0.003, 0.02, 0.1, 0.3, 0.6, 0.95] {
                    let (c, g) = w.integrate_with_gradient(theta1, i);
                    let h = 1e-6;
                    let (lo, hi) = (w.integrate(theta1, i - h), w.integrate(theta1, i + h));
                    let fd = |f: fn(
                        &mobility_sim::terramechanics::wong_reece::ContactIntegrals,
                    ) -> f64| { (f(&hi) - f(&lo)) / (2.0 * h) };
                    // The load's difference from load_only, whose nodes do not move with
                    // slip (integrate's cuts at the shear's sign change do, and their
                    // quadrature error would enter the difference).
                    let fd_load =
                        (w.load_only(theta1, i + h).0 - w.load_only(theta1, i - h).0) / (2.0 * h);
                    let pairs = [
                        (g.d_slip[0], fd_load, c.load),
                        (g.d_slip[1], fd(|c| c.drawbar_pull), c.load),
                        (g.d_slip[3], fd(|c| c.torque), c.load * R),
                    ];
                    for (k, (an, num, scale)) in pairs.into_iter().enumerate() {
                        // Relative to the derivative (floor 1e-2 of the load), as in
                        // tests/scm_wheel.rs.
                        let e = (an - num).abs() / (num.abs() + 1e-2 * scale);
                        worst = worst.max(e);
                        assert!(
                            e < 1e-5,
                            "{} theta1 {theta1} i {i} [{k}]: analytic {an} vs {num}",
                            s.name
                        );
                    }
                }
            }
        }
    }
    println!("largest relative derivative difference: {worst:e}");
}

#[test]
fn the_damped_load_alone_matches_the_full_integrals() {
    for s in fixture_soils().into_iter().map(damped) {
        let w = wheel(&s).with_travel_speed(8.0);
        for theta1 in [0.05, 0.3, 0.6] {
            for i in [-0.2, 0.05, 0.5] {
                let (load, dload) = w.load_only(theta1, i);
                let full = w.integrate(theta1, i).load;
                assert!(
                    (load - full).abs() <= 1e-6 * full,
                    "{}: {load} vs {full}",
                    s.name
                );
                if s.k_c == 0.0 {
                    let h = 1e-6 * theta1;
                    let fd =
                        (w.load_only(theta1 + h, i).0 - w.load_only(theta1 - h, i).0) / (2.0 * h);
                    assert!(
                        (dload - fd).abs() <= 1e-5 * fd,
                        "{} theta1 {theta1} i {i}: {dload} vs {fd}",
                        s.name
                    );
                }
            }
        }
    }
}

#[test]
fn damping_dissipates_power() {
    // T omega - DP V >= 0 per unit V: T / (r q) - DP >= 0, and the damped wheel at the same
    // entry angle dissipates at least the undamped one's compaction loss on cohesive soil
    // (checked in closed form above); here over every fixture soil with damping.
    let mut worst = f64::INFINITY;
    for s in fixture_soils().into_iter().map(damped) {
        let w = wheel(&s).with_travel_speed(8.0);
        for theta1 in [0.05, 0.2, 0.4, 0.7] {
            for k in 0..=40 {
                let i = -0.5 + 1.45 * k as f64 / 40.0;
                let q = WongReece::velocity_ratio(i);
                let c = w.integrate(theta1, i);
                let surplus = c.torque / (R * q) - c.drawbar_pull;
                worst = worst.min(surplus / c.load.max(1.0));
                assert!(
                    surplus >= -1e-9 * c.load.max(1.0),
                    "{} theta1 {theta1} i {i}: T/(rq) {} < DP {}",
                    s.name,
                    c.torque / (R * q),
                    c.drawbar_pull
                );
            }
        }
    }
    println!("smallest (T omega - DP V) / (W V): {worst:e}");
}

#[test]
fn both_solvers_agree_on_the_damped_demo_soil_and_damping_costs_speed() {
    let chrono = chrono_hmmwv();
    let mut best_gear = chrono.clone();
    best_gear.transmission.shift_schedule = None;
    let demo = fixture_soil("hmmwv_demo");
    assert_eq!(demo.damping, Some(DAMPING));
    let mut undamped = demo.clone();
    undamped.damping = None;
    let opt = WongReeceOptions::default();
    for v in [&chrono, &best_gear] {
        let pt = Powertrain::new(v).expect("powertrain");
        for slope in [0.0, 5.0, 10.0, 15.0, 20.0] {
            let p = SpeedProblem::new(v, &pt, &demo, slope, opt).expect("problem");
            assert!(p.speed_dependent());
            let qs = quasi_static::solve(&p).expect("quasi-static");
            let td = time_domain::simulate(&p, &TimeDomainOptions::default()).expect("time domain");
            let p0 = SpeedProblem::new(v, &pt, &undamped, slope, opt).expect("problem");
            let qs0 = quasi_static::solve(&p0).expect("quasi-static");
            println!(
                "schedule {:?} slope {slope}: damped QS {:.4} (gear {}) TD {:.4}, undamped {:.4}",
                v.transmission.shift_schedule.is_some(),
                qs.speed,
                qs.gear + 1,
                td.speed,
                qs0.speed
            );
            assert!(qs.speed > 0.0 && td.immobility.is_none());
            assert!(
                (qs.speed - td.speed).abs() <= 2e-3 * qs.speed,
                "slope {slope}: QS {} vs TD {}",
                qs.speed,
                td.speed
            );
            assert!(
                qs.speed < qs0.speed,
                "slope {slope}: {} vs {}",
                qs.speed,
                qs0.speed
            );
        }
    }
}

/// Damping 3e4 on every fixture soil (the soft demo soil left out, as in
/// `tests/shift_schedule.rs`: its bottoming verdicts differ at rest), both HMMWV gearings,
/// 0-30 deg: the two solvers give the same verdict and, where mobile and settled, the same
/// speed within 0.2 %.
#[test]
fn both_solvers_agree_with_damping_on_every_fixture_soil() {
    let chrono = chrono_hmmwv();
    let mut best_gear = chrono.clone();
    best_gear.transmission.shift_schedule = None;
    let opt = WongReeceOptions::default();
    let mut compared = 0;
    for s in fixture_soils()
        .into_iter()
        .filter(|s| s.name != "Chrono soft demo soil")
        .map(damped)
    {
        for v in [&chrono, &best_gear] {
            let pt = Powertrain::new(v).expect("powertrain");
            for slope in [0.0, 7.5, 15.0, 22.5, 30.0] {
                let at = format!("{} at {slope} deg", s.name);
                let p = SpeedProblem::new(v, &pt, &s, slope, opt).expect("problem");
                let qs = quasi_static::solve(&p).unwrap_or_else(|e| panic!("{at}: {e}"));
                let td =
                    time_domain::simulate(&p, &TimeDomainOptions::default()).expect("time domain");
                assert_eq!(qs.immobility, td.immobility, "{at}");
                if qs.immobility.is_some() || qs.hunting.is_some() {
                    continue;
                }
                assert!(td.converged, "{at}: the time domain did not settle");
                assert!(
                    (qs.speed - td.speed).abs() <= 2e-3 * qs.speed,
                    "{at}: QS {} vs TD {}",
                    qs.speed,
                    td.speed
                );
                compared += 1;
            }
        }
    }
    println!("{compared} mobile points compared");
    assert!(compared >= 60, "{compared}");
}
