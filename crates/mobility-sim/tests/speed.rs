//! Maximum attainable speed (Fig. 4.7): the time-domain run from rest and the quasi-static
//! solve agree over the Table 4.2 domain, speed falls as slope rises, the HMMWV's
//! gradeability on firm ground matches its published figure, and the model stays finite and
//! non-negative at the corners of the domain.

use mobility_sim::inputs::sweep_rows;
use mobility_sim::simulator::SpeedReport;
use mobility_sim::speed::time_domain::TimeDomainOptions;
use mobility_sim::speed::{Immobility, SpeedProblem, quasi_static};
use mobility_sim::terramechanics::wong_reece::WongReeceOptions;
use mobility_sim::{MaxSpeedSimulator, SimError, Simulator, Soil, SpeedMethod, Vehicle};

fn fixture_soil(name: &str) -> Soil {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../fixtures/soils/{name}.ron"));
    Soil::from_ron_file(p).expect("soil fixture")
}

/// The HMMWV with Wong-Reece rigid parts and the lossless driveline it had when the
/// regressions below were found on it (the knife-edge points are knife edges of that vehicle).
fn wong_reece_hmmwv() -> Vehicle {
    let mut v = Vehicle::hmmwv().expect("fixture");
    v.front.tyre.terramechanics = mobility_sim::terramechanics::rigid::Terramechanics::WongReece;
    v.rear.tyre.terramechanics = mobility_sim::terramechanics::rigid::Terramechanics::WongReece;
    v.driveline.efficiency = 1.0;
    v
}

fn simulators(v: Vehicle) -> (MaxSpeedSimulator, MaxSpeedSimulator) {
    let qs = MaxSpeedSimulator::new(v, SpeedMethod::QuasiStatic).expect("simulator");
    let td = qs.with_method(SpeedMethod::TimeDomain(TimeDomainOptions::default()));
    (qs, td)
}

#[test]
fn time_domain_agrees_with_quasi_static_over_200_lhs_samples() {
    let (qs, td) = simulators(Vehicle::hmmwv().expect("fixture"));
    let xs = sweep_rows(200, 4_2);
    let flat = xs.concat();
    let a = qs.eval_batch(&flat).expect("quasi-static");
    let b = td.eval_batch(&flat).expect("time domain");
    assert_eq!((a.len(), b.len()), (200, 200));
    let (mut max_rel, mut immobile, mut mobile) = (0.0f64, 0, 0);
    for (k, x) in xs.iter().enumerate() {
        let (vq, vt) = (a[k], b[k]);
        assert!(
            vq.is_finite() && vt.is_finite() && vq >= 0.0 && vt >= 0.0,
            "{x:?}: {vq} {vt}"
        );
        if vq == 0.0 || vt == 0.0 {
            // Immobile: both must say so.
            assert!(
                vq == 0.0 && vt == 0.0,
                "{x:?}: quasi-static {vq}, time domain {vt}"
            );
            immobile += 1;
            continue;
        }
        let rel = (vq - vt).abs() / vq.max(vt);
        assert!(
            rel <= 0.02,
            "{x:?}: quasi-static {vq}, time domain {vt} ({rel:.4})"
        );
        max_rel = max_rel.max(rel);
        mobile += 1;
    }
    println!(
        "200 LHS samples: {mobile} mobile, {immobile} immobile ({:.1} %), max relative difference {max_rel:.2e}",
        100.0 * immobile as f64 / 200.0
    );
    assert!(
        mobile >= 20,
        "too few mobile samples to mean anything: {mobile}"
    );
}

