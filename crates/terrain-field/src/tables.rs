//! Soil and slope statistics tables of the dissertation (Tables 3.1, 4.2, 4.3, 5.1) as typed
//! structs, loaded from the RON fixtures in `fixtures/tables/` and validated once.
//!
//! The fixtures are also compiled in ([`builtin`]) so that every command has defaults on a
//! fresh machine.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{FieldError, Result};
use ormp_core::ron_io::{parse_ron, read_ron};

/// Unit in which a table's correlation lengths are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LengthUnit {
    /// Map cells (Table 3.1: the map is given in cells only).
    Cells,
    /// Metres (Table 5.1).
    Metres,
}

/// Statistics of one Gaussian property: mean `mu`, standard deviation `sigma` and, for a
/// random field, the correlation lengths `(l1, l2)` of
/// `rho = exp(-(dd1/l1)^2 - (dd2/l2)^2)` (Eqs. 3.7, 5.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FieldStat {
    /// Mean `mu`.
    pub mean: f64,
    /// Standard deviation `sigma`.
    pub std: f64,
    /// Correlation lengths `(l1, l2)`; `None` for a random variable without spatial correlation.
    pub lengths: Option<(f64, f64)>,
}

/// Name, symbol and unit of one tabulated parameter.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ParameterInfo {
    /// Machine name (`k_phi`, `cohesion`, ...).
    pub name: String,
    /// The dissertation's symbol.
    pub symbol: String,
    /// Unit.
    pub unit: String,
}

/// Statistics of every parameter of one slope or soil ID.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdStats {
    /// The slope or soil ID as it appears on the ID map.
    pub id: i32,
    /// One entry per parameter, in the order of [`PropertyGroup::parameters`].
    pub values: Vec<FieldStat>,
}

/// The parameters of one kind of ID map (slope IDs or soil IDs) and their statistics per ID.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PropertyGroup {
    /// Parameter descriptions.
    pub parameters: Vec<ParameterInfo>,
    /// Statistics per ID.
    pub ids: Vec<IdStats>,
}

impl PropertyGroup {
    /// Index of the parameter called `name`.
    pub fn parameter_index(&self, name: &str) -> Option<usize> {
        self.parameters.iter().position(|p| p.name == name)
    }
    /// Statistics of all parameters of `id`.
    pub fn id(&self, id: i32) -> Option<&IdStats> {
        self.ids.iter().find(|s| s.id == id)
    }
    /// Statistics of parameter `name` for `id`.
    pub fn stat(&self, id: i32, name: &str) -> Option<&FieldStat> {
        let k = self.parameter_index(name)?;
        self.id(id)?.values.get(k)
    }
    /// The IDs in table order.
    pub fn id_list(&self) -> Vec<i32> {
        self.ids.iter().map(|s| s.id).collect()
    }

    fn check(&self, table: &str, group: &str) -> Result<()> {
        if self.parameters.is_empty() {
            return Err(FieldError::invalid(
                format!("{table}.{group}.parameters"),
                "[]",
                "no parameters listed",
            ));
        }
        let mut seen = Vec::new();
        for s in &self.ids {
            if seen.contains(&s.id) {
                return Err(FieldError::invalid(
                    format!("{table}.{group}.ids"),
                    s.id,
                    "ID listed twice",
                ));
            }
            seen.push(s.id);
            if s.values.len() != self.parameters.len() {
                return Err(FieldError::dims(
                    format!("{table}.{group} values of ID {}", s.id),
                    self.parameters.len(),
                    s.values.len(),
                ));
            }
            for (v, p) in s.values.iter().zip(&self.parameters) {
                check_stat(v, &format!("{table}.{group}[id {}].{}", s.id, p.name))?;
            }
        }
        Ok(())
    }
}

fn check_stat(v: &FieldStat, place: &str) -> Result<()> {
    if !v.mean.is_finite() {
        return Err(FieldError::invalid(
            format!("{place}.mean"),
            v.mean,
            "must be finite",
        ));
    }
    if !(v.std.is_finite() && v.std >= 0.0) {
        return Err(FieldError::invalid(
            format!("{place}.std"),
            v.std,
            "must be finite and >= 0",
        ));
    }
    if let Some((l1, l2)) = v.lengths {
        for (k, l) in [(1, l1), (2, l2)] {
            if !(l.is_finite() && l > 0.0) {
                return Err(FieldError::invalid(
                    format!("{place}.lengths.{k}"),
                    l,
                    "must be positive",
                ));
            }
        }
    }
    Ok(())
}

