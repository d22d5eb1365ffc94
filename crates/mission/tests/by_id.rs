//! A slope-ID mission's SMR-by-ID map and MMR_v over ID maps (`mission::by_id`) against
//! closed forms. With a speed model that fails exactly where the slope exceeds 18 deg and
//! a slope ID distributed N(16, 2^2), a cell's SMR is `Phi(1)`; along a path of `n` speed
//! points the MMR is `Phi(1)` when the slope field is fully correlated (one draw for the
//! whole path) and `Phi(1)^n` when its points are independent (Eq. 3.28 at both limits).

use std::collections::BTreeMap;
use std::path::Path;

use mission::by_id::{id_gonogo, id_mmr_check};
use mission::gonogo::SMR_NODATA;
use mission::inputs::Inputs;
use reliability::smr::model::SpeedModel;
use statrs::distribution::{ContinuousCDF, Normal};
use terrain_field::tables::StatsTable;
use terrain_field::{GeoRef, Grid};

/// `V = 20 - slope_deg`: below the 2 m/s threshold exactly where the slope exceeds 18 deg.
struct Linear;

impl SpeedModel for Linear {
    fn dim(&self) -> usize {
        7
    }
    fn predict(
        &self,
        x: &[f64],
        mean: &mut [f64],
        std: Option<&mut [f64]>,
    ) -> reliability::Result<()> {
        for (m, row) in mean.iter_mut().zip(x.chunks_exact(7)) {
            *m = 20.0 - row[0];
        }
        if let Some(s) = std {
            s.fill(0.0);
        }
        Ok(())
    }
}

fn table(length: f64) -> StatsTable {
    let soil = "(mean: 1.0, std: 0.01, lengths: Some((50.0, 50.0)))";
    let text = format!(
        r#"(
    table: "closed form",
    length_unit: Metres,
    water_id: Some(9),
    height: None,
    slope: Some((
        parameters: [(name: "slope", symbol: "s", unit: "deg")],
        ids: [(id: 1, values: [(mean: 16.0, std: 2.0, lengths: Some(({length}, {length})))])],
    )),
    soil: (
        parameters: [
            (name: "k_phi", symbol: "a", unit: "-"), (name: "k_c", symbol: "b", unit: "-"),
            (name: "n", symbol: "c", unit: "-"), (name: "cohesion", symbol: "d", unit: "-"),
            (name: "friction_angle", symbol: "e", unit: "-"),
            (name: "janosi_k", symbol: "f", unit: "-"),
        ],
        ids: [(id: 1, values: [{soil}, {soil}, {soil}, {soil}, {soil}, {soil}])],
    ),
)"#
    );
    StatsTable::from_ron_str(&text, Path::new("closed_form.ron")).expect("table")
}

/// A 12 x 3 map of 10 m cells, slope ID 1 and soil ID 1 everywhere but one water cell.
fn inputs(length: f64) -> Inputs {
    let geo = GeoRef {
        xll: 0.0,
        yll: 0.0,
        cellsize: 10.0,
        nodata: -9999.0,
    };
    let slope = Grid::from_vec(12, 3, geo, vec![1; 36]).expect("slope");
    let mut soil = vec![1; 36];
    soil[0] = 9;
    Inputs {
        height: None,
        height_nodata: 0,
        slope_ids: Some(slope),
        soil_ids: Grid::from_vec(12, 3, geo, soil).expect("soil"),
        table: table(length),
        vehicle: mobility_sim::Vehicle::hmmwv().expect("hmmwv"),
        soil_cells: BTreeMap::new(),
    }
}

fn phi1() -> f64 {
    Normal::new(0.0, 1.0).expect("normal").cdf(1.0)
}

#[test]
fn smr_by_id_is_the_closed_form_and_water_is_no_go() {
    let n = 20_000;
    let maps = id_gonogo(&inputs(100.0), &Linear, 2.0, 0.8, (n, 3)).expect("maps");
    let p = phi1();
    let tol = 4.0 * (p * (1.0 - p) / n as f64).sqrt();
    let smr = maps.smr.data();
    assert_eq!(smr[0], SMR_NODATA, "the water cell has no SMR");
    for &v in &smr[1..] {
        assert!(
            (v - p).abs() < tol,
            "SMR {v} against Phi(1) = {p:.5} +- {tol:.4}"
        );
    }
    // One estimate per ID pair: every land cell holds the same value.
    assert!(smr[1..].iter().all(|v| *v == smr[1]));
    assert_eq!(
        maps.gonogo.go_count(),
        35,
        "every land cell is GO at R_v = 0.8 < Phi(1)"
    );
    let none = id_gonogo(&inputs(100.0), &Linear, 2.0, 0.9, (n, 3)).expect("maps");
    assert_eq!(
        none.gonogo.go_count(),
        0,
        "no cell is GO at R_v = 0.9 > Phi(1)"
    );
}

#[test]
fn mmr_over_id_maps_reaches_both_correlation_limits() {
    let path = [[15.0, 15.0], [105.0, 15.0]];
    let samples = 20_000;
    let p = phi1();
    // Fully correlated: one slope for the whole path.
    let c = id_mmr_check(&inputs(1e7), &Linear, &path, (2.0, 10.0), (samples, 5)).expect("mmr");
    let npts = c.along.len();
    assert!(npts >= 9, "{npts} speed points");
    let tol = 4.0 * (p * (1.0 - p) / samples as f64).sqrt();
    assert!(
        (c.mmr_v.value - p).abs() < tol,
        "correlated MMR {} against Phi(1) = {p:.5}",
        c.mmr_v.value
    );
    // Independent points: the product of the SMRs.
    let i = id_mmr_check(&inputs(1e-3), &Linear, &path, (2.0, 10.0), (samples, 5)).expect("mmr");
    assert_eq!(i.along.len(), npts);
    let q = p.powi(npts as i32);
    let tol = 4.0 * (q * (1.0 - q) / samples as f64).sqrt();
    assert!(
        (i.mmr_v.value - q).abs() < tol,
        "independent MMR {} against Phi(1)^{npts} = {q:.5}",
        i.mmr_v.value
    );
    // Along the path the MMR only falls, from about Phi(1) to the whole path's.
    for w in i.along.windows(2) {
        assert!(w[1].1 <= w[0].1 && w[1].0 > w[0].0);
    }
    assert!((i.along[0].1 - p).abs() < 4.0 * (p * (1.0 - p) / samples as f64).sqrt());
    assert_eq!(i.along.last().map(|a| a.1), Some(i.mmr_v.value));
    // Each point alone is as mobile as a cell.
    assert!((i.min_point_smr - p).abs() < 0.02, "{}", i.min_point_smr);
}