#[test]
fn time_domain_runs_converge_and_do_not_depend_on_the_step() {
    let v = Vehicle::hmmwv().expect("fixture");
    let qs = MaxSpeedSimulator::new(v, SpeedMethod::QuasiStatic).expect("simulator");
    let fine = qs.with_method(SpeedMethod::TimeDomain(TimeDomainOptions {
        dt: 0.01,
        ..TimeDomainOptions::default()
    }));
    let coarse = qs.with_method(SpeedMethod::TimeDomain(TimeDomainOptions::default()));
    for (slope, soil) in [
        (0.0, "lete_sand"),
        (12.0, "lete_sand"),
        (5.0, "table_4_3_soil_1"),
        (3.0, "hmmwv_demo"),
    ] {
        let s = fixture_soil(soil);
        let (SpeedReport::TimeDomain(a), SpeedReport::TimeDomain(b)) = (
            fine.run(slope, &s).expect("fine"),
            coarse.run(slope, &s).expect("coarse"),
        ) else {
            panic!("time-domain reports expected")
        };
        assert!(
            a.converged && b.converged,
            "{soil} {slope}: {} {}",
            a.time,
            b.time
        );
        assert!(
            a.speed > 0.0 && (a.speed - b.speed).abs() <= 1e-3 * a.speed,
            "{soil} {slope}: {} vs {}",
            a.speed,
            b.speed
        );
    }
}

#[test]
fn speed_falls_as_slope_rises_for_every_table_4_3_soil() {
    let (qs, _) = simulators(Vehicle::hmmwv().expect("fixture"));
    for id in 1..=6 {
        let s = fixture_soil(&format!("table_4_3_soil_{id}"));
        let mut last = f64::INFINITY;
        for k in 0..=90 {
            let slope = 0.5 * k as f64;
            let v = qs.run(slope, &s).expect("runs").speed();
            assert!(
                v <= last * (1.0 + 1e-9),
                "soil {id}: {v} at {slope} deg after {last}"
            );
            last = v;
        }
        // At its own (mean) slope, soil ID 1 (39 deg, phi 37.5 deg) is immobile, as
        // PHYSICS-NOTES §9 check 2 expects.
        if id == 1 {
            assert_eq!(last, 0.0);
            assert_eq!(qs.run(39.0, &s).expect("runs").speed(), 0.0);
        }
    }
    // On level firm soil the HMMWV reaches the governed top speed of about 18-20 m/s
    // (PHYSICS-NOTES §6 "flat firm ground ~ 20 m/s").
    let v = qs
        .run(0.0, &fixture_soil("firm_ground"))
        .expect("runs")
        .speed();
    assert!((17.0..=21.0).contains(&v), "{v}");
}

