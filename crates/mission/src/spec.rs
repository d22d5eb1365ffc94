//! The mission file (RON): what a user brings to one planning run, field by field.
//!
//! A mission names its maps, its statistics table and its vehicle, the start and goal, the
//! failure thresholds and reliability targets, the planner and the Monte Carlo sizes. File
//! paths are relative to the mission file's folder. Every section after `targets` may be
//! left out; its defaults are those of [`PlannerSpec::default`], [`MonteCarloSpec::default`]
//! and [`SurrogateSpec::default`]. Unknown fields are errors (a misspelt field is not
//! silently ignored). `fixtures/missions/jacksboro.ron` is an annotated example.
//!
//! [`MissionSpec::check`] refuses values outside their valid range with the field's name;
//! the maps and table are read and cross-checked later ([`crate::inputs`]).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{MissionError, Result};

/// Largest mission file read (bytes): a mission is a page of settings.
pub const MAX_MISSION_BYTES: u64 = 1 << 20;

/// The vehicle of a mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub enum VehicleSource {
    /// The built-in HMMWV (`mobility_sim::Vehicle::hmmwv`, PHYSICS-NOTES.md).
    #[default]
    Hmmwv,
    /// The built-in John Deere Gator.
    Gator,
    /// A vehicle file (`fixtures/vehicles/*.ron`), relative to the mission file.
    File(PathBuf),
}

/// Failure thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thresholds {
    /// The vehicle fails where its maximum attainable speed is below this (m/s; `v_e` of
    /// Eqs. 4.8 and 5.4).
    pub speed: f64,
    /// ... or where the magnitude of its vertical acceleration exceeds this (m/s^2; `a_th`
    /// of Eq. 5.28).
    pub accel: f64,
}

/// Reliability targets, each in (0, 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Targets {
    /// `R_v`: the share of Monte Carlo samples that must stay mobile along the whole path
    /// (MMR_v, Eq. 5.10), and of every GO cell (Eq. 5.36).
    pub speed: f64,
    /// `R_a`: the share that must keep the vertical acceleration within its threshold
    /// (MMR_a, Eq. 5.29). Verified on the final path with the ride simulator.
    pub accel: f64,
}

/// The planning algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum PlannerKind {
    /// A* on the 8-connected grid of GO cells: the shortest GO path (Ch. 4's planning;
    /// MMR is verified afterwards, not enforced).
    AStar,
    /// Dijkstra on the same grid (equal lengths to A*; a cross-check).
    Dijkstra,
    /// RRT* on the GO/NO-GO map (Sec. 5.1.3).
    RrtStar,
    /// R-RRT* on the GO/NO-GO map: every node's path keeps MMR_v >= R_v on the planning
    /// samples (Sec. 5.2.4 with Alg. 5.2's GO/NO-GO check first).
    #[default]
    RRrtStar,
    /// MC-RRT* (Alg. 5.1): every node's path keeps MMR_v >= R_v and MMR_a >= R_a on the
    /// planning samples, MMR_a by the `accel` model stepped along it (Eq. 5.29); on the
    /// passable map (every cell with soil), without the GO/NO-GO check.
    McRrtStar,
    /// MC-RRT*-2 (Alg. 5.2): MC-RRT* on the GO/NO-GO map (the GO check first).
    McRrtStar2,
}

impl PlannerKind {
    /// Whether the planner works on a slope-ID mission (it reads no heights).
    pub fn works_on_slope_ids(self) -> bool {
        matches!(
            self,
            PlannerKind::AStar | PlannerKind::Dijkstra | PlannerKind::RrtStar
        )
    }

    /// The name in reports.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::AStar => "A*",
            PlannerKind::Dijkstra => "Dijkstra",
            PlannerKind::RrtStar => "RRT*",
            PlannerKind::RRrtStar => "R-RRT*",
            PlannerKind::McRrtStar => "MC-RRT*",
            PlannerKind::McRrtStar2 => "MC-RRT*-2",
        }
    }

    /// Whether the planner checks MMR_a with the `accel` model.
    pub fn checks_accel(self) -> bool {
        matches!(self, PlannerKind::McRrtStar | PlannerKind::McRrtStar2)
    }
}

/// RRT*'s neighbour sets (`planners::Neighbours` under RON-friendly names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum NeighbourSpec {
    /// The `ceil(k_rrt ln n)` nearest nodes (k-nearest RRT*).
    #[default]
    KNearest,
    /// The nodes within the shrinking radius of Eq. 5.2.
    Radius,
}

impl NeighbourSpec {
    /// The planner's mode.
    pub fn mode(self) -> planners::Neighbours {
        match self {
            NeighbourSpec::KNearest => planners::Neighbours::KNearest,
            NeighbourSpec::Radius => planners::Neighbours::Radius,
        }
    }
}

