//! The enveloping tyre of the ride model (`mobility_sim::ride::contact`): closed forms of the
//! rigid-circle envelope on a step, a one-cell spike and a plane, a half-sine bump shorter
//! than the tyre contact made smoother, the body modes against the 1.2-2.2 Hz band of
//! PHYSICS-NOTES Sec. 7, and the CoM vertical acceleration on the Ch. 2 terrain with point
//! contact against the envelope.

mod common;
use common::geo;

use mobility_sim::Vehicle;
use mobility_sim::ride::linear::modal_parameters;
use mobility_sim::ride::{
    Drive, Envelope, LinearRide, Path, RideOptions, RideParams, TyreContact, envelope_of_profile,
    simulate_ride,
};
use terrain_field::Grid;
use terrain_field::kernel::Kernel;
use terrain_field::sampler::GridMethod;
use terrain_field::spec::{FieldSpec, GridSpec};

/// The HMMWV tyre radius (m).
const R: f64 = 0.467;

/// Envelope of a convex corner of height `h` above a flat base, reached over a face of
/// slope `m` (> 0) whose top edge lies a distance `d >= 0` ahead of the wheel centre:
/// circle on the corner for `d <= r sin(a)`, tangent to the face beyond, never below the base.
fn corner_closed_form(h: f64, m: f64, r: f64, d: f64) -> f64 {
    let q = (1.0 + m * m).sqrt();
    let on_corner = d <= r * m / q;
    let e = if on_corner {
        h - (r - (r * r - d * d).sqrt())
    } else {
        h - m * d + r * (q - 1.0)
    };
    e.max(0.0)
}

#[test]
fn envelope_of_a_step_is_the_circle_on_its_edge() {
    // A vertical step of height h at distance d ahead: h_e = max(0, h - (r - sqrt(r^2 - d^2)))
    // for d < r, and 0 (the level ground under the centre) for d >= r.
    let h = 0.12;
    for k in 0..=70 {
        let d = 0.01 * k as f64;
        let prof = [(-R, 0.0), (0.0, 0.0), (d, 0.0), (d, h), (R.max(d), h)];
        let got = envelope_of_profile(&prof, R).expect("envelope");
        let want = if d < R {
            (h - (R - (R * R - d * d).sqrt())).max(0.0)
        } else {
            0.0
        };
        assert!((got - want).abs() < 1e-9, "d = {d}: {got} vs {want}");
    }
    // The wheel starts to rise d0 = sqrt(2 r h - h^2) ahead of the step.
    let d0 = (2.0 * R * h - h * h).sqrt();
    let before = envelope_of_profile(&[(-R, 0.0), (d0 + 1e-6, 0.0), (d0 + 1e-6, h), (R, h)], R);
    assert_eq!(before, Some(0.0));
}

#[test]
fn envelope_of_a_grid_step_and_a_one_cell_spike_match_the_closed_form() {
    let (cs, h) = (0.05, 0.1);
    let m = h / cs;
    let (xll, yll) = (-2.0, -1.0);
    let node_x = |i: usize| xll + (i as f64 + 0.5) * cs;
    let y = yll + 20.5 * cs;
    // Step: nodes from column 40 on at height h; bilinear makes a ramp of slope h / cs
    // between columns 39 and 40, the top edge at node_x(40).
    let step = Grid::from_fn(
        80,
        40,
        geo(xll, yll, cs),
        |c, _| if c >= 40 { h } else { 0.0 },
    )
    .expect("grid");
    // Spike: one node (column 40, row 20) at height h, a tent of slope h / cs along the row.
    let spike = Grid::from_fn(80, 40, geo(xll, yll, cs), |c, r| {
        if c == 40 && r == 20 { h } else { 0.0 }
    })
    .expect("grid");
    let mut env = Envelope::new();
    let mut worst: f64 = 0.0;
    for k in 0..=75 {
        let d = 0.01 * k as f64;
        let want = corner_closed_form(h, m, R, d);
        let x = node_x(40) - d;
        let got = env.height(&step, x, y, [1.0, 0.0], R).expect("on map");
        worst = worst.max((got - want).abs());
        assert!((got - want).abs() < 1e-9, "step, d = {d}: {got} vs {want}");
        for (x, u) in [(x, [1.0, 0.0]), (node_x(40) + d, [-1.0, 0.0])] {
            let got = env.height(&spike, x, y, u, R).expect("on map");
            assert!((got - want).abs() < 1e-9, "spike, d = {d}: {got} vs {want}");
        }
        // The point contact sees the raw tent.
        let point = spike.sample_bilinear(x, y).expect("on map");
        assert!((point - (h * (1.0 - d / cs)).max(0.0)).abs() < 1e-9);
    }
    eprintln!("grid step / spike envelope: worst error {worst:.2e} m");
}

