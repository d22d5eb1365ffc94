//! A mission's inputs read and cross-checked before any computation: the height and soil-ID
//! maps on one grid, a statistics table that covers every soil ID of the map, a vehicle, and
//! a start and goal on passable land. Every refusal names the file or field and says what to
//! change.
//!
//! *Impassable cells.* A soil-ID cell holding NODATA or the table's water ID has no soil and
//! is never GO; so is a cell whose height is NODATA (its soil ID is set to NODATA here). The
//! mean-height function fills such cells from their neighbours so that bilinear reads next
//! to them stay smooth ([`fill_nodata`]).

use std::collections::BTreeMap;
use std::path::Path;

use mobility_sim::Vehicle;
use terrain_field::Grid;
use terrain_field::tables::StatsTable;

use crate::error::{MissionError, Result};
use crate::spec::{Mission, VehicleSource};

/// The soil parameters the built-in simulator reads, in its order.
pub const SIM_SOIL_PARAMETERS: [&str; 6] = [
    "k_phi",
    "k_c",
    "n",
    "cohesion",
    "friction_angle",
    "janosi_k",
];

/// A mission's checked inputs.
#[derive(Debug, Clone)]
pub struct Inputs {
    /// Mean height (m), NODATA cells filled ([`fill_nodata`]); `None` on a slope-ID
    /// mission.
    pub height: Option<Grid<f64>>,
    /// Cells whose height was NODATA (or whose slope ID was NODATA).
    pub height_nodata: usize,
    /// Slope IDs of a slope-ID mission (NODATA cells are impassable, like the soil's).
    pub slope_ids: Option<Grid<i32>>,
    /// Soil IDs; impassable cells hold the grid's NODATA value.
    pub soil_ids: Grid<i32>,
    /// The statistics table.
    pub table: StatsTable,
    /// The vehicle.
    pub vehicle: Vehicle,
    /// Cells per soil ID (impassable cells under key `None`).
    pub soil_cells: BTreeMap<Option<i32>, usize>,
}

/// Reads a height raster by its extension (`.asc`, `.tif` / `.tiff`).
pub fn read_height(path: &Path) -> Result<Grid<f64>> {
    Ok(terrain_field::raster::read_height_raster(path)?)
}

/// Reads a soil-ID raster by its extension.
pub fn read_ids(path: &Path) -> Result<Grid<i32>> {
    Ok(terrain_field::raster::read_id_raster(path)?)
}

/// Whether two grids share size and georeference; the difference otherwise.
pub fn layout_difference<A, B>(a: &Grid<A>, b: &Grid<B>) -> Option<String> {
    if (a.ncols(), a.nrows()) != (b.ncols(), b.nrows()) {
        return Some(format!(
            "{} x {} cells against {} x {}",
            b.ncols(),
            b.nrows(),
            a.ncols(),
            a.nrows()
        ));
    }
    let (ga, gb) = (a.geo(), b.geo());
    let tol = 1e-6 * ga.cellsize;
    let differs = |x: f64, y: f64| (x - y).abs() > tol;
    if differs(ga.cellsize, gb.cellsize) {
        return Some(format!("cell size {} against {}", gb.cellsize, ga.cellsize));
    }
    if differs(ga.xll, gb.xll) || differs(ga.yll, gb.yll) {
        return Some(format!(
            "lower-left corner ({}, {}) against ({}, {})",
            gb.xll, gb.yll, ga.xll, ga.yll
        ));
    }
    None
}

/// Replaces NODATA cells of `h` by the mean of their valid 8-neighbours, sweep after sweep
/// (a lake's surface gets its shore's heights); returns how many cells were filled. Errors
/// when no cell holds data.
pub fn fill_nodata(h: &mut Grid<f64>) -> Result<usize> {
    let nodata = h.geo().nodata;
    let (nc, nr) = (h.ncols(), h.nrows());
    let mut valid: Vec<bool> = h.data().iter().map(|&v| v != nodata).collect();
    let missing = valid.iter().filter(|v| !**v).count();
    if missing == nc * nr {
        return Err(MissionError::invalid(
            "height",
            "all NODATA",
            "the height map holds no data",
        ));
    }
    let mut left = missing;
    while left > 0 {
        let snapshot = valid.clone();
        let data = h.data().to_vec();
        let out = h.data_mut();
        for r in 0..nr {
            for c in 0..nc {
                let i = r * nc + c;
                if snapshot[i] {
                    continue;
                }
                let (mut sum, mut k) = (0.0, 0usize);
                for dr in -1i64..=1 {
                    for dc in -1i64..=1 {
                        let (cc, rr) = (c as i64 + dc, r as i64 + dr);
                        if cc < 0 || rr < 0 || cc >= nc as i64 || rr >= nr as i64 {
                            continue;
                        }
                        let j = rr as usize * nc + cc as usize;
                        if snapshot[j] {
                            sum += data[j];
                            k += 1;
                        }
                    }
                }
                if k > 0 {
                    out[i] = sum / k as f64;
                    valid[i] = true;
                    left -= 1;
                }
            }
        }
    }
    Ok(missing)
}

