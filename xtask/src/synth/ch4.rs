//! The Ch. 4 maps (Fig. 4.14) and the planning case on them (Figs. 4.20 and 4.22).
//!
//! The dissertation's Fig. 4.14 is drawn by hand and not published as data, so the layout is
//! ours, designed to make the maps a planning problem with the physics as it is (Table 4.3's
//! slope column read as percent grade, see `crate::ch4`):
//!
//! * a *ridge* of steep loose sand (slope IDs 1-3 on soils 6 and 5) runs along the
//!   anti-diagonal, across the straight line from the start S (lower left) to the target T
//!   (upper right), so that line meets NO-GO;
//! * two *passes* cut the ridge, graded saddles where its height and bumps are cut: pass A
//!   near the S-T line (the shortest way) and pass B near the upper-left corner (the
//!   detour, once the new obstacle closes pass A);
//! * scattered *dunes* (steep sand patches where a smooth random field is high) and gentle
//!   *bumps* everywhere else give the map its other obstacles and all six slope IDs;
//! * the soils off the ridge and the dunes are the argmax of six smooth random fields (as in
//!   the other synthetic maps), so every soil ID is present;
//! * *staging areas*, flat discs around every endpoint of the planning case ([`CH4_CASE`]),
//!   make sure vehicles start and end on GO ground.
//!
//! Lengths are in cells (the study's cells are 1 m); the random layers come from streams 0-8
//! of the `synth-maps` domain of the seed, so the maps are deterministic per seed while the
//! designed features (ridge, passes, staging areas) do not depend on it.

use serde::Serialize;
use terrain_field::synth::smooth_field;
use terrain_field::{FieldError, GeoRef, Grid, Result};

use super::soil_classes;

/// Cells a side of the Ch. 4 maps (60 in the dissertation).
pub const CH4_SIDE: usize = 60;

/// The Ch. 4 maps (Fig. 4.14): 60 x 60 cells, slope IDs 1-6 and soil IDs 1-6.
#[derive(Debug, Clone, PartialEq)]
pub struct Ch4Maps {
    /// Slope IDs 1-6 (Table 4.3: 1 is the steepest).
    pub slope_ids: Grid<i32>,
    /// Soil IDs 1-6 (Table 4.3: 6 is the softest, with the lowest friction angle).
    pub soil_ids: Grid<i32>,
}

/// An axis-aligned rectangle in world coordinates (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rect {
    /// West edge.
    pub xmin: f64,
    /// South edge.
    pub ymin: f64,
    /// East edge.
    pub xmax: f64,
    /// North edge.
    pub ymax: f64,
}

impl Rect {
    /// Whether `p` lies inside or on the rectangle.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        (self.xmin..=self.xmax).contains(&p[0]) && (self.ymin..=self.ymax).contains(&p[1])
    }

    fn scaled(self, k: f64) -> Rect {
        Rect {
            xmin: self.xmin * k,
            ymin: self.ymin * k,
            xmax: self.xmax * k,
            ymax: self.ymax * k,
        }
    }
}

/// The endpoints and the dynamic obstacle of the Ch. 4 planning cases, in world coordinates
/// (m; the maps' lower-left corner is the origin, `x` east, `y` north).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ch4Case {
    /// Start S of the single-vehicle case (Fig. 4.20a): in a staging area in the lower-left
    /// corner.
    pub start: [f64; 2],
    /// Target T of the single-vehicle case: in the upper-right corner, across the ridge.
    pub goal: [f64; 2],
    /// The three starts of the multi-vehicle case (Fig. 4.22), on S's side of the ridge:
    /// west edge, lower left, south edge.
    pub starts: [[f64; 2]; 3],
    /// The three targets of the multi-vehicle case, across the ridge: north edge, upper
    /// right, east edge.
    pub goals: [[f64; 2]; 3],
    /// The obstacle that appears during the mission (Figs. 4.20b, 4.22b): it closes pass A,
    /// which the S-T shortest path at `R_t = 0.9` takes, so the vehicles re-plan through
    /// pass B. It holds no endpoint.
    pub new_obstacle: Rect,
}