/// How a table's slope values are read: the unit of its `slope` parameter.
///
/// A model's slope input is in degrees (Table 4.2's `slope_deg`), so a percent-grade value
/// `s` is the angle `atan(s / 100)`. The transform is applied to every sample, not to the
/// statistics: a normal in percent is not a normal in degrees.
///
/// Why both: Table 4.3 prints its slope column in degrees (17.5-39 deg), which on its
/// soils (friction angles 25-37.5 deg) no HMMWV climbs (39 deg is an 81 % grade), so its
/// slope IDs 1-5 could never be GO. ORMP's Ch. 4 planning cases read the column as percent
/// grade (9.9-21.3 deg) and report the as-printed reading beside it (`DESIGN.md`, "Known
/// slips").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SlopeUnit {
    /// Degrees (unit `deg`): the value is the angle.
    Degrees,
    /// Percent grade (unit `%`): rise over run times 100; the angle is `atan(s / 100)`.
    PercentGrade,
}

impl SlopeUnit {
    /// The unit as written in a table (`deg` or `%`).
    pub fn label(self) -> &'static str {
        match self {
            SlopeUnit::Degrees => "deg",
            SlopeUnit::PercentGrade => "%",
        }
    }

    /// The reading of a table's unit string: `deg`, `degree(s)` or `°` for degrees, `%`,
    /// `percent` or `percent grade` for percent grade (case-insensitive); `None` otherwise.
    pub fn from_label(unit: &str) -> Option<Self> {
        match unit.trim().to_ascii_lowercase().as_str() {
            "deg" | "degree" | "degrees" | "\u{b0}" => Some(SlopeUnit::Degrees),
            "%" | "percent" | "percent grade" | "pct" => Some(SlopeUnit::PercentGrade),
            _ => None,
        }
    }

    /// The slope angle in degrees of a value `v` in this unit.
    pub fn to_degrees(self, v: f64) -> f64 {
        match self {
            SlopeUnit::Degrees => v,
            SlopeUnit::PercentGrade => (v / 100.0).atan().to_degrees(),
        }
    }
}

/// A slope/soil statistics table (Tables 3.1, 4.3, 5.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StatsTable {
    /// Which table of the dissertation this is.
    pub table: String,
    /// Unit of the correlation lengths.
    pub length_unit: LengthUnit,
    /// The ID that marks water (no statistics, not traversable), if any.
    pub water_id: Option<i32>,
    /// Height field statistics (Table 5.1).
    pub height: Option<FieldStat>,
    /// Slope-ID parameters (Tables 3.1, 4.3).
    pub slope: Option<PropertyGroup>,
    /// Soil-ID parameters.
    pub soil: PropertyGroup,
}

impl StatsTable {
    /// Parses and validates a table from RON text (`path` labels errors).
    pub fn from_ron_str(text: &str, path: &Path) -> Result<Self> {
        let t: StatsTable = parse_ron(text, path)?;
        t.check()?;
        Ok(t)
    }
    /// Reads and validates a table from a RON file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let t: StatsTable = read_ron(path)?;
        t.check()?;
        Ok(t)
    }
    /// Validates every statistic; errors name the table, group, ID and parameter.
    pub fn check(&self) -> Result<()> {
        if let Some(h) = &self.height {
            check_stat(h, &format!("{}.height", self.table))?;
        }
        if let Some(s) = &self.slope {
            s.check(&self.table, "slope")?;
        }
        self.soil.check(&self.table, "soil")
    }

    /// The unit of the slope parameter (the slope group's parameter named `slope`, or its
    /// only parameter): `None` without slope statistics, an error naming the unit when it
    /// is neither degrees nor percent grade ([`SlopeUnit::from_label`]).
    pub fn slope_unit(&self) -> Result<Option<SlopeUnit>> {
        let Some(g) = &self.slope else {
            return Ok(None);
        };
        let p = match g.parameter_index("slope") {
            Some(k) => &g.parameters[k],
            None => match &g.parameters[..] {
                [p] => p,
                _ => return Ok(None),
            },
        };
        SlopeUnit::from_label(&p.unit).map(Some).ok_or_else(|| {
            FieldError::invalid(
                format!("{}.slope.{}.unit", self.table, p.name),
                &p.unit,
                "a slope is read in deg or % (percent grade)",
            )
        })
    }

    /// The same numbers with the slope parameter read in `unit` (its unit label replaced;
    /// the table's name says so when the reading changes). This is how Table 4.3's slope
    /// column, printed in degrees, is read as percent grade ([`SlopeUnit`] says why).
    pub fn with_slope_unit(&self, unit: SlopeUnit) -> Result<Self> {
        let Some(from) = self.slope_unit()? else {
            return Err(FieldError::invalid(
                format!("{}.slope", self.table),
                "None",
                "the table has no slope parameter to read",
            ));
        };
        let mut t = self.clone();
        if from == unit {
            return Ok(t);
        }
        if let Some(g) = t.slope.as_mut() {
            let k = g.parameter_index("slope").unwrap_or(0);
            g.parameters[k].unit = unit.label().to_string();
        }
        t.table = format!("{} (slope read in {})", self.table, unit.label());
        Ok(t)
    }

    /// The table with correlation lengths `(l1, l2)` (in its length unit) for every slope
    /// and soil statistic that has none (a random variable per ID, as in Table 4.3, made a
    /// field with those lengths); the lengths it gives are kept.
    pub fn with_default_lengths(&self, lengths: (f64, f64)) -> Result<Self> {
        let mut t = self.clone();
        let groups = t.slope.iter_mut().chain(std::iter::once(&mut t.soil));
        for stat in groups.flat_map(|g| g.ids.iter_mut().flat_map(|i| i.values.iter_mut())) {
            stat.lengths.get_or_insert(lengths);
        }
        t.check()?;
        Ok(t)
    }
}

