//! A surrogate file that says what it is: a fitted [`Gp`] together with the names, units,
//! scales and training bounds of its inputs, the name and unit of its target and a format
//! version. The GP itself works in *coordinates* (`log10` of a `Log10` input, the value of a
//! `Linear` one, see `ormp_core::schema`); a [`Surrogate`] takes raw values, applies the
//! stored scales and adds the target's offset, so the file alone decides how it is used.
//! Consumers check its inputs by name ([`Surrogate::expect_inputs`]) and count queries that
//! leave the training bounds ([`Surrogate::outside_training`]), where a GP extrapolates.

use std::path::Path;

use ormp_core::CoreError;
use ormp_core::ron_io;
use ormp_core::schema::{InputSpec, Scale};
use serde::{Deserialize, Serialize};

use crate::error::{GpError, Result};
use crate::model::Gp;

/// The `format` tag of a surrogate file.
pub const SURROGATE_FORMAT: &str = "ormp-surrogate";
/// The format version this build writes and reads.
pub const SURROGATE_VERSION: u32 = 1;

/// One input of a surrogate: name, unit, scale and the range of the training values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurrogateInput {
    /// Name (the column it was trained on).
    pub name: String,
    /// Unit (empty when unknown).
    pub unit: String,
    /// The scale the GP sees the input on.
    pub scale: Scale,
    /// Smallest training value (raw, not the coordinate).
    pub train_lower: f64,
    /// Largest training value (raw).
    pub train_upper: f64,
}

/// What a surrogate predicts: `value = GP output + offset`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Name (e.g. `max_speed`).
    pub name: String,
    /// Unit (e.g. `m/s`; empty when unknown).
    pub unit: String,
    /// Added to the GP's mean (e.g. the threshold `e` of a GP of `g = V - e`).
    pub offset: f64,
}

/// A GP with the description of its inputs and target.
#[derive(Debug, Clone)]
pub struct Surrogate {
    inputs: Vec<SurrogateInput>,
    target: Target,
    gp: Gp,
}

/// Rows of a query outside the training bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Outside {
    /// Rows with at least one input outside its training range.
    pub rows: usize,
    /// The first such `(row, input)`.
    pub first: Option<(usize, usize)>,
}

#[derive(Serialize, Deserialize)]
struct SurrogateFile {
    format: String,
    version: u32,
    inputs: Vec<SurrogateInput>,
    target: Target,
    gp: Gp,
}

#[derive(Serialize)]
struct SurrogateFileRef<'a> {
    format: &'a str,
    version: u32,
    inputs: &'a [SurrogateInput],
    target: &'a Target,
    gp: &'a Gp,
}

impl Surrogate {
    /// A surrogate of `gp`, trained on coordinates of the inputs `specs` (name, unit and
    /// scale are taken from them; the training bounds from the GP's training points).
    pub fn new(gp: Gp, specs: &[InputSpec], target: Target) -> Result<Surrogate> {
        if specs.len() != gp.dim() {
            return Err(GpError::DimensionMismatch {
                what: "surrogate inputs vs GP inputs",
                expected: gp.dim(),
                got: specs.len(),
            });
        }
        let d = gp.dim();
        let mut inputs: Vec<SurrogateInput> = specs
            .iter()
            .map(|s| SurrogateInput {
                name: s.name.clone(),
                unit: s.unit.clone(),
                scale: s.scale,
                train_lower: f64::INFINITY,
                train_upper: f64::NEG_INFINITY,
            })
            .collect();
        for row in gp.train_x().chunks(d) {
            for (inp, z) in inputs.iter_mut().zip(row) {
                let v = inp.scale.from_coord(*z);
                inp.train_lower = inp.train_lower.min(v);
                inp.train_upper = inp.train_upper.max(v);
            }
        }
        let s = Surrogate { inputs, target, gp };
        s.check()?;
        Ok(s)
    }

    fn check(&self) -> Result<()> {
        for (k, a) in self.inputs.iter().enumerate() {
            if self.inputs[..k].iter().any(|b| b.name == a.name) {
                return Err(GpError::InvalidModel {
                    reason: format!("input `{}` appears twice", a.name),
                });
            }
        }
        if self.inputs.len() != self.gp.dim() {
            return Err(GpError::InvalidModel {
                reason: format!(
                    "{} inputs described for a GP of {}",
                    self.inputs.len(),
                    self.gp.dim()
                ),
            });
        }
        if !self.target.offset.is_finite() {
            return Err(GpError::InvalidModel {
                reason: format!("target offset {}", self.target.offset),
            });
        }
        Ok(())
    }