/// The planning case on the maps of 1 m cells ([`Ch4Case::at_cellsize`] for others).
pub const CH4_CASE: Ch4Case = Ch4Case {
    start: [5.5, 5.5],
    goal: [54.5, 54.5],
    starts: [[4.5, 30.5], [14.5, 12.5], [30.5, 4.5]],
    goals: [[30.5, 55.5], [46.5, 47.5], [55.5, 30.5]],
    new_obstacle: Rect {
        xmin: 34.0,
        ymin: 14.0,
        xmax: 46.0,
        ymax: 26.0,
    },
};

impl Ch4Case {
    /// The case on maps of `cellsize` m cells (the coordinates scale with the cell size).
    pub fn at_cellsize(&self, cellsize: f64) -> Ch4Case {
        let s = |p: [f64; 2]| [p[0] * cellsize, p[1] * cellsize];
        Ch4Case {
            start: s(self.start),
            goal: s(self.goal),
            starts: self.starts.map(s),
            goals: self.goals.map(s),
            new_obstacle: self.new_obstacle.scaled(cellsize),
        }
    }

    /// Every endpoint: S, T, the starts, the goals.
    pub fn endpoints(&self) -> Vec<[f64; 2]> {
        let mut v = vec![self.start, self.goal];
        v.extend(self.starts);
        v.extend(self.goals);
        v
    }
}

/// The numbers of the layout (lengths in cells). [`CH4_LAYOUT`] is the study's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ch4Layout {
    /// The ridge's centre line is `x + y = ridge_sum`: the anti-diagonal.
    pub ridge_sum: f64,
    /// Half-width of the ridge's Gaussian profile `exp(-(d / w)^2)`.
    pub ridge_half_width: f64,
    /// How far the ridge's centre line wanders, per unit of its smooth random field.
    pub ridge_wander: f64,
    /// The passes `(t, w, depth)`: position along the ridge (from the map's centre towards
    /// the lower-right corner), half-width and the share of the ridge's height they remove.
    pub passes: [(f64, f64, f64); 2],
    /// Dunes rise where the smooth dune field exceeds `dune_level` ...
    pub dune_level: f64,
    /// ... to full height over `dune_ramp` more.
    pub dune_ramp: f64,
    /// Dunes stay `dune_clearance.0` away from the ridge's centre line (full height from
    /// `dune_clearance.1`), so that the ground along the ridge's flanks, which leads to both
    /// passes, is open.
    pub dune_clearance: (f64, f64),
    /// Amplitude of the gentle bumps everywhere.
    pub bumps: f64,
    /// Staging areas: flat within `staging.0` of an endpoint, blending into the terrain by
    /// `staging.1`.
    pub staging: (f64, f64),
    /// Steepness cuts of slope IDs 1-5 (below the last: ID 6).
    pub slope_cuts: [f64; 5],
    /// Relief (ridge or dune height) from which the ground is soil 6 (loose sand), and from
    /// which it is soil 5 (the sand's apron).
    pub sand: (f64, f64),
    /// Correlation lengths of the random layers: the ridge's wander, dunes, bumps, soils.
    pub lengths: (f64, f64, f64, f64),
}

/// The study's layout. Pass A (`t = 14`, around (40, 20)) is a graded saddle near the S-T
/// line, 70 % lower than the ridge; pass B (`t = -28`, around (10, 50)) is lower still, far
/// off the line: the detour.
pub const CH4_LAYOUT: Ch4Layout = Ch4Layout {
    ridge_sum: 60.0,
    ridge_half_width: 7.5,
    ridge_wander: 2.5,
    passes: [(14.0, 4.5, 0.7), (-28.0, 4.0, 0.85)],
    dune_level: 0.75,
    dune_ramp: 0.5,
    dune_clearance: (10.0, 14.0),
    bumps: 0.2,
    staging: (3.0, 6.0),
    slope_cuts: [0.72, 0.58, 0.44, 0.30, 0.15],
    sand: (0.45, 0.25),
    lengths: (15.0, 5.0, 10.0, 12.0),
};

fn smoothstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// Generates the Ch. 4 slope and soil ID maps: 60 x 60 cells of side `cellsize` laid out as in
/// the module docs ([`CH4_LAYOUT`]); the random layers from `seed`.
pub fn ch4_maps(cellsize: f64, seed: u64) -> Result<Ch4Maps> {
    ch4_maps_with(&CH4_LAYOUT, cellsize, seed)
}