#[test]
fn envelope_of_a_plane_at_any_heading_is_the_tangent_circle() {
    let (cs, mx, my) = (0.1, 0.2, -0.15);
    let (xll, yll) = (-3.0, -3.0);
    let plane = Grid::from_fn(60, 60, geo(xll, yll, cs), |c, r| {
        let (x, y) = (xll + (c as f64 + 0.5) * cs, yll + (r as f64 + 0.5) * cs);
        mx * x + my * y
    })
    .expect("grid");
    let mut env = Envelope::new();
    for deg in [0.0f64, 17.0, 45.0, 120.0, 233.0] {
        let u = [deg.to_radians().cos(), deg.to_radians().sin()];
        let (x, y) = (0.123, -0.456);
        let m = mx * u[0] + my * u[1];
        let want = mx * x + my * y + R * ((1.0 + m * m).sqrt() - 1.0);
        let got = env.height(&plane, x, y, u, R).expect("on map");
        assert!((got - want).abs() < 1e-9, "heading {deg}: {got} vs {want}");
    }
}

/// Largest `|dz/dx|`, total variation of the slope `sum |dz/dx_(k+1) - dz/dx_k|` and the
/// largest `|d2z/dx2|` within `crest` of the highest sample, for a profile sampled every `dx`.
fn smoothness(z: &[f64], dx: f64, crest: f64) -> (f64, f64, f64) {
    let slopes: Vec<f64> = z.windows(2).map(|w| (w[1] - w[0]) / dx).collect();
    let max_slope = slopes.iter().fold(0.0, |m: f64, s| m.max(s.abs()));
    let variation = slopes.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>();
    let top = (0..z.len()).fold(0, |b, k| if z[k] > z[b] { k } else { b });
    let reach = (crest / dx).round() as usize;
    let lo = top.saturating_sub(reach).max(1);
    let hi = (top + reach).min(z.len() - 2);
    let curvature = (lo..=hi)
        .map(|k| ((z[k + 1] - 2.0 * z[k] + z[k - 1]) / (dx * dx)).abs())
        .fold(0.0, f64::max);
    (max_slope, variation, curvature)
}

