//! Helpers shared by the integration tests (each test binary uses a part of them).
#![allow(dead_code)]

use mobility_sim::Soil;
use terrain_field::GeoRef;

/// A soil from its six SCM parameters, `Ke` left to the default.
pub fn soil(k_phi: f64, k_c: f64, n: f64, c: f64, phi: f64, k: f64) -> Soil {
    Soil {
        name: "test".into(),
        k_phi,
        k_c,
        n,
        cohesion: c,
        friction_angle: phi,
        janosi_k: k,
        elastic_k: None,
        damping: None,
    }
}

/// Every soil in `fixtures/soils/`, by file name.
pub fn fixture_soils() -> Vec<Soil> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/soils");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .expect("fixtures/soils")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    names.sort();
    names
        .iter()
        .map(|p| Soil::from_ron_file(p).expect("soil"))
        .collect()
}

/// A soil from `fixtures/soils/NAME.ron`.
pub fn fixture_soil(name: &str) -> Soil {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../fixtures/soils/{name}.ron"));
    Soil::from_ron_file(p).expect("soil fixture")
}

/// A georeference with lower-left corner `(xll, yll)`, square cells of `cellsize` and the
/// usual NODATA value.
pub fn geo(xll: f64, yll: f64, cellsize: f64) -> GeoRef {
    GeoRef {
        xll,
        yll,
        cellsize,
        nodata: -9999.0,
    }
}

/// The default HMMWV's front tyre on every fixture soil with both rigid-wheel soil models
/// and the rigid and automatic contact (ground clearance 0.406 m, nominal load 6 kN):
/// `(soil name, model, contact, wheel)`.
pub fn fixture_wheels() -> Vec<(
    String,
    mobility_sim::terramechanics::rigid::Terramechanics,
    mobility_sim::vehicle::ContactModel,
    mobility_sim::terramechanics::wheel::WheelSoil,
)> {
    use mobility_sim::terramechanics::rigid::Terramechanics;
    use mobility_sim::terramechanics::wheel::WheelSoil;
    use mobility_sim::terramechanics::wong_reece::WongReeceOptions;
    use mobility_sim::vehicle::ContactModel;
    let base = mobility_sim::Vehicle::hmmwv().expect("fixture").front.tyre;
    let mut out = Vec::new();
    for soil in fixture_soils() {
        for model in [Terramechanics::Scm, Terramechanics::WongReece] {
            for contact in [ContactModel::Rigid, ContactModel::Auto] {
                let mut tyre = base.clone();
                tyre.terramechanics = model;
                tyre.contact = contact;
                let w = WheelSoil::new(&tyre, &soil, 0.406, 6e3, WongReeceOptions::default());
                out.push((soil.name.clone(), model, contact, w));
            }
        }
    }
    out
}

/// The Chrono-equivalent HMMWV (`fixtures/vehicles/hmmwv_chrono.ron`).
pub fn chrono_hmmwv() -> mobility_sim::Vehicle {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/vehicles/hmmwv_chrono.ron");
    mobility_sim::Vehicle::from_ron_file(path).expect("vehicle")
}

/// The HMMWV's rigid SCM wheel (r 0.467 m, b 0.254 m) on `s`, sinkage capped at its radius,
/// on fresh soil and with half its width in a rut (plastic depth 10 mm, yield stress 50 kPa,
/// accumulated shear 4 mm).
pub fn scm_fresh_and_rutted(s: &Soil) -> [mobility_sim::terramechanics::scm::ScmWheel; 2] {
    use mobility_sim::terramechanics::scm::{Rut, ScmOptions, ScmWheel, Strip};
    let (r, b) = (0.467, 0.254);
    let w = ScmWheel::new(r, b, s, r, ScmOptions::default());
    let rut = Rut {
        depth: 0.01,
        yield_stress: 5e4,
        shear: 0.004,
    };
    let rutted = w.with_strips(&[Strip {
        width: 0.5 * b,
        rut,
    }]);
    [w, rutted]
}
