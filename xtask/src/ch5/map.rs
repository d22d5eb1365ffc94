//! The Ch. 5 map (Sec. 5.3.1, Fig. 5.8): the mean height `mu(x)` of Eq. 5.6 on 0.5 m cells
//! over 200 m x 200 m and the soil-ID map of Table 5.1's five soils, "artificially modified"
//! as the dissertation's is, so that the four planners of Sec. 5.3.3 differ.
//!
//! *Base.* A smooth height field with Table 5.1's statistics (mean 1.3 m, sd 0.45 m,
//! correlation length 30 m) and the soil IDs, both from [`crate::synth::ch5_maps`] on the soil
//! cell (1 m), the height interpolated bilinearly onto the 0.5 m raster.
//!
//! *Features.* In the frame of the START-GOAL line (axis `e` from START to GOAL, `n` its
//! left normal, i.e. north-west for this map):
//!
//! - a **knoll**, `A exp(-t^2 / 2 s_t^2 - y^2 / 2 s_y^2)` with `t`, `y` the coordinates along
//!   `e` and `n` from its centre, which lies `offset` south-east of the line's midpoint. The
//!   steep axis `s_t` is the line's direction; `s_y > s_t` elongates it across the line so
//!   the detours are not trivially short. The amplitude `A` is calibrated (bisection; the
//!   height is affine in `A`) so that the steepest uphill grade along the straight line,
//!   by a central difference over 2 m on the mean map, is the configured 23 deg: the
//!   HMMWV's quasi-static speed falls below `v_e = 2 m/s` at 22.5-24.2 deg on Table 5.1's
//!   soils, and the height uncertainty moves a grade by about `sqrt(2) 0.45 / 30 = 1.2 deg`
//!   (sd), so crossing fails often but not always. The knoll's own steepest grade (its
//!   centre line) is a little higher.
//! - a **rough patch** (Fig. 5.14's bumpy valley): a zero-mean Gaussian field (sd 0.2 m,
//!   correlation length 7 m; stream [`ROUGH_STREAM`] of the synth-maps domain) times a
//!   weight that is 1 inside the region and blends to 0 over `ramp` m at its border
//!   (smoothstep). The region starts `gap` m north-west of the line, covers the knoll's
//!   north-west flank and runs to the map's north-west edge, `half_width` m either side of
//!   the knoll along `e`. Every north-west route (the shorter detour) therefore either climbs
//!   the knoll or crosses the patch; the south-east detour is smooth and longer. Ch. 2's
//!   probes (sd 0.26 m, 8 m) gave full-throttle rms accelerations of about 5 m/s^2 with
//!   peaks of 13-28 m/s^2, so the patch exceeds `a_th = 5 m/s^2` almost surely.
//!
//! *Grades.* [`uphill_grade_deg`] is the grade a vehicle heading `dir` climbs (a downhill
//! grade reads 0 deg: downhill is treated as level, as the speed surrogate's box starts at
//! 0 deg); [`max_grade_grid`] the steepest grade of every cell (the gradient's magnitude by
//! central differences).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context as _;
use ormp_viz::{Category, LegendKind, Overlay};
use reliability::mmr::MapSamples;
use serde::Serialize;
use terrain_field::asc::{id_grid_to_f64, write_asc};
use terrain_field::synth::smooth_field;
use terrain_field::tables::StatsTable;
use terrain_field::{GeoRef, Grid};

use super::config::Ch5Config;
use super::figures::{self, push};

/// Stream of the synth-maps domain that draws the rough patch's field
/// (`crate::synth::ch5_maps` uses stream 0 for the height and 1-5 for the soils).
pub const ROUGH_STREAM: u64 = 16;

/// The knoll (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Knoll {
    /// Centre (m).
    pub centre: [f64; 2],
    /// Unit vector from START to GOAL (the knoll's steep axis).
    pub axis: [f64; 2],
    /// Calibrated amplitude `A` (m).
    pub amplitude_m: f64,
    /// Standard deviation along the axis (m).
    pub sigma_along_m: f64,
    /// Standard deviation across the axis (m).
    pub sigma_across_m: f64,
    /// Steepest grade (deg) of the mean map on the knoll outside the rough patch.
    pub max_grade_deg: f64,
    /// Steepest uphill grade (deg) along the straight START-GOAL line (the calibration
    /// target).
    pub line_grade_deg: f64,
    /// Where on the line it is (m).
    pub line_grade_at: [f64; 2],
}

