//! The seven methods of Table 2.2 behind one type: training ([`train`]), recursive
//! prediction along a path ([`NarxModel::predict_path`], Eq. 2.26) and model files.

use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::base::{BaseModel, GpNarxParams, Learner, Scratch};
use crate::dena::{Dena, DenaOptions};
use crate::error::{NarxError, Result};
use crate::lags::{Lags, NarxData, Series};
use crate::net::{Lstm, LstmParams, MlpParams};

/// The methods compared in Sec. 2.3 (Table 2.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Method {
    /// One GP-NARX model (Sec. 2.1.2).
    GpNarx,
    /// One NARX-Net model (Sec. 2.1.2).
    NarxNet,
    /// The LSTM baseline (Sec. 2.1.3, Eq. 2.8).
    Lstm,
    /// DENA with GP-NARX models (Sec. 2.2.2).
    DenaGp,
    /// DENA with NARX-Net models.
    DenaNet,
    /// DENA-DIFF with GP-NARX models (Sec. 2.2.3).
    DenaDiffGp,
    /// DENA-DIFF with NARX-Net models.
    DenaDiffNet,
}

impl Method {
    /// All seven, in Table 2.2's order.
    pub const ALL: [Method; 7] = [
        Method::Lstm,
        Method::GpNarx,
        Method::NarxNet,
        Method::DenaGp,
        Method::DenaNet,
        Method::DenaDiffGp,
        Method::DenaDiffNet,
    ];

    /// The command-line name (`gp-narx`, `dena-diff-net`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Method::GpNarx => "gp-narx",
            Method::NarxNet => "narx-net",
            Method::Lstm => "lstm",
            Method::DenaGp => "dena-gp",
            Method::DenaNet => "dena-net",
            Method::DenaDiffGp => "dena-diff-gp",
            Method::DenaDiffNet => "dena-diff-net",
        }
    }

    /// The dissertation's label (`GP-NARX`, `DENA-DIFF-Net`, ...).
    pub fn label(self) -> &'static str {
        match self {
            Method::GpNarx => "GP-NARX",
            Method::NarxNet => "NARX-Net",
            Method::Lstm => "LSTM",
            Method::DenaGp => "DENA-GP",
            Method::DenaNet => "DENA-Net",
            Method::DenaDiffGp => "DENA-DIFF-GP",
            Method::DenaDiffNet => "DENA-DIFF-Net",
        }
    }

    /// Whether the base models are GPs (the prediction has a standard deviation).
    pub fn uses_gp(self) -> bool {
        matches!(self, Method::GpNarx | Method::DenaGp | Method::DenaDiffGp)
    }
}

impl FromStr for Method {
    type Err = NarxError;

    fn from_str(s: &str) -> Result<Method> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| NarxError::InvalidParam {
                field: "method".into(),
                message: format!(
                    "unknown method `{s}`; one of {}",
                    Method::ALL.map(Method::name).join(", ")
                ),
            })
    }
}

/// Options of [`train`]: one set for all methods, each method reads what it uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainOptions {
    /// Lags of the single models and DENA's base lags (default `p = q = 10`, no lead).
    pub lags: Lags,
    /// GP-NARX models.
    pub gp: GpNarxParams,
    /// NARX-Net models.
    pub net: MlpParams,
    /// The LSTM (its input at step `k` is the exogenous window of `lags`).
    pub lstm: LstmParams,
    /// DENA and DENA-DIFF (`dena.lags` is replaced by `lags`; `dena.added_lags` is used by
    /// DENA-DIFF only, default `[0, 5, 10]`).
    pub dena: DenaOptions,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            lags: Lags::new(10, 10),
            gp: GpNarxParams::default(),
            net: MlpParams::default(),
            lstm: LstmParams::default(),
            dena: DenaOptions {
                added_lags: vec![0, 5, 10],
                ..DenaOptions::default()
            },
        }
    }
}

/// A trained model of any method.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum NarxModel {
    /// GP-NARX or NARX-Net.
    Single(BaseModel),
    /// DENA or DENA-DIFF.
    Dena(Box<Dena>),
    /// The LSTM, fed the exogenous window of `lags` at each step.
    Lstm {
        /// Exogenous window (`q` unused).
        lags: Lags,
        /// The network.
        lstm: Lstm,
    },
}

/// A prediction along a path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathPrediction {
    /// Mean acceleration per step (the given initial values before `first_step`).
    pub mean: Vec<f64>,
    /// Standard deviation per step (Eq. 2.25; 0 for networks and the initial values).
    pub std: Vec<f64>,
    /// Steps `0..first_step` are the given initial values.
    pub first_step: usize,
    /// Ensemble weights per step, `len x Q` (DENA only; zeros before `first_step`).
    pub weights: Option<Vec<f64>>,
}

