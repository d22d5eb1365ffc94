//! Base NARX models `a_k = g(x_k)` (Eq. 2.7, Eq. 2.19, Eq. 5.21): GP-NARX on
//! `surrogate-gp`, NARX-Net on [`crate::net::Mlp`] and the linear ARX of Eq. 2.6. DENA and DENA-DIFF hold any mix of
//! them; a [`Learner`] says which to train.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use surrogate_gp::{Gp, GpParams, KernelKind, Noise, PredictScratch, Trend};

use crate::error::{Result, bad_param};
use crate::lags::{Lags, NarxData};
use crate::linear::Linear;
use crate::net::{Mlp, MlpParams};

/// Options of a GP-NARX model: the GP's own options and a cap on its training rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GpNarxParams {
    /// The Gaussian process (default: squared-exponential ARD, constant trend, estimated
    /// nugget, 2 restarts of at most 60 L-BFGS iterations).
    pub gp: GpParams,
    /// Most training rows; larger sets are thinned to this many by a seeded draw without
    /// replacement (default 600). The fit costs `O(n^3)` per likelihood evaluation and every
    /// prediction `O(n d)` for the mean and `O(n^2)` for the variance, so this is the
    /// accuracy-for-time knob; NARX rows along a path are strongly correlated, so a thinned
    /// set loses less than its size suggests.
    pub max_train: usize,
}

impl Default for GpNarxParams {
    fn default() -> Self {
        GpNarxParams {
            gp: GpParams {
                kernel: KernelKind::SquaredExponentialArd,
                trend: Trend::Constant,
                noise: Noise::Estimate {
                    lower: 1e-8,
                    upper: 1.0,
                },
                restarts: 2,
                ..GpParams::default()
            },
            max_train: 600,
        }
    }
}

/// Which base model to train.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Learner {
    /// GP-NARX.
    Gp(GpNarxParams),
    /// NARX-Net (a feed-forward network).
    Net(MlpParams),
    /// The linear ARX model of Eq. 2.6 (least squares), a baseline and a check.
    Linear,
}

impl Learner {
    /// Short name (`gp` or `net`).
    pub fn name(&self) -> &'static str {
        match self {
            Learner::Gp(_) => "gp",
            Learner::Net(_) => "net",
            Learner::Linear => "linear",
        }
    }

    /// Checks the options.
    pub fn check(&self) -> Result<()> {
        match self {
            Learner::Gp(p) => {
                if p.max_train < 2 {
                    return Err(bad_param("gp.max_train", "needs at least 2 rows"));
                }
                p.gp.check()?;
                Ok(())
            }
            Learner::Net(p) => p.check(),
            Learner::Linear => Ok(()),
        }
    }
}

/// A trained base model with its lags.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum BaseModel {
    /// GP-NARX: mean and variance.
    Gp {
        /// Lags of its rows.
        lags: Lags,
        /// The process (boxed: it is much larger than the other variants).
        gp: Box<Gp>,
    },
    /// NARX-Net: a point prediction (variance 0).
    Net {
        /// Lags of its rows.
        lags: Lags,
        /// The network.
        mlp: Mlp,
    },
    /// Linear ARX (Eq. 2.6): a point prediction (variance 0).
    Linear {
        /// Lags of its rows.
        lags: Lags,
        /// The coefficients.
        model: Linear,
    },
}

/// Reusable buffers for [`BaseModel::mean`].
#[derive(Debug, Default)]
pub struct Scratch {
    gp: PredictScratch,
}

impl BaseModel {
    /// Fits `learner` to `data` (rows of `lags`), seeded.
    pub fn fit(learner: &Learner, data: &NarxData, lags: Lags, seed: u64) -> Result<BaseModel> {
        learner.check()?;
        assert_eq!(data.d, lags.dim(), "the data rows do not match the lags");
        match learner {
            Learner::Gp(p) => {
                let thin;
                let data = if data.n > p.max_train {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6770_6e61_7278);
                    let mut idx =
                        rand::seq::index::sample(&mut rng, data.n, p.max_train).into_vec();
                    idx.sort_unstable();
                    thin = data.subset(&idx);
                    &thin
                } else {
                    data
                };
                let mut gp_params = p.gp.clone();
                gp_params.seed = seed;
                let gp = Gp::fit(&data.x, data.n, data.d, &data.y, &gp_params.check()?)?;
                Ok(BaseModel::Gp {
                    lags,
                    gp: Box::new(gp),
                })
            }
            Learner::Net(p) => {
                let (mlp, _) = Mlp::fit(&data.x, data.n, data.d, &data.y, p, seed)?;
                Ok(BaseModel::Net { lags, mlp })
            }
            Learner::Linear => Ok(BaseModel::Linear {
                lags,
                model: Linear::fit(&data.x, data.n, data.d, &data.y)?,
            }),
        }
    }

    /// Lags of the model's rows.
    pub fn lags(&self) -> Lags {
        match self {
            BaseModel::Gp { lags, .. }
            | BaseModel::Net { lags, .. }
            | BaseModel::Linear { lags, .. } => *lags,
        }
    }

    /// Whether the model has a predictive variance (GP) or not (network: 0).
    pub fn has_variance(&self) -> bool {
        matches!(self, BaseModel::Gp { .. })
    }

    /// Predictive mean at one row.
    #[inline]
    pub fn mean(&self, row: &[f64], scratch: &mut Scratch) -> Result<f64> {
        match self {
            BaseModel::Gp { gp, .. } => {
                let mut m = [0.0];
                gp.predict_mean_into_with(row, &mut m, &mut scratch.gp)?;
                Ok(m[0])
            }
            BaseModel::Net { mlp, .. } => Ok(mlp.predict(row)),
            BaseModel::Linear { model, .. } => Ok(model.predict(row)),
        }
    }

    /// Predictive means at `rows` (row-major), in parallel for a GP.
    pub fn mean_batch(&self, rows: &[f64]) -> Result<Vec<f64>> {
        match self {
            BaseModel::Gp { gp, .. } => {
                let mut m = vec![0.0; rows.len() / gp.dim().max(1)];
                gp.predict_mean_into(rows, &mut m)?;
                Ok(m)
            }
            BaseModel::Net { mlp, .. } => Ok(mlp.predict_batch(rows, rows.len() / mlp.dim())),
            BaseModel::Linear { lags, model } => Ok(rows
                .chunks_exact(lags.dim())
                .map(|r| model.predict(r))
                .collect()),
        }
    }

    /// Predictive variances of an observation at `rows` (row-major): the GP's latent
    /// variance plus its noise variance; zeros for a network.
    pub fn variance_batch(&self, rows: &[f64]) -> Result<Vec<f64>> {
        match self {
            BaseModel::Gp { gp, .. } => {
                let m = rows.len() / gp.dim().max(1);
                let (mut mean, mut var) = (vec![0.0; m], vec![0.0; m]);
                gp.predict_into(rows, &mut mean, &mut var)?;
                let noise = gp.noise_variance();
                Ok(var.into_iter().map(|v| v.max(0.0) + noise).collect())
            }
            BaseModel::Net { lags, .. } | BaseModel::Linear { lags, .. } => {
                Ok(vec![0.0; rows.len() / lags.dim()])
            }
        }
    }

    /// One-step prediction error on rows whose true outputs are known: the l2 norm of
    /// Eq. 2.32 divided by `sqrt(n)`, i.e. the one-step RMSE.
    pub fn one_step_rmse(&self, data: &NarxData) -> Result<f64> {
        let m = self.mean_batch(&data.x)?;
        Ok(crate::lags::rmse(&m, &data.y))
    }
}
