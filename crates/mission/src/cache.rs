//! The cache of a mission's results after the surrogate: the SMR map, the path and its
//! verification, keyed by everything they depend on ([`ResultKey`]): the surrogate's own
//! cache entry (itself a hash of the vehicle, box, soils, threshold and AK-MCS settings),
//! the maps' and table's contents (hashed, so that a moved file still hits), the start,
//! goal, thresholds, targets, planner, Monte Carlo and ride settings, the seed, the
//! acceleration model's identity (MC-RRT*) and [`RESULTS_VERSION`].
//!
//! As for the surrogate ([`crate::speed`]), an entry `<cache>/result-<hash>/` is used only
//! when its stored key equals the key byte for byte. Floating-point values round-trip
//! exactly through JSON, so a run from the cache writes the same `report.json`, byte for
//! byte, as the run that filled it (tested).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use terrain_field::{GeoRef, Grid};

use crate::error::{MissionError, Result};
use crate::gonogo::SmrGoNoGo;
use crate::inputs::Inputs;
use crate::route::Route;
use crate::spec::{
    MissionSpec, MonteCarloSpec, PlannerSpec, RideSpec, Targets, Thresholds, VehicleSource,
};
use crate::verify::{MmrCheck, PhysicsCheck};

/// FNV-1a, 64 bits.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn hash_f64(v: &[f64]) -> String {
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    format!("{:016x}", fnv1a(&bytes))
}

/// Version of the recipe of the results (maps, planning, verification): part of the key,
/// raised whenever what they hold or how they are computed changes (2: MMR_a on `|a|`
/// averaged over `ride.ds`, slope-ID missions, the MC planners).
pub const RESULTS_VERSION: &str = concat!("mission-results/2 ormp ", env!("CARGO_PKG_VERSION"));

/// What the results depend on (module docs).
#[derive(Debug, Clone, Serialize)]
pub struct ResultKey<'a> {
    /// The recipe's version.
    pub model_version: &'static str,
    /// The surrogate's cache entry name.
    pub surrogate: String,
    /// Height grid: size, georeference, hash of the values (`None` on a slope-ID mission).
    pub height: Option<((usize, usize), [f64; 4], String)>,
    /// Slope-ID grid of a slope-ID mission: size, georeference, hash of the IDs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slope_ids: Option<((usize, usize), [f64; 4], String)>,
    /// Soil grid: size, georeference, hash of the IDs.
    pub soil: ((usize, usize), [f64; 4], String),
    /// The table, as RON.
    pub table: String,
    /// The vehicle.
    pub vehicle: &'a VehicleSource,
    /// Start and goal.
    pub endpoints: ([f64; 2], [f64; 2]),
    /// Thresholds.
    pub thresholds: &'a Thresholds,
    /// Targets.
    pub targets: &'a Targets,
    /// Planner.
    pub planner: &'a PlannerSpec,
    /// Monte Carlo sizes.
    pub monte_carlo: &'a MonteCarloSpec,
    /// Ride settings.
    pub ride: &'a RideSpec,
    /// Seed.
    pub seed: u64,
    /// The acceleration model of MC-RRT* (its identity: the cache entry of a trained one,
    /// a hash of a model file's bytes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel: Option<String>,
}

fn geo4(g: &GeoRef) -> [f64; 4] {
    [g.xll, g.yll, g.cellsize, g.nodata]
}

impl<'a> ResultKey<'a> {
    /// The key of `spec` on `inputs` with the surrogate entry `surrogate`.
    pub fn new(spec: &'a MissionSpec, inputs: &Inputs, surrogate: String) -> Result<Self> {
        let s = &inputs.soil_ids;
        let id_hash = |g: &terrain_field::Grid<i32>| {
            let ids: Vec<f64> = g.data().iter().map(|&v| f64::from(v)).collect();
            ((g.ncols(), g.nrows()), geo4(g.geo()), hash_f64(&ids))
        };
        Ok(ResultKey {
            model_version: RESULTS_VERSION,
            surrogate,
            height: inputs
                .height
                .as_ref()
                .map(|h| ((h.ncols(), h.nrows()), geo4(h.geo()), hash_f64(h.data()))),
            slope_ids: inputs.slope_ids.as_ref().map(id_hash),
            soil: id_hash(s),
            table: ormp_core::ron_io::to_ron_string(&inputs.table)?,
            vehicle: &spec.vehicle,
            endpoints: (spec.start, spec.goal),
            thresholds: &spec.thresholds,
            targets: &spec.targets,
            planner: &spec.planner,
            monte_carlo: &spec.monte_carlo,
            ride: &spec.ride,
            seed: spec.seed,
            accel: None,
        })
    }