/// The dissertation's tables compiled into the library.
pub mod builtin {
    use super::*;

    /// RON text of Table 3.1.
    pub const TABLE_3_1: &str = include_str!("../../../fixtures/tables/table_3_1.ron");
    /// RON text of Table 4.3.
    pub const TABLE_4_3: &str = include_str!("../../../fixtures/tables/table_4_3.ron");
    /// RON text of Table 5.1.
    pub const TABLE_5_1: &str = include_str!("../../../fixtures/tables/table_5_1.ron");

    /// Table 3.1: slope and soil fields of the Ch. 3 map (lengths in cells).
    pub fn table_3_1() -> StatsTable {
        StatsTable::from_ron_str(TABLE_3_1, Path::new("fixtures/tables/table_3_1.ron"))
            .expect("the compiled-in Table 3.1 is valid (tested)")
    }
    /// Table 4.3: slope and soil statistics of the Ch. 4 map.
    pub fn table_4_3() -> StatsTable {
        StatsTable::from_ron_str(TABLE_4_3, Path::new("fixtures/tables/table_4_3.ron"))
            .expect("the compiled-in Table 4.3 is valid (tested)")
    }
    /// Table 5.1: height and soil fields of the Ch. 5 map (lengths in metres).
    pub fn table_5_1() -> StatsTable {
        StatsTable::from_ron_str(TABLE_5_1, Path::new("fixtures/tables/table_5_1.ron"))
            .expect("the compiled-in Table 5.1 is valid (tested)")
    }
}

#[cfg(test)]
mod tests {
    use super::builtin::*;
    use super::*;
    use ormp_core::CoreError;

    #[test]
    fn default_lengths_fill_only_the_missing_ones() {
        let t = table_4_3()
            .with_default_lengths((12.0, 8.0))
            .expect("filled");
        for g in [t.slope.as_ref().expect("slope"), &t.soil] {
            for id in &g.ids {
                assert!(id.values.iter().all(|v| v.lengths == Some((12.0, 8.0))));
            }
        }
        // Table 3.1 has its own lengths: unchanged.
        assert_eq!(
            table_3_1().with_default_lengths((12.0, 8.0)).expect("same"),
            table_3_1()
        );
        let e = table_4_3()
            .with_default_lengths((-1.0, 8.0))
            .expect_err("negative");
        assert!(e.to_string().contains("lengths"), "{e}");
    }

    fn stat(mean: f64, std: f64) -> (f64, f64) {
        (mean, std)
    }
    fn ms(s: &FieldStat) -> (f64, f64) {
        (s.mean, s.std)
    }

    /// A sample of values read off the dissertation by hand, one or more per table.
    #[test]
    fn sample_values_match_the_dissertation() {
        let t31 = table_3_1();
        assert_eq!(t31.water_id, Some(0));
        let slope = t31.slope.as_ref().expect("slope");
        assert_eq!(slope.ids.len(), 9);
        assert_eq!(ms(slope.stat(7, "slope").expect("id 7")), stat(22.0, 2.0));
        assert_eq!(
            slope.stat(3, "slope").expect("id 3").lengths,
            Some((4.3, 2.2))
        );
        let c6 = t31.soil.stat(6, "cohesive_strength").expect("id 6");
        assert_eq!(
            (c6.mean, c6.std, c6.lengths),
            (11.0, 0.2, Some((38.0, 37.0)))
        );
        assert_eq!(
            ms(t31.soil.stat(8, "friction_coefficient").expect("8")),
            stat(0.45, 0.005)
        );
        assert_eq!(
            t31.soil.stat(9, "bulk_density").expect("9").lengths,
            Some((26.0, 24.0))
        );

        let t43 = table_4_3();
        assert_eq!(
            ms(t43
                .slope
                .as_ref()
                .expect("slope")
                .stat(5, "slope")
                .expect("5")),
            stat(26.5, 2.0)
        );
        assert_eq!(ms(t43.soil.stat(3, "k_c").expect("3")), stat(5e7, 2500.0));
        assert_eq!(
            ms(t43.soil.stat(4, "cohesion").expect("4")),
            stat(500.0, 10.0)
        );
        assert_eq!(
            ms(t43.soil.stat(6, "janosi_k").expect("6")),
            stat(0.024, 0.001)
        );

        let t51 = table_5_1();
        assert_eq!(
            t51.height.map(|h| (h.mean, h.std, h.lengths)),
            Some((1.3, 0.45, Some((30.0, 30.0))))
        );
        assert_eq!(t51.soil.ids.len(), 5);
        assert_eq!(ms(t51.soil.stat(2, "n").expect("2")), stat(2.6, 0.05));
        assert_eq!(
            ms(t51.soil.stat(5, "friction_angle").expect("5")),
            stat(27.5, 2.0)
        );
    }

