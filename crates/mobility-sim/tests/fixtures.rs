//! Vehicle and soil fixtures: every file in `fixtures/` loads and validates, and bad files
//! (missing fields, unknown fields, negative masses, NaN, broken tables) give errors that
//! name the field and the file.

use std::path::{Path, PathBuf};

use mobility_sim::{SimError, Soil, Vehicle};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

fn ron_files(dir: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(fixtures().join(dir))
        .expect("fixture folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_vehicle_and_soil_fixture_loads() {
    let vehicles = ron_files("vehicles");
    assert!(vehicles.len() >= 2, "{vehicles:?}");
    for p in &vehicles {
        let v = Vehicle::from_ron_file(p).unwrap_or_else(|e| panic!("{e}"));
        assert!(v.sprung_mass() > 0.0);
    }
    let soils = ron_files("soils");
    assert!(soils.len() >= 8, "{soils:?}");
    for p in &soils {
        Soil::from_ron_file(p).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn hmmwv_carries_the_dissertation_values() {
    // Dissertation Sec. 2.3.1: 2422.74 kg, wheelbase 3.378 m, track 1.819 m, AWD.
    let v = Vehicle::hmmwv().expect("built-in fixture");
    assert_eq!(v.mass, 2422.74);
    assert_eq!(v.wheelbase, 3.378);
    assert_eq!(v.track, 1.819);
    assert!(v.front.driven && v.rear.driven);
    assert_eq!(v.driven_wheels(), 4);
    // The built-in copy is the file.
    let from_file = Vehicle::from_ron_file(fixtures().join("vehicles/hmmwv.ron")).expect("file");
    assert_eq!(v, from_file);
    let g = Vehicle::gator().expect("built-in fixture");
    assert!(g.mass < v.mass && !g.front.driven && g.rear.driven && g.torque_converter.is_none());
}

/// The HMMWV fixture text with `from` replaced by `to` (exactly once).
fn edited(from: &str, to: &str) -> String {
    let text = mobility_sim::vehicle::HMMWV_RON;
    assert_eq!(
        text.matches(from).count(),
        1,
        "fixture edit `{from}` must be unique"
    );
    text.replacen(from, to, 1)
}

fn field_of(e: &SimError) -> &str {
    match e {
        SimError::InvalidField { field, .. } => field,
        other => panic!("expected an InvalidField error, got {other:?}"),
    }
}

#[test]
fn bad_vehicle_files_name_the_field() {
    let path = "bad.ron";
    // Missing field: RON/serde name it.
    let e =
        Vehicle::from_ron_str(&edited("    wheelbase: 3.378,\n", ""), path).expect_err("missing");
    assert!(
        matches!(e, SimError::Core(ormp_core::CoreError::Ron { .. })),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("wheelbase") && e.to_string().contains(path),
        "{e}"
    );
    // Unknown field.
    let e = Vehicle::from_ron_str(
        &edited(
            "    track: 1.819,\n",
            "    track: 1.819,\n    tracks: 2.0,\n",
        ),
        path,
    )
    .expect_err("unknown");
    assert!(e.to_string().contains("tracks"), "{e}");
    // Negative mass.
    let e = Vehicle::from_ron_str(&edited("mass: 2422.74,", "mass: -2422.74,"), path)
        .expect_err("mass");
    assert_eq!(field_of(&e), "mass");
    assert!(e.to_string().contains(path), "{e}");
    // Negative unsprung mass (rear axle, the second occurrence is edited by context).
    let text = mobility_sim::vehicle::HMMWV_RON;
    let k = text.rfind("unsprung_mass: 105.44").expect("rear unsprung");
    let bad = format!(
        "{}unsprung_mass: -1.0{}",
        &text[..k],
        &text[k + "unsprung_mass: 105.44".len()..]
    );
    let e = Vehicle::from_ron_str(&bad, path).expect_err("unsprung");
    assert_eq!(field_of(&e), "rear.unsprung_mass");
    // NaN tyre radius.
    let k = text.find("radius: 0.467").expect("front radius");
    let bad = format!(
        "{}radius: NaN{}",
        &text[..k],
        &text[k + "radius: 0.467".len()..]
    );
    let e = Vehicle::from_ron_str(&bad, path).expect_err("nan");
    assert_eq!(field_of(&e), "front.tyre.radius");
    // A torque curve out of order.
    let e = Vehicle::from_ron_str(&edited("(1700.0, 788.0)", "(1500.0, 788.0)"), path)
        .expect_err("curve");
    assert_eq!(field_of(&e), "engine.torque_curve[10].0");
    // Efficiency above one.
    let e = Vehicle::from_ron_str(&edited("efficiency: 0.88,", "efficiency: 1.2,"), path)
        .expect_err("eta");
    assert_eq!(field_of(&e), "driveline.efficiency");
    // CoG outside the wheelbase.
    let e = Vehicle::from_ron_str(
        &edited("cog_to_front_axle: 1.64,", "cog_to_front_axle: 4.0,"),
        path,
    )
    .expect_err("cog");
    assert_eq!(field_of(&e), "cog_to_front_axle");
    // Empty gear list.
    let e = Vehicle::from_ron_str(
        &edited("gear_ratios: [0.2, 0.4, 0.8],", "gear_ratios: [],"),
        path,
    )
    .expect_err("gears");
    assert_eq!(field_of(&e), "transmission.gear_ratios");
}

#[test]
fn bad_soil_files_name_the_field_and_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).expect("write");
        p
    };
    let good = "Soil(name: \"s\", k_phi: 2e6, k_c: 0.0, n: 1.1, cohesion: 0.0, friction_angle: 30.0, janosi_k: 0.01)";
    Soil::from_ron_file(write("good.ron", good)).expect("good soil");
    let cases = [
        ("missing.ron", good.replace("k_phi: 2e6, ", ""), "k_phi"),
        (
            "negative.ron",
            good.replace("cohesion: 0.0", "cohesion: -5.0"),
            "cohesion",
        ),
        (
            "nan.ron",
            good.replace("janosi_k: 0.01", "janosi_k: NaN"),
            "janosi_k",
        ),
        (
            "phi.ron",
            good.replace("friction_angle: 30.0", "friction_angle: 95.0"),
            "friction_angle",
        ),
        ("n.ron", good.replace("n: 1.1", "n: 0.0"), "n"),
        (
            "k.ron",
            good.replace("janosi_k: 0.01", "janosi_k: 0.0"),
            "janosi_k",
        ),
    ];
    for (file, text, field) in cases {
        let p = write(file, &text);
        let e = Soil::from_ron_file(&p).expect_err(file);
        let msg = e.to_string();
        assert!(msg.contains(field) && msg.contains(file), "{file}: {msg}");
        if !matches!(e, SimError::Core(ormp_core::CoreError::Ron { .. })) {
            assert_eq!(field_of(&e), field, "{file}");
        }
    }
    let e = Soil::from_ron_file(dir.path().join("absent.ron")).expect_err("absent");
    assert!(
        matches!(e, SimError::Core(ormp_core::CoreError::Io { .. }))
            && e.to_string().contains("absent.ron"),
        "{e}"
    );
}
