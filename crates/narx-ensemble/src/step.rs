//! One recursion step for many samples at once (Eqs. 5.21-5.26), for planners that grow a
//! tree of paths (Ch. 5, Algs. 5.1-5.2): every Monte Carlo sample drives over its own
//! terrain, so each keeps its own window of recent heights and predicted accelerations,
//! and a new path point advances all of them.
//!
//! [`StepWindows`] holds, per sample, the last `hu` heights (the newest is the current
//! point's) and the last `ha` predicted accelerations; [`NarxModel::step_batch`] predicts
//! the current point's acceleration of every sample from them and shifts it into the
//! window. A step is the same computation as a step of [`NarxModel::predict_mean`] (the
//! same rows, the same weights, the same model calls), so driving a path point by point
//! gives the recursion's values bit for bit (tested).
//!
//! Only models whose window ends at the current point can step this way: a lead (heights
//! ahead of the current point) would need the path beyond a tree node, and the LSTM's state
//! is not a window.

use rayon::prelude::*;

use crate::base::Scratch;
use crate::error::{NarxError, Result};
use crate::model::NarxModel;

/// Samples per parallel chunk of a step (fixed, so results do not depend on threads).
const CHUNK: usize = 256;

/// Per-sample windows of heights and accelerations (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct StepWindows {
    /// Samples.
    pub n: usize,
    /// Heights kept per sample (the newest is the current point's).
    pub hu: usize,
    /// Accelerations kept per sample.
    pub ha: usize,
    /// `n x hu`, oldest first.
    pub u: Vec<f64>,
    /// `n x ha`, oldest first.
    pub a: Vec<f64>,
}

impl NarxModel {
    /// The window lengths `(hu, ha)` a step needs: the largest `p` and `q` of the model's
    /// rows. Errors for an LSTM or a model with a lead (module docs).
    pub fn step_history(&self) -> Result<(usize, usize)> {
        let lags: Vec<crate::Lags> = match self {
            NarxModel::Single(m) => vec![m.lags()],
            NarxModel::Dena(d) => d
                .models
                .iter()
                .map(|m| m.lags())
                .chain([d.gmm_lags])
                .collect(),
            NarxModel::Lstm { .. } => {
                return Err(NarxError::InvalidInput(
                    "an LSTM cannot be stepped sample by sample on a tree (its state is not a \
                     window of past values); use GP-NARX, NARX-Net or a DENA"
                        .into(),
                ));
            }
        };
        if let Some(l) = lags.iter().find(|l| l.lead > 0) {
            return Err(NarxError::InvalidInput(format!(
                "a model with a lead of {} steps reads heights beyond the current point, which a \
                 tree node does not have; train it with lead 0",
                l.lead
            )));
        }
        let hu = lags.iter().map(|l| l.p).max().unwrap_or(1);
        let ha = lags.iter().map(|l| l.q).max().unwrap_or(1);
        Ok((hu, ha))
    }

    /// Windows for `n` samples that start on flat ground at `height` with zero acceleration
    /// history (the vehicle at rest before the first point), or with the given per-sample
    /// start heights.
    pub fn start_windows(&self, heights: &[f64]) -> Result<StepWindows> {
        let (hu, ha) = self.step_history()?;
        let n = heights.len();
        let mut u = Vec::with_capacity(n * hu);
        for &h in heights {
            u.extend(std::iter::repeat_n(h, hu));
        }
        Ok(StepWindows {
            n,
            hu,
            ha,
            u,
            a: vec![0.0; n * ha],
        })
    }

