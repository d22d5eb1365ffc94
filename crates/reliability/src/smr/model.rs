//! Speed models of SMR: the [`SpeedModel`] trait, a speed surrogate ([`GpSpeedModel`]) and
//! the simulator itself ([`SimSpeedModel`]).

use mobility_sim::Simulator;
use ormp_core::schema::InputSchema;
use surrogate_gp::Surrogate;

use crate::error::{ReliabilityError, Result};

/// Names of the speed-model inputs, in order (those of the simulator).
pub const SPEED_INPUTS: [&str; 7] = mobility_sim::inputs::TABLE_4_2_INPUTS;

/// A model of the maximum attainable speed at rows of Table 4.2 inputs.
pub trait SpeedModel: Sync {
    /// Length of an input row (7 for the Table 4.2 inputs).
    fn dim(&self) -> usize;

    /// Means (and, if asked, standard deviations) of `V` at the rows of `x` (row-major).
    /// A deterministic model has standard deviation 0.
    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()>;

    /// How many rows of `x` lie outside the model's validity range (a surrogate's training
    /// range); 0 for a physics model.
    fn outside(&self, x: &[f64]) -> usize {
        let _ = x;
        0
    }

    /// Means of `V` at inputs given column by column (`cols[c][i]` is input `c` of row `i`,
    /// `dim` columns of `mean.len()` values): the values of [`SpeedModel::predict`] on the
    /// rows. The default builds the rows; a model that works on columns skips that.
    fn predict_columns(&self, cols: &[&[f64]], mean: &mut [f64]) -> Result<()> {
        if cols.len() != self.dim() || cols.iter().any(|c| c.len() != mean.len()) {
            return Err(ReliabilityError::DimensionMismatch {
                what: "input columns (one per model input, one value per row)",
                expected: self.dim() * mean.len(),
                got: cols.iter().map(|c| c.len()).sum(),
            });
        }
        let rows: Vec<f64> = (0..mean.len())
            .flat_map(|i| cols.iter().map(move |c| c[i]))
            .collect();
        self.predict(&rows, mean, None)
    }
}

/// A speed surrogate file ([`Surrogate`]) as a speed model of raw Table 4.2 inputs: the
/// file's own scales are applied, its offset added, and its inputs checked against the
/// schema by name when it is built.
#[derive(Debug, Clone)]
pub struct GpSpeedModel {
    surrogate: Surrogate,
}

impl GpSpeedModel {
    /// A model of `surrogate`, refused unless its inputs are `schema`'s, in order, and its
    /// target is a speed (unit `m/s`, or no unit recorded).
    pub fn new(surrogate: Surrogate, schema: &InputSchema) -> Result<Self> {
        Self::for_inputs(surrogate, &schema.names())
    }

    /// A model of `surrogate` for input rows named `names` (e.g. a statistics table's
    /// parameters for an MMR), refused unless its inputs are those, in order, and its
    /// target is a speed.
    pub fn for_inputs(surrogate: Surrogate, names: &[String]) -> Result<Self> {
        surrogate.expect_inputs("speed surrogate", names)?;
        let unit = &surrogate.target().unit;
        if !unit.is_empty() && unit != mobility_sim::inputs::MAX_SPEED_UNIT {
            return Err(ReliabilityError::invalid(
                "surrogate target",
                format!("`{}` in {unit}", surrogate.target().name),
                "a speed model predicts a speed in m/s",
            ));
        }
        Ok(GpSpeedModel { surrogate })
    }

    /// The surrogate.
    pub fn surrogate(&self) -> &Surrogate {
        &self.surrogate
    }
}

impl SpeedModel for GpSpeedModel {
    fn dim(&self) -> usize {
        self.surrogate.dim()
    }

    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()> {
        match std {
            Some(s) => {
                self.surrogate.predict_into(x, mean, Some(&mut *s))?;
                for v in s.iter_mut() {
                    *v = v.max(0.0).sqrt();
                }
            }
            None => self.surrogate.predict_into(x, mean, None)?,
        }
        Ok(())
    }

    fn outside(&self, x: &[f64]) -> usize {
        self.surrogate.outside_training(x).rows
    }
}

/// The simulator as a speed model (output `output` of every row; standard deviation 0).
pub struct SimSpeedModel<'a, S: Simulator + ?Sized> {
    sim: &'a S,
    output: usize,
}

impl<'a, S: Simulator + ?Sized> SimSpeedModel<'a, S> {
    /// Output `output` of `sim` as the speed.
    pub fn new(sim: &'a S, output: usize) -> Result<Self> {
        if output >= sim.n_outputs() {
            return Err(ReliabilityError::invalid(
                "output",
                output,
                "not a simulator output",
            ));
        }
        Ok(SimSpeedModel { sim, output })
    }
}

impl<S: Simulator + ?Sized> SpeedModel for SimSpeedModel<'_, S> {
    fn dim(&self) -> usize {
        self.sim.n_inputs()
    }

    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()> {
        let d = self.dim().max(1);
        let n_out = self.sim.n_outputs().max(1);
        let ys = self.sim.eval_batch(x)?;
        for ((m, y), row) in mean.iter_mut().zip(ys.chunks(n_out)).zip(x.chunks(d)) {
            let v = y.get(self.output).copied().unwrap_or(f64::NAN);
            *m = crate::limit_state::checked("simulator speed", v, row)?;
        }
        if let Some(s) = std {
            s.iter_mut().for_each(|v| *v = 0.0);
        }
        Ok(())
    }
}