    /// The inputs, in model order.
    pub fn inputs(&self) -> &[SurrogateInput] {
        &self.inputs
    }

    /// Input names, in model order.
    pub fn input_names(&self) -> Vec<String> {
        self.inputs.iter().map(|i| i.name.clone()).collect()
    }

    /// The target.
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// The GP (in coordinates, without the offset).
    pub fn gp(&self) -> &Gp {
        &self.gp
    }

    /// Number of inputs.
    pub fn dim(&self) -> usize {
        self.inputs.len()
    }

    /// Errors unless the inputs are `names`, in this order ([`CoreError::InputMismatch`]
    /// naming `what` and the first difference).
    pub fn expect_inputs(&self, what: &str, names: &[String]) -> Result<()> {
        if self.input_names() != names {
            return Err(CoreError::InputMismatch {
                what: what.to_string(),
                expected: names.to_vec(),
                got: self.input_names(),
            }
            .into());
        }
        Ok(())
    }

    /// Raw row-major values to the GP's coordinates.
    pub fn to_coords(&self, x: &[f64]) -> Vec<f64> {
        let d = self.dim().max(1);
        x.iter()
            .enumerate()
            .map(|(k, v)| self.inputs[k % d].scale.to_coord(*v))
            .collect()
    }

    /// Means (with the offset) and, if asked, variances at raw row-major inputs.
    pub fn predict_into(&self, x: &[f64], mean: &mut [f64], var: Option<&mut [f64]>) -> Result<()> {
        let z = self.to_coords(x);
        match var {
            Some(v) => self.gp.predict_into(&z, mean, v)?,
            None => self.gp.predict_mean_into(&z, mean)?,
        }
        let off = self.target.offset;
        if off != 0.0 {
            mean.iter_mut().for_each(|m| *m += off);
        }
        Ok(())
    }

    /// Means (with the offset) and variances at raw row-major inputs.
    pub fn predict(&self, x: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = x.len() / self.dim().max(1);
        let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
        self.predict_into(x, &mut m, Some(&mut v))?;
        Ok((m, v))
    }

    /// Rows of raw row-major `x` with an input outside its training range.
    pub fn outside_training(&self, x: &[f64]) -> Outside {
        let d = self.dim().max(1);
        let mut out = Outside::default();
        for (i, row) in x.chunks(d).enumerate() {
            if let Some(k) = row
                .iter()
                .zip(&self.inputs)
                .position(|(v, s)| !(*v >= s.train_lower && *v <= s.train_upper))
            {
                out.rows += 1;
                out.first.get_or_insert((i, k));
            }
        }
        out
    }

    /// The surrogate as pretty RON.
    pub fn to_ron(&self) -> Result<String> {
        Ok(ron_io::to_ron_string(&self.file_ref())?)
    }

    /// Writes the surrogate file.
    pub fn save(&self, path: &Path) -> Result<()> {
        Ok(ron_io::write_ron(path, &self.file_ref())?)
    }

    /// Parses RON text of a surrogate file; `path` labels errors.
    pub fn from_ron(text: &str, path: &Path) -> Result<Surrogate> {
        Self::from_file(ron_io::parse_ron(text, path)?, path)
    }

    /// Reads a surrogate file, refusing other formats and versions with a message naming
    /// the file.
    pub fn load(path: &Path) -> Result<Surrogate> {
        let text = std::fs::read_to_string(path).map_err(|source| CoreError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        // Say what the file is before a field-level complaint.
        if !text.contains(SURROGATE_FORMAT) {
            return Err(GpError::InvalidModel {
                reason: format!(
                    "{} is not an ORMP surrogate file (no `format: \"{SURROGATE_FORMAT}\"`; \
                     write one with `ormp gp fit`)",
                    path.display()
                ),
            });
        }
        Self::from_ron(&text, path)
    }

    fn file_ref(&self) -> SurrogateFileRef<'_> {
        SurrogateFileRef {
            format: SURROGATE_FORMAT,
            version: SURROGATE_VERSION,
            inputs: &self.inputs,
            target: &self.target,
            gp: &self.gp,
        }
    }