#[test]
fn a_bump_shorter_than_the_contact_is_smoothed() {
    // Half-sine bump 0.2 m long and 0.05 m high across the road. The HMMWV tyre's static
    // contact length 2 sqrt(2 r delta) is about 0.24 m.
    let v = Vehicle::hmmwv().expect("fixture");
    let p = RideParams::from_vehicle(&v).expect("params");
    let model = mobility_sim::ride::VerticalModel::new(p).expect("model");
    let delta = model.static_deflections().1[0];
    let contact = 2.0 * (2.0 * R * delta).sqrt();
    let (len, h, cs) = (0.2, 0.05, 0.005);
    assert!(len < contact, "bump {len} m vs contact {contact} m");
    let (xll, yll) = (-2.0, -0.5);
    let bump = Grid::from_fn(800, 200, geo(xll, yll, cs), |c, _| {
        let x = xll + (c as f64 + 0.5) * cs;
        if (0.0..len).contains(&x) {
            h * (std::f64::consts::PI * x / len).sin()
        } else {
            0.0
        }
    })
    .expect("grid");
    let mut env = Envelope::new();
    let dx = 0.005;
    let xs: Vec<f64> = (0..=400).map(|k| -1.0 + dx * k as f64).collect();
    let raw: Vec<f64> = xs
        .iter()
        .map(|&x| bump.sample_bilinear(x, 0.0).expect("on map"))
        .collect();
    let enveloped: Vec<f64> = xs
        .iter()
        .map(|&x| env.height(&bump, x, 0.0, [1.0, 0.0], R).expect("on map"))
        .collect();
    // The rigid-circle envelope has a slope jump where the circle leaves the level ground
    // for the bump (a kink of either profile makes its largest finite-difference curvature
    // a matter of sampling), so the curvature is compared over the crest (+-0.04 m) and the
    // slope through its total variation. Closed forms: raw slope pi h / L = 0.785, crest
    // curvature h pi^2 / L^2 = 12.3 1/m; enveloped slope about sqrt(2 h / r) = 0.46, crest
    // curvature 1 / r = 2.1 1/m (the circle rests on a vertex of the sampled crest; on the
    // smooth crest it would be 1 / (r + L^2 / (h pi^2)) = 1.8 1/m).
    let (s_raw, tv_raw, k_raw) = smoothness(&raw, dx, 0.04);
    let (s_env, tv_env, k_env) = smoothness(&enveloped, dx, 0.04);
    let width = |z: &[f64]| z.iter().filter(|&&v| v > 1e-9).count() as f64 * dx;
    let peak = enveloped.iter().copied().fold(f64::MIN, f64::max);
    eprintln!(
        "half-sine bump {len} m x {h} m (static contact {contact:.3} m): raw max slope {s_raw:.3}, slope variation {tv_raw:.3}, crest curvature {k_raw:.2} 1/m, width {:.3} m; enveloped {s_env:.3}, {tv_env:.3}, {k_env:.2} 1/m, width {:.3} m, peak {peak:.4} m",
        width(&raw),
        width(&enveloped)
    );
    assert!(s_env < 0.7 * s_raw, "max slope {s_env} vs {s_raw}");
    assert!(
        tv_env < 0.7 * tv_raw,
        "slope variation {tv_env} vs {tv_raw}"
    );
    assert!(k_env < 0.25 * k_raw, "crest curvature {k_env} vs {k_raw}");
    assert!(width(&enveloped) > width(&raw));
    assert!(
        (peak - h).abs() < 1e-3,
        "the circle still reaches the crest"
    );
    for (e, r) in enveloped.iter().zip(&raw) {
        assert!(e >= r, "the envelope never lies below the terrain");
    }
}

#[test]
fn body_modes_fall_in_the_physics_notes_band() {
    // PHYSICS-NOTES Sec. 7: body modes 1.2-2.2 Hz. With Chrono's linear HMMWV springs (the
    // fixture's 35.35 / 78.11 kN/m wheel rates) the three lowest modes of the damped linear
    // model ring at Im(lambda) / 2 pi inside the band.
    let p = RideParams::from_vehicle(&Vehicle::hmmwv().expect("fixture")).expect("params");
    let mut lin = LinearRide::new(&p);
    let tau = std::f64::consts::TAU;
    let modes = lin.modes();
    let damped: Vec<(f64, f64, f64)> = modes
        .iter()
        .map(|&l| {
            let (w, z) = modal_parameters(l);
            (l.im / tau, w / tau, z)
        })
        .collect();
    lin.damping = [[0.0; 7]; 7];
    let undamped: Vec<f64> = lin.modes().iter().map(|l| l.abs() / tau).collect();
    eprintln!(
        "HMMWV body modes: damped (Im/2pi Hz, |lambda|/2pi Hz, zeta) {:.3?}; undamped {:.3?} Hz",
        &damped[..3],
        &undamped[..3]
    );
    for (k, &(f, _, z)) in damped[..3].iter().enumerate() {
        assert!((1.2..=2.2).contains(&f), "body mode {k}: {f} Hz");
        assert!(z > 0.2 && z < 0.6, "body mode {k}: zeta {z}");
    }
    // Undamped: heave and roll inside the band; pitch a little above (Chrono's chassis
    // pitch inertia gives a dynamic index k_y^2 / (a b) of about 0.5).
    assert!(undamped[..2].iter().all(|f| (1.2..=2.2).contains(f)));
    assert!(undamped[2] < 2.4);
    assert!(
        damped[3..].iter().all(|m| m.1 > 8.0 && m.1 < 13.0),
        "wheel hop"
    );
}

