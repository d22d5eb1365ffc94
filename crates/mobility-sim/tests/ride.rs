//! Vertical ride dynamics (Fig. 2.2, Sec. 2.1.1.2): static deflections on flat ground, the
//! steady response to a sinusoidal road against the linear 7-DOF frequency response, free
//! decay against the linear model's heave damping ratio, energy in drop tests, path
//! following on a line and an arc, full-throttle driving, and bad input.

mod common;
use common::geo;

use mobility_sim::ride::linear::modal_parameters;
use mobility_sim::ride::{
    Complex, CorneringLimit, Drive, LinearRide, Path, PurePursuit, RideOptions, RideParams,
    RideSim, TyreContact, cornering_profile, simulate_ride,
};
use mobility_sim::{SimError, Vehicle};
use terrain_field::Grid;

const G: f64 = 9.80665;

fn flat(xll: f64, yll: f64, w: f64, h: f64) -> Grid<f64> {
    let cs = 0.5;
    Grid::filled((w / cs) as usize, (h / cs) as usize, geo(xll, yll, cs), 0.0).expect("grid")
}

fn standing() -> RideOptions {
    RideOptions::new(Drive::FixedThrottle(0.0))
}

fn cruise(v: f64) -> RideOptions {
    let mut o = RideOptions::new(Drive::SpeedProfile {
        profile: vec![(0.0, v)],
        kp: 1.0,
        ki: 0.2,
    });
    o.initial_speed = v;
    o
}

/// The HMMWV with linear (mean) dampers, so the linear model is its exact linearisation.
fn hmmwv_symmetric_dampers() -> Vehicle {
    let mut v = Vehicle::hmmwv().expect("fixture");
    for axle in [&mut v.front, &mut v.rear] {
        let s = &mut axle.suspension;
        let c = 0.5 * (s.damping_compression + s.damping_rebound);
        s.damping_compression = c;
        s.damping_rebound = c;
    }
    v
}

fn run_sim(sim: &mut RideSim<'_>, mut f: impl FnMut(&RideSim<'_>)) {
    while !sim.finished() {
        sim.step().expect("step");
        f(sim);
    }
}

#[test]
fn static_deflections_equal_weight_over_stiffness() {
    let v = Vehicle::hmmwv().expect("fixture");
    let map = flat(-10.0, -10.0, 30.0, 20.0);
    let path = Path::new(&[[0.0, 0.0], [10.0, 0.0]]).expect("path");
    let mut o = standing();
    o.initial_heave_offset = 0.03;
    o.t_end = 30.0;
    let mut sim = RideSim::new(&v, &map, &path, o).expect("sim");
    run_sim(&mut sim, |_| {});
    let model = sim.model();
    let s = *sim.state();
    let a = model.accelerations(&s, &sim.ground(), &[0.0; 4], [0.0, 0.0]);
    // Independent static loads: sprung weight by the lever rule, halves left/right.
    let l = v.wheelbase;
    let ms = v.mass - 2.0 * (v.front.unsprung_mass + v.rear.unsprung_mass);
    let front = 0.5 * ms * G * v.cog_to_rear_axle() / l;
    let rear = 0.5 * ms * G * v.cog_to_front_axle / l;
    let loads = [front, front, rear, rear];
    let axles = [&v.front, &v.front, &v.rear, &v.rear];
    let susp = model.suspension_compression(&s);
    let tyre = model.tyre_deflection(&s, &sim.ground());
    let mut worst: f64 = 0.0;
    for i in 0..4 {
        let ds = loads[i] / axles[i].suspension.wheel_rate;
        let dt = (loads[i] + axles[i].unsprung_mass * G) / axles[i].tyre.vertical_stiffness;
        worst = worst
            .max(((susp[i] - ds) / ds).abs())
            .max(((tyre[i] - dt) / dt).abs());
    }
    let total: f64 = a.tyre_force.iter().sum();
    eprintln!(
        "static: worst relative deflection error {worst:.2e}, |z''| {:.2e}, sum Ft / mg - 1 = {:.2e}",
        a.z.abs(),
        total / (v.mass * G) - 1.0
    );
    assert!(worst < 1e-6, "deflection error {worst:e}");
    assert!(a.z.abs() < 1e-6 && a.theta.abs() < 1e-6 && a.phi.abs() < 1e-6);
    assert!((total / (v.mass * G) - 1.0).abs() < 1e-9);
}