impl Knoll {
    /// Coordinates of `p` along the axis and to its left (north-west) from the centre.
    fn frame(&self, p: [f64; 2]) -> (f64, f64) {
        let d = [p[0] - self.centre[0], p[1] - self.centre[1]];
        let n = left(self.axis);
        (
            d[0] * self.axis[0] + d[1] * self.axis[1],
            d[0] * n[0] + d[1] * n[1],
        )
    }

    /// The knoll's shape, `exp(-t^2 / 2 s_t^2 - y^2 / 2 s_y^2)` in `(0, 1]`.
    pub fn unit(&self, p: [f64; 2]) -> f64 {
        let (t, y) = self.frame(p);
        (-0.5 * (t / self.sigma_along_m).powi(2) - 0.5 * (y / self.sigma_across_m).powi(2)).exp()
    }
}

/// The rough patch (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RoughPatch {
    /// The point of the START-GOAL line beside the knoll's centre (m): the patch's frame.
    pub origin: [f64; 2],
    /// Unit vector from START to GOAL.
    pub axis: [f64; 2],
    /// Standard deviation of the added field (m).
    pub sd_m: f64,
    /// Its correlation length (m).
    pub length_m: f64,
    /// Start of the patch north-west of the line (m).
    pub gap_m: f64,
    /// Half-width along the axis of the full-weight region (m).
    pub half_width_m: f64,
    /// Blend width (m).
    pub ramp_m: f64,
    /// Measured rms of the added relief where the weight is 1 (m).
    pub rms_m: f64,
}

impl RoughPatch {
    /// The weight of the rough field at `p`: 1 inside, smoothstep to 0 over the ramp.
    pub fn weight(&self, p: [f64; 2]) -> f64 {
        let d = [p[0] - self.origin[0], p[1] - self.origin[1]];
        let n = left(self.axis);
        let t = d[0] * self.axis[0] + d[1] * self.axis[1];
        let y = d[0] * n[0] + d[1] * n[1];
        smoothstep((y - self.gap_m) / self.ramp_m)
            * smoothstep((self.half_width_m + self.ramp_m - t.abs()) / self.ramp_m)
    }
}

/// Which feature a point belongs to (for the ride statistics; [`Ch5Map::region`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Region {
    /// The smooth 30 m terrain.
    Smooth,
    /// The knoll (inside its 2-sigma ellipse, rough weight below 0.5).
    Knoll,
    /// Near a feature: the knoll's foot (2 to 3 sigma) or the rough patch's outer blend
    /// (weight above 0 and below 0.5).
    Near,
    /// The rough patch (weight at least 0.5).
    Rough,
}

impl Region {
    /// All three, in order.
    pub const ALL: [Region; 4] = [Region::Smooth, Region::Near, Region::Knoll, Region::Rough];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Region::Smooth => "smooth",
            Region::Knoll => "knoll",
            Region::Near => "near",
            Region::Rough => "rough",
        }
    }
}

/// Grade statistics of the mean map (deg).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GradeStats {
    /// Steepest grade of the smooth terrain (outside knoll and patch).
    pub smooth_max_deg: f64,
    /// Its 99th percentile.
    pub smooth_p99_deg: f64,
    /// Steepest grade in the rough patch (weight at least 0.5; includes the knoll's rough
    /// flank).
    pub rough_max_deg: f64,
    /// Steepest grade anywhere.
    pub map_max_deg: f64,
}

/// The Ch. 5 map (module docs): what the planning half plans on.
#[derive(Debug, Clone)]
pub struct Ch5Map {
    /// Mean height `mu(x)` (m, Eq. 5.6) on the study's cell (0.5 m).
    pub height_mean: Grid<f64>,
    /// Soil IDs 1-5 (Table 5.1) on the soil cell (1 m).
    pub soil_ids: Grid<i32>,
    /// START (m).
    pub start: [f64; 2],
    /// GOAL (m).
    pub goal: [f64; 2],
    /// The knoll.
    pub knoll: Knoll,
    /// The rough patch.
    pub rough: RoughPatch,
    /// Grades of the mean map.
    pub grades: GradeStats,
}