    /// Table 5.1's soils are Table 4.3's soils 1-5 (same numbers in the dissertation).
    #[test]
    fn table_5_1_soils_equal_table_4_3_soils() {
        let (t43, t51) = (table_4_3(), table_5_1());
        for id in 1..=5 {
            let a: Vec<_> = t43
                .soil
                .id(id)
                .expect("4.3")
                .values
                .iter()
                .map(ms)
                .collect();
            let b: Vec<_> = t51
                .soil
                .id(id)
                .expect("5.1")
                .values
                .iter()
                .map(ms)
                .collect();
            assert_eq!(a, b, "soil {id}");
        }
    }

    #[test]
    fn slope_units_are_read_and_replaced() {
        let t = table_4_3();
        assert_eq!(t.slope_unit().expect("unit"), Some(SlopeUnit::Degrees));
        assert_eq!(table_5_1().slope_unit().expect("none"), None);
        let p = t.with_slope_unit(SlopeUnit::PercentGrade).expect("percent");
        assert_eq!(p.slope_unit().expect("unit"), Some(SlopeUnit::PercentGrade));
        assert_eq!(p.table, "Table 4.3 (slope read in %)");
        // Same numbers, only the reading differs.
        assert_eq!(
            p.slope.as_ref().expect("s").ids,
            t.slope.as_ref().expect("s").ids
        );
        assert_eq!(p.with_slope_unit(SlopeUnit::PercentGrade).expect("same"), p);
        assert!(table_5_1().with_slope_unit(SlopeUnit::Degrees).is_err());
        // 100 % is 45 deg; Table 4.3's 39 % and 17.5 % are 21.3 and 9.9 deg.
        let pg = SlopeUnit::PercentGrade;
        assert!((pg.to_degrees(100.0) - 45.0).abs() < 1e-12);
        assert!((pg.to_degrees(39.0) - 21.3).abs() < 0.05);
        assert!((pg.to_degrees(17.5) - 9.9).abs() < 0.05);
        assert_eq!(SlopeUnit::Degrees.to_degrees(39.0), 39.0);
        for (label, u) in [("deg", SlopeUnit::Degrees), ("%", pg), ("Percent", pg)] {
            assert_eq!(SlopeUnit::from_label(label), Some(u), "{label}");
        }
        let odd = TABLE_4_3.replacen("unit: \"deg\")", "unit: \"rad\")", 1);
        let e = StatsTable::from_ron_str(&odd, Path::new("t.ron"))
            .expect("loads")
            .slope_unit()
            .expect_err("rad");
        assert!(e.to_string().contains("Table 4.3.slope.slope.unit"), "{e}");
    }

    #[test]
    fn invalid_tables_name_the_place() {
        let bad_std = TABLE_4_3.replacen("(mean: 39.0, std: 1.0", "(mean: 39.0, std: -1.0", 1);
        let e = StatsTable::from_ron_str(&bad_std, Path::new("t.ron")).expect_err("negative std");
        assert!(
            e.to_string().contains("Table 4.3.slope[id 1].slope.std"),
            "{e}"
        );

        let short = TABLE_4_3.replacen("(mean: 0.048, std: 0.001, lengths: None),", "", 1);
        let e = StatsTable::from_ron_str(&short, Path::new("t.ron")).expect_err("short row");
        assert!(
            matches!(
                e,
                FieldError::Core(CoreError::DimensionMismatch {
                    expected: 6,
                    got: 5,
                    ..
                })
            ),
            "{e}"
        );

        let e =
            StatsTable::from_ron_str("(table: \"x\", length_unit: Furlongs)", Path::new("t.ron"))
                .expect_err("enum");
        assert!(
            matches!(
                e,
                FieldError::Core(ormp_core::CoreError::Ron { line: 1, .. })
            ),
            "{e}"
        );
    }
}