    fn from_file(f: SurrogateFile, path: &Path) -> Result<Surrogate> {
        if f.format != SURROGATE_FORMAT || f.version != SURROGATE_VERSION {
            return Err(GpError::InvalidModel {
                reason: format!(
                    "{}: format `{}` version {} (this build reads `{SURROGATE_FORMAT}` \
                     version {SURROGATE_VERSION})",
                    path.display(),
                    f.format,
                    f.version
                ),
            });
        }
        let s = Surrogate {
            inputs: f.inputs,
            target: f.target,
            gp: f.gp,
        };
        s.check()?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GpParams;

    fn specs() -> Vec<InputSpec> {
        vec![
            InputSpec {
                name: "a".into(),
                unit: "m".into(),
                lower: 0.0,
                upper: 1.0,
                scale: Scale::Linear,
            },
            InputSpec {
                name: "k".into(),
                unit: "Pa".into(),
                lower: 1.0,
                upper: 1e4,
                scale: Scale::Log10,
            },
        ]
    }

    /// A surrogate of `y = 2 a + log10 k + 1` on a 5 x 5 grid of coordinates.
    fn fitted() -> Surrogate {
        let mut z = Vec::new();
        let mut y = Vec::new();
        for i in 0..5 {
            for j in 0..5 {
                let (a, lk) = (i as f64 / 4.0, j as f64);
                z.extend([a, lk]);
                y.push(2.0 * a + lk);
            }
        }
        let p = GpParams {
            restarts: 1,
            ..GpParams::default()
        }
        .check()
        .expect("params");
        let gp = Gp::fit(&z, 25, 2, &y, &p).expect("fit");
        let t = Target {
            name: "y".into(),
            unit: "-".into(),
            offset: 1.0,
        };
        Surrogate::new(gp, &specs(), t).expect("surrogate")
    }

    #[test]
    fn raw_inputs_go_through_the_stored_scales_and_offset() {
        let s = fitted();
        assert_eq!(s.inputs()[1].train_lower, 1.0);
        assert!((s.inputs()[1].train_upper - 1e4).abs() < 1e-9);
        // Raw query k = 100 -> coordinate 2, y = 2 * 0.5 + 2 + 1.
        let (m, _) = s.predict(&[0.5, 100.0]).expect("predict");
        let (g, _) = s.gp().predict_one(&[0.5, 2.0]).expect("gp");
        assert!((m[0] - (g + 1.0)).abs() < 1e-12);
        assert!((m[0] - 4.0).abs() < 1e-6, "{}", m[0]);
        let out = s.outside_training(&[0.5, 100.0, 0.5, 1e5, 2.0, 10.0]);
        assert_eq!(out.rows, 2);
        assert_eq!(out.first, Some((1, 1)));
    }

    #[test]
    fn files_round_trip_and_mismatches_are_refused() {
        let s = fitted();
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("s.ron");
        s.save(&p).expect("save");
        let back = Surrogate::load(&p).expect("load");
        assert_eq!(back.inputs(), s.inputs());
        assert_eq!(back.target(), s.target());
        let q = [0.3, 42.0, 0.9, 7.0];
        assert_eq!(back.predict(&q).expect("p"), s.predict(&q).expect("p"));
        let e = back
            .expect_inputs("m.ron", &["a".into(), "b".into()])
            .expect_err("mismatch");
        assert!(e.to_string().contains("expected `b`, got `k`"), "{e}");
        // A bare GP file is named as not a surrogate file.
        let bare = dir.path().join("bare.ron");
        s.gp().save(&bare).expect("save gp");
        let e = Surrogate::load(&bare).expect_err("bare");
        assert!(e.to_string().contains("not an ORMP surrogate file"), "{e}");
        // Another version is refused.
        let text = std::fs::read_to_string(&p).expect("read");
        let v2 = text.replacen("version: 1", "version: 2", 1);
        let e = Surrogate::from_ron(&v2, &p).expect_err("v2");
        assert!(e.to_string().contains("version 2"), "{e}");
    }
}