impl Ch5Map {
    /// Table 5.1, the statistics of the map's random fields.
    pub fn table(&self) -> StatsTable {
        terrain_field::tables::builtin::table_5_1()
    }

    /// `n` map-wide Monte Carlo samples of Table 5.1's fields over this map (height mean
    /// `mu(x)` = [`Ch5Map::height_mean`]) from `seed`, at the study's KL settings.
    pub fn map_samples(&self, cfg: &Ch5Config, n: usize, seed: u64) -> anyhow::Result<MapSamples> {
        MapSamples::new(
            &self.table(),
            Some(&self.height_mean),
            &self.soil_ids,
            &cfg.map_samples_options(n, seed),
        )
        .context("sampling Table 5.1's fields over the Ch. 5 map")
    }

    /// The feature at `p`.
    pub fn region(&self, p: [f64; 2]) -> Region {
        let (w, k) = (self.rough.weight(p), self.knoll.unit(p));
        if w >= 0.5 {
            Region::Rough
        } else if k >= (-2.0f64).exp() {
            Region::Knoll
        } else if w > 0.0 || k >= (-4.5f64).exp() {
            Region::Near
        } else {
            Region::Smooth
        }
    }

    /// Length of the straight START-GOAL line (m).
    pub fn straight_length(&self) -> f64 {
        (self.goal[0] - self.start[0]).hypot(self.goal[1] - self.start[1])
    }
}

/// `3x^2 - 2x^3` on `[0, 1]`, 0 below, 1 above.
fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The left normal of `v` (north-west of a south-west to north-east axis).
fn left(v: [f64; 2]) -> [f64; 2] {
    [-v[1], v[0]]
}

/// The grade (deg) that a vehicle at `p` heading `dir` (unit) climbs, by a central
/// difference over `step` m of the height `h`; downhill reads 0 deg. `None` where `h` is.
pub fn uphill_grade_deg(
    h: impl Fn([f64; 2]) -> Option<f64>,
    p: [f64; 2],
    dir: [f64; 2],
    step: f64,
) -> Option<f64> {
    let k = 0.5 * step;
    let ahead = h([p[0] + k * dir[0], p[1] + k * dir[1]])?;
    let behind = h([p[0] - k * dir[0], p[1] - k * dir[1]])?;
    Some(((ahead - behind) / step).max(0.0).atan().to_degrees())
}

/// The steepest grade (deg) of every cell of `h`: the gradient's magnitude by central
/// differences over `step` m (bilinear; clamped at the raster's edge).
pub fn max_grade_grid(h: &Grid<f64>, step: f64) -> anyhow::Result<Grid<f64>> {
    let [x0, y0, x1, y1] = h.extent();
    let at = |x: f64, y: f64| h.sample_bilinear(x.clamp(x0, x1), y.clamp(y0, y1));
    let k = 0.5 * step;
    let mut data = Vec::with_capacity(h.len());
    for (c, r, _) in h.iter_cells() {
        let [x, y] = h.cell_center(c, r);
        let (Some(e), Some(w), Some(n), Some(s)) =
            (at(x + k, y), at(x - k, y), at(x, y + k), at(x, y - k))
        else {
            anyhow::bail!("no height around ({x}, {y})");
        };
        data.push(((e - w) / step).hypot((n - s) / step).atan().to_degrees());
    }
    Ok(h.with_data(data)?)
}

/// Per point of the straight line (every `spacing` m), the uphill grades (as slopes, not
/// degrees) of `h0` and of `g` along the line, and the point.
fn line_profile(
    h0: &Grid<f64>,
    g: &Grid<f64>,
    start: [f64; 2],
    goal: [f64; 2],
    step: f64,
    spacing: f64,
) -> Vec<([f64; 2], f64, f64)> {
    let len = (goal[0] - start[0]).hypot(goal[1] - start[1]);
    let e = [(goal[0] - start[0]) / len, (goal[1] - start[1]) / len];
    let k = 0.5 * step;
    let n = ((len - step) / spacing).floor().max(0.0) as usize;
    let diff = |grid: &Grid<f64>, p: [f64; 2]| -> Option<f64> {
        let a = grid.sample_bilinear(p[0] + k * e[0], p[1] + k * e[1])?;
        let b = grid.sample_bilinear(p[0] - k * e[0], p[1] - k * e[1])?;
        Some((a - b) / step)
    };
    (0..=n)
        .filter_map(|i| {
            let s = k + i as f64 * spacing;
            let p = [start[0] + s * e[0], start[1] + s * e[1]];
            Some((p, diff(h0, p)?, diff(g, p)?))
        })
        .collect()
}

