//! The [`Simulator`] abstraction: a deterministic map `x -> y` from an input vector to an
//! output vector, the shape in which the surrogate and reliability layers consume a
//! physics model (dissertation Eq. 4.11: `V = G(x, y)` replaced by a Kriging surrogate).
//!
//! Built-in: [`MaxSpeedSimulator`] (Table 4.2 inputs -> maximum attainable speed, Fig. 4.7),
//! in quasi-static or time-domain form. External: [`external::ExternalSimulator`], a
//! subprocess speaking JSON lines, for PyChrono or any other code.

pub mod external;
mod max_speed;

pub use max_speed::{MaxSpeedSimulator, SpeedMethod, SpeedReport, TABLE_4_2_INPUTS};

use rayon::prelude::*;

use crate::error::{Result, SimError};

/// A deterministic simulator `x -> y`.
///
/// Implementations must be pure functions of `x` (same input, same bits), so batched and
/// parallel evaluation give the same results as a serial loop.
///
/// Batches are flat row-major slices: row i of an n x d batch is x[i*d..(i+1)*d]; outputs
/// likewise. (In [`Simulator::eval_batch`], `d` is [`Simulator::n_inputs`] for the inputs
/// and [`Simulator::n_outputs`] for the outputs: the convention of `reliability`'s limit
/// states and of the Gaussian-process surrogate.)
pub trait Simulator: Sync {
    /// Length of an input vector.
    fn n_inputs(&self) -> usize;

    /// Length of an output vector.
    fn n_outputs(&self) -> usize;

    /// Names of the inputs, in order (for reports and CSV headers).
    fn input_names(&self) -> Vec<String> {
        (0..self.n_inputs()).map(|k| format!("x{k}")).collect()
    }

    /// Names of the outputs, in order.
    fn output_names(&self) -> Vec<String> {
        (0..self.n_outputs()).map(|k| format!("y{k}")).collect()
    }

    /// Evaluates one input vector.
    fn eval(&self, x: &[f64]) -> Result<Vec<f64>>;

    /// Evaluates the `n = x.len() / n_inputs()` rows of `x` (row-major) and returns their
    /// `n * n_outputs()` outputs, row-major in input order, identical to calling
    /// [`Simulator::eval`] on each row. In parallel with rayon by default; the first error
    /// (in row order) is returned. Errors: [`SimError::InputLength`] if `x.len()` is not a
    /// multiple of `n_inputs()`; [`SimError::Numerical`] if a row's output vector is not
    /// `n_outputs()` long.
    fn eval_batch(&self, x: &[f64]) -> Result<Vec<f64>> {
        let d = batch_rows(self, x)?;
        let out: Vec<Result<Vec<f64>>> = x.par_chunks(d.max(1)).map(|row| self.eval(row)).collect();
        flatten_outputs(self, out)
    }
}

/// Checks that `x` holds whole rows of `sim`'s inputs and returns the row length.
pub(crate) fn batch_rows<S: Simulator + ?Sized>(sim: &S, x: &[f64]) -> Result<usize> {
    let d = sim.n_inputs();
    let partial = if d == 0 { x.len() } else { x.len() % d };
    if partial == 0 {
        Ok(d)
    } else {
        Err(SimError::InputLength {
            what: format!(
                "batch of {} values, not a whole number of {d}-input rows (last row)",
                x.len()
            ),
            expected: d,
            got: partial,
        })
    }
}

/// Concatenates per-row outputs (the first error in row order wins), checking that each
/// row has `sim.n_outputs()` values.
pub(crate) fn flatten_outputs<S: Simulator + ?Sized>(
    sim: &S,
    rows: Vec<Result<Vec<f64>>>,
) -> Result<Vec<f64>> {
    let m = sim.n_outputs();
    let mut y = Vec::with_capacity(rows.len() * m);
    for (i, row) in rows.into_iter().enumerate() {
        let row = row?;
        if row.len() != m {
            return Err(SimError::numerical(
                "simulator batch",
                format!("row {i} gave {} outputs, expected {m}", row.len()),
            ));
        }
        y.extend_from_slice(&row);
    }
    Ok(y)
}