/// Least-squares amplitude of `y ~ a cos(k x) + b sin(k x) + c`.
fn fit_amplitude(xs: &[f64], ys: &[f64], k: f64) -> f64 {
    let mut a = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for (&x, &y) in xs.iter().zip(ys) {
        let f = [(k * x).cos(), (k * x).sin(), 1.0];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += f[i] * f[j];
            }
            r[i] += f[i] * y;
        }
    }
    // Cramer's rule on the 3x3 normal equations.
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let col = |j: usize| {
        let mut m = a;
        for i in 0..3 {
            m[i][j] = r[i];
        }
        det(m) / d
    };
    col(0).hypot(col(1))
}

#[test]
fn sinusoidal_road_matches_linear_frequency_response() {
    let v = hmmwv_symmetric_dampers();
    let lin = LinearRide::new(&RideParams::from_vehicle(&v).expect("params"));
    let (amp, speed, cs) = (0.005, 10.0, 0.025);
    // Body heave (1.0 Hz), pitch (2.2 Hz; not 6 m = 1.7 Hz, where front and rear inputs are
    // 200 deg apart and the heave response nearly cancels) and near wheel hop (8 Hz). At 8 Hz
    // the error is the integrator's, first order in dt: 1.04 % at 1e-3 s, 0.52 % at 5e-4,
    // 0.26 % at 2.5e-4.
    for wavelength in [10.0, 4.5, 1.25] {
        let k = 2.0 * std::f64::consts::TAU / (2.0 * wavelength);
        let (x0, y0) = (-10.0, -2.0);
        let map = Grid::from_fn(6000, 160, geo(x0, y0, cs), |c, _| {
            amp * (k * (x0 + (c as f64 + 0.5) * cs)).sin()
        })
        .expect("grid");
        let path = Path::new(&[[0.0, 0.0], [140.0, 0.0]]).expect("path");
        let mut o = cruise(speed);
        o.t_end = 12.0;
        // The linear model's road input is the height under the wheel centre.
        o.contact = TyreContact::Point;
        let rec = simulate_ride(&v, &map, &path, o).expect("ride");
        let steady: Vec<_> = rec.iter().filter(|r| r.t > 5.0).collect();
        let xs: Vec<f64> = steady.iter().map(|r| r.x).collect();
        let ys: Vec<f64> = steady.iter().map(|r| r.vertical_acceleration).collect();
        let measured = fit_amplitude(&xs, &ys, k);
        // The vehicle sees the bilinear interpolant of the sampled sine, whose fundamental
        // has amplitude A sinc^2(k h / 2).
        let sinc = (0.5 * k * cs).sin() / (0.5 * k * cs);
        let a_eff = amp * sinc * sinc;
        let p = RideParams::from_vehicle(&v).expect("params");
        let u: [Complex; 4] = std::array::from_fn(|i| Complex::polar(a_eff, k * p.corners[i].x));
        let expected = lin.heave_acceleration(k * speed, &u).expect("solve").abs();
        let err = (measured - expected).abs() / expected;
        let max_lat = rec
            .iter()
            .map(|r| r.lateral_error.abs())
            .fold(0.0, f64::max);
        eprintln!(
            "frequency response: wavelength {wavelength} m ({:.2} Hz): measured {measured:.4} m/s^2, linear {expected:.4} m/s^2, error {:.3} %, lateral {max_lat:.1e} m",
            k * speed / std::f64::consts::TAU,
            100.0 * err
        );
        assert!(err < 0.02, "wavelength {wavelength}: error {err}");
    }
}

/// A HMMWV made symmetric front/rear (CoG mid-wheelbase, rear corner = front corner), so
/// that heave decouples from pitch and roll.
fn symmetric_hmmwv() -> Vehicle {
    let mut v = hmmwv_symmetric_dampers();
    v.cog_to_front_axle = 0.5 * v.wheelbase;
    v.rear = v.front.clone();
    v
}