    /// Moves every sample to its next point, with height `heights[s]`, and predicts its
    /// acceleration there (into `out[s]`, also shifted into the window).
    pub fn step_batch(&self, w: &mut StepWindows, heights: &[f64], out: &mut [f64]) -> Result<()> {
        let (hu, ha) = self.step_history()?;
        if (w.hu, w.ha) != (hu, ha) || w.u.len() != w.n * hu || w.a.len() != w.n * ha {
            return Err(NarxError::InvalidInput(format!(
                "windows of {} heights and {} accelerations per sample, the model needs {hu} \
                 and {ha}",
                w.hu, w.ha
            )));
        }
        if heights.len() != w.n || out.len() != w.n {
            return Err(NarxError::InvalidInput(format!(
                "{} samples, but {} heights and {} outputs given",
                w.n,
                heights.len(),
                out.len()
            )));
        }
        if let Some(s) = heights.iter().position(|h| !h.is_finite()) {
            return Err(NarxError::InvalidInput(format!(
                "height of sample {s} is not finite ({})",
                heights[s]
            )));
        }
        // Local series with the current step at index k: u[0..=k], a[0..k].
        let k = (hu - 1).max(ha);
        let results: Vec<Result<()>> =
            w.u.par_chunks_mut(CHUNK * hu)
                .zip(w.a.par_chunks_mut(CHUNK * ha))
                .zip(heights.par_chunks(CHUNK))
                .zip(out.par_chunks_mut(CHUNK))
                .map(|(((uc, ac), hc), oc)| {
                    let mut lu = vec![0.0; k + 1];
                    let mut la = vec![0.0; k];
                    let mut step = Stepper::new(self);
                    for (i, (&h, o)) in hc.iter().zip(oc.iter_mut()).enumerate() {
                        let us = &mut uc[i * hu..(i + 1) * hu];
                        let as_ = &mut ac[i * ha..(i + 1) * ha];
                        us.rotate_left(1);
                        us[hu - 1] = h;
                        lu[k + 1 - hu..].copy_from_slice(us);
                        la[k - ha..].copy_from_slice(as_);
                        let v = step.mean(self, &lu, &la, k)?;
                        as_.rotate_left(1);
                        as_[ha - 1] = v;
                        *o = v;
                    }
                    Ok(())
                })
                .collect();
        results.into_iter().collect()
    }
}

/// Buffers of one chunk's steps.
struct Stepper {
    row: Vec<f64>,
    w: Vec<f64>,
    dena: Option<crate::dena::DenaScratch>,
    base: Scratch,
}

impl Stepper {
    fn new(m: &NarxModel) -> Stepper {
        match m {
            NarxModel::Dena(d) => Stepper {
                row: vec![0.0; d.scratch().row.len()],
                w: vec![0.0; d.clusters()],
                dena: Some(d.scratch()),
                base: Scratch::default(),
            },
            _ => Stepper {
                row: Vec::new(),
                w: Vec::new(),
                dena: None,
                base: Scratch::default(),
            },
        }
    }

    /// The mean at step `k` of the local series, as the recursion computes it.
    fn mean(&mut self, m: &NarxModel, u: &[f64], a: &[f64], k: usize) -> Result<f64> {
        match m {
            NarxModel::Single(b) => {
                let lags = b.lags();
                self.row.resize(lags.dim(), 0.0);
                lags.row_into(u, a, k, &mut self.row);
                b.mean(&self.row, &mut self.base)
            }
            NarxModel::Dena(d) => {
                let buf = self
                    .dena
                    .as_mut()
                    .ok_or_else(|| NarxError::InvalidInput("DENA scratch missing".into()))?;
                d.weights_into(u, a, k, &mut self.w, buf);
                let mut acc = 0.0;
                for (i, b) in d.models.iter().enumerate() {
                    if self.w[i] == 0.0 {
                        continue;
                    }
                    let lags = b.lags();
                    let r = &mut self.row[..lags.dim()];
                    lags.row_into(u, a, k, r);
                    acc += self.w[i] * b.mean(r, &mut buf.base)?;
                }
                Ok(acc)
            }
            NarxModel::Lstm { .. } => Err(NarxError::InvalidInput(
                "an LSTM cannot be stepped sample by sample".into(),
            )),
        }
    }
}