    /// The key with the acceleration model's identity.
    pub fn with_accel(mut self, accel: Option<String>) -> Self {
        self.accel = accel;
        self
    }

    /// The key as JSON.
    pub fn text(&self) -> Result<String> {
        serde_json::to_string_pretty(self)
            .map_err(|e| MissionError::invalid("cache key", "-", e.to_string()))
    }
}

/// A cached result.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ResultEntry {
    /// SMR raster: columns, rows, georeference `[xll, yll, cellsize, nodata]`, values.
    pub smr: (usize, usize, [f64; 4], Vec<f64>),
    /// KL terms of the planning samples' expansions.
    pub kl_terms: Vec<usize>,
    /// The path.
    pub route: Route,
    /// Its MMR_v check.
    pub check: MmrCheck,
    /// Its physics check.
    pub physics: Option<PhysicsCheck>,
}

impl ResultEntry {
    /// The SMR and GO/NO-GO maps at target `R_v`.
    pub fn maps(&self, target: f64) -> Result<SmrGoNoGo> {
        let (nc, nr, g, ref v) = self.smr;
        let geo = GeoRef {
            xll: g[0],
            yll: g[1],
            cellsize: g[2],
            nodata: g[3],
        };
        SmrGoNoGo::from_smr(Grid::from_vec(nc, nr, geo, v.clone())?, target)
    }

    /// The entry of a computed result.
    pub fn of(
        maps: &SmrGoNoGo,
        kl_terms: &[usize],
        route: &Route,
        check: &MmrCheck,
        physics: Option<&PhysicsCheck>,
    ) -> ResultEntry {
        let g = &maps.smr;
        ResultEntry {
            smr: (g.ncols(), g.nrows(), geo4(g.geo()), g.data().to_vec()),
            kl_terms: kl_terms.to_vec(),
            route: route.clone(),
            check: check.clone(),
            physics: physics.cloned(),
        }
    }
}

/// The entry folder of `key` under `cache`.
pub fn entry_dir(cache: &Path, key: &str) -> PathBuf {
    cache.join(format!("result-{:016x}", fnv1a(key.as_bytes())))
}

/// The entry at `dir` when its key is `key`.
pub fn load(dir: &Path, key: &str) -> Option<ResultEntry> {
    let stored = std::fs::read_to_string(dir.join("key.json")).ok()?;
    if stored != key {
        return None;
    }
    let text = std::fs::read_to_string(dir.join("result.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Writes an entry (into a temporary sibling folder renamed into place).
pub fn save(dir: &Path, key: &str, entry: &ResultEntry) -> Result<()> {
    commit_entry(dir, key, |tmp| {
        let text = serde_json::to_string(entry).map_err(|e| write_err(tmp, e))?;
        std::fs::write(tmp.join("result.json"), text).map_err(|e| write_err(tmp, e))
    })
}

/// A write error at `path`.
pub(crate) fn write_err(path: &Path, e: impl std::fmt::Display) -> MissionError {
    MissionError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes a cache entry `dir` whole or not at all: `key.json` and what `fill` writes go into a
/// temporary sibling folder, which then replaces `dir`. Every cache (surrogate, acceleration
/// model, results) writes its entries through this.
pub(crate) fn commit_entry(
    dir: &Path,
    key: &str,
    fill: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let parent = dir.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| write_err(parent, e))?;
    let name = dir
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let tmp = parent.join(format!(".tmp-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(|e| write_err(&tmp, e))?;
    std::fs::write(tmp.join("key.json"), key).map_err(|e| write_err(&tmp, e))?;
    fill(&tmp)?;
    let _ = std::fs::remove_dir_all(dir);
    std::fs::rename(&tmp, dir).map_err(|e| write_err(dir, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        // From the FNV reference test suite (Fowler, Noll, Vo).
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