/// Trains `method` on `series`, seeded.
pub fn train(
    method: Method,
    series: &[Series],
    opts: &TrainOptions,
    seed: u64,
) -> Result<NarxModel> {
    if series.is_empty() {
        return Err(NarxError::InvalidInput("no training series".into()));
    }
    let lags = opts.lags;
    lags.check()?;
    let dena = |learner: Learner, diff: bool| -> Result<NarxModel> {
        let mut o = opts.dena.clone();
        o.lags = lags;
        if !diff {
            o.added_lags.clear();
        } else if o.added_lags.is_empty() {
            return Err(NarxError::InvalidParam {
                field: "dena.added_lags".into(),
                message: "DENA-DIFF needs at least one lag count to try".into(),
            });
        }
        Ok(NarxModel::Dena(Box::new(Dena::train(
            series, &learner, &o, seed,
        )?)))
    };
    match method {
        Method::GpNarx | Method::NarxNet => {
            let learner = if method == Method::GpNarx {
                Learner::Gp(opts.gp.clone())
            } else {
                Learner::Net(opts.net.clone())
            };
            let data = NarxData::build(series, lags, 0)?;
            Ok(NarxModel::Single(BaseModel::fit(
                &learner, &data, lags, seed,
            )?))
        }
        Method::DenaGp => dena(Learner::Gp(opts.gp.clone()), false),
        Method::DenaNet => dena(Learner::Net(opts.net.clone()), false),
        Method::DenaDiffGp => dena(Learner::Gp(opts.gp.clone()), true),
        Method::DenaDiffNet => dena(Learner::Net(opts.net.clone()), true),
        Method::Lstm => {
            let seqs: Vec<(Vec<f64>, Vec<f64>)> = series
                .iter()
                .map(|s| (exogenous_windows(&s.u, lags), s.a.clone()))
                .collect();
            let (lstm, _) = Lstm::fit(&seqs, lags.p, &opts.lstm, seed)?;
            Ok(NarxModel::Lstm { lags, lstm })
        }
    }
}

/// The lags of least recursive validation error among `candidates`: each is trained on the
/// training series outside a held-out fraction (`validation_fraction`, seeded) and run
/// recursively along the held-out ones from their true first accelerations (the largest
/// window of all candidates, so that every candidate is scored on the same steps). Returns
/// the best lags and every candidate's RMSE. Sec. 2.3.2: "the number of lags is optimized
/// for each model".
pub fn select_lags(
    method: Method,
    series: &[Series],
    candidates: &[Lags],
    opts: &TrainOptions,
    validation_fraction: f64,
    seed: u64,
) -> Result<(Lags, Vec<(Lags, f64)>)> {
    if candidates.is_empty() {
        return Err(NarxError::InvalidParam {
            field: "candidates".into(),
            message: "no lags to choose from".into(),
        });
    }
    let holdout = crate::dena::holdout_series(series.len(), validation_fraction, seed);
    if !holdout.iter().any(|h| *h) {
        return Err(NarxError::InvalidInput(
            "choosing lags needs at least two series (one to hold out)".into(),
        ));
    }
    let train_part: Vec<Series> = series
        .iter()
        .zip(&holdout)
        .filter(|(_, h)| !**h)
        .map(|(s, _)| s.clone())
        .collect();
    let mut scored = Vec::with_capacity(candidates.len());
    let mut fitted = Vec::with_capacity(candidates.len());
    for &lags in candidates {
        let mut o = opts.clone();
        o.lags = lags;
        fitted.push(train(method, &train_part, &o, seed)?);
    }
    let start = fitted.iter().map(NarxModel::first_step).max().unwrap_or(0);
    for (&lags, model) in candidates.iter().zip(&fitted) {
        let e =
            crate::dena::holdout_rmse(series, &holdout, start, |u, a0| model.predict_mean(u, a0))?;
        scored.push((lags, e));
    }
    let best = scored
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|x| x.0)
        .unwrap_or(candidates[0]);
    Ok((best, scored))
}

/// The exogenous window of `lags` at every step of `u` (`len x p`, row-major); steps
/// before the window is full repeat the first height.
fn exogenous_windows(u: &[f64], lags: Lags) -> Vec<f64> {
    let (p, last) = (lags.p, u.len() - 1);
    let mut out = Vec::with_capacity(u.len() * p);
    for k in 0..u.len() {
        let top = k + lags.lead;
        for j in 0..p {
            let idx = (top + 1 + j).saturating_sub(p);
            out.push(u[idx.min(last)]);
        }
    }
    out
}

/// Rows queried from one base model during a recursion, for the variance afterwards.
#[derive(Default)]
struct Queries {
    /// Record rows (off for mean-only recursions).
    on: bool,
    rows: Vec<f64>,
    /// `(step, weight)` of each row.
    at: Vec<(usize, f64)>,
}

