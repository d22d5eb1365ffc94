//! Wheel-soil interaction against closed forms and independent integration:
//!
//! * Bekker's closed-form sinkage and compaction resistance of a towed rigid wheel against
//!   the front-arc, no-shear Wong-Reece integral (the closed form's own assumptions), for
//!   several soils with `0.8 <= n <= 1.2` and `z0 <= D/6` (PHYSICS-NOTES §4: agreement
//!   degrades with `n` because of the `(3 - n)/3` series truncation);
//! * the same integral against Bekker's parabolic form with the exact factor
//!   `B(n) = sqrt(pi) Gamma(n+1) / (2 Gamma(n+3/2))`, for any `n`;
//! * the Gauss-Legendre contact quadrature against adaptive Simpson on the plate-pressure
//!   form;
//! * qualitative checks: drawbar pull rises with slip and falls with slope, no thrust without
//!   cohesion and friction, near-zero sinkage on a very stiff soil.
//!
//! Wheels here use the Wong-Reece rigid part ([`Terramechanics::WongReece`]) except the
//! vehicle-level pull-against-slope check, which runs the default SCM wheel; the SCM wheel's
//! own checks are in `scm_wheel.rs`.

mod common;
use common::{fixture_soil, soil};

use mobility_sim::Vehicle;
use mobility_sim::numeric::roots::{Bracket, RootOptions, brent};
use mobility_sim::terramechanics::bekker;
use mobility_sim::terramechanics::rigid::Terramechanics;
use mobility_sim::terramechanics::wheel::{ContactMode, WheelSoil, WheelSolve};
use mobility_sim::terramechanics::wong_reece::{Sinkage, WongReece, WongReeceOptions};
use mobility_sim::vehicle::ContactModel;

/// HMMWV rigid tyre (PHYSICS-NOTES §4): r 0.467 m, b 0.254 m.
const R: f64 = 0.467;
const B: f64 = 0.254;

/// Sinkage at which the front-arc, no-shear Wong-Reece load equals `w` (`None` when even a
/// sinkage of one radius cannot carry it).
fn front_arc_sinkage(wr: &WongReece, w: f64) -> Option<f64> {
    let f = |th: f64| wr.front_arc_no_shear(th).0 - w;
    let hi = std::f64::consts::FRAC_PI_2;
    let br = Bracket::new(1e-9, f(1e-9), hi, f(hi))?;
    let th = brent(
        f,
        br,
        RootOptions {
            x_tol: 1e-15,
            f_tol: 1e-10 * w,
            max_iter: 200,
        },
    )
    .x;
    Some(wr.sinkage_for_theta(th))
}

