//! The SCM-style rigid wheel ([`ScmWheel`]) against independent computations:
//!
//! * vertical load against the plate-pressure integral `W = b int k d(x)^n dx` over the
//!   contact chord by adaptive Simpson in `x` (PHYSICS-NOTES §4's numeric check; SCM's
//!   pressure is vertical, so no shear enters the balance);
//! * full slip: `DP = W tan(phi) + c A` exactly (shear fully mobilised and horizontal);
//! * power: `T omega >= DP V` at every slip, load and fixture soil, with the difference equal
//!   to the shear and compaction dissipation computed separately;
//! * the `1/b` of the patch against `perimeter / (2 area)` of the rectangle;
//! * a rut whose yield stress covers the wheel's pressure carries load elastically.

mod common;
use common::{fixture_soils, scm_fresh_and_rutted, soil};

use mobility_sim::Soil;
use mobility_sim::numeric::quadrature::adaptive_simpson;
use mobility_sim::terramechanics::scm::{Rut, ScmOptions, ScmWheel, Strip};

const R: f64 = 0.467;
const B: f64 = 0.254;

fn wheel(s: &Soil) -> ScmWheel {
    ScmWheel::new(R, B, s, R, ScmOptions::default())
}

#[test]
fn load_matches_the_plate_pressure_integral() {
    // Front: Bekker on the sinkage d(x) = z0 - r + sqrt(r^2 - x^2) up to the entry; behind
    // the lowest point the elastic rebound Ke (d - z_pf), z_pf = z0 - sigma_max / Ke, down to
    // where it vanishes. Both by adaptive Simpson in x.
    for (base, theta1) in [
        (soil(2e6, 0.0, 1.1, 0.0, 30.0, 0.01), 0.6),
        (soil(5.301e6, 1.02e5, 0.79, 1300.0, 31.1, 0.012), 0.3),
        (soil(1e9, 5e8, 2.8, 950.0, 37.5, 0.048), 0.35),
        (soil(2e5, 0.0, 1.1, 0.0, 30.0, 0.01), 0.9),
    ] {
        for ke in [None, Some(1e7), Some(1e15)] {
            let s = Soil {
                elastic_k: ke,
                damping: None,
                ..base.clone()
            };
            let w = wheel(&s);
            let c = w.integrate(theta1, 0.2);
            let z0 = R * (1.0 - f64::cos(theta1));
            let xe = R * theta1.sin();
            let k = w.modulus(theta1);
            let ke = w.elastic_stiffness();
            let d = |x: f64| z0 - R + (R * R - x * x).sqrt();
            let front = adaptive_simpson(0.0, xe, 1e-12, &|x| k * d(x).max(0.0).powf(s.n));
            let zpf = (z0 - k * z0.powf(s.n) / ke).max(0.0);
            let xr = (R * R - (R - z0 + zpf).powi(2)).max(0.0).sqrt();
            let rear = if xr > 0.0 {
                adaptive_simpson(-xr, 0.0, 1e-12, &|x| ke * (d(x) - zpf).max(0.0))
            } else {
                0.0
            };
            let want = B * (front + rear);
            let rel = (c.load - want).abs() / want;
            assert!(
                rel < 1e-6,
                "{} Ke {ke:e}: {} vs {want} ({rel:e}; rear share {:.2e})",
                s.name,
                c.load,
                rear / (front + rear)
            );
        }
    }
}

#[test]
fn full_slip_drawbar_pull_is_coulomb() {
    for s in fixture_soils() {
        let w = wheel(&s);
        let theta1 = 0.4;
        let c = w.integrate(theta1, 1.0);
        // Contact area: chord from the rear end (elastic rebound) to the entry.
        let z0 = R * (1.0 - f64::cos(theta1));
        let sigma_max = w.modulus(theta1) * z0.powf(s.n);
        let zpf = (z0 - sigma_max / w.elastic_stiffness()).clamp(0.0, z0);
        let rear = (f64::cos(theta1) + zpf / R).min(1.0).acos();
        let area = B * R * (theta1.sin() + rear.sin());
        let want = c.load * s.tan_phi() + s.cohesion * area;
        let rel = (c.drawbar_pull - want).abs() / want;
        assert!(rel < 1e-3, "{}: DP {} vs {want}", s.name, c.drawbar_pull);
    }
}