/// Checks a slope-ID map against the table: slope statistics in a unit SMR reads, every ID
/// of the map covered, each ID's slope inside the surrogate's box (mean + 3 sd up to
/// `surrogate.max_slope_deg`, else the surrogate would extrapolate); NODATA slope cells
/// become NODATA soil. Returns how many cells that made impassable.
fn check_slope_ids(
    ids: &Grid<i32>,
    table: &StatsTable,
    label: &str,
    path: &Path,
    soil_ids: &mut Grid<i32>,
    s: &crate::spec::MissionSpec,
) -> Result<usize> {
    let Some(slope) = &table.slope else {
        return Err(MissionError::invalid(
            "table",
            label,
            "a slope-ID mission needs the table's slope statistics (`slope: Some((parameters: \
             [(name: \"slope\", ..)], ids: [..]))`, as in Table 4.3)",
        ));
    };
    let unit = table.slope_unit()?.ok_or_else(|| {
        MissionError::invalid(
            "table",
            label,
            "the slope statistics need one parameter named `slope` in deg or %",
        )
    })?;
    let nodata = ids.geo().nodata as i32;
    let soil_nodata = soil_ids.geo().nodata as i32;
    let mut unknown: BTreeMap<i32, usize> = BTreeMap::new();
    let mut filled = 0;
    for (i, &id) in ids.data().iter().enumerate() {
        if id == nodata {
            if soil_ids.data()[i] != soil_nodata {
                soil_ids.data_mut()[i] = soil_nodata;
                filled += 1;
            }
        } else if Some(id) != table.water_id && !slope.ids.iter().any(|t| t.id == id) {
            *unknown.entry(id).or_default() += 1;
        }
    }
    if !unknown.is_empty() {
        let known: Vec<i32> = slope.ids.iter().map(|t| t.id).collect();
        return Err(unknown_ids(
            "slope_ids",
            path,
            "slope",
            label,
            &unknown,
            &known,
        ));
    }
    for t in &slope.ids {
        let Some(v) = t.values.first() else { continue };
        let top = unit.to_degrees(v.mean + 3.0 * v.std);
        if top > s.surrogate.max_slope_deg {
            return Err(MissionError::invalid(
                "surrogate.max_slope_deg",
                s.surrogate.max_slope_deg,
                format!(
                    "slope ID {}'s mean + 3 sd is {top:.1} deg, beyond the surrogate's box: \
                     raise surrogate.max_slope_deg above it (below 90)",
                    t.id
                ),
            ));
        }
    }
    Ok(filled)
}

impl Inputs {
    /// Reads and checks the mission's maps, table and vehicle.
    pub fn load(m: &Mission) -> Result<Inputs> {
        let s = &m.spec;
        let sp = m.resolve(&s.soil_ids);
        let mut soil_ids = read_ids(&sp)?;
        let table = StatsTable::load(m.resolve(&s.table))?;
        let label = m.resolve(&s.table).display().to_string();
        let nodata_id = soil_ids.geo().nodata as i32;
        let (height, slope_ids, height_nodata) = match (&s.height, &s.slope_ids) {
            (Some(h), _) => {
                let hp = m.resolve(h);
                let mut height = read_height(&hp)?;
                if let Some(d) = layout_difference(&height, &soil_ids) {
                    return Err(MissionError::Layout {
                        a: format!("the height map {}", hp.display()),
                        b: format!("the soil-ID map {}", sp.display()),
                        detail: format!("{d}; both maps must share one grid"),
                    });
                }
                if table.height.is_none() {
                    return Err(MissionError::invalid(
                        "table",
                        &label,
                        "the table has no height statistics: give `height: Some((mean: 0.0, \
                         std: .., lengths: Some((.., ..))))`, the uncertainty of the height map",
                    ));
                }
                // Impassable cells: NODATA heights take NODATA soil.
                let h_nodata = height.geo().nodata;
                for (i, v) in height.data().iter().enumerate() {
                    if *v == h_nodata {
                        soil_ids.data_mut()[i] = nodata_id;
                    }
                }
                let filled = fill_nodata(&mut height)?;
                (Some(height), None, filled)
            }
            (None, Some(p)) => {
                let ip = m.resolve(p);
                let ids = read_ids(&ip)?;
                if let Some(d) = layout_difference(&ids, &soil_ids) {
                    return Err(MissionError::Layout {
                        a: format!("the slope-ID map {}", ip.display()),
                        b: format!("the soil-ID map {}", sp.display()),
                        detail: format!("{d}; both maps must share one grid"),
                    });
                }
                let filled = check_slope_ids(&ids, &table, &label, &ip, &mut soil_ids, s)?;
                (None, Some(ids), filled)
            }
            (None, None) => {
                return Err(MissionError::invalid(
                    "height",
                    "missing",
                    "give a height map or a slope-ID map",
                ));
            }
        };
        if s.simulator.is_none() {
            let names: Vec<&str> = table
                .soil
                .parameters
                .iter()
                .map(|p| p.name.as_str())
                .collect();
            if names != SIM_SOIL_PARAMETERS {
                return Err(MissionError::invalid(
                    "table",
                    &label,
                    format!(
                        "the built-in simulator reads the soil parameters {SIM_SOIL_PARAMETERS:?} \
                         in that order; the table has {names:?} (an external `simulator` takes \
                         any)"
                    ),
                ));
            }
        }
        let mut soil_cells: BTreeMap<Option<i32>, usize> = BTreeMap::new();
        let mut unknown: BTreeMap<i32, usize> = BTreeMap::new();
        for &id in soil_ids.data() {
            let passable = id != nodata_id && Some(id) != table.water_id;
            if !passable {
                *soil_cells.entry(None).or_default() += 1;
            } else if table.soil.ids.iter().any(|t| t.id == id) {
                *soil_cells.entry(Some(id)).or_default() += 1;
            } else {
                *unknown.entry(id).or_default() += 1;
            }
        }
        if !unknown.is_empty() {
            let known: Vec<i32> = table.soil.ids.iter().map(|t| t.id).collect();
            return Err(unknown_ids(
                "soil_ids", &sp, "soil", &label, &unknown, &known,
            ));
        }
        if !soil_cells.keys().any(Option::is_some) {
            return Err(MissionError::invalid(
                "soil_ids",
                sp.display(),
                "no cell of the map is passable (all NODATA or water)",
            ));
        }
        let vehicle = match &s.vehicle {
            VehicleSource::Hmmwv => Vehicle::hmmwv()?,
            VehicleSource::Gator => Vehicle::gator()?,
            VehicleSource::File(p) => Vehicle::from_ron_file(m.resolve(p)).map_err(|e| {
                MissionError::invalid("vehicle", m.resolve(p).display(), e.to_string())
            })?,
        };
        let inputs = Inputs {
            height,
            height_nodata,
            slope_ids,
            soil_ids,
            table,
            vehicle,
            soil_cells,
        };
        inputs.check_endpoint("start", s.start, 0.0)?;
        inputs.check_endpoint("goal", s.goal, 0.0)?;
        Ok(inputs)
    }