#[test]
fn free_decay_matches_heave_damping_ratio() {
    let v = symmetric_hmmwv();
    let p = RideParams::from_vehicle(&v).expect("params");
    let c = &p.corners[0];
    // Quarter-car estimate as the starting guess; the root is the full linear model's.
    let mq = 0.25 * p.sprung_mass;
    let keq = c.spring_rate * c.tyre_stiffness / (c.spring_rate + c.tyre_stiffness);
    let w0 = (keq / mq).sqrt();
    let z0 = c.damping_compression / (2.0 * (c.spring_rate * mq).sqrt());
    let guess = Complex::new(-z0 * w0, w0 * (1.0 - z0 * z0).sqrt());
    let lambda = LinearRide::new(&p).mode_near(guess).expect("heave mode");
    let (wn, zeta) = modal_parameters(lambda);

    let map = flat(-10.0, -10.0, 30.0, 20.0);
    let path = Path::new(&[[0.0, 0.0], [10.0, 0.0]]).expect("path");
    let mut o = standing();
    o.initial_heave_offset = 0.03;
    o.t_end = 4.0;
    let mut sim = RideSim::new(&v, &map, &path, o).expect("sim");
    let z_eq = sim.model().static_state(&sim.ground(), 0.0, 0.0).z;
    let mut extrema = Vec::new();
    let mut last_vz = 0.0;
    run_sim(&mut sim, |s| {
        let st = s.state();
        if st.vz * last_vz < 0.0 {
            extrema.push(((st.z - z_eq).abs(), s.time()));
        }
        last_vz = st.vz;
    });
    // Half-cycle decrements ln(|x_n| / |x_n+1|) = pi zeta / sqrt(1 - zeta^2); skip the
    // first extremum (wheel hop still ringing).
    let d: Vec<f64> = extrema
        .windows(2)
        .skip(1)
        .take(3)
        .map(|w| (w[0].0 / w[1].0).ln())
        .collect();
    let delta = d.iter().sum::<f64>() / d.len() as f64;
    let zeta_meas = delta / (std::f64::consts::PI.powi(2) + delta * delta).sqrt();
    let period = 2.0 * (extrema[3].1 - extrema[2].1);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let err = (zeta_meas - zeta).abs() / zeta;
    eprintln!(
        "free decay: linear heave mode {:.3} Hz zeta {zeta:.4}; log decrement gives zeta {zeta_meas:.4} ({:.2} %), damped period {period:.4} s vs {:.4} s; decrements {d:?}",
        wn / std::f64::consts::TAU,
        100.0 * err,
        std::f64::consts::TAU / wd
    );
    assert!(err < 0.03, "zeta {zeta_meas} vs {zeta}");
    assert!((period * wd / std::f64::consts::TAU - 1.0).abs() < 0.01);
}

fn undamped(mut v: Vehicle) -> Vehicle {
    for axle in [&mut v.front, &mut v.rear] {
        axle.suspension.damping_compression = 0.0;
        axle.suspension.damping_rebound = 0.0;
        axle.tyre.vertical_damping = 0.0;
    }
    v
}

fn drop_energies(v: &Vehicle, lift: f64, t_end: f64) -> (Vec<f64>, usize) {
    let map = flat(-10.0, -10.0, 30.0, 20.0);
    let path = Path::new(&[[0.0, 0.0], [10.0, 0.0]]).expect("path");
    let mut o = standing();
    o.initial_lift = lift;
    o.t_end = t_end;
    let mut sim = RideSim::new(v, &map, &path, o).expect("sim");
    let mut e = vec![sim.vertical_energy()];
    let mut airborne = 0;
    run_sim(&mut sim, |s| {
        e.push(s.vertical_energy());
        let a = s
            .model()
            .accelerations(s.state(), &s.ground(), &[0.0; 4], [0.0; 2]);
        airborne += usize::from(a.tyre_force.iter().all(|&f| f == 0.0));
    });
    (e, airborne)
}