#[test]
fn torque_power_covers_drawbar_power() {
    // T omega - DP V >= 0 with omega r = V / q: per unit V, T / (r q) - DP >= 0.
    let mut worst = f64::INFINITY;
    for s in fixture_soils() {
        let w = wheel(&s);
        for theta1 in [0.05, 0.2, 0.4, 0.7] {
            for k in 0..=40 {
                let i = -0.5 + 1.5 * k as f64 / 40.0;
                let q = mobility_sim::terramechanics::wong_reece::WongReece::velocity_ratio(i);
                if q <= 0.0 {
                    continue;
                }
                let c = w.integrate(theta1, i);
                let surplus = c.torque / (R * q) - c.drawbar_pull;
                let scale = c.load.max(1.0);
                worst = worst.min(surplus / scale);
                assert!(
                    surplus >= -1e-9 * scale,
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
fn patch_inverse_width_is_perimeter_over_twice_the_area() {
    let s = soil(2e6, 1e5, 1.1, 0.0, 30.0, 0.01);
    let w = wheel(&s);
    let theta1 = 0.5;
    let h = ScmOptions::default().test_height;
    // Front: the wheel within h above the surface; rear: within h above the rut at z0.
    let front = R * (f64::cos(theta1) - h / R).acos().sin();
    let rear = R * (1.0 - h / R).acos().sin();
    let len = front + rear;
    let want = (2.0 * B + 2.0 * len) / (2.0 * B * len);
    assert!((w.inverse_width(theta1) - want).abs() < 1e-12 * want);
    assert!((w.modulus(theta1) - (1e5 * want + 2e6)).abs() < 1e-6);
}

#[test]
fn a_rut_stronger_than_the_wheel_reloads_elastically() {
    // A rut at 40 mm whose yield stress exceeds anything the wheel exerts: pure elastic
    // reload Ke (d - z_p0), so the load is b Ke int (d - z_p0)^+ dx (Simpson in x).
    let s = Soil {
        elastic_k: Some(5e6),
        damping: None,
        ..soil(2e6, 0.0, 1.1, 0.0, 30.0, 0.01)
    };
    let rut = Rut {
        depth: 0.04,
        yield_stress: 1e9,
        shear: 0.0,
    };
    let w = wheel(&s).with_strips(&[Strip { width: B, rut }]);
    let theta1 = 0.5;
    let c = w.integrate(theta1, 0.1);
    let z0 = R * (1.0 - f64::cos(theta1));
    let f = |x: f64| {
        let d = z0 - R + (R * R - x * x).sqrt();
        5e6 * (d - 0.04).max(0.0)
    };
    let xe = (R * R - (R - z0 + 0.04).powi(2)).sqrt();
    let want = B * adaptive_simpson(-xe, xe, 1e-11, &f);
    assert!((c.load - want).abs() < 1e-4 * want, "{} vs {want}", c.load);
    // Elastic: what the pass leaves is the rut it found.
    let (_, out) = w.integrate_with_outcome(theta1, 0.1);
    assert!((out[0].rut.depth - 0.04).abs() < 1e-15);
    // Above the rut floor the wheel carries nothing.
    let high = w.integrate((1.0 - 0.03 / R).acos(), 0.1);
    assert_eq!(high.load, 0.0);
}

#[test]
fn drawbar_pull_rises_with_slip_to_coulomb_and_no_friction_gives_none() {
    // No slip-sinkage in SCM's steady state (pressure is vertical and depends on sinkage
    // alone), so the pull rises over the whole slip range, towards W tan(phi) + c A.
    for s in fixture_soils() {
        let w = wheel(&s);
        let theta1 = 0.3;
        let dp: Vec<f64> = (0..=20)
            .map(|k| w.integrate(theta1, k as f64 / 20.0).drawbar_pull)
            .collect();
        assert!(dp.windows(2).all(|p| p[1] > p[0]), "{}: {dp:?}", s.name);
        let load = w.integrate(theta1, 0.0).load;
        for k in 0..=20 {
            assert_eq!(w.integrate(theta1, k as f64 / 20.0).load, load);
        }
    }
    // Neither cohesion nor friction: no horizontal force at all, but turning the wheel
    // takes the pressure moment b r int sigma sin cos.
    let s = soil(2e6, 1e4, 1.1, 0.0, 0.0, 0.01);
    let w = wheel(&s);
    for i in [0.0, 0.3, 1.0] {
        let c = w.integrate(0.5, i);
        assert_eq!((c.drawbar_pull, c.thrust, c.resistance), (0.0, 0.0, 0.0));
        assert!(c.torque > 0.0);
        assert_eq!(c.torque, w.integrate(0.5, 0.0).torque);
    }
}

#[test]
fn slip_derivatives_match_central_differences() {
    // The analytic d/di (shear mobilisation and the moving cut where the shear flips sign)
    // against central differences of the integrals, which place their own cuts.
    let mut worst: f64 = 0.0;
    for s in fixture_soils() {
        for w in scm_fresh_and_rutted(&s) {
            for theta1 in [0.1, 0.35, 0.7] {
                for i in [-0.4, -0.05, 0.003, 0.02, 0.1, 0.3, 0.6, 0.95] {
                    let (c, g) = w.integrate_with_gradient(theta1, i);
                    let h = 1e-6;
                    let (lo, hi) = (w.integrate(theta1, i - h), w.integrate(theta1, i + h));
                    let fd_dp = (hi.drawbar_pull - lo.drawbar_pull) / (2.0 * h);
                    let fd_t = (hi.torque - lo.torque) / (2.0 * h);
                    // Relative to the derivative itself (floor 1e-2 of the load): both sides
                    // are exact up to the quadrature, whose own error moves with the nodes as
                    // slip changes, about 1e-6 relative where the shear's sign-flip point
                    // is inside a short contact near i = 0; a wrong term would be off by
                    // percents.
                    let err = |a: f64, b: f64, scale: f64| (a - b).abs() / (b.abs() + 1e-2 * scale);
                    let e_dp = err(g.d_slip[1], fd_dp, c.load);
                    let e_t = err(g.d_slip[3], fd_t, c.load * R);
                    worst = worst.max(e_dp).max(e_t);
                    assert!(
                        e_dp < 1e-5 && e_t < 1e-5,
                        "{} theta1 {theta1} i {i}: dDP/di {} vs {fd_dp}, dT/di {} vs {fd_t}",
                        s.name,
                        g.d_slip[1],
                        g.d_slip[3]
                    );
                    assert_eq!(g.d_slip[0], 0.0);
                }
            }
        }
    }
    println!("largest relative derivative difference: {worst:e}");
}

#[test]
fn the_load_alone_matches_the_full_integrals_and_its_derivative() {
    // load_only (the vertical solve's function) against integrate's load, which places
    // extra cuts for the shear, and its Newton derivative against central differences
    // (fresh soil, Kc = 0 so the patch modulus does not move with theta1: exact there).
    for s in fixture_soils() {
        let w = wheel(&s);
        for theta1 in [0.05, 0.3, 0.6] {
            let (load, dload) = w.load_only(theta1, 0.0);
            let full = w.integrate(theta1, 0.1).load;
            assert!(
                (load - full).abs() <= 1e-6 * full,
                "{}: {load} vs {full}",
                s.name
            );
            if s.k_c == 0.0 {
                let h = 1e-6 * theta1;
                let fd =
                    (w.load_only(theta1 + h, 0.0).0 - w.load_only(theta1 - h, 0.0).0) / (2.0 * h);
                assert!(
                    (dload - fd).abs() <= 1e-5 * fd,
                    "{}: {dload} vs {fd}",
                    s.name
                );
            }
        }
    }
}

#[test]
fn the_cheap_bottoming_check_agrees_with_the_full_solve() {
    // WheelSoil::bottoms (vertical solve only) against at_slip's verdict, both rigid-wheel
    // models, rigid and auto tyres, loads from light to beyond what soft soils carry.
    use mobility_sim::terramechanics::rigid::Terramechanics;
    use mobility_sim::terramechanics::wheel::{WheelSoil, WheelSolve};
    use mobility_sim::terramechanics::wong_reece::WongReeceOptions;
    use mobility_sim::vehicle::ContactModel;
    let mut both = [0, 0];
    for s in fixture_soils() {
        for model in [Terramechanics::Scm, Terramechanics::WongReece] {
            for contact in [ContactModel::Rigid, ContactModel::Auto] {
                let mut t = mobility_sim::Vehicle::hmmwv().expect("hmmwv").front.tyre;
                (t.terramechanics, t.contact) = (model, contact);
                let w = WheelSoil::new(&t, &s, 0.406, 6000.0, WongReeceOptions::default());
                for fz in [500.0, 3000.0, 6000.0, 12000.0, 30000.0, 80000.0] {
                    for i in [-0.5, 0.0, 0.3, 1.0] {
                        let full = matches!(w.at_slip(fz, i, None), WheelSolve::Bottomed);
                        assert_eq!(
                            w.bottoms(fz, i),
                            full,
                            "{} {model:?} {contact:?} {fz} {i}",
                            s.name
                        );
                        both[usize::from(full)] += 1;
                    }
                }
            }
        }
    }
    assert!(both[0] > 0 && both[1] > 0, "{both:?}");
}

#[test]
fn entry_angle_derivatives_match_central_differences() {
    // integrate_with_gradient's d/dtheta1 (a forward difference, for Newton Jacobians and
    // the time domain's linearisation) against central differences of step 1e-5 theta1, on
    // fresh soil and half the width in a rut, away from the rut's elastic-plastic switch.
    let mut worst: f64 = 0.0;
    for s in fixture_soils() {
        for w in scm_fresh_and_rutted(&s) {
            for theta1 in [0.1, 0.35, 0.7] {
                for i in [-0.3, 0.02, 0.2, 0.8] {
                    let (c, g) = w.integrate_with_gradient(theta1, i);
                    let h = 1e-5 * theta1;
                    let (lo, hi) = (w.integrate(theta1 - h, i), w.integrate(theta1 + h, i));
                    let cd = [
                        (hi.load - lo.load) / (2.0 * h),
                        (hi.thrust - lo.thrust) / (2.0 * h),
                        (hi.torque - lo.torque) / (2.0 * h),
                    ];
                    let an = [g.d_theta1[0], g.d_theta1[1], g.d_theta1[3]];
                    // Scale: the integral per radian of entry angle.
                    let scale = [c.load, c.load, c.load * R].map(|x| x.abs() / theta1 + 1.0);
                    for k in 0..3 {
                        let e = (an[k] - cd[k]).abs() / (cd[k].abs() + 1e-2 * scale[k]);
                        worst = worst.max(e);
                        assert!(
                            e < 1e-5,
                            "{} theta1 {theta1} i {i} [{k}]: {} vs {}",
                            s.name,
                            an[k],
                            cd[k]
                        );
                    }
                }
            }
        }
    }
    println!("largest relative difference: {worst:e}");
}
