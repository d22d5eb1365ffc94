//! A speed model over the simulator's inputs (Table 4.2, [`SPEED_INPUTS`]) read off a
//! statistics table's input rows (its slope parameters, then its soil parameters, the rows
//! [`super::PathFields`] realizes): [`TableInputs`].

use terrain_field::tables::{SlopeUnit, StatsTable};

use super::input_names;
use crate::error::{ReliabilityError, Result};
use crate::smr::{SPEED_INPUTS, SpeedModel};

/// `model` (rows of [`SPEED_INPUTS`]) at a table's input rows: `slope_deg` is the table's
/// slope parameter (its only one, in degrees or in percent grade, [`SlopeUnit`]: a grade is
/// turned into degrees value by value), every soil input the soil parameter of the same
/// name; parameters the model does not take are ignored.
pub struct TableInputs<M> {
    model: M,
    /// Per model input, its column in the table's rows.
    columns: Vec<usize>,
    dim: usize,
    /// The unit of the slope column (model input 0).
    slope_unit: SlopeUnit,
}

impl<M: SpeedModel> TableInputs<M> {
    /// The model on `table`'s rows; an error naming the first model input the table does
    /// not give.
    pub fn new(model: M, table: &StatsTable) -> Result<Self> {
        if model.dim() != SPEED_INPUTS.len() {
            return Err(ReliabilityError::DimensionMismatch {
                what: "speed model inputs against Table 4.2's",
                expected: SPEED_INPUTS.len(),
                got: model.dim(),
            });
        }
        let names = input_names(table);
        let slope = table.slope.as_ref().map_or(&[][..], |g| &g.parameters[..]);
        let slope_unit = match slope {
            [p] => SlopeUnit::from_label(&p.unit),
            _ => None,
        };
        let mut columns = Vec::with_capacity(SPEED_INPUTS.len());
        for input in SPEED_INPUTS {
            let col = if input == "slope_deg" {
                slope_unit.map(|_| 0)
            } else {
                (slope.len()..names.len()).find(|&c| names[c] == input)
            };
            let Some(col) = col else {
                return Err(ReliabilityError::invalid(
                    "table for the simulator",
                    table.table.clone(),
                    if input == "slope_deg" {
                        "needs one slope parameter in deg or %"
                    } else {
                        "lacks a soil parameter the simulator takes \
                         (k_phi, k_c, n, cohesion, friction_angle, janosi_k)"
                    },
                ));
            };
            columns.push(col);
        }
        Ok(TableInputs {
            model,
            columns,
            dim: names.len(),
            slope_unit: slope_unit.unwrap_or(SlopeUnit::Degrees),
        })
    }
}

impl<M: SpeedModel> SpeedModel for TableInputs<M> {
    fn dim(&self) -> usize {
        self.dim
    }

    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()> {
        if x.len() != self.dim * mean.len() {
            return Err(ReliabilityError::DimensionMismatch {
                what: "table input rows",
                expected: self.dim * mean.len(),
                got: x.len(),
            });
        }
        let rows = self.rows(x);
        self.model.predict(&rows, mean, std)
    }

    fn outside(&self, x: &[f64]) -> usize {
        self.model.outside(&self.rows(x))
    }

    fn predict_columns(&self, cols: &[&[f64]], mean: &mut [f64]) -> Result<()> {
        if cols.len() != self.dim {
            return Err(ReliabilityError::DimensionMismatch {
                what: "table input columns",
                expected: self.dim,
                got: cols.len(),
            });
        }
        let mut picked: Vec<&[f64]> = self.columns.iter().map(|&c| cols[c]).collect();
        let degrees: Vec<f64>;
        if self.slope_unit != SlopeUnit::Degrees {
            degrees = picked[0]
                .iter()
                .map(|&v| self.slope_unit.to_degrees(v))
                .collect();
            picked[0] = &degrees;
        }
        self.model.predict_columns(&picked, mean)
    }
}

impl<M> TableInputs<M> {
    /// The model's rows from the table's (the slope in degrees).
    fn rows(&self, x: &[f64]) -> Vec<f64> {
        let unit = self.slope_unit;
        x.chunks_exact(self.dim.max(1))
            .flat_map(|row| {
                self.columns.iter().enumerate().map(move |(k, &c)| {
                    if k == 0 {
                        unit.to_degrees(row[c])
                    } else {
                        row[c]
                    }
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_field::tables::builtin::{table_3_1, table_4_3};

    /// Sums its inputs with weights 1, 10, ..., 10^6: the row it saw, digit by digit.
    struct Probe;
    impl SpeedModel for Probe {
        fn dim(&self) -> usize {
            7
        }
        fn predict(&self, x: &[f64], mean: &mut [f64], _: Option<&mut [f64]>) -> Result<()> {
            for (m, r) in mean.iter_mut().zip(x.chunks(7)) {
                *m = r.iter().rev().fold(0.0, |a, v| 10.0 * a + v);
            }
            Ok(())
        }
    }

    #[test]
    fn table_4_3_columns_reach_the_simulator_inputs_by_name() {
        let t = table_4_3();
        assert_eq!(
            input_names(&t),
            [
                "slope",
                "k_phi",
                "k_c",
                "n",
                "cohesion",
                "friction_angle",
                "janosi_k"
            ]
        );
        let m = TableInputs::new(Probe, &t).expect("table 4.3");
        let mut v = [0.0];
        m.predict(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], &mut v, None)
            .expect("predict");
        assert_eq!(v[0], 7_654_321.0);
        let cols: Vec<[f64; 1]> = (1..=7).map(|c| [f64::from(c)]).collect();
        let refs: Vec<&[f64]> = cols.iter().map(|c| &c[..]).collect();
        m.predict_columns(&refs, &mut v).expect("columns");
        assert_eq!(v[0], 7_654_321.0);
    }

    #[test]
    fn a_percent_grade_slope_reaches_the_model_in_degrees() {
        let t = table_4_3()
            .with_slope_unit(SlopeUnit::PercentGrade)
            .expect("percent");
        let m = TableInputs::new(Probe, &t).expect("table 4.3 in %");
        // 100 % is 45 deg; the other inputs pass unchanged.
        let row = [100.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
        let mut v = [0.0];
        m.predict(&row, &mut v, None).expect("predict");
        assert!((v[0] - 7_654_320.0 - 45.0).abs() < 1e-6, "{}", v[0]);
        let cols: Vec<[f64; 1]> = row.iter().map(|&c| [c]).collect();
        let refs: Vec<&[f64]> = cols.iter().map(|c| &c[..]).collect();
        let mut w = [0.0];
        m.predict_columns(&refs, &mut w).expect("columns");
        assert_eq!(w[0], v[0]);
    }

    #[test]
    fn a_table_without_the_simulator_inputs_is_refused() {
        let e = TableInputs::new(Probe, &table_3_1())
            .err()
            .expect("refused");
        assert!(e.to_string().contains("Table 3.1"), "{e}");
        assert!(e.to_string().contains("k_phi"), "{e}");
    }
}