impl NarxModel {
    /// The first predicted step: the recursion needs this many initial accelerations.
    pub fn first_step(&self) -> usize {
        match self {
            NarxModel::Single(m) => m.lags().first_step(),
            NarxModel::Dena(d) => d.first_step(),
            NarxModel::Lstm { .. } => 0,
        }
    }

    /// Predicts the accelerations along a path with heights `u`, starting from the
    /// accelerations `a_init` (at least [`NarxModel::first_step`] of them; extra ones are
    /// ignored). Each step's mean is fed back as the newest output lag (Eq. 2.26). The
    /// standard deviations are those of Eqs. 2.25 / 5.27 at the inputs the mean recursion
    /// visits; since the recursion does not depend on them they are computed afterwards,
    /// in one batch per model (a blocked solve instead of one triangular solve per step).
    pub fn predict_path(&self, u: &[f64], a_init: &[f64]) -> Result<PathPrediction> {
        self.recurse(u, a_init, true)
    }

    /// The means of [`NarxModel::predict_path`] alone (no variance), e.g. for validation.
    pub fn predict_mean(&self, u: &[f64], a_init: &[f64]) -> Result<Vec<f64>> {
        Ok(self.recurse(u, a_init, false)?.mean)
    }

    fn recurse(&self, u: &[f64], a_init: &[f64], with_std: bool) -> Result<PathPrediction> {
        let n = u.len();
        let start = self.first_step().min(n);
        if a_init.len() < start {
            return Err(NarxError::InvalidInput(format!(
                "the recursion needs {start} initial accelerations, {} given",
                a_init.len()
            )));
        }
        if let Some(k) = u.iter().position(|x| !x.is_finite()) {
            return Err(NarxError::InvalidInput(format!(
                "height {k} along the path is not finite ({})",
                u[k]
            )));
        }
        let mut mean = vec![0.0; n];
        mean[..start].copy_from_slice(&a_init[..start]);
        let mut var = vec![0.0; n];
        let mut weights = None;
        let queries = || Queries {
            on: with_std,
            ..Queries::default()
        };
        match self {
            NarxModel::Lstm { lags, lstm } => {
                if n > 0 {
                    let pred = lstm.predict(&exogenous_windows(u, *lags));
                    mean[start..].copy_from_slice(&pred[start..]);
                }
            }
            NarxModel::Single(m) => {
                let mut q = queries();
                recurse_single(m, u, &mut mean, start, &mut q)?;
                accumulate_variance(m, &q, &mut var)?;
            }
            NarxModel::Dena(d) => {
                let mut qs: Vec<Queries> = d.models.iter().map(|_| queries()).collect();
                let w = recurse_dena(d, u, &mut mean, start, &mut qs)?;
                for (m, q) in d.models.iter().zip(&qs) {
                    accumulate_variance(m, q, &mut var)?;
                }
                weights = Some(w);
            }
        }
        Ok(PathPrediction {
            mean,
            std: var.into_iter().map(f64::sqrt).collect(),
            first_step: start,
            weights,
        })
    }