/// The Ch. 2 ride terrain: Gaussian, mean 0, sd 0.26 m, squared-exponential correlation
/// length 0.5 m (D Sec. 2.3.1, PHYSICS-NOTES Sec. 7), on a 0.1 m grid, 100 m x 8 m.
fn ch2_terrain(seed: u64) -> Grid<f64> {
    let spec = FieldSpec {
        grid: GridSpec {
            ncols: 1000,
            nrows: 80,
            cellsize: 0.1,
            xll: 0.0,
            yll: 0.0,
        },
        mean: 0.0,
        std: 0.26,
        kernel: Kernel::SquaredExponential { lx: 0.5, ly: 0.5 },
        method: GridMethod::Auto,
    };
    spec.sample(1, seed).expect("field").remove(0)
}

/// Squared accelerations `a_z^2` after the first second (m^2/s^4) and the peak `|a_z|` at
/// constant speed `v` over 60 m (or 30 s).
fn ride_stats(terrain: &Grid<f64>, v: f64, contact: TyreContact) -> (Vec<f64>, f64) {
    let path = Path::new(&[[5.0, 4.0], [95.0, 4.0]]).expect("path");
    let mut o = RideOptions::new(Drive::SpeedProfile {
        profile: vec![(0.0, v)],
        kp: 1.0,
        ki: 0.2,
    });
    o.initial_speed = v;
    o.t_end = (60.0 / v).min(30.0);
    o.contact = contact;
    let rec = simulate_ride(&Vehicle::hmmwv().expect("fixture"), terrain, &path, o).expect("ride");
    let a: Vec<f64> = rec
        .iter()
        .filter(|r| r.t >= 1.0)
        .map(|r| r.vertical_acceleration)
        .collect();
    let peak = a.iter().fold(0.0, |m: f64, x| m.max(x.abs()));
    (a.iter().map(|x| x * x).collect(), peak)
}

#[test]
fn the_envelope_lowers_the_ch2_ride_acceleration() {
    // On this terrain the HMMWV has a wheel off the ground and a suspension on a stop most
    // of the time, so one 60 m run is noisy (the envelope's rms is lower on most seeds, not
    // all): the statistics pool four realizations.
    let terrains: Vec<Grid<f64>> = (1..=4).map(ch2_terrain).collect();
    for v in [3.0, 5.0, 8.0] {
        let mut out = Vec::new();
        for contact in [TyreContact::Point, TyreContact::Envelope] {
            let (mut sq, mut peak, mut per_seed) = (Vec::new(), 0.0f64, Vec::new());
            for t in &terrains {
                let (s, p) = ride_stats(t, v, contact);
                per_seed.push((s.iter().sum::<f64>() / s.len() as f64).sqrt());
                sq.extend(s);
                peak = peak.max(p);
            }
            let rms = (sq.iter().sum::<f64>() / sq.len() as f64).sqrt();
            eprintln!(
                "Ch. 2 terrain at {v} m/s, {contact:?}: rms {rms:.2} m/s^2, peak {peak:.1} m/s^2 (rms per realization {per_seed:.2?})"
            );
            out.push(rms);
        }
        assert!(
            out[1].is_finite() && out[1] < 0.95 * out[0],
            "{v} m/s: {out:?}"
        );
    }
}