#[test]
fn bekker_closed_form_sinkage_and_compaction_resistance() {
    // Tolerances: sinkage 5 %, compaction resistance 12 % (about (n + 1) times the sinkage
    // error, since Rc ~ z0^(n+1)), valid for 0.8 <= n <= 1.2 and z0 <= D/6.
    let soils = [
        soil(2e6, 0.0, 1.1, 0.0, 30.0, 0.01), // Chrono HMMWV demo soil
        soil(5.301e6, 1.02e5, 0.79, 0.0, 31.1, 0.012), // LETE sand (n 0.79)
        soil(1.528e6, 990.0, 1.1, 0.0, 28.0, 0.02), // dry sand, LLL
        soil(8e5, 2e4, 1.0, 0.0, 30.0, 0.02),
        soil(4e6, 5e4, 1.2, 0.0, 30.0, 0.02),
        soil(2e7, 0.0, 0.9, 0.0, 30.0, 0.02),
    ];
    let mut checked = 0;
    for s in &soils {
        let wr = WongReece::new(R, B, s, R, WongReeceOptions::default());
        for w in [2000.0, 4000.0, 6300.0, 9000.0] {
            let Some(z_num) = front_arc_sinkage(&wr, w) else {
                continue;
            };
            if z_num > 2.0 * R / 6.0 {
                continue;
            }
            let z_bek = bekker::closed_form_sinkage(s, B, 2.0 * R, w).expect("n < 3");
            let rel = (z_bek - z_num).abs() / z_num;
            assert!(
                rel <= 0.05,
                "n={} k_phi={} W={w}: closed {z_bek:.5} vs integral {z_num:.5} ({rel:.3})",
                s.n,
                s.k_phi
            );
            // Compaction resistance of the front arc at the solved sinkage equals Bekker's
            // formula at that sinkage (an identity of the plate model) ...
            let th = wr.theta_for_sinkage(z_num);
            let rc_num = wr.front_arc_no_shear(th).1;
            let rc_at_z = bekker::compaction_resistance(s, B, z_num);
            assert!(
                (rc_num - rc_at_z).abs() <= 1e-6 * rc_at_z,
                "{rc_num} vs {rc_at_z}"
            );
            // ... and Bekker's closed-form Rc (at the closed-form sinkage) is within 12 %.
            let rc_bek = bekker::compaction_resistance(s, B, z_bek);
            assert!(
                (rc_bek - rc_num).abs() <= 0.12 * rc_num,
                "Rc {rc_bek} vs {rc_num}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 15, "{checked}");
}

#[test]
fn parabolic_form_with_exact_factor_holds_for_any_n() {
    let mut checked = 0;
    // With Bekker's truncation replaced by the exact factor, the only remaining assumption is
    // the parabolic arc, whose error is first order in z0/D: within z0/(2D) (5 % at
    // z0 = D/10) at any n, including Table 4.3's n = 2.8.
    for n in [0.5, 0.8, 1.1, 1.5, 2.0, 2.8] {
        for k_phi in [1e5, 1e7, 1e9] {
            let s = soil(k_phi, 0.0, n, 0.0, 30.0, 0.01);
            let wr = WongReece::new(R, B, &s, R, WongReeceOptions::default());
            for w in [1000.0, 6300.0] {
                let Some(z_num) = front_arc_sinkage(&wr, w) else {
                    continue;
                };
                if z_num > 2.0 * R / 10.0 {
                    continue;
                }
                let z_par = bekker::parabolic_sinkage(&s, B, 2.0 * R, w);
                // First neglected term of the circle, x^4/(8 r^3), relative to z0 at the
                // contact edge: z0 / (4 r) = z0 / (2 D).
                let tol = 0.5 * z_num / (2.0 * R) + 1e-6;
                assert!(
                    (z_par - z_num).abs() <= tol * z_num,
                    "n={n} k={k_phi} W={w}: {z_par} vs {z_num}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 20, "{checked}");
    // Bekker's own closed form departs from it by the ratio of factors, as PHYSICS-NOTES §4
    // says: 38 % low at n = 2 in load, hence a larger sinkage.
    let s = soil(1e9, 5e8, 2.8, 950.0, 37.5, 0.048);
    let z_bek = bekker::closed_form_sinkage(&s, B, 2.0 * R, 6300.0).expect("n < 3");
    let wr = WongReece::new(R, B, &s, R, WongReeceOptions::default());
    let z_num = front_arc_sinkage(&wr, 6300.0).expect("carries the load");
    assert!(z_bek > 1.5 * z_num, "{z_bek} vs {z_num}");
}

#[test]
fn contact_quadrature_matches_direct_integration_of_the_plate_pressure_form() {
    // The front-arc integral in theta and the plate-pressure integral in x are the same
    // quantity; the first uses the 8-point rule on a smoothing map, the second adaptive
    // Simpson to 1e-11.
    for n in [0.5, 0.8, 1.0, 1.4, 2.0, 2.8] {
        let s = soil(3e6, 4e4, n, 0.0, 30.0, 0.01);
        let wr = WongReece::new(R, B, &s, R, WongReeceOptions::default());
        for z in [0.001, 0.02, 0.1, 0.3] {
            let (w_gl, _) = wr.front_arc_no_shear(wr.theta_for_sinkage(z));
            let w_ref = bekker::plate_integral_load(&s, B, R, z);
            assert!(
                (w_gl - w_ref).abs() <= 2e-6 * w_ref,
                "n={n} z={z}: {w_gl} vs {w_ref}"
            );
        }
    }
}

#[test]
fn vertical_equilibrium_returns_the_load() {
    // PHYSICS-NOTES §9 check 5: the W integral at the solved entry angle returns Fz (1e-6).
    let soils = [
        fixture_soil("hmmwv_demo"),
        fixture_soil("lete_sand"),
        fixture_soil("table_4_3_soil_3"),
    ];
    for s in &soils {
        let wr = WongReece::new(R, B, s, 0.406, WongReeceOptions::default());
        for slip in [-0.3, 0.0, 0.05, 0.3, 1.0] {
            if let Sinkage::Equilibrium {
                theta1, integrals, ..
            } = wr.solve(6000.0, slip, None)
            {
                assert!(
                    (integrals.load - 6000.0).abs() <= 1e-6 * 6000.0,
                    "{integrals:?}"
                );
                assert!((wr.integrate(theta1, slip).load - 6000.0).abs() <= 1e-6 * 6000.0);
            }
        }
    }
}

/// The HMMWV tyre with the Wong-Reece rigid part (the model this file checks; the SCM
/// wheel has its own checks in `scm_wheel.rs`).
fn tyre(contact: ContactModel) -> mobility_sim::vehicle::Tyre {
    let mut t = Vehicle::hmmwv().expect("fixture").front.tyre;
    t.contact = contact;
    t.terramechanics = Terramechanics::WongReece;
    t
}

/// The HMMWV with Wong-Reece tyres.
fn wong_reece_hmmwv() -> Vehicle {
    let mut v = Vehicle::hmmwv().expect("fixture");
    v.front.tyre.terramechanics = Terramechanics::WongReece;
    v.rear.tyre.terramechanics = Terramechanics::WongReece;
    v
}

fn dp_curve(w: &WheelSoil, fz: f64, slips: &[f64]) -> Vec<f64> {
    slips
        .iter()
        .map(|&i| match w.at_slip(fz, i, None) {
            WheelSolve::State(s) => s.drawbar_pull,
            WheelSolve::Bottomed => f64::NAN,
        })
        .collect()
}

#[test]
fn drawbar_pull_rises_with_slip() {
    let slips: Vec<f64> = (0..=20).map(|k| k as f64 / 20.0).collect();
    let model = |contact, name: &str| {
        WheelSoil::new(
            &tyre(contact),
            &fixture_soil(name),
            0.406,
            6000.0,
            WongReeceOptions::default(),
        )
    };
    let peak_of = |dp: &[f64]| {
        dp.iter()
            .enumerate()
            .fold((0, f64::MIN), |a, (k, &v)| if v > a.1 { (k, v) } else { a })
            .0
    };
    for name in [
        "lete_sand",
        "table_4_3_soil_1",
        "table_4_3_soil_4",
        "scm_hard",
        "firm_ground",
        "hmmwv_demo",
    ] {
        for contact in [ContactModel::Rigid, ContactModel::Auto] {
            let dp = dp_curve(&model(contact, name), 6000.0, &slips);
            let peak = peak_of(&dp);
            // Rising from zero slip to the peak, and the peak is not at small slip.
            assert!(
                dp[..=peak].windows(2).all(|p| p[1] > p[0]),
                "{name} {contact:?}: {dp:?}"
            );
            assert!(
                slips[peak] >= 0.15,
                "{name} {contact:?}: peak at {}",
                slips[peak]
            );
        }
    }
    // A tyre flattened by firm soil has a slip-independent sinkage, so its pull rises over the
    // whole slip range ...
    for name in ["lete_sand", "table_4_3_soil_1", "scm_hard", "firm_ground"] {
        let w = model(ContactModel::Auto, name);
        assert_ne!(w.mode(6000.0), ContactMode::Rigid, "{name}");
        let dp = dp_curve(&w, 6000.0, &slips);
        assert!(dp.windows(2).all(|p| p[1] > p[0]), "{name}: {dp:?}");
    }
    // ... while on soft soil the rigid wheel's Wong-Reece slip-sinkage (theta_m moving forward
    // with slip deepens the rut) gives a peak at moderate slip and little pull at full slip.
    let dp = dp_curve(&model(ContactModel::Rigid, "hmmwv_demo"), 6000.0, &slips);
    let peak = peak_of(&dp);
    assert!(
        slips[peak] <= 0.4 && dp[20] < 0.5 * dp[peak],
        "peak at i = {}: {dp:?}",
        slips[peak]
    );
}

#[test]
fn net_drawbar_pull_falls_with_slope() {
    // Vehicle-level pull at a fixed slip of all wheels: 2 sum DP_k(Fz_k(theta)) - W sin theta.
    let v = Vehicle::hmmwv().expect("fixture");
    let pt = mobility_sim::powertrain::Powertrain::new(&v).expect("powertrain");
    for name in ["lete_sand", "table_4_3_soil_2", "hmmwv_demo"] {
        let s = fixture_soil(name);
        for slip in [0.1, 0.3] {
            let mut last = f64::INFINITY;
            for deg in (0..=40).step_by(4) {
                let p = mobility_sim::speed::SpeedProblem::new(
                    &v,
                    &pt,
                    &s,
                    deg as f64,
                    WongReeceOptions::default(),
                )
                .expect("problem");
                let loads = p.wheel_loads(0.0, 0.0);
                let mut pull = -p.weight * p.slope.sin();
                for (w, load) in p.wheels.iter().zip(loads) {
                    if let WheelSolve::State(st) = w.at_slip(load, slip, None) {
                        pull += 2.0 * st.drawbar_pull;
                    }
                }
                assert!(pull < last, "{name} i={slip} {deg} deg: {pull} !< {last}");
                last = pull;
            }
        }
    }
}

#[test]
fn no_cohesion_and_no_friction_gives_no_thrust() {
    let s = soil(2e6, 1e4, 1.1, 0.0, 0.0, 0.01);
    for contact in [ContactModel::Rigid, ContactModel::Auto] {
        let w = WheelSoil::new(
            &tyre(contact),
            &s,
            0.406,
            6000.0,
            WongReeceOptions::default(),
        );
        for i in [0.0, 0.2, 0.6, 1.0] {
            let WheelSolve::State(st) = w.at_slip(6000.0, i, None) else {
                panic!("bottomed")
            };
            assert_eq!(st.thrust, 0.0);
            assert_eq!(st.torque, 0.0);
            assert!(
                st.drawbar_pull < 0.0 && st.drawbar_pull == -st.resistance,
                "{st:?}"
            );
        }
    }
    // ... so the vehicle cannot move even on the level.
    let sim = mobility_sim::MaxSpeedSimulator::new(
        wong_reece_hmmwv(),
        mobility_sim::SpeedMethod::QuasiStatic,
    )
    .expect("simulator");
    assert_eq!(sim.run(0.0, &s).expect("runs").speed(), 0.0);
}

#[test]
fn very_stiff_soil_gives_near_zero_sinkage() {
    // k_phi = 1e9 N/m^3 (n = 1): Bekker's rigid-wheel sinkage is about 1 mm at 6 kN, the
    // flexible tyre's (p_g / k) about 0.14 mm.
    let s = soil(1e9, 0.0, 1.0, 0.0, 30.0, 0.01);
    let rigid = WheelSoil::new(
        &tyre(ContactModel::Rigid),
        &s,
        0.406,
        6000.0,
        WongReeceOptions::default(),
    );
    let WheelSolve::State(st) = rigid.at_slip(6000.0, 0.0, None) else {
        panic!("bottomed")
    };
    let z_bek = bekker::closed_form_sinkage(&s, B, 2.0 * R, 6000.0).expect("n < 3");
    assert!(st.sinkage < 2e-3 && z_bek < 2e-3, "{} {z_bek}", st.sinkage);
    let auto = WheelSoil::new(
        &tyre(ContactModel::Auto),
        &s,
        0.406,
        6000.0,
        WongReeceOptions::default(),
    );
    assert_eq!(auto.mode(6000.0), ContactMode::Flexible);
    let WheelSolve::State(st) = auto.at_slip(6000.0, 0.1, None) else {
        panic!("bottomed")
    };
    assert!(st.sinkage < 2e-4, "{}", st.sinkage);
    // With n > 1 a large k_phi is not stiff in metres (PHYSICS-NOTES §9 check 3): Table 4.3
    // soil 1 still sinks several centimetres.
    let d1 = fixture_soil("table_4_3_soil_1");
    let w = WheelSoil::new(
        &tyre(ContactModel::Rigid),
        &d1,
        0.406,
        6000.0,
        WongReeceOptions::default(),
    );
    let WheelSolve::State(st) = w.at_slip(6000.0, 0.0, None) else {
        panic!("bottomed")
    };
    assert!(st.sinkage > 0.02, "{}", st.sinkage);
}

#[test]
fn rigid_and_flexible_blend_continuously() {
    // Drawbar pull is continuous in load across the rigid-flexible transition.
    let s = fixture_soil("table_4_3_soil_6");
    let w = WheelSoil::new(
        &tyre(ContactModel::Auto),
        &s,
        0.406,
        6000.0,
        WongReeceOptions::default(),
    );
    let f0 = w.flexible_above();
    let mut last: Option<f64> = None;
    for k in 0..=400 {
        let fz = f0 * (0.9 + 2.2 * k as f64 / 400.0);
        let WheelSolve::State(st) = w.at_slip(fz, 0.3, None) else {
            panic!("bottomed")
        };
        let dp = st.drawbar_pull / fz;
        if let Some(prev) = last {
            assert!((dp - prev).abs() < 0.01, "jump at {fz}: {prev} -> {dp}");
        }
        last = Some(dp);
    }
}

/// `WheelSoil::torque_at` (the scans' torque without derivatives) is `at_slip`'s torque and
/// entry angle, bit for bit, for every fixture soil, both soil models, rigid and automatic
/// contact, 2-10 kN and slips from -0.3 to 1, cold and warm-started; and both bottom out
/// together.
#[test]
fn torque_at_is_the_torque_of_at_slip() {
    use mobility_sim::terramechanics::wheel::WheelSolve;
    let mut checked = 0;
    for (name, _, _, w) in common::fixture_wheels() {
        for load in [2e3, 6e3, 10e3] {
            let mut guess = None;
            for k in -6..=20 {
                let i = f64::from(k) * 0.05;
                for g in [None, guess] {
                    let fast = w.torque_at(load, i, g);
                    match w.at_slip(load, i, g) {
                        WheelSolve::State(s) => {
                            assert_eq!(fast, Some((s.torque, s.theta1)), "{name}");
                            guess = Some(s.theta1).filter(|t| *t > 0.0);
                        }
                        WheelSolve::Bottomed => assert_eq!(fast, None),
                    }
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 3000, "{checked}");
}