    /// Writes the model as RON.
    pub fn save(&self, path: &Path) -> Result<()> {
        ormp_core::ron_io::write_ron(path, self).map_err(|e| NarxError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Reads a model written by [`NarxModel::save`].
    pub fn load(path: &Path) -> Result<NarxModel> {
        ormp_core::ron_io::read_ron(path).map_err(|e| NarxError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }
}

impl Dena {
    /// The recursive mean along a path (no variance), as in [`NarxModel::predict_mean`].
    pub fn predict_mean(&self, u: &[f64], a_init: &[f64]) -> Result<Vec<f64>> {
        let start = self.first_step().min(u.len());
        if a_init.len() < start {
            return Err(NarxError::InvalidInput(format!(
                "the recursion needs {start} initial accelerations, {} given",
                a_init.len()
            )));
        }
        let mut mean = vec![0.0; u.len()];
        mean[..start].copy_from_slice(&a_init[..start]);
        let mut qs: Vec<Queries> = self.models.iter().map(|_| Queries::default()).collect();
        recurse_dena(self, u, &mut mean, start, &mut qs)?;
        Ok(mean)
    }
}

fn recurse_single(
    m: &BaseModel,
    u: &[f64],
    mean: &mut [f64],
    start: usize,
    q: &mut Queries,
) -> Result<()> {
    let lags = m.lags();
    let mut row = vec![0.0; lags.dim()];
    let mut scratch = Scratch::default();
    let keep_rows = q.on && m.has_variance();
    for k in start..u.len() {
        lags.row_into(u, &mean[..k], k, &mut row);
        mean[k] = m.mean(&row, &mut scratch)?;
        if keep_rows {
            q.rows.extend_from_slice(&row);
            q.at.push((k, 1.0));
        }
    }
    Ok(())
}

fn recurse_dena(
    d: &Dena,
    u: &[f64],
    mean: &mut [f64],
    start: usize,
    qs: &mut [Queries],
) -> Result<Vec<f64>> {
    let nq = d.clusters();
    let mut all_w = vec![0.0; u.len() * nq];
    let mut buf = d.scratch();
    let mut row = vec![0.0; buf.row.len()];
    for k in start..u.len() {
        let w = &mut all_w[k * nq..(k + 1) * nq];
        d.weights_into(u, &mean[..k], k, w, &mut buf);
        let mut acc = 0.0;
        for (i, m) in d.models.iter().enumerate() {
            if w[i] == 0.0 {
                continue;
            }
            let lags = m.lags();
            let r = &mut row[..lags.dim()];
            lags.row_into(u, &mean[..k], k, r);
            acc += w[i] * m.mean(r, &mut buf.base)?;
            if qs[i].on && m.has_variance() {
                qs[i].rows.extend_from_slice(r);
                qs[i].at.push((k, w[i]));
            }
        }
        mean[k] = acc;
    }
    Ok(all_w)
}

/// Adds `w^2 sigma^2` of each queried row to its step (Eq. 2.25).
fn accumulate_variance(m: &BaseModel, q: &Queries, var: &mut [f64]) -> Result<()> {
    if q.at.is_empty() {
        return Ok(());
    }
    let v = m.variance_batch(&q.rows)?;
    for (&(k, w), vi) in q.at.iter().zip(v) {
        var[k] += w * w * vi;
    }
    Ok(())
}

/// Format tag of a model file.
pub const MODEL_FORMAT: &str = "ormp-narx";
/// Version of the model file this build writes and reads.
pub const MODEL_VERSION: u32 = 1;

/// A model file: the model with what a user of it must know, the method, its lags and the
/// sample spacing of its training series (a path must be sampled the same way).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModelFile {
    /// [`MODEL_FORMAT`].
    pub format: String,
    /// [`MODEL_VERSION`].
    pub version: u32,
    /// The method.
    pub method: Method,
    /// Its lags (DENA: the base lags).
    pub lags: Lags,
    /// Spacing of the training samples along the paths (m), when known.
    pub ds: Option<f64>,
    /// Training series and rows.
    pub training_series: usize,
    /// What the model's exogenous input is (heights unless recorded otherwise).
    #[serde(default)]
    pub input: Exogenous,
    /// The model.
    pub model: NarxModel,
}

/// What the exogenous input `u` of a model is: what a user must feed it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Exogenous {
    /// The terrain heights along the path (Eqs. 2.20, 5.11).
    #[default]
    Heights,
    /// The height increments `u_k = h_k - h_{k-1}` (`u_0 = 0`): the same information as a
    /// window of heights relative to its newest one, and invariant to a constant offset of
    /// the map, which a model of absolute heights is not.
    Increments,
}

impl Exogenous {
    /// The input series of heights `h` along a path.
    pub fn from_heights(self, h: &[f64]) -> Vec<f64> {
        match self {
            Exogenous::Heights => h.to_vec(),
            Exogenous::Increments => (0..h.len())
                .map(|k| if k == 0 { 0.0 } else { h[k] - h[k - 1] })
                .collect(),
        }
    }
}

impl ModelFile {
    /// A file for `model`.
    pub fn new(
        method: Method,
        lags: Lags,
        ds: Option<f64>,
        training_series: usize,
        model: NarxModel,
    ) -> ModelFile {
        ModelFile {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            method,
            lags,
            ds,
            training_series,
            input: Exogenous::Heights,
            model,
        }
    }

    /// The same file recording that the model's input is `input`.
    pub fn with_input(self, input: Exogenous) -> ModelFile {
        ModelFile { input, ..self }
    }

    /// Writes the file as RON.
    pub fn save(&self, path: &Path) -> Result<()> {
        ormp_core::ron_io::write_ron(path, self).map_err(|e| NarxError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Reads a file written by [`ModelFile::save`], checking its format and version.
    pub fn load(path: &Path) -> Result<ModelFile> {
        let f: ModelFile = ormp_core::ron_io::read_ron(path).map_err(|e| NarxError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        if f.format != MODEL_FORMAT || f.version != MODEL_VERSION {
            return Err(NarxError::Io {
                path: path.to_path_buf(),
                message: format!(
                    "format `{}` version {} (this build reads `{MODEL_FORMAT}` version {MODEL_VERSION})",
                    f.format, f.version
                ),
            });
        }
        Ok(f)
    }
}