#[test]
fn drop_test_energy_never_increases() {
    let v = Vehicle::hmmwv().expect("fixture");
    let (e, airborne) = drop_energies(&v, 0.15, 5.0);
    let e_end = e[e.len() - 1];
    let lost = e[0] - e_end;
    let mut run_min = e[0];
    let mut worst_rise: f64 = 0.0;
    for &x in &e[1..] {
        worst_rise = worst_rise.max(x - run_min);
        run_min = run_min.min(x);
    }
    eprintln!(
        "drop test: {airborne} airborne steps, energy lost {lost:.1} J, worst rise above the running minimum {worst_rise:.3e} J ({:.2e} of the loss)",
        worst_rise / lost
    );
    assert!(airborne > 100, "the drop must start airborne");
    assert!(lost > 0.0);
    assert!(worst_rise <= 1e-3 * lost, "energy rose by {worst_rise} J");
}

#[test]
fn undamped_energy_is_conserved_within_a_bound() {
    let v = undamped(Vehicle::hmmwv().expect("fixture"));
    let (e, _) = drop_energies(&v, 0.05, 10.0);
    let e0 = e[0];
    let static_e = {
        let map = flat(-10.0, -10.0, 30.0, 20.0);
        let path = Path::new(&[[0.0, 0.0], [10.0, 0.0]]).expect("path");
        let sim = RideSim::new(&v, &map, &path, standing()).expect("sim");
        sim.vertical_energy()
    };
    let scale = e0 - static_e;
    let dev = e.iter().map(|x| (x - e0).abs()).fold(0.0, f64::max) / scale;
    let n = e.len();
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let drift = (mean(&e[n - 1000..]) - mean(&e[..1000])).abs() / scale;
    eprintln!(
        "undamped drop: max |E - E0| = {:.3} % of the drop energy {scale:.1} J, drift of 1 s means {:.3} %",
        100.0 * dev,
        100.0 * drift
    );
    assert!(dev < 0.05 && drift < 0.01);
}

#[test]
fn pure_pursuit_tracks_a_line_and_an_arc() {
    let v = Vehicle::hmmwv().expect("fixture");
    let map = flat(-60.0, -60.0, 120.0, 120.0);
    // An oblique line.
    let line = Path::new(&[[-40.0, -30.0], [40.0, 30.0]]).expect("path");
    let mut o = cruise(5.0);
    o.t_end = 30.0;
    let rec = simulate_ride(&v, &map, &line, o.clone()).expect("line");
    let line_err = rec
        .iter()
        .map(|r| r.lateral_error.abs())
        .fold(0.0, f64::max);
    // A closed circle of radius 25 m, 400 chords, 1.3 laps.
    let r = 25.0;
    let pts: Vec<[f64; 2]> = (0..=400)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 400.0;
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    let circle = Path::new(&pts).expect("circle");
    o.t_end = 40.0;
    let rec = simulate_ride(&v, &map, &circle, o).expect("circle");
    let arc_err = rec
        .iter()
        .map(|r| r.lateral_error.abs())
        .fold(0.0, f64::max);
    let radius_err = rec
        .iter()
        .map(|p| (p.x.hypot(p.y) - r).abs())
        .fold(0.0, f64::max);
    let laps = rec.last().map_or(0.0, |p| p.s) / circle.length();
    eprintln!(
        "path following at 5 m/s: line max |e| {line_err:.2e} m; circle R 25 m max |e| {arc_err:.3} m (radius {radius_err:.3} m) over {laps:.2} laps"
    );
    assert!(line_err < 0.3 && arc_err < 0.3 && radius_err < 0.3);
    assert!(laps > 1.2);
}

