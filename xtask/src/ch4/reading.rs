//! What the `ch4` study says about Table 4.3's slope reading: the reading and its means
//! ([`slope_reading`]), SMR per slope ID ([`smr_by_slope_id`]) and the finding in words
//! ([`finding`]).

use std::fmt::Write as _;

use terrain_field::tables::{SlopeUnit, StatsTable};

use super::config::{Ch4Config, slope_reading_note};
use super::output::Combo;
use super::report::{GoCells, SlopeIdSmr, SlopeMean, SlopeReading};

/// The reading of `table`'s slope column (as the study reads it).
pub(crate) fn slope_reading(cfg: &Ch4Config, table: &StatsTable) -> SlopeReading {
    let means = table
        .slope
        .iter()
        .flat_map(|g| {
            g.ids.iter().filter_map(|s| {
                s.values.first().map(|v| SlopeMean {
                    slope_id: s.id,
                    printed: v.mean,
                    degrees: cfg.slopes.to_degrees(v.mean),
                })
            })
        })
        .collect();
    SlopeReading {
        unit: cfg.slopes,
        note: slope_reading_note(cfg.slopes),
        means,
    }
}

/// SMR per slope ID over the soils it meets on the map (`combos`), with its mean angle.
pub(crate) fn smr_by_slope_id(combos: &[Combo], reading: &SlopeReading) -> Vec<SlopeIdSmr> {
    let mut ids: Vec<i32> = combos.iter().map(|c| c.slope_id).collect();
    ids.dedup();
    ids.into_iter()
        .map(|id| {
            let of: Vec<&Combo> = combos.iter().filter(|c| c.slope_id == id).collect();
            let range = |f: &dyn Fn(&Combo) -> f64| {
                of.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                        (lo.min(f(c)), hi.max(f(c)))
                    })
            };
            SlopeIdSmr {
                slope_id: id,
                mean_deg: reading
                    .means
                    .iter()
                    .find(|m| m.slope_id == id)
                    .map_or(f64::NAN, |m| m.degrees),
                cells: of.iter().map(|c| c.cells).sum(),
                soils: of.len(),
                smr_gp: range(&|c| c.gp.smr),
                smr_sim: range(&|c| c.sim.smr),
            }
        })
        .collect()
}

/// The study's finding in words: the reading, which combinations the simulator says are GO
/// at the lowest target, the GO shares, and how far the surrogates are from the simulator.
pub(crate) fn finding(
    cfg: &Ch4Config,
    combos: &[Combo],
    go: &[GoCells],
    cells: usize,
    diffs: (f64, f64, f64),
) -> String {
    let lowest = cfg
        .reliability_targets
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let (reach, miss): (Vec<&Combo>, Vec<&Combo>) =
        combos.iter().partition(|c| c.sim.smr >= lowest);
    let list = |v: &[&Combo]| {
        v.iter()
            .map(|c| {
                format!(
                    "slope {} / soil {} ({:.3})",
                    c.slope_id, c.soil_id, c.sim.smr
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let shares: Vec<String> = go
        .iter()
        .map(|g| {
            format!(
                "{:.1} % at R_t = {}",
                100.0 * g.go_cells as f64 / cells as f64,
                g.r_t
            )
        })
        .collect();
    let mut o = String::new();
    let _ = match cfg.slopes {
        SlopeUnit::PercentGrade => write!(
            o,
            "Slope column read as percent grade (9.9-21.3 deg): the simulator-direct SMR \
             reaches R_t = {lowest} for {} of the map's {} ID combinations; below it: [{}]. \
             NO-GO comes from the steep slope IDs on the soft soils 5-6, which the layout puts \
             on its ridge and dunes. ",
            reach.len(),
            combos.len(),
            list(&miss)
        ),
        SlopeUnit::Degrees => write!(
            o,
            "Slope column read as printed (17.5-39 deg): with ORMP's terramechanics the HMMWV \
             cannot climb slope IDs 1-5 on any of Table 4.3's soils, so the GO/NO-GO maps are \
             degenerate (GO only on slope ID 6); the simulator-direct SMR reaches R_t = \
             {lowest} only for [{}]. The dissertation's Fig. 4.18 is mostly GO: the difference \
             comes from the reading and the physics, not the reliability method. ",
            list(&reach)
        ),
    };
    let (stage1, refined, steep) = diffs;
    let _ = write!(
        o,
        "GO share {}. Surrogate vs simulator-direct SMR per ID combination: the first-stage GP \
         (AK-MCS over the Table 4.2 box, as in the dissertation) is off by up to {stage1:.3}, \
         since Table 4.3's soils sit at the box's edges; after map refinement the maps' GP is \
         off by up to {refined:.3} over all combinations ({steep:.3} over slope IDs 1-4).",
        shares.join(", ")
    );
    o
}
