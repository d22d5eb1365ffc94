//! Unit tests of [`super`] (the wheel-soil blend).
use super::*;
use crate::terramechanics::rigid::Terramechanics;

fn tyre(contact: ContactModel) -> Tyre {
    tyre_on(contact, Terramechanics::WongReece)
}

fn tyre_on(contact: ContactModel, terramechanics: Terramechanics) -> Tyre {
    Tyre {
        radius: 0.467,
        width: 0.254,
        spin_inertia: 7.8,
        vertical_stiffness: 4.11e5,
        vertical_damping: 3.9e3,
        inflation_pressure: 1.38e5,
        rolling_resistance: 0.015,
        contact,
        terramechanics,
    }
}

#[test]
fn torque_inversion_and_linearisation() {
    for model in [Terramechanics::WongReece, Terramechanics::Scm] {
        torque_inversion_and_linearisation_on(model);
    }
}

fn torque_inversion_and_linearisation_on(model: Terramechanics) {
    let soil = Soil {
        name: "t".into(),
        k_phi: 2e6,
        k_c: 0.0,
        n: 1.1,
        cohesion: 200.0,
        friction_angle: 30.0,
        janosi_k: 0.01,
        elastic_k: None,
        damping: None,
    };
    let w = WheelSoil::new(
        &tyre_on(ContactModel::Auto, model),
        &soil,
        0.4,
        6000.0,
        WongReeceOptions::default(),
    );
    assert_eq!(w.mode(6000.0), ContactMode::Rigid);
    let WheelSolve::State(s) = w.at_slip(6000.0, 0.3, None) else {
        panic!("bottomed")
    };
    let t = w.at_torque(6000.0, s.torque, None).expect("reachable");
    assert!((t.slip - 0.3).abs() < 1e-6, "{}", t.slip);
    // Zero torque is a towed wheel with negative drawbar pull: braked under Wong-Reece,
    // at a small positive slip under SCM (its shear is horizontal and acts below the
    // axle at less than r, so the wheel turns slightly faster than V / r).
    let towed = w.at_torque(6000.0, 0.0, None).expect("towed");
    let slip_ok = match model {
        Terramechanics::WongReece => towed.slip < 0.0,
        Terramechanics::Scm => towed.slip > 0.0 && towed.slip < 0.02,
    };
    assert!(slip_ok && towed.drawbar_pull < 0.0, "{model:?}: {towed:?}");
    // Beyond full-slip torque: None.
    let WheelSolve::State(full) = w.at_slip(6000.0, 1.0, None) else {
        panic!()
    };
    assert!(w.at_torque(6000.0, full.torque * 1.01, None).is_none());
    // Linearisation from a nearby cached angle reproduces the exact state closely.
    let WheelSolve::State(l) = w.linearize(6000.0, 0.3, s.theta1 * 1.01) else {
        panic!()
    };
    assert!(
        (l.torque - s.torque).abs() < 1e-3 * s.torque,
        "{} {}",
        l.torque,
        s.torque
    );
    assert!((l.theta1 - s.theta1).abs() < 1e-3 * s.theta1);
}

#[test]
fn stiff_soil_switches_to_flexible_mode() {
    let soil = Soil {
        name: "t".into(),
        k_phi: 1e9,
        k_c: 0.0,
        n: 0.8,
        cohesion: 0.0,
        friction_angle: 30.0,
        janosi_k: 0.01,
        elastic_k: None,
        damping: None,
    };
    let w = WheelSoil::new(
        &tyre(ContactModel::Auto),
        &soil,
        0.4,
        6000.0,
        WongReeceOptions::default(),
    );
    assert_eq!(w.mode(6000.0), ContactMode::Flexible);
    let r = WheelSoil::new(
        &tyre(ContactModel::Rigid),
        &soil,
        0.4,
        6000.0,
        WongReeceOptions::default(),
    );
    assert_eq!(r.mode(6000.0), ContactMode::Rigid);
    let WheelSolve::State(s) = w.at_slip(6000.0, 0.1, None) else {
        panic!()
    };
    // The thrust acts at the effective rolling radius, the unloaded 0.467 m (the slip's).
    assert!(s.sinkage < 1e-3, "{s:?}");
    assert!(
        (s.torque - s.thrust * 0.467).abs() <= 1e-9 * s.torque,
        "{s:?}"
    );
}