/// Settings of the planner. Lengths left `None` follow the height map's cell size `c`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerSpec {
    /// The algorithm.
    pub kind: PlannerKind,
    /// RRT* iterations.
    pub iterations: usize,
    /// Longest RRT* step (m; `None`: 3 c).
    pub range: Option<f64>,
    /// Share of RRT* samples drawn at the goal.
    pub goal_bias: f64,
    /// RRT*'s neighbour sets.
    pub neighbours: NeighbourSpec,
    /// Cell of the GO/NO-GO map (m; `None`: c).
    pub gonogo_cell: Option<f64>,
    /// Arc length between speed checks along a path (m; `None`: c / 2).
    pub speed_spacing: Option<f64>,
    /// Base of the central differences of a grade (m; `None`: c).
    pub slope_step: Option<f64>,
    /// Shorten the found path by cutting corners that stay feasible.
    pub shortcut: bool,
}

impl Default for PlannerSpec {
    fn default() -> Self {
        PlannerSpec {
            kind: PlannerKind::RRrtStar,
            iterations: 1500,
            range: None,
            goal_bias: 0.1,
            neighbours: NeighbourSpec::KNearest,
            gonogo_cell: None,
            speed_spacing: None,
            slope_step: None,
            shortcut: true,
        }
    }
}

/// Monte Carlo sizes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MonteCarloSpec {
    /// Samples of the map's fields the GO/NO-GO map and the planner use.
    pub planning: usize,
    /// Fresh samples (another seed) on which the final path's MMR_v is estimated.
    pub verification: usize,
    /// Fresh terrains on which the ride simulator drives the final path (MMR_a) and the
    /// speed simulator re-checks its speed points (MMR_v by the physics).
    pub physics_terrains: usize,
    /// Retained KL energy of the map-wide fields.
    pub energy: f64,
    /// Node spacing of the KL expansions (m; `None`: c / 2).
    pub node_spacing: Option<f64>,
}

impl Default for MonteCarloSpec {
    fn default() -> Self {
        MonteCarloSpec {
            planning: 500,
            verification: 5000,
            physics_terrains: 20,
            energy: 0.95,
            node_spacing: None,
        }
    }
}

/// How the physics re-check drives the path: a speed profile that brakes for corners
/// (`mobility_sim::ride::cornering_profile`), at most `top_speed` elsewhere. MMR_a depends
/// on it: a jolt grows with the square of the speed over a dip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RideSpec {
    /// Speed away from corners (m/s).
    pub top_speed: f64,
    /// Largest lateral acceleration in a corner (m/s^2).
    pub lateral_accel: f64,
    /// Spacing (m of travel) at which the vertical acceleration is read: `|a|` is the mean
    /// over each `ds` of the path (`narx_ensemble::ride`), the spatial index of Eq. 5.28 and
    /// the step of the `accel` model, so that the planner and the verification judge one
    /// quantity against `a_th`. (The report also gives the largest raw `|a|` of the 200 Hz
    /// record.)
    pub ds: f64,
}

impl Default for RideSpec {
    fn default() -> Self {
        RideSpec {
            top_speed: 12.0,
            lateral_accel: 3.0,
            ds: 5.0,
        }
    }
}

/// The speed surrogate: AK-MCS with U learning on the vehicle's simulator (Eqs. 5.7-5.9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurrogateSpec {
    /// Initial Latin-hypercube points.
    pub initial: usize,
    /// Most simulator calls (initial design included).
    pub max_calls: usize,
    /// Stop when the least U over the population reaches this (Eq. 5.9: 2).
    pub u_stop: f64,
    /// Population rows per soil ID of the table (slope uniform over the box, the soil's
    /// parameters from its distribution).
    pub population_per_soil: usize,
    /// Steepest grade of the input box (deg).
    pub max_slope_deg: f64,
    /// Seed of the population, the initial design and the GP fits (its own, so that
    /// missions with other seeds share a cached surrogate).
    pub seed: u64,
}

impl Default for SurrogateSpec {
    fn default() -> Self {
        SurrogateSpec {
            initial: 40,
            max_calls: 500,
            u_stop: 2.0,
            population_per_soil: 2000,
            max_slope_deg: 35.0,
            seed: 1,
        }
    }
}

/// An external speed simulator speaking JSON lines (`{"id":N,"x":[..]}` in,
/// `{"id":N,"y":[speed]}` out; `mobility_sim::simulator::external`), in place of the
/// built-in maximum-speed solver. Its inputs are `[slope_deg, soil parameters...]` in the
/// table's order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalSpec {
    /// Program and arguments (the program is looked up on `PATH` unless a path).
    pub command: Vec<String>,
    /// Longest wait for one reply (s).
    #[serde(default = "default_timeout")]
    pub timeout_s: f64,
}

