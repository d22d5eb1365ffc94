//! Limit states `g(x)`, with `g >= 0` safe and `g < 0` failure (the performance function of
//! Eqs. 4.6 and 4.12 written as `g = V - e`).

use mobility_sim::Simulator;
use rayon::prelude::*;

use crate::error::{ReliabilityError, Result};

/// A deterministic limit state `g: R^dim -> R`, `g(x) >= 0` safe.
///
/// Implementations must be pure (same `x`, same bits) so that parallel and serial
/// evaluation agree. A non-finite value is an error, never a silent failure count: use
/// [`checked`] in implementations or rely on [`LimitState::eval_batch`], which checks.
pub trait LimitState: Sync {
    /// Length of an input vector.
    fn dim(&self) -> usize;

    /// A short name for reports and errors.
    fn name(&self) -> String {
        "limit state".to_string()
    }

    /// `g(x)`.
    fn eval(&self, x: &[f64]) -> Result<f64>;

    /// `g` at the `n = x.len() / dim` rows of `x` (row-major), in parallel, in row order;
    /// the first error in row order is returned, and a non-finite value is an error
    /// ([`ReliabilityError::NonFinite`]).
    fn eval_batch(&self, x: &[f64]) -> Result<Vec<f64>> {
        let d = self.dim();
        let out: Vec<Result<f64>> = x
            .par_chunks(d)
            .map(|row| self.eval(row).and_then(|g| checked(&self.name(), g, row)))
            .collect();
        out.into_iter().collect()
    }
}

/// `g` unchanged if finite, else [`ReliabilityError::NonFinite`] naming the model and the
/// input.
pub fn checked(what: &str, g: f64, x: &[f64]) -> Result<f64> {
    if g.is_finite() {
        Ok(g)
    } else {
        Err(ReliabilityError::NonFinite {
            what: what.to_string(),
            value: g,
            point: x.to_vec(),
        })
    }
}

/// A limit state from a closure.
pub struct FnLimitState<F> {
    dim: usize,
    name: String,
    f: F,
}

impl<F: Fn(&[f64]) -> f64 + Sync> FnLimitState<F> {
    /// `g = f` on `R^dim`.
    pub fn new(name: impl Into<String>, dim: usize, f: F) -> Self {
        FnLimitState {
            dim,
            name: name.into(),
            f,
        }
    }
}

impl<F: Fn(&[f64]) -> f64 + Sync> LimitState for FnLimitState<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn name(&self) -> String {
        self.name.clone()
    }
    fn eval(&self, x: &[f64]) -> Result<f64> {
        checked(&self.name, (self.f)(x), x)
    }
}

/// A simulator output against a threshold: `g(x) = y_k(x) - e` (Eq. 4.6: the vehicle is
/// mobile when its maximum attainable speed `V >= e`).
pub struct SimulatorLimitState<'a, S: Simulator + ?Sized> {
    sim: &'a S,
    output: usize,
    threshold: f64,
}

impl<'a, S: Simulator + ?Sized> SimulatorLimitState<'a, S> {
    /// `g = y[output] - threshold`. Errors: `output` not an output of `sim`, or a
    /// non-finite threshold.
    pub fn new(sim: &'a S, output: usize, threshold: f64) -> Result<Self> {
        if output >= sim.n_outputs() {
            return Err(ReliabilityError::invalid(
                "output",
                output,
                "not an output index of the simulator",
            ));
        }
        if !threshold.is_finite() {
            return Err(ReliabilityError::invalid(
                "threshold",
                threshold,
                "must be finite",
            ));
        }
        Ok(SimulatorLimitState {
            sim,
            output,
            threshold,
        })
    }
}

impl<S: Simulator + ?Sized> SimulatorLimitState<'_, S> {
    /// `g = y[output] - e` of the simulator's outputs `y` at input `x`.
    fn g_of(&self, y: &[f64], x: &[f64]) -> Result<f64> {
        let v = y
            .get(self.output)
            .copied()
            .ok_or(ReliabilityError::DimensionMismatch {
                what: "simulator outputs",
                expected: self.sim.n_outputs(),
                got: y.len(),
            })?;
        checked(&self.name(), v - self.threshold, x)
    }
}

impl<S: Simulator + ?Sized> LimitState for SimulatorLimitState<'_, S> {
    fn dim(&self) -> usize {
        self.sim.n_inputs()
    }
    fn name(&self) -> String {
        let names = self.sim.output_names();
        format!(
            "simulator output {} - {}",
            names.get(self.output).cloned().unwrap_or_default(),
            self.threshold
        )
    }
    fn eval(&self, x: &[f64]) -> Result<f64> {
        let y = self.sim.eval(x).map_err(|e| ReliabilityError::Model {
            point: x.to_vec(),
            message: e.to_string(),
        })?;
        self.g_of(&y, x)
    }

    /// One [`Simulator::eval_batch`] call on the flat rows (an external process gets the
    /// whole batch pipelined).
    fn eval_batch(&self, x: &[f64]) -> Result<Vec<f64>> {
        // Row lengths (at least 1: `new` checked that there is an output; a 0-input
        // simulator has only empty batches).
        let d = self.dim().max(1);
        let m = self.sim.n_outputs().max(1);
        let n = x.len() / d;
        let ys = match self.sim.eval_batch(x) {
            Ok(ys) => ys,
            Err(batch_err) => {
                // Name the failing input: re-evaluate one by one (error path only).
                for row in x.chunks(d) {
                    if let Err(e) = self.sim.eval(row) {
                        return Err(ReliabilityError::Model {
                            point: row.to_vec(),
                            message: e.to_string(),
                        });
                    }
                }
                return Err(ReliabilityError::Model {
                    point: Vec::new(),
                    message: format!("in a batch of {n} inputs: {batch_err}"),
                });
            }
        };
        if ys.len() != n * m {
            return Err(ReliabilityError::DimensionMismatch {
                what: "simulator batch outputs",
                expected: n * m,
                got: ys.len(),
            });
        }
        ys.chunks(m)
            .zip(x.chunks(d))
            .map(|(y, row)| self.g_of(y, row))
            .collect()
    }
}
