//! Energy: a driven wheel never delivers more power than it receives. For every fixture soil,
//! both rigid-wheel soil models, the rigid and the automatic (rigid / blended / flexible)
//! contact, loads from 2 to 10 kN and slips from 0 to 1, the soil torque's power `T omega`
//! covers the drawbar power `DP V` with `V = r omega (1 - i)` at the state's own rolling
//! radius, i.e. `T >= DP r (1 - i)`.

mod common;

use mobility_sim::terramechanics::wheel::{ContactMode, WheelSolve};

#[test]
fn wheel_power_out_never_exceeds_power_in() {
    let mut checked = 0;
    let mut modes = [0usize; 3];
    for (name, model, contact, w) in common::fixture_wheels() {
        for load in [2e3, 4e3, 6e3, 8e3, 10e3] {
            for k in 0..=50 {
                let i = f64::from(k) / 50.0;
                let WheelSolve::State(s) = w.at_slip(load, i, None) else {
                    continue;
                };
                let power_in = s.torque;
                let power_out = s.drawbar_pull * s.rolling_radius * (1.0 - i);
                let scale = s.torque.abs() + s.drawbar_pull.abs() * s.rolling_radius;
                assert!(
                    power_out <= power_in + 1e-9 * scale,
                    "{name} {model:?} {contact:?} load {load} slip {i}: DP r (1 - i) = \
                     {power_out} above T = {power_in} ({:?})",
                    s.mode
                );
                checked += 1;
                modes[match s.mode {
                    ContactMode::Rigid => 0,
                    ContactMode::Blended => 1,
                    ContactMode::Flexible => 2,
                }] += 1;
            }
        }
    }
    // Every contact mode was exercised.
    assert!(modes.iter().all(|&m| m > 0), "{modes:?}");
    assert!(checked > 5000, "{checked}");
}
