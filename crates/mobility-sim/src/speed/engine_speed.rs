//! Step 3 of the quasi-static solver: the vehicle speed at which the engine delivers the
//! equilibrium wheel torque, by the tractive-effort envelope or the shift schedule.

use super::SpeedProblem;
use super::traction::Equilibrium;
use crate::powertrain::ScheduledSpeed;
use crate::terramechanics::wheel::WheelState;
use crate::terramechanics::wong_reece::WongReece;

/// Vehicle speed, gear and (under a hunting shift schedule) speed band at which the engine
/// delivers the equilibrium torque.
pub(super) struct EngineSpeed {
    pub speed: f64,
    pub gear: usize,
    pub hunting: Option<(f64, f64)>,
}

/// Where the engine delivers the equilibrium torque: the envelope's first crossing, or the
/// steady state of the shift schedule ([`crate::powertrain::ScheduledSpeed`]).
pub(super) fn speed_for(p: &SpeedProblem, eq: &Equilibrium) -> Option<EngineSpeed> {
    let Some((kappa, t_out)) = drive_ratio(p, eq) else {
        let (speed, gear, hunting) = (0.0, 0, None);
        return Some(EngineSpeed {
            speed,
            gear,
            hunting,
        });
    };
    Some(
        match p.powertrain.scheduled_speed_at_output_torque(t_out)? {
            ScheduledSpeed::Steady { w_out, gear } => EngineSpeed {
                speed: w_out / kappa,
                gear,
                hunting: None,
            },
            ScheduledSpeed::Hunting {
                gear,
                w_low,
                w_high,
            } => EngineSpeed {
                speed: w_low / kappa,
                gear: gear + 1,
                hunting: Some((w_low / kappa, w_high / kappa)),
            },
        },
    )
}

/// The gearbox-output speed per unit vehicle speed `kappa` (the mean driven wheel speed,
/// `omega = V / (r q)`, through the final drive) and the gearbox-output torque of the
/// equilibrium; `None` when a driven wheel is at full slip (`q = 0`: no speed).
pub(super) fn drive_ratio(p: &SpeedProblem, eq: &Equilibrium) -> Option<(f64, f64)> {
    let driven = p.driven();
    let pt = p.powertrain;
    let n_axles = driven.iter().filter(|d| **d).count() as f64;
    let mut kappa = 0.0;
    for (s, _) in eq.states.iter().zip(driven).filter(|(_, d)| *d) {
        let q = WongReece::velocity_ratio(s.slip);
        if !(q > 0.0) {
            return None;
        }
        kappa += 1.0 / (s.rolling_radius * q);
    }
    kappa /= n_axles * pt.final_drive;
    let t_out = eq.torque * pt.final_drive * p.vehicle.driven_wheels() as f64;
    Some((kappa, t_out))
}

/// The first speed at which the engine (envelope or shift schedule) falls to the
/// driven-wheel torque `torque` with the slips of `states`, with its gear; `None` when the
/// schedule hunts.
pub(super) fn first_crossing(
    p: &SpeedProblem,
    states: &[WheelState; 2],
    torque: f64,
) -> Option<(f64, usize)> {
    let eq = Equilibrium {
        torque,
        states: *states,
        capped: false,
    };
    speed_for(p, &eq)
        .filter(|a| a.hunting.is_none())
        .map(|a| (a.speed, a.gear))
}
