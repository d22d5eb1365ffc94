//! # narx-ensemble
//!
//! NARX surrogates of the vertical acceleration of a vehicle along a path (dissertation
//! Ch. 2 and Sec. 5.2.3): the acceleration at step `k` is a function of the last terrain
//! heights and the last accelerations (Eq. 2.7), learned from simulated rides and run
//! recursively along a new path (Eq. 2.26).
//!
//! - **Data** ([`lags`]): lag structures, series, the training matrices of Eqs. 2.9 and
//!   5.12-5.13; [`ride`] makes series with `mobility-sim`, sampled by distance.
//! - **Base models** ([`base`]): GP-NARX on `surrogate-gp` and NARX-Net on our own
//!   feed-forward network ([`net::Mlp`], Adam); the LSTM baseline of Eq. 2.8 ([`net::Lstm`],
//!   backpropagation through time).
//! - **Clustering** ([`dpgmm`]): a Dirichlet-process Gaussian mixture by variational
//!   inference (Eqs. 2.10-2.14).
//! - **Ensembles** ([`partition`], [`dena`]): the overlap and minimum-size rules
//!   (Eqs. 2.15-2.18), DENA (Eqs. 2.19-2.26) and DENA-DIFF (Eqs. 2.27-2.35), generic over
//!   the base model.
//! - **One entry point** ([`model`]): the seven methods of Table 2.2 ([`Method`]),
//!   [`train`], recursive prediction with its standard deviation
//!   ([`NarxModel::predict_path`]) and RON model files.

pub mod base;
pub mod dena;
pub mod dpgmm;
mod error;
pub mod lags;
pub mod linear;
pub mod model;
pub mod net;
pub mod partition;
pub mod ride;
pub mod step;

pub use base::{BaseModel, GpNarxParams, Learner};
pub use dena::{Dena, DenaOptions, DenaReport, LagCriterion};
pub use dpgmm::{Concentration, DpGmm, DpGmmParams};
pub use error::{NarxError, Result};
pub use lags::{Lags, NarxData, Series, mae, rmse};
pub use model::{
    Exogenous, Method, ModelFile, NarxModel, PathPrediction, TrainOptions, select_lags, train,
};
pub use step::StepWindows;