fn default_timeout() -> f64 {
    60.0
}

/// A mission (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSpec {
    /// A short name for reports.
    pub name: String,
    /// Mean height map (`.asc`, or single-band GeoTIFF `.tif`; metres). Give this or
    /// `slope_ids`.
    #[serde(default)]
    pub height: Option<PathBuf>,
    /// Slope-ID map (IDs of the table's slope statistics, Tables 3.1 / 4.3) in place of a
    /// height map: the slope of a cell is its ID's random field, read in the table's slope
    /// unit. Such a mission has no heights, so it plans with A*, Dijkstra or RRT* on the
    /// SMR-by-ID GO/NO-GO map (Eqs. 4.8, 4.15), verifies MMR_v over the ID maps (Eq. 3.28)
    /// and rides nothing (MMR_a is not assessed).
    #[serde(default)]
    pub slope_ids: Option<PathBuf>,
    /// Soil-ID map on the same grid (IDs of the table; NODATA or the table's water ID are
    /// impassable).
    pub soil_ids: PathBuf,
    /// Statistics table (`terrain_field::tables::StatsTable`): with a height map, the
    /// height's uncertainty (standard deviation, correlation lengths); with a slope-ID map,
    /// every slope ID's slope; and every soil ID's six parameters.
    pub table: PathBuf,
    /// The vehicle.
    #[serde(default)]
    pub vehicle: VehicleSource,
    /// Start (map units, the rasters' frame).
    pub start: [f64; 2],
    /// Goal.
    pub goal: [f64; 2],
    /// Failure thresholds.
    pub thresholds: Thresholds,
    /// Reliability targets.
    pub targets: Targets,
    /// The planner.
    #[serde(default)]
    pub planner: PlannerSpec,
    /// Monte Carlo sizes.
    #[serde(default)]
    pub monte_carlo: MonteCarloSpec,
    /// The speed surrogate.
    #[serde(default)]
    pub surrogate: SurrogateSpec,
    /// How the physics re-check drives.
    #[serde(default)]
    pub ride: RideSpec,
    /// Seed of every random choice.
    #[serde(default)]
    pub seed: u64,
    /// An external speed simulator (optional).
    #[serde(default)]
    pub simulator: Option<ExternalSpec>,
    /// The model of the vertical acceleration of MC-RRT* and MC-RRT*-2
    /// ([`crate::accel`]): `Train((..))` on rides over the mission's map (the default), or
    /// `File("accel.ron")`, an `ormp narx train` model with lead 0 and `ds` = `ride.ds`
    /// (relative to the mission file). Unused by the other planners.
    #[serde(default)]
    pub accel: crate::accel::AccelSource,
}

/// A mission with its paths resolved against its file's folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// The file's settings (paths as written).
    pub spec: MissionSpec,
    /// The mission file.
    pub file: PathBuf,
    /// Its folder (the base of relative paths).
    pub base: PathBuf,
}

impl Mission {
    /// Reads and checks a mission file.
    pub fn load(path: impl AsRef<Path>) -> Result<Mission> {
        let path = path.as_ref();
        let meta = std::fs::metadata(path).map_err(|e| {
            MissionError::invalid("mission", path.display(), format!("cannot read: {e}"))
        })?;
        if meta.len() > MAX_MISSION_BYTES {
            return Err(MissionError::invalid(
                "mission",
                path.display(),
                format!(
                    "{} bytes: a mission file is at most {MAX_MISSION_BYTES} bytes",
                    meta.len()
                ),
            ));
        }
        let text = std::fs::read_to_string(path).map_err(|e| {
            MissionError::invalid("mission", path.display(), format!("cannot read: {e}"))
        })?;
        Self::from_str(&text, path)
    }

    /// Parses and checks mission text; `path` labels errors and is the base of relative
    /// paths.
    pub fn from_str(text: &str, path: &Path) -> Result<Mission> {
        let spec: MissionSpec = ormp_core::ron_io::parse_ron_implicit_some(text, path)?;
        spec.check()?;
        let base = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        Ok(Mission {
            spec,
            file: path.to_path_buf(),
            base,
        })
    }

    /// `p` resolved against the mission's folder (absolute paths unchanged).
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base.join(p)
        }
    }
}

fn positive(name: &str, v: f64) -> Result<()> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(MissionError::invalid(name, v, "must be a positive number"))
    }
}

fn count(name: &str, v: usize, lo: usize, hi: usize) -> Result<()> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(MissionError::invalid(
            name,
            v,
            format!("must be between {lo} and {hi}"),
        ))
    }
}