/// The amplitude `A` at which `max_s (g0(s) + A g1(s)) = tan(target)` (bisection), and the
/// point where the maximum is.
fn calibrate(profile: &[([f64; 2], f64, f64)], target_deg: f64) -> anyhow::Result<(f64, [f64; 2])> {
    let want = target_deg.to_radians().tan();
    let top = |a: f64| {
        profile.iter().map(|(p, g0, g1)| (g0 + a * g1, *p)).fold(
            (f64::NEG_INFINITY, [f64::NAN; 2]),
            |m, x| {
                if x.0 > m.0 { x } else { m }
            },
        )
    };
    let (mut lo, mut hi) = (0.0, 100.0);
    anyhow::ensure!(
        top(lo).0 < want,
        "the base terrain alone is steeper than {target_deg} deg along the START-GOAL line"
    );
    anyhow::ensure!(
        top(hi).0 >= want,
        "no knoll amplitude up to {hi} m gives {target_deg} deg along the START-GOAL line"
    );
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if top(mid).0 < want {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((hi, top(hi).1))
}

/// Builds the map (module docs); deterministic in `cfg.seed`.
pub fn build_map(cfg: &Ch5Config) -> anyhow::Result<Ch5Map> {
    let base = crate::synth::ch5_maps(cfg.side_m, cfg.soil_cellsize, cfg.seed)
        .context("the Ch. 5 base maps")?;
    let n = (cfg.side_m / cfg.cellsize).round() as usize;
    anyhow::ensure!(n >= 8, "a map of {n} cells a side is too small");
    let geo = GeoRef::with_cellsize(cfg.cellsize);
    let len = (cfg.goal[0] - cfg.start[0]).hypot(cfg.goal[1] - cfg.start[1]);
    anyhow::ensure!(len > 0.0, "START and GOAL coincide");
    let axis = [
        (cfg.goal[0] - cfg.start[0]) / len,
        (cfg.goal[1] - cfg.start[1]) / len,
    ];
    let nw = left(axis);
    let mid = [
        0.5 * (cfg.start[0] + cfg.goal[0]),
        0.5 * (cfg.start[1] + cfg.goal[1]),
    ];
    let ks = cfg.knoll;
    let rs = cfg.rough;
    for (what, v) in [
        ("knoll sigma along", ks.sigma_along_m),
        ("knoll sigma across", ks.sigma_across_m),
        ("rough correlation length", rs.length_m),
        ("rough ramp", rs.ramp_m),
        ("grade step", cfg.slope_step_m),
    ] {
        anyhow::ensure!(v > 0.0 && v.is_finite(), "{what} must be positive, not {v}");
    }
    let mut knoll = Knoll {
        centre: [mid[0] - ks.offset_m * nw[0], mid[1] - ks.offset_m * nw[1]],
        axis,
        amplitude_m: 0.0,
        sigma_along_m: ks.sigma_along_m,
        sigma_across_m: ks.sigma_across_m,
        max_grade_deg: f64::NAN,
        line_grade_deg: f64::NAN,
        line_grade_at: [f64::NAN; 2],
    };
    let mut rough = RoughPatch {
        origin: mid,
        axis,
        sd_m: rs.sd_m,
        length_m: rs.length_m,
        gap_m: rs.gap_m,
        half_width_m: rs.half_width_m,
        ramp_m: rs.ramp_m,
        rms_m: f64::NAN,
    };
    let field = smooth_field(n, n, cfg.cellsize, rs.length_m, cfg.seed, ROUGH_STREAM)?;
    let centres = Grid::filled(n, n, geo, 0.0)?.cell_centers();
    let (mut h0, mut g, mut sq, mut full) = (Vec::new(), Vec::new(), 0.0, 0usize);
    for (i, p) in centres.iter().enumerate() {
        let b = base
            .height
            .sample_bilinear(p[0], p[1])
            .with_context(|| format!("base height at ({}, {})", p[0], p[1]))?;
        let w = rough.weight(*p);
        let r = rs.sd_m * field[i];
        if w >= 1.0 {
            sq += r * r;
            full += 1;
        }
        h0.push(b + w * r);
        g.push(knoll.unit(*p));
    }
    rough.rms_m = (sq / full.max(1) as f64).sqrt();
    let (h0, g) = (
        Grid::from_vec(n, n, geo, h0)?,
        Grid::from_vec(n, n, geo, g)?,
    );
    let profile = line_profile(
        &h0,
        &g,
        cfg.start,
        cfg.goal,
        cfg.slope_step_m,
        0.5 * cfg.cellsize,
    );
    let (a, at) = calibrate(&profile, ks.line_grade_deg)?;
    knoll.amplitude_m = a;
    knoll.line_grade_at = at;
    let height: Vec<f64> = h0
        .data()
        .iter()
        .zip(g.data())
        .map(|(h, k)| h + a * k)
        .collect();
    let height_mean = Grid::from_vec(n, n, geo, height)?;
    let line = line_profile(
        &height_mean,
        &g,
        cfg.start,
        cfg.goal,
        cfg.slope_step_m,
        0.5 * cfg.cellsize,
    );
    knoll.line_grade_deg = line
        .iter()
        .map(|x| x.1)
        .fold(f64::NEG_INFINITY, f64::max)
        .atan()
        .to_degrees();
    let grade = max_grade_grid(&height_mean, cfg.slope_step_m)?;
    let mut map = Ch5Map {
        height_mean,
        soil_ids: base.soil_ids,
        start: cfg.start,
        goal: cfg.goal,
        knoll,
        rough,
        grades: GradeStats {
            smooth_max_deg: f64::NAN,
            smooth_p99_deg: f64::NAN,
            rough_max_deg: f64::NAN,
            map_max_deg: f64::NAN,
        },
    };
    let (mut smooth, mut knoll_max, mut rough_max) = (Vec::new(), 0.0f64, 0.0f64);
    for (c, r, v) in grade.iter_cells() {
        let p = grade.cell_center(c, r);
        let (w, k) = (map.rough.weight(p), map.knoll.unit(p));
        if w >= 0.5 {
            rough_max = rough_max.max(*v);
        } else if k >= 0.05 && w == 0.0 {
            knoll_max = knoll_max.max(*v);
        } else if k < 0.05 && w == 0.0 {
            smooth.push(*v);
        }
    }
    smooth.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        smooth
            .get(((smooth.len() as f64 - 1.0) * q) as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    map.knoll.max_grade_deg = knoll_max;
    map.grades = GradeStats {
        smooth_max_deg: pct(1.0),
        smooth_p99_deg: pct(0.99),
        rough_max_deg: rough_max,
        map_max_deg: grade.min_max().map_or(f64::NAN, |m| m.1),
    };
    Ok(map)
}

/// What [`write_map`] summarises: the features and the mean map's statistics.
#[derive(Debug, Clone, Serialize)]
pub struct MapSummary {
    /// Cells and cell size of the mean height raster.
    pub height_cells: (usize, usize, f64),
    /// Cells and cell size of the soil map.
    pub soil_cells: (usize, usize, f64),
    /// Mean, sd, min and max of the mean height (m).
    pub height_stats: [f64; 4],
    /// Share of the map per soil ID.
    pub soil_shares: BTreeMap<i32, f64>,
    /// START and GOAL.
    pub start_goal: [[f64; 2]; 2],
    /// Straight START-GOAL length (m).
    pub straight_length_m: f64,
    /// The knoll.
    pub knoll: Knoll,
    /// The rough patch.
    pub rough: RoughPatch,
    /// Grades of the mean map.
    pub grades: GradeStats,
}

impl Ch5Map {
    /// The summary of the map.
    pub fn summary(&self) -> MapSummary {
        let d = self.height_mean.data();
        let mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
        let sd = (d.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / d.len().max(1) as f64).sqrt();
        let (lo, hi) = self.height_mean.min_max().unwrap_or((f64::NAN, f64::NAN));
        let mut shares = BTreeMap::new();
        for id in self.soil_ids.data() {
            *shares.entry(*id).or_insert(0.0) += 1.0 / self.soil_ids.len() as f64;
        }
        MapSummary {
            height_cells: (
                self.height_mean.ncols(),
                self.height_mean.nrows(),
                self.height_mean.cellsize(),
            ),
            soil_cells: (
                self.soil_ids.ncols(),
                self.soil_ids.nrows(),
                self.soil_ids.cellsize(),
            ),
            height_stats: [mean, sd, lo, hi],
            soil_shares: shares,
            start_goal: [self.start, self.goal],
            straight_length_m: self.straight_length(),
            knoll: self.knoll,
            rough: self.rough,
            grades: self.grades,
        }
    }
}

/// Overlays of the features: the rough patch's and the knoll's outlines, the straight line.
pub(crate) fn feature_overlays(map: &Ch5Map) -> anyhow::Result<Vec<Overlay>> {
    let h = &map.height_mean;
    let stride = (2.0 / h.cellsize()).round().max(1.0) as usize;
    let weight = h.with_data(
        h.cell_centers()
            .iter()
            .map(|p| map.rough.weight(*p))
            .collect(),
    )?;
    let unit = h.with_data(
        h.cell_centers()
            .iter()
            .map(|p| map.knoll.unit(*p))
            .collect(),
    )?;
    let outline = |g: &Grid<f64>, level: f64, color, label: &str| Overlay {
        points: figures::contour_segments(g, &[level], stride),
        color,
        width: 2,
        closed: false,
        marker: 0,
        label: Some(label.into()),
        segments: true,
    };
    Ok(vec![
        outline(&weight, 0.5, (255, 140, 0), "rough patch (w = 0.5)"),
        outline(&unit, (-0.5f64).exp(), (0, 90, 255), "knoll (1 sigma)"),
        Overlay::path(vec![map.start, map.goal], (230, 0, 180), "straight line"),
        figures::endpoints(map.start, map.goal),
    ])
}

/// Writes `height_mean.asc`, `soil_ids.asc`, `max_grade_deg.asc` and Fig. 5.8's PNGs.
pub fn write_map(
    map: &Ch5Map,
    cfg: &Ch5Config,
    dir: &Path,
    outputs: &mut Vec<String>,
) -> anyhow::Result<()> {
    let h = &map.height_mean;
    write_asc(dir.join("height_mean.asc"), h)?;
    write_asc(dir.join("soil_ids.asc"), &id_grid_to_f64(&map.soil_ids))?;
    let grade = max_grade_grid(h, cfg.slope_step_m)?;
    write_asc(dir.join("max_grade_deg.asc"), &grade)?;
    for f in ["height_mean.asc", "soil_ids.asc", "max_grade_deg.asc"] {
        push(outputs, f);
    }
    let stride = (2.0 / h.cellsize()).round().max(1.0) as usize;
    let mut overlays = vec![figures::contour_overlay(h, 1.0, stride, "contours (1 m)")];
    overlays.extend(feature_overlays(map)?);
    let cont = LegendKind::Continuous {
        min: None,
        max: None,
    };
    figures::raster(
        h,
        &format!(
            "Mean height mu(x), cf. Fig. 5.8a (knoll {:.1} m high)",
            map.knoll.amplitude_m
        ),
        "height (m)",
        cont,
        &overlays,
        &dir.join("fig_5_8a_height_mean.png"),
    )?;
    let labels: BTreeMap<i64, Category> = (1..=5)
        .map(|k| (k, Category::named(format!("soil {k}"))))
        .collect();
    figures::raster(
        &id_grid_to_f64(&map.soil_ids),
        "Soil IDs of Table 5.1, cf. Fig. 5.8b",
        "soil ID",
        LegendKind::Categorical { labels },
        &[figures::endpoints(map.start, map.goal)],
        &dir.join("fig_5_8b_soil_ids.png"),
    )?;
    let mut grade_overlays = feature_overlays(map)?;
    grade_overlays.truncate(2);
    grade_overlays.push(figures::endpoints(map.start, map.goal));
    figures::raster(
        &grade,
        "Steepest grade of mu(x) (deg, over 2 m)",
        "grade (deg)",
        LegendKind::Continuous {
            min: Some(0.0),
            max: Some(30.0),
        },
        &grade_overlays,
        &dir.join("fig_5_8c_max_grade.png"),
    )?;
    for f in [
        "fig_5_8a_height_mean.png",
        "fig_5_8b_soil_ids.png",
        "fig_5_8c_max_grade.png",
    ] {
        push(outputs, f);
    }
    Ok(())
}
