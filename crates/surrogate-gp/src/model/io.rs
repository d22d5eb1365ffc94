//! RON serialisation of fitted models: hyperparameters, scalings, jitter and the raw
//! training data. Loading refactorises (the factor is not stored, which keeps files `O(n d)`
//! rather than `O(n^2)`); because the jitter is stored and the factorisation is
//! deterministic, a reloaded model predicts the same bits as a freshly built one. A model
//! grown by [`Gp::add_point`] reloads to a full factorisation, which agrees with the grown
//! one to rounding amplified by the condition number of `R` (below `1e-10` relative in the
//! tests with a noise ratio of `1e-6`), not bit for bit.

use super::{Gp, Hyperparameters};
use crate::error::{GpError, Result};
#[cfg(doc)]
use ormp_core::CoreError;
use ormp_core::ron_io;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Format version written by this crate.
const FORMAT_VERSION: u32 = 1;

/// The serialised form of a [`Gp`].
#[derive(Debug, Clone, Serialize, Deserialize)]
struct GpFile {
    /// Format version (1).
    format_version: u32,
    /// Kernel, trend, length scales, noise ratio, scalings.
    hyperparameters: Hyperparameters,
    /// Diagonal jitter the factorisation needed.
    jitter: f64,
    /// Number of training points.
    n: usize,
    /// Number of inputs.
    d: usize,
    /// Raw training inputs, row-major.
    x: Vec<f64>,
    /// Raw training targets.
    y: Vec<f64>,
}

/// [`GpFile`] borrowing from a model, for writing without copying it.
#[derive(Serialize)]
struct GpFileRef<'a> {
    format_version: u32,
    hyperparameters: &'a Hyperparameters,
    jitter: f64,
    n: usize,
    d: usize,
    x: &'a [f64],
    y: &'a [f64],
}

impl<'a> From<&'a Gp> for GpFileRef<'a> {
    fn from(gp: &'a Gp) -> Self {
        GpFileRef {
            format_version: FORMAT_VERSION,
            hyperparameters: &gp.hyper,
            jitter: gp.jitter,
            n: gp.n,
            d: gp.d,
            x: &gp.x,
            y: &gp.y,
        }
    }
}

impl TryFrom<GpFile> for Gp {
    type Error = GpError;

    fn try_from(f: GpFile) -> Result<Gp> {
        if f.format_version != FORMAT_VERSION {
            return Err(GpError::InvalidModel {
                reason: format!(
                    "format_version {} (this build reads {FORMAT_VERSION})",
                    f.format_version
                ),
            });
        }
        if !(f.jitter.is_finite() && f.jitter >= 0.0) {
            return Err(GpError::InvalidModel {
                reason: format!("jitter {}", f.jitter),
            });
        }
        Gp::from_hyperparameters_with_jitter(&f.x, f.n, f.d, &f.y, &f.hyperparameters, f.jitter)
    }
}

impl Serialize for Gp {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        GpFileRef::from(self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Gp {
    fn deserialize<D: serde::Deserializer<'de>>(de: D) -> std::result::Result<Gp, D::Error> {
        let f = GpFile::deserialize(de)?;
        Gp::try_from(f).map_err(serde::de::Error::custom)
    }
}

impl Gp {
    /// The model as pretty-printed RON.
    pub fn to_ron(&self) -> Result<String> {
        Ok(ron_io::to_ron_string(&GpFileRef::from(self))?)
    }

    /// A model from RON text written by [`Gp::to_ron`]; errors carry line and column
    /// ([`CoreError::Ron`] inside [`GpError::Core`]) or say what is inconsistent
    /// ([`GpError::InvalidModel`]).
    pub fn from_ron(text: &str) -> Result<Gp> {
        Gp::try_from(ron_io::parse_ron::<GpFile>(text, Path::new("<memory>"))?)
    }

    /// Writes [`Gp::to_ron`] to `path`.
    pub fn save(&self, path: &Path) -> Result<()> {
        Ok(ron_io::write_ron(path, &GpFileRef::from(self))?)
    }

    /// Reads a model written by [`Gp::save`].
    pub fn load(path: &Path) -> Result<Gp> {
        Gp::try_from(ron_io::read_ron::<GpFile>(path)?)
    }
}