/// Largest lateral acceleration `v^2 kappa` of a ride, with the curvature of the circle
/// through three CoM positions 50 ms apart (Menger curvature).
fn max_lateral_acceleration(rec: &[mobility_sim::ride::RideRecord]) -> f64 {
    let pts: Vec<_> = rec.iter().step_by(50).collect();
    pts.windows(3)
        .map(|w| {
            let (a, b, c) = ([w[0].x, w[0].y], [w[1].x, w[1].y], [w[2].x, w[2].y]);
            let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            let d = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]);
            let den = d(a, b) * d(b, c) * d(a, c);
            let kappa = if den > 1e-9 {
                2.0 * cross.abs() / den
            } else {
                0.0
            };
            w[1].speed * w[1].speed * kappa
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_cornering_profile_keeps_the_lateral_acceleration_near_its_limit() {
    let v = Vehicle::hmmwv().expect("fixture");
    let ground = flat(0.0, 0.0, 200.0, 200.0);
    let lim = CorneringLimit::default();
    let mut worst = Vec::new();
    // A right angle and a 45 deg bend.
    for end in [[150.0f64, 150.0], [185.0, 55.0]] {
        let path = Path::new(&[[10.0, 20.0], [150.0, 20.0], end]).expect("path");
        let profile = cornering_profile(&path, &PurePursuit::default(), &lim).expect("profile");
        let mut o = RideOptions::new(Drive::SpeedProfile {
            profile,
            kp: 4.0,
            ki: 0.4,
        });
        o.t_end = 120.0;
        let slow = max_lateral_acceleration(&simulate_ride(&v, &ground, &path, o).expect("ride"));
        let mut full = RideOptions::new(Drive::FixedThrottle(1.0));
        full.t_end = 120.0;
        let fast =
            max_lateral_acceleration(&simulate_ride(&v, &ground, &path, full).expect("ride"));
        worst.push((slow, fast));
    }
    for (slow, fast) in worst {
        // The arc estimate of the module docs, within 20 % (3.03 and 2.54 m/s^2 measured);
        // full throttle is far beyond it (56 and 21 m/s^2).
        assert!(slow <= 1.2 * lim.lateral, "profile: {slow} m/s^2");
        assert!(fast >= 3.0 * lim.lateral, "full throttle: {fast} m/s^2");
    }
}

#[test]
fn full_throttle_accelerates_and_stops_at_the_path_end() {
    let v = Vehicle::hmmwv().expect("fixture");
    let map = flat(-20.0, -20.0, 260.0, 40.0);
    let path = Path::new(&[[0.0, 0.0], [200.0, 0.0]]).expect("path");
    let mut o = RideOptions::new(Drive::FixedThrottle(1.0));
    o.record_every = 10;
    let rec = simulate_ride(&v, &map, &path, o).expect("ride");
    let last = rec.last().expect("records");
    let monotone = rec.windows(2).all(|w| w[1].speed >= w[0].speed - 1e-9);
    eprintln!(
        "full throttle: 200 m reached at t = {:.2} s, {:.2} m/s; max |a_z| {:.3} m/s^2",
        last.t,
        last.speed,
        rec.iter()
            .map(|r| r.vertical_acceleration.abs())
            .fold(0.0, f64::max)
    );
    assert!(monotone && last.speed > 10.0 && last.speed < 25.0);
    assert!(
        last.s > 199.0 && last.t < 59.0,
        "stopped at the end of the path"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let v = Vehicle::hmmwv().expect("fixture");
    let map = flat(-20.0, -20.0, 40.0, 40.0);
    assert!(matches!(Path::new(&[]), Err(SimError::InvalidRide { .. })));
    assert!(matches!(
        Path::new(&[[0.0, 0.0]]),
        Err(SimError::InvalidRide { .. })
    ));
    match Path::new(&[[0.0, 0.0], [f64::NAN, 1.0]]) {
        Err(SimError::InvalidRide { field, .. }) => assert_eq!(field, "path[1].x"),
        other => panic!("expected InvalidRide, got {other:?}"),
    }
    match Path::new(&[[0.0, 0.0], [0.0, 0.0]]) {
        Err(SimError::InvalidRide { field, .. }) => assert_eq!(field, "path[1]"),
        other => panic!("expected InvalidRide, got {other:?}"),
    }
    // A path vertex off the map.
    let off = Path::new(&[[0.0, 0.0], [50.0, 0.0]]).expect("path");
    match RideSim::new(&v, &map, &off, cruise(5.0)) {
        Err(SimError::OffMap { what, x, .. }) => {
            assert_eq!(what, "path point 1");
            assert_eq!(x, 50.0);
        }
        other => panic!("expected OffMap, got {other:?}"),
    }
    // A path on the map whose end lets the front wheels run off it.
    let edge = Path::new(&[[0.0, 0.0], [19.5, 0.0]]).expect("path");
    let mut o = cruise(5.0);
    o.t_end = 10.0;
    match simulate_ride(&v, &map, &edge, o) {
        Err(SimError::OffMap { what, x, t, .. }) => {
            assert!(
                what.contains("front") && x > 20.0 && t > 0.0,
                "{what} {x} {t}"
            );
        }
        other => panic!("expected OffMap, got {other:?}"),
    }
    // Options.
    let ok = Path::new(&[[0.0, 0.0], [5.0, 0.0]]).expect("path");
    for (field, o) in [
        ("options.dt", {
            let mut o = standing();
            o.dt = f64::NAN;
            o
        }),
        (
            "options.drive.throttle",
            RideOptions::new(Drive::FixedThrottle(1.5)),
        ),
        ("options.initial_lift", {
            let mut o = standing();
            o.initial_lift = f64::INFINITY;
            o
        }),
        // Step counts past MAX_STEPS (a typo'd dt, or a standing vehicle given 1e9 s).
        ("options.t_end", {
            let mut o = standing();
            o.dt = 1e-9;
            o
        }),
        ("options.t_end", {
            let mut o = standing();
            o.t_end = 1e9;
            o
        }),
    ] {
        match RideSim::new(&v, &map, &ok, o) {
            Err(SimError::InvalidRide { field: f, .. }) => assert_eq!(f, field),
            other => panic!("expected InvalidRide for {field}, got {other:?}"),
        }
    }
}

#[test]
fn linear_modes_match_hand_estimates() {
    // Hand estimates with each tyre in series with its spring (k per corner): roll
    // sqrt(sum k y^2 / I_x); heave and pitch from the coupled bounce-pitch pair
    // det([[sum k, -sum k x], [-sum k x, sum k x^2]] - w^2 diag(m_s, I_y)) = 0 (the HMMWV's
    // front and rear rates differ by 2x, so bounce and pitch couple strongly); wheel hop
    // sqrt((k_s + k_t) / m_u). Compared with the undamped 7-DOF modes; the damped modes
    // must have body damping ratios in (0.1, 0.5).
    let p = RideParams::from_vehicle(&hmmwv_symmetric_dampers()).expect("params");
    let mut lin = LinearRide::new(&p);
    let hz = |w: f64| w / std::f64::consts::TAU;
    let damped: Vec<(f64, f64)> = lin
        .modes()
        .iter()
        .map(|&l| {
            let (w, z) = modal_parameters(l);
            (hz(w), z)
        })
        .collect();
    lin.damping = [[0.0; 7]; 7];
    let got: Vec<f64> = lin.modes().iter().map(|l| hz(l.abs())).collect();
    let keq = |c: &mobility_sim::ride::Corner| {
        c.spring_rate * c.tyre_stiffness / (c.spring_rate + c.tyre_stiffness)
    };
    let sum = |f: &dyn Fn(&mobility_sim::ride::Corner) -> f64| p.corners.iter().map(f).sum::<f64>();
    let (k0, k1, k2) = (
        sum(&|c| keq(c)),
        sum(&|c| keq(c) * c.x),
        sum(&|c| keq(c) * c.x * c.x),
    );
    let (m, iy) = (p.sprung_mass, p.pitch_inertia);
    let (a, b, c) = (m * iy, -(k0 * iy + k2 * m), k0 * k2 - k1 * k1);
    let disc = (b * b - 4.0 * a * c).sqrt();
    let heave = hz(((-b - disc) / (2.0 * a)).sqrt());
    let pitch = hz(((-b + disc) / (2.0 * a)).sqrt());
    let roll = hz((sum(&|c| keq(c) * c.y * c.y) / p.roll_inertia).sqrt());
    let hop: Vec<f64> = p
        .corners
        .iter()
        .map(|c| hz(((c.spring_rate + c.tyre_stiffness) / c.unsprung_mass).sqrt()))
        .collect();
    eprintln!(
        "undamped modes (Hz): {got:.3?}; estimates heave {heave:.3}, roll {roll:.3}, pitch {pitch:.3}, hop {hop:.3?}; damped (|lambda| Hz, zeta) {damped:.3?}"
    );
    assert_eq!(got.len(), 7, "seven undamped modes");
    assert_eq!(damped.len(), 7, "seven oscillatory modes");
    for (k, est) in [heave, roll, pitch].into_iter().enumerate() {
        assert!(
            (got[k] / est - 1.0).abs() < 0.03,
            "body mode {k}: {} vs {est}",
            got[k]
        );
        assert!(damped[k].1 > 0.1 && damped[k].1 < 0.5);
    }
    let (lo, hi) = (hop[0].min(hop[2]), hop[0].max(hop[2]));
    assert!(got[3..].iter().all(|&f| f > 0.97 * lo && f < 1.03 * hi));
}

#[test]
fn a_hard_bump_lifts_wheels_and_hits_the_stops_without_tension() {
    // A 0.25 m high, 1.5 m long cosine bump across the road, taken at 12 m/s.
    let v = Vehicle::hmmwv().expect("fixture");
    let cs = 0.05;
    let (x0, y0) = (-10.0, -4.0);
    let map = Grid::from_fn(1200, 160, geo(x0, y0, cs), |c, _| {
        let x = x0 + (c as f64 + 0.5) * cs;
        if (20.0..21.5).contains(&x) {
            0.125 * (1.0 - (std::f64::consts::TAU * (x - 20.0) / 1.5).cos())
        } else {
            0.0
        }
    })
    .expect("grid");
    let path = Path::new(&[[0.0, 0.0], [45.0, 0.0]]).expect("path");
    let mut o = cruise(12.0);
    o.t_end = 10.0;
    let mut sim = RideSim::new(&v, &map, &path, o).expect("sim");
    let (mut lift_off, mut on_stop, mut min_force) = (0usize, 0usize, f64::INFINITY);
    let (static_susp, _) = sim.model().static_deflections();
    let mut peak_az: f64 = 0.0;
    while !sim.finished() {
        let rec = sim.step().expect("step");
        peak_az = peak_az.max(rec.map_or(0.0, |r| r.vertical_acceleration.abs()));
        let a = sim
            .model()
            .accelerations(sim.state(), &sim.ground(), &[0.0; 4], [0.0; 2]);
        min_force = a.tyre_force.iter().copied().fold(min_force, f64::min);
        lift_off += usize::from(a.tyre_force.contains(&0.0));
        let d = sim.model().suspension_compression(sim.state());
        let travel = v.front.suspension.bump_travel;
        on_stop += usize::from((0..4).any(|i| (d[i] - static_susp[i]).abs() > travel));
    }
    eprintln!(
        "hard bump at 12 m/s: {lift_off} steps with a wheel off the ground, {on_stop} steps on a stop, min tyre force {min_force:.1} N, peak |a_z| {peak_az:.1} m/s^2"
    );
    assert!(min_force >= 0.0, "tyres pull no tension");
    assert!(lift_off > 0 && on_stop > 0);
    assert!(peak_az.is_finite() && peak_az < 200.0);
}

#[test]
fn the_gator_rides_a_rough_road_with_its_stiff_rear() {
    // The Gator's rigid rear axle (1e7 N/m, zero travel) must stay stable at dt = 1e-3.
    let v = Vehicle::gator().expect("fixture");
    let cs = 0.1;
    let (x0, y0) = (-10.0, -10.0);
    let map = Grid::from_fn(700, 200, geo(x0, y0, cs), |c, r| {
        let (x, y) = (x0 + (c as f64 + 0.5) * cs, y0 + (r as f64 + 0.5) * cs);
        0.03 * (0.9 * x).sin() * (0.7 * y + 0.3).cos() + 0.02 * (2.3 * x + 1.1 * y).sin()
    })
    .expect("grid");
    let path = Path::new(&[[0.0, 0.0], [55.0, 0.0]]).expect("path");
    let mut o = cruise(6.0);
    o.t_end = 8.0;
    let rec = simulate_ride(&v, &map, &path, o).expect("ride");
    let rms = (rec
        .iter()
        .map(|r| r.vertical_acceleration.powi(2))
        .sum::<f64>()
        / rec.len() as f64)
        .sqrt();
    eprintln!(
        "gator rough road: rms a_z {rms:.3} m/s^2 over {} records",
        rec.len()
    );
    assert!(rms.is_finite() && rms > 0.01 && rms < 20.0);
}