    /// Refuses an endpoint outside the map (by more than `margin` inside its edge) or on an
    /// impassable cell.
    pub fn check_endpoint(&self, name: &str, p: [f64; 2], margin: f64) -> Result<()> {
        let [x0, y0, x1, y1] = self.soil_ids.extent();
        let at = format!("({}, {})", p[0], p[1]);
        if !(p[0] >= x0 + margin
            && p[0] <= x1 - margin
            && p[1] >= y0 + margin
            && p[1] <= y1 - margin)
        {
            return Err(MissionError::invalid(
                name,
                at,
                format!(
                    "outside the map: x in [{}, {}], y in [{}, {}]{}",
                    x0 + margin,
                    x1 - margin,
                    y0 + margin,
                    y1 - margin,
                    if margin > 0.0 {
                        " (a grade needs heights on both sides of a point)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        let c = (((p[0] - x0) / self.soil_ids.cellsize()) as usize).min(self.soil_ids.ncols() - 1);
        let r = (((p[1] - y0) / self.soil_ids.cellsize()) as usize).min(self.soil_ids.nrows() - 1);
        let id = self.soil_ids.get(c, r).copied().unwrap_or(self.nodata_id());
        if id == self.nodata_id() {
            return Err(MissionError::invalid(
                name,
                at,
                "on a cell without data (NODATA in the soil-ID or height map)",
            ));
        }
        if Some(id) == self.table.water_id {
            return Err(MissionError::invalid(
                name,
                at,
                format!("in water (soil ID {id} is the table's water ID)"),
            ));
        }
        Ok(())
    }

    /// The soil map's NODATA ID.
    pub fn nodata_id(&self) -> i32 {
        self.soil_ids.geo().nodata as i32
    }

    /// The maps' cell size (m): the scale of the defaults.
    pub fn cellsize(&self) -> f64 {
        self.soil_ids.cellsize()
    }

    /// The mean height map, or the error of a slope-ID mission asked for heights by `what`.
    pub fn heights(&self, what: &str) -> Result<&Grid<f64>> {
        self.height.as_ref().ok_or_else(|| {
            MissionError::invalid(
                "slope_ids",
                "a slope-ID mission",
                format!("{what} needs a height map; this mission gives slope IDs"),
            )
        })
    }
}

/// The error for map cells whose IDs the table has no statistics for: each unknown ID with
/// its cell count, and the IDs the table has.
fn unknown_ids(
    field: &str,
    map: &Path,
    what: &str,
    label: &str,
    unknown: &BTreeMap<i32, usize>,
    known: &[i32],
) -> MissionError {
    let list: Vec<String> = unknown
        .iter()
        .map(|(id, n)| format!("{id} ({n} cells)"))
        .collect();
    MissionError::invalid(
        field,
        map.display(),
        format!(
            "{what} IDs without statistics in {label}: {}; the table has {known:?}",
            list.join(", ")
        ),
    )
}