/// [`ch4_maps`] with another layout.
pub fn ch4_maps_with(lay: &Ch4Layout, cellsize: f64, seed: u64) -> Result<Ch4Maps> {
    if !(cellsize.is_finite() && cellsize > 0.0) {
        return Err(FieldError::invalid(
            "cellsize",
            cellsize,
            "must be positive",
        ));
    }
    let n = CH4_SIDE;
    let field = |len: f64, stream: u64| smooth_field(n, n, cellsize, len * cellsize, seed, stream);
    let wander = field(lay.lengths.0, 0)?;
    let dunes = field(lay.lengths.1, 1)?;
    let bumps = field(lay.lengths.2, 2)?;
    let soils = soil_classes(n, n, cellsize, lay.lengths.3 * cellsize, 6, seed, 3)?;
    let ends = CH4_CASE.endpoints();
    let (mut slope, mut soil) = (vec![0; n * n], vec![0; n * n]);
    for row in 0..n {
        for col in 0..n {
            let i = row * n + col;
            let (x, y) = (col as f64 + 0.5, row as f64 + 0.5);
            let d =
                (x + y - lay.ridge_sum) / std::f64::consts::SQRT_2 + lay.ridge_wander * wander[i];
            let t = (x - y) / std::f64::consts::SQRT_2;
            let cut = lay
                .passes
                .iter()
                .map(|&(tp, w, depth)| depth * (-((t - tp) / w).powi(2)).exp())
                .fold(0.0, f64::max);
            let profile = (-(d / lay.ridge_half_width).powi(2)).exp();
            let ridge = profile * (1.0 - cut);
            let clear = lay.dune_clearance;
            let dune = ((dunes[i] - lay.dune_level) / lay.dune_ramp).clamp(0.0, 1.0)
                * smoothstep((d.abs() - clear.0) / (clear.1 - clear.0));
            let flat = ends
                .iter()
                .map(|p| {
                    let r = (p[0] - x).hypot(p[1] - y);
                    smoothstep((r - lay.staging.0) / (lay.staging.1 - lay.staging.0))
                })
                .fold(1.0, f64::min);
            let raw = ridge.max(dune);
            let relief = raw * flat;
            // A pass is a graded saddle: on the ridge its bumps are cut with its height.
            let steep = (raw + lay.bumps * bumps[i] * (1.0 - cut * profile)) * flat;
            slope[i] = 1 + lay.slope_cuts.iter().take_while(|&&c| steep < c).count() as i32;
            soil[i] = if relief >= lay.sand.0 {
                6
            } else if relief >= lay.sand.1 {
                5
            } else {
                soils[i]
            };
        }
    }
    let geo = GeoRef::with_cellsize(cellsize);
    Ok(Ch4Maps {
        slope_ids: Grid::from_vec(n, n, geo, slope)?,
        soil_ids: Grid::from_vec(n, n, geo, soil)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ch4_maps_have_six_ids_and_are_seeded() {
        let a = ch4_maps(1.0, 5).expect("maps");
        let b = ch4_maps(1.0, 5).expect("maps");
        assert_eq!(a, b);
        assert_ne!(a, ch4_maps(1.0, 6).expect("maps"));
        assert_eq!((a.slope_ids.ncols(), a.slope_ids.nrows()), (60, 60));
        for id in 1..=6 {
            assert!(a.slope_ids.data().contains(&id), "slope ID {id} present");
            assert!(a.soil_ids.data().contains(&id), "soil ID {id} present");
        }
    }

    #[test]
    fn endpoints_sit_on_flat_ground_on_either_side_of_the_ridge() {
        for seed in [1, 2024] {
            let m = ch4_maps(1.0, seed).expect("maps");
            for p in CH4_CASE.endpoints() {
                let (c, r) = m.slope_ids.world_to_cell(p[0], p[1]).expect("inside");
                assert_eq!(m.slope_ids.get(c, r), Some(&6), "seed {seed}: {p:?}");
                assert!(!CH4_CASE.new_obstacle.contains(p), "{p:?}");
            }
            // The map's centre, on the S-T line, is the ridge's steep sand.
            let (c, r) = m.slope_ids.world_to_cell(30.0, 30.0).expect("inside");
            assert!(*m.slope_ids.get(c, r).expect("cell") <= 2);
            assert_eq!(m.soil_ids.get(c, r), Some(&6));
        }
        let s = CH4_CASE.at_cellsize(2.0);
        assert_eq!(s.goal, [109.0, 109.0]);
        assert_eq!(s.new_obstacle.xmax, 92.0);
    }
}