/// Largest slope (deg) with a positive speed, by bisection.
fn gradeability(sim: &MaxSpeedSimulator, soil: &Soil) -> f64 {
    let (mut lo, mut hi) = (0.0, 60.0);
    for _ in 0..30 {
        let m = 0.5 * (lo + hi);
        if sim.run(m, soil).expect("runs").speed() > 0.0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    lo
}

#[test]
fn hmmwv_gradeability_on_firm_ground_matches_the_published_figure() {
    // Published: 60 % grade (HMMWV operator's manual TM 9-2320-280-10, "gradability 60 %";
    // military-today.com/trucks/hmmwv.htm). On firm ground with the friction of Chrono's rigid
    // HMMWV tyre (mu 0.9, fixtures/soils/firm_ground.ron) the model must climb 60 +- 10 %.
    let (qs, td) = simulators(Vehicle::hmmwv().expect("fixture"));
    let firm = fixture_soil("firm_ground");
    let deg = gradeability(&qs, &firm);
    let grade = 100.0 * deg.to_radians().tan();
    println!("HMMWV gradeability on firm ground: {deg:.2} deg = {grade:.1} %");
    assert!((50.0..=70.0).contains(&grade), "{grade} %");
    // The time-domain run agrees just below and above the limit.
    assert!(td.run(deg - 0.5, &firm).expect("runs").speed() > 0.0);
    assert_eq!(td.run(deg + 0.5, &firm).expect("runs").speed(), 0.0);
    // Softer soils climb less: LETE sand below firm ground, the Chrono demo soil far below.
    let lete = gradeability(&qs, &fixture_soil("lete_sand"));
    let demo = gradeability(&qs, &fixture_soil("hmmwv_demo"));
    assert!(demo < lete && lete < deg, "{demo} {lete} {deg}");
}

#[test]
fn immobility_reasons() {
    let v = Vehicle::hmmwv().expect("fixture");
    let (qs, td) = simulators(v.clone());
    // Mush: bottoms out.
    let mush = Soil::from_inputs(&[1.0, 1.0, 2.0, 0.0, 25.0, 0.02], 1).expect("valid");
    for sim in [&qs, &td] {
        let r = sim.run(0.0, &mush).expect("runs");
        assert_eq!(
            (r.speed(), r.immobility()),
            (0.0, Some(Immobility::Bottomed))
        );
    }
    // Steeper than the backward tip-over angle atan(b'/h) = atan(1.738/0.70) = 68 deg.
    let firm = fixture_soil("firm_ground");
    for sim in [&qs, &td] {
        let r = sim.run(70.0, &firm).expect("runs");
        assert_eq!(
            (r.speed(), r.immobility()),
            (0.0, Some(Immobility::TipOver))
        );
    }
    // Frictionless, cohesionless: no breakaway.
    let ice = Soil::from_inputs(&[1e9, 0.0, 1.0, 0.0, 0.0, 0.01], 1).expect("valid");
    for sim in [&qs, &td] {
        let r = sim.run(0.0, &ice).expect("runs");
        assert_eq!(
            (r.speed(), r.immobility()),
            (0.0, Some(Immobility::NoBreakaway))
        );
    }
    // Bad inputs are errors naming the input, not panics.
    let e = qs
        .eval(&[10.0, 1e6, 1e6, 1.0, 100.0, f64::NAN, 0.01])
        .expect_err("NaN phi");
    assert!(e.to_string().contains("friction_angle"), "{e}");
    let e = qs
        .eval(&[-1.0, 1e6, 1e6, 1.0, 100.0, 30.0, 0.01])
        .expect_err("negative slope");
    assert!(e.to_string().contains("slope_deg"), "{e}");
    assert!(qs.eval(&[1.0, 2.0]).is_err());
}

#[test]
fn finite_and_non_negative_at_every_corner_of_the_domain() {
    let (qs, td) = simulators(Vehicle::hmmwv().expect("fixture"));
    let schema = mobility_sim::inputs::table_4_2();
    let corners: Vec<Vec<f64>> = (0..128u32)
        .map(|m| {
            (0..7)
                .map(|d| {
                    if m & (1 << d) != 0 {
                        schema.inputs[d].upper
                    } else {
                        schema.inputs[d].lower
                    }
                })
                .collect()
        })
        .collect();
    for sim in [&qs, &td] {
        let ys = sim
            .eval_batch(&corners.concat())
            .expect("every corner evaluates");
        assert_eq!(ys.len(), corners.len());
        for (x, y) in corners.iter().zip(&ys) {
            assert!(y.is_finite() && *y >= 0.0 && *y < 30.0, "{x:?}: {y:?}");
        }
    }
}

#[test]
fn batch_evaluation_is_deterministic() {
    let (qs, _) = simulators(Vehicle::hmmwv().expect("fixture"));
    let xs = sweep_rows(64, 7);
    let flat = xs.concat();
    let batch = qs.eval_batch(&flat).expect("batch");
    // Flat row-major outputs: one speed per row, bit-identical to the serial loop.
    let serial: Vec<f64> = xs
        .iter()
        .flat_map(|x| qs.eval(x).expect("serial"))
        .collect();
    assert_eq!(batch.len(), 64);
    assert_eq!(
        batch.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        serial.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    // The reports behind the batch agree with it row by row.
    let reports = qs.run_batch(&flat).expect("reports");
    assert_eq!(
        reports.iter().map(SpeedReport::speed).collect::<Vec<_>>(),
        batch
    );
    // An empty batch is empty; a ragged one is an input-length error.
    assert_eq!(qs.eval_batch(&[]).expect("empty"), Vec::<f64>::new());
    assert!(matches!(
        qs.eval_batch(&flat[..10]),
        Err(SimError::InputLength {
            expected: 7,
            got: 3,
            ..
        })
    ));
    assert!(matches!(
        qs.run_batch(&flat[..8]),
        Err(SimError::InputLength { got: 1, .. })
    ));
    assert_eq!(qs.n_inputs(), 7);
    assert_eq!(qs.n_outputs(), 1);
    assert_eq!(qs.input_names()[5], "friction_angle");
}

/// The default HMMWV (envelope shifts) and the Chrono-equivalent one (Chrono's shift
/// schedule: the fast path may be solved in the schedule's gear).
#[test]
fn joint_newton_fast_path_matches_the_bracketed_solver() {
    let chrono = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/vehicles/hmmwv_chrono.ron");
    for v in [
        Vehicle::hmmwv().expect("fixture"),
        Vehicle::from_ron_file(chrono).expect("fixture"),
    ] {
        let pt = mobility_sim::powertrain::Powertrain::new(&v).expect("powertrain");
        let mut compared = 0;
        for x in sweep_rows(120, 11) {
            let soil = Soil::from_inputs(&x[1..], 1).expect("valid");
            let p = SpeedProblem::new(&v, &pt, &soil, x[0], WongReeceOptions::default())
                .expect("problem");
            let fast = quasi_static::solve_with(&p, true).expect("fast");
            let slow = quasi_static::solve_with(&p, false).expect("slow");
            assert_eq!(fast.immobility, slow.immobility, "{x:?}");
            assert_eq!(fast.gear, slow.gear, "{}: {x:?}", v.name);
            assert!(
                (fast.speed - slow.speed).abs() <= 1e-6 * fast.speed.max(1e-3),
                "{}: {x:?}: {} vs {}",
                v.name,
                fast.speed,
                slow.speed
            );
            compared += usize::from(fast.speed > 0.0);
        }
        assert!(compared >= 10, "{compared}");
    }
}

#[test]
fn gator_rear_drive_direct_coupling_agrees_too() {
    let (qs, td) = simulators(Vehicle::gator().expect("fixture"));
    let mut mobile = 0;
    for x in sweep_rows(60, 5) {
        let (a, b) = (qs.eval(&x).expect("qs")[0], td.eval(&x).expect("td")[0]);
        if a == 0.0 || b == 0.0 {
            assert!(a == 0.0 && b == 0.0, "{x:?}: {a} {b}");
            continue;
        }
        assert!((a - b).abs() <= 0.02 * a, "{x:?}: {a} {b}");
        mobile += 1;
    }
    assert!(mobile >= 5, "{mobile}");
    // Lighter and slower than the HMMWV: governed top speed about 8 m/s (ratio 0.07).
    let v = qs
        .run(0.0, &fixture_soil("firm_ground"))
        .expect("runs")
        .speed();
    assert!((6.0..=9.5).contains(&v), "{v}");
}

/// Regression (issue #9, item 3): a Table 4.2 point (soft soil, `n < 1`) where the
/// quasi-static solver used to fail with "no convergence on torque in [0, 2.8e-21]" (then
/// reported it as immobile) while the time-domain run reaches 5.31 m/s. A warm-started torque
/// inversion stepped onto a braking slip where the wheel bottoms out and reported the torque
/// unreachable; the traction balance shrank its bracket to zero. Now quasi-static and time
/// domain agree within 2 %, on the joint Newton path, the bracketed path alone and batched.
#[test]
fn soft_soil_point_that_failed_the_traction_balance_agrees_with_the_time_domain() {
    // Wong-Reece wheels: the braking-slip bottoming of this regression is its slip-sinkage.
    let (qs, td) = simulators(wong_reece_hmmwv());
    let x = [
        4.480219588581306,
        32236.479210930018,
        102835.93102777061,
        0.8656939535059038,
        315.45675640872537,
        31.024586054394852,
        0.009582367065618977,
    ];
    let r = qs.run_inputs(&x).expect("a result, not an error");
    let t = td.run_inputs(&x).expect("time domain");
    let (vq, vt) = (r.speed(), t.speed());
    assert_eq!((r.immobility(), t.immobility()), (None, None));
    assert!((vt - 5.31).abs() < 0.01, "time domain {vt}");
    assert!(
        (vq - vt).abs() <= 0.02 * vt,
        "quasi-static {vq}, time domain {vt}"
    );
    let SpeedReport::QuasiStatic(s) = &r else {
        panic!("quasi-static report expected")
    };
    assert!(s.wheels.is_some() && s.wheel_torque > 0.0, "{s:?}");
    // The same through the simulator interface, single and batched, and with the bracketed
    // solver alone (no joint Newton fast path).
    assert_eq!(qs.eval(&x).expect("eval"), vec![vq]);
    let mut two = x.to_vec();
    two.extend_from_slice(&[10.0, 5.301e6, 1.02e5, 0.79, 1300.0, 31.1, 0.012]);
    let ys = qs.eval_batch(&two).expect("batch");
    assert_eq!(ys[0], vq);
    assert!(ys[1] > 5.0, "LETE sand at 10 deg is drivable: {}", ys[1]);
    let v = wong_reece_hmmwv();
    let pt = mobility_sim::powertrain::Powertrain::new(&v).expect("powertrain");
    let soil = Soil::from_inputs(&x[1..], 1).expect("valid");
    let p = SpeedProblem::new(&v, &pt, &soil, x[0], WongReeceOptions::default()).expect("problem");
    let slow = quasi_static::solve_with(&p, false).expect("slow path");
    assert_eq!(slow.immobility, None);
    assert!(
        (slow.speed - vq).abs() <= 1e-6 * vq,
        "bracketed {} vs {vq}",
        slow.speed
    );
}

/// Regression (issue #9, item 3): two Table 4.2 points where the weakest driven wheel's
/// torque-slip curve is flat to 0.1 % and peaks at zero slip. The quasi-static launch used
/// to hold exactly the peak torque and report 5.61 and 4.81 m/s while the time-domain run
/// spun the front wheels up and stayed at rest. With the launch torque reserve and the
/// launch checked under its own load transfer, the first launches in both solvers (the
/// steady state is engine-limited, below the held torque, so the speed is unchanged) and the
/// second, whose surplus exists only within 0.03 % of the peak torque, is immobile in both.
#[test]
fn knife_edge_launches_agree_between_the_solvers() {
    // Wong-Reece wheels: the interior torque peaks of this regression are its slip-sinkage.
    let (qs, td) = simulators(wong_reece_hmmwv());
    let mobile = [
        5.787297922528607,
        2047486.4002638075,
        74.36052736298656,
        1.5872982191621938,
        660.2438124843532,
        33.07667748830922,
        0.0043478344916212785,
    ];
    let stuck = [
        8.967278456475126,
        87743.61365354511,
        172400.22346124088,
        1.1081360781070688,
        171.30576268874128,
        35.845362831944406,
        0.005263358800271397,
    ];
    let (vq, vt) = (
        qs.eval(&mobile).expect("qs")[0],
        td.eval(&mobile).expect("td")[0],
    );
    assert!((vq - 5.6087).abs() < 1e-3, "quasi-static {vq}");
    assert!(
        (vq - vt).abs() <= 1e-3 * vq,
        "quasi-static {vq}, time domain {vt}"
    );
    let v = wong_reece_hmmwv();
    let pt = mobility_sim::powertrain::Powertrain::new(&v).expect("powertrain");
    let soil = Soil::from_inputs(&mobile[1..], 1).expect("valid");
    let p =
        SpeedProblem::new(&v, &pt, &soil, mobile[0], WongReeceOptions::default()).expect("problem");
    let l = quasi_static::launch(&p).expect("launches");
    assert!(l.limited);
    // The held torque sits at least the reserve below the peak torque of the front wheel at
    // rest (the largest torque of a slip scan up to 0.3: the curve dips after it and rises
    // again, to 1592 N m at full slip), on the rising branch.
    let loads = p.wheel_loads(0.0, 0.0);
    let peak = (-30..=30)
        .filter_map(
            |j| match p.wheels[0].at_slip(loads[0], f64::from(j) * 0.01, None) {
                mobility_sim::terramechanics::wheel::WheelSolve::State(s) => Some(s.torque),
                _ => None,
            },
        )
        .fold(f64::MIN, f64::max);
    assert!((1547.0..1549.0).contains(&peak), "{peak}");
    let reserve = 1.0 - l.t_cap / peak;
    assert!((0.02..0.03).contains(&reserve), "{} vs {peak}", l.t_cap);
    assert!(l.states[0].dtorque_dslip > 1000.0, "{:?}", l.states[0]);
    let rq = qs.run_inputs(&stuck).expect("qs");
    let rt = td.run_inputs(&stuck).expect("td");
    assert_eq!(
        (rq.speed(), rq.immobility(), rt.speed(), rt.immobility()),
        (
            0.0,
            Some(Immobility::NoBreakaway),
            0.0,
            Some(Immobility::NoBreakaway)
        )
    );
}

/// Regression: with the SCM wheel (`fixtures/vehicles/hmmwv_chrono.ron`) the sinkage does
/// not depend on slip, so a wheel loaded beyond what the soil carries at the ground clearance
/// bottoms at every slip. At this Table 4.2 point (20.6 deg, a soft `n = 1.9` soil) the rear
/// wheels do so under the slope's load transfer (6266 N against about 6200 N at the
/// clearance), and the quasi-static traction balance reported "no reachable driven-wheel
/// torque in [0, 3e-21]" as a solver failure. It is a verdict: both solvers say bottomed.
#[test]
fn a_wheel_bottomed_at_every_slip_is_an_immobility_not_a_solver_failure() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/vehicles/hmmwv_chrono.ron");
    let (qs, td) = simulators(Vehicle::from_ron_file(path).expect("chrono-equivalent HMMWV"));
    let x = [
        20.64277313419192,
        42013.41905276108,
        74746.39678719518,
        1.895919070670975,
        307.76905538130933,
        36.423529073617054,
        0.02451817210223619,
    ];
    let r = qs.run_inputs(&x).expect("a verdict, not an error");
    let t = td.run_inputs(&x).expect("time domain");
    assert_eq!(r.immobility(), Some(Immobility::Bottomed));
    assert_eq!(t.immobility(), Some(Immobility::Bottomed));
}

/// SCM regression: soils whose static wheel load is just below what they carry at the ground
/// clearance. Row 1856 of the 10^4-point LHS (seed 9) carries its static loads, but the
/// launch's load transfer bottoms the rear wheels: the time-domain run digs in, and the
/// quasi-static launch now finds the same from the fixed point of its acceleration
/// (`a* = Phi(a*) / m`, the front's full-slip torque falling as it unloads). Row 45 would
/// bottom at the rest surplus `Phi(0) / m` (4.1 m/s^2) but not at the fixed point (the
/// time-domain run peaks at 2.7 m/s^2): both solvers drive on at the same speed.
#[test]
fn a_launch_that_digs_in_under_its_own_load_transfer_does_so_in_both_solvers() {
    let v = Vehicle::hmmwv().expect("fixture");
    let (qs, td) = simulators(v.clone());
    let digs_in = [
        13.636992419974527,
        333.7669800082988,
        87369.1294254173,
        1.9591581110017002,
        548.0777813852851,
        35.21334397839071,
        0.00525464163024499,
    ];
    let pt = mobility_sim::powertrain::Powertrain::new(&v).expect("powertrain");
    let soil = Soil::from_inputs(&digs_in[1..], 1).expect("valid");
    let p = SpeedProblem::new(&v, &pt, &soil, digs_in[0], WongReeceOptions::default())
        .expect("problem");
    let loads0 = p.wheel_loads(0.0, 0.0);
    for (w, load) in p.wheels.iter().zip(loads0) {
        assert!(matches!(
            w.at_slip(load, 0.0, None),
            mobility_sim::terramechanics::wheel::WheelSolve::State(_)
        ));
    }
    let (r, t) = (
        qs.run_inputs(&digs_in).expect("qs"),
        td.run_inputs(&digs_in).expect("td"),
    );
    assert_eq!(r.immobility(), Some(Immobility::Bottomed));
    assert_eq!(t.immobility(), Some(Immobility::Bottomed));
    let drives_on = [
        8.151420664783446,
        2.5654535340073275,
        31440.629171259283,
        0.8940987893609309,
        581.5436664932957,
        32.209216141483346,
        0.010527410967284555,
    ];
    let (vq, vt) = (
        qs.run_inputs(&drives_on).expect("qs").speed(),
        td.run_inputs(&drives_on).expect("td").speed(),
    );
    assert!(vq > 3.0 && (vq - vt).abs() <= 0.02 * vq, "{vq} vs {vt}");
}