impl MissionSpec {
    /// Refuses values outside their valid range, naming the field.
    pub fn check(&self) -> Result<()> {
        match (&self.height, &self.slope_ids) {
            (Some(_), Some(_)) => {
                return Err(MissionError::invalid(
                    "slope_ids",
                    "given with `height`",
                    "give a height map or a slope-ID map, not both",
                ));
            }
            (None, None) => {
                return Err(MissionError::invalid(
                    "height",
                    "missing",
                    "give the height map (`height: \"h.asc\"`) or a slope-ID map \
                     (`slope_ids: \"s.asc\"` with the table's slope statistics)",
                ));
            }
            (None, Some(_)) if !self.planner.kind.works_on_slope_ids() => {
                return Err(MissionError::invalid(
                    "planner.kind",
                    self.planner.kind.name(),
                    "a slope-ID map carries no heights, which this planner reads along its \
                     paths (grades, rides); choose AStar, Dijkstra or RrtStar, or give a \
                     height map",
                ));
            }
            _ => {}
        }
        if self.name.trim().is_empty() {
            return Err(MissionError::invalid(
                "name",
                "\"\"",
                "give the mission a name",
            ));
        }
        for (name, p) in [("start", self.start), ("goal", self.goal)] {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(MissionError::invalid(
                    name,
                    format!("({}, {})", p[0], p[1]),
                    "coordinates must be finite numbers",
                ));
            }
        }
        if self.start == self.goal {
            return Err(MissionError::invalid(
                "goal",
                format!("({}, {})", self.goal[0], self.goal[1]),
                "the goal is the start",
            ));
        }
        positive("thresholds.speed", self.thresholds.speed)?;
        positive("thresholds.accel", self.thresholds.accel)?;
        for (name, t) in [
            ("targets.speed", self.targets.speed),
            ("targets.accel", self.targets.accel),
        ] {
            if !(t > 0.0 && t < 1.0) {
                return Err(MissionError::invalid(
                    name,
                    t,
                    "a reliability target lies strictly between 0 and 1",
                ));
            }
        }
        let p = &self.planner;
        count("planner.iterations", p.iterations, 1, 10_000_000)?;
        if !(0.0..1.0).contains(&p.goal_bias) {
            return Err(MissionError::invalid(
                "planner.goal_bias",
                p.goal_bias,
                "a share in [0, 1)",
            ));
        }
        for (name, v) in [
            ("planner.range", p.range),
            ("planner.gonogo_cell", p.gonogo_cell),
            ("planner.speed_spacing", p.speed_spacing),
            ("planner.slope_step", p.slope_step),
            ("monte_carlo.node_spacing", self.monte_carlo.node_spacing),
        ] {
            if let Some(v) = v {
                positive(name, v)?;
            }
        }
        let m = &self.monte_carlo;
        count("monte_carlo.planning", m.planning, 1, 100_000)?;
        count("monte_carlo.verification", m.verification, 1, 1_000_000)?;
        count(
            "monte_carlo.physics_terrains",
            m.physics_terrains,
            0,
            10_000,
        )?;
        if !(m.energy > 0.0 && m.energy <= 1.0) {
            return Err(MissionError::invalid(
                "monte_carlo.energy",
                m.energy,
                "a share of the KL energy in (0, 1]",
            ));
        }
        let s = &self.surrogate;
        count("surrogate.initial", s.initial, 2, 10_000)?;
        count("surrogate.max_calls", s.max_calls, s.initial, 100_000)?;
        positive("surrogate.u_stop", s.u_stop)?;
        count(
            "surrogate.population_per_soil",
            s.population_per_soil,
            1,
            1_000_000,
        )?;
        if !(s.max_slope_deg > 0.0 && s.max_slope_deg < 90.0) {
            return Err(MissionError::invalid(
                "surrogate.max_slope_deg",
                s.max_slope_deg,
                "a grade in degrees, in (0, 90)",
            ));
        }
        positive("ride.top_speed", self.ride.top_speed)?;
        positive("ride.lateral_accel", self.ride.lateral_accel)?;
        positive("ride.ds", self.ride.ds)?;
        if let crate::accel::AccelSource::Train(t) = &self.accel {
            t.check()?;
        }
        if let Some(e) = &self.simulator {
            if e.command.is_empty() || e.command[0].trim().is_empty() {
                return Err(MissionError::invalid(
                    "simulator.command",
                    "[]",
                    "name the program, e.g. [\"python3\", \"my_sim.py\"]",
                ));
            }
            positive("simulator.timeout_s", e.timeout_s)?;
        }
        Ok(())
    }
}
