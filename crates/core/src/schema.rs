//! Typed descriptions of a model's inputs: one [`InputSpec`] per input (name, unit, bounds,
//! scale) and an ordered [`InputSchema`]. The Table 4.2 schema of the mobility inputs is
//! read from `fixtures/tables/table_4_2.ron` (see `mobility_sim::inputs`), and every layer
//! that sweeps, trains, transforms or reports those inputs uses it: one set of names, one
//! set of bounds, one rule for which inputs live on a log scale.
//!
//! *Coordinates.* A `Log10` input is handled in `log10` of its value by samplers and
//! surrogates ("coordinates"); [`InputSpec::to_coord`] and [`InputSpec::from_coord`] map
//! between the two. Its design distribution is uniform in its scale: uniform for `Linear`,
//! log-uniform for `Log10` ([`InputSpec::marginal`]).

use std::path::Path;

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::doe::{LatinHypercube, Marginal};
use crate::error::{CoreError, Result};

/// The scale an input is designed and modelled on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Scale {
    /// The value itself.
    Linear,
    /// `log10` of the value (inputs spanning decades, e.g. the sinkage moduli).
    Log10,
}

impl Scale {
    /// The value in this scale's coordinate (`log10` of a non-positive value is NaN).
    pub fn to_coord(self, v: f64) -> f64 {
        match self {
            Scale::Linear => v,
            Scale::Log10 if v > 0.0 => v.log10(),
            Scale::Log10 => f64::NAN,
        }
    }

    /// The value of a coordinate.
    pub fn from_coord(self, z: f64) -> f64 {
        match self {
            Scale::Linear => z,
            Scale::Log10 => 10f64.powf(z),
        }
    }

    /// Lower-case name (`linear`, `log10`), as the command line writes it.
    pub fn name(self) -> &'static str {
        match self {
            Scale::Linear => "linear",
            Scale::Log10 => "log10",
        }
    }

    /// Parses [`Scale::name`].
    pub fn parse(text: &str) -> Option<Scale> {
        match text.trim().to_ascii_lowercase().as_str() {
            "linear" | "identity" | "none" => Some(Scale::Linear),
            "log10" | "log" => Some(Scale::Log10),
            _ => None,
        }
    }
}

/// One input: its name, unit, bounds (in the value, not the coordinate) and scale.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputSpec {
    /// Name, as CSV columns, model files and reports write it.
    pub name: String,
    /// Unit (`deg`, `Pa`, `N/m^(n+2)`, `-`).
    pub unit: String,
    /// Lower bound of the value.
    pub lower: f64,
    /// Upper bound of the value.
    pub upper: f64,
    /// Scale of designs and surrogates.
    pub scale: Scale,
}

impl InputSpec {
    /// Checks bounds and scale ([`CoreError::InvalidParameter`] named `<name>.lower` or
    /// `<name>.upper`).
    pub fn check(&self) -> Result<()> {
        if self.name.trim().is_empty() {
            return Err(CoreError::invalid("name", "\"\"", "an input needs a name"));
        }
        let log = self.scale == Scale::Log10;
        if !self.lower.is_finite() || (log && !(self.lower > 0.0)) {
            return Err(CoreError::invalid(
                format!("{}.lower", self.name),
                self.lower,
                "must be finite (and positive on a log10 scale)",
            ));
        }
        if !(self.upper.is_finite() && self.upper > self.lower) {
            return Err(CoreError::invalid(
                format!("{}.upper", self.name),
                self.upper,
                "must be finite and greater than the lower bound",
            ));
        }
        Ok(())
    }

    /// The coordinate of value `v`.
    pub fn to_coord(&self, v: f64) -> f64 {
        self.scale.to_coord(v)
    }

    /// The value of coordinate `z`.
    pub fn from_coord(&self, z: f64) -> f64 {
        self.scale.from_coord(z)
    }

    /// Whether `v` lies within the bounds (ends included).
    pub fn contains(&self, v: f64) -> bool {
        v >= self.lower && v <= self.upper
    }

    /// The design distribution of the value: uniform in the scale.
    pub fn marginal(&self) -> Marginal {
        match self.scale {
            Scale::Linear => Marginal::Uniform {
                lower: self.lower,
                upper: self.upper,
            },
            Scale::Log10 => Marginal::LogUniform {
                lower: self.lower,
                upper: self.upper,
            },
        }
    }

    /// The design distribution of the coordinate: uniform between the coordinates of the
    /// bounds.
    pub fn coord_marginal(&self) -> Marginal {
        Marginal::Uniform {
            lower: self.to_coord(self.lower),
            upper: self.to_coord(self.upper),
        }
    }
}

/// An ordered list of inputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputSchema {
    /// Where the schema comes from (e.g. `Table 4.2`).
    pub table: String,
    /// The inputs, in model order.
    pub inputs: Vec<InputSpec>,
}

impl InputSchema {
    /// Parses a RON schema (`(table: "..", inputs: [(name: .., unit: .., lower: ..,
    /// upper: .., scale: Linear|Log10), ..])`) and checks it; `path` labels errors.
    pub fn from_ron_str(text: &str, path: &Path) -> Result<Self> {
        let s: InputSchema = crate::ron_io::parse_ron(text, path)?;
        s.check()?;
        Ok(s)
    }

    /// Loads and checks a RON schema file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let s: InputSchema = crate::ron_io::read_ron(path)?;
        s.check()?;
        Ok(s)
    }

    /// Checks every input and that names are distinct.
    pub fn check(&self) -> Result<()> {
        if self.inputs.is_empty() {
            return Err(CoreError::invalid("inputs", "[]", "a schema needs inputs"));
        }
        for (k, a) in self.inputs.iter().enumerate() {
            a.check()?;
            if self.inputs[..k].iter().any(|b| b.name == a.name) {
                return Err(CoreError::invalid(
                    "inputs",
                    &a.name,
                    "an input name appears twice",
                ));
            }
        }
        Ok(())
    }

    /// Number of inputs.
    pub fn dim(&self) -> usize {
        self.inputs.len()
    }

    /// The names, in order.
    pub fn names(&self) -> Vec<String> {
        self.inputs.iter().map(|i| i.name.clone()).collect()
    }

    /// The scales, in order.
    pub fn scales(&self) -> Vec<Scale> {
        self.inputs.iter().map(|i| i.scale).collect()
    }

    /// The input named `name`.
    pub fn get(&self, name: &str) -> Option<&InputSpec> {
        self.inputs.iter().find(|i| i.name == name)
    }

    /// Position of the input named `name`, or an error listing the names.
    pub fn index_of(&self, name: &str) -> Result<usize> {
        self.inputs
            .iter()
            .position(|i| i.name == name)
            .ok_or_else(|| {
                CoreError::invalid(
                    "input",
                    name,
                    format!(
                        "not an input of {} ({})",
                        self.table,
                        self.names().join(", ")
                    ),
                )
            })
    }

    /// The same schema with new bounds for one input (checked).
    pub fn with_bounds(mut self, name: &str, lower: f64, upper: f64) -> Result<Self> {
        let k = self.index_of(name)?;
        self.inputs[k].lower = lower;
        self.inputs[k].upper = upper;
        self.inputs[k].check()?;
        Ok(self)
    }

    /// Errors unless `names` equals the schema's names in order
    /// ([`CoreError::InputMismatch`] naming the first difference).
    pub fn expect_names(&self, what: &str, names: &[String]) -> Result<()> {
        if names != self.names().as_slice() {
            return Err(CoreError::InputMismatch {
                what: what.to_string(),
                expected: self.names(),
                got: names.to_vec(),
            });
        }
        Ok(())
    }

    /// Row-major values to coordinates (batches are flat row-major, `dim` wide).
    pub fn to_coords(&self, x: &[f64]) -> Vec<f64> {
        map_rows(x, &self.scales(), Scale::to_coord)
    }

    /// Row-major coordinates to values.
    pub fn to_values(&self, z: &[f64]) -> Vec<f64> {
        map_rows(z, &self.scales(), Scale::from_coord)
    }

    /// Design distributions of the values, in order.
    pub fn marginals(&self) -> Vec<Marginal> {
        self.inputs.iter().map(InputSpec::marginal).collect()
    }

    /// Design distributions of the coordinates, in order.
    pub fn coord_marginals(&self) -> Vec<Marginal> {
        self.inputs.iter().map(InputSpec::coord_marginal).collect()
    }

    /// `n` rows (values, row-major) of a Latin hypercube that is uniform in every input's
    /// scale: one point per stratum of each axis. The rows of
    /// [`InputSchema::latin_hypercube_stream`] with the same generator, materialised.
    pub fn latin_hypercube<R: Rng + ?Sized>(&self, n: usize, rng: &mut R) -> Vec<f64> {
        self.latin_hypercube_stream(n, rng).to_vec()
    }

    /// The design of [`InputSchema::latin_hypercube`] as a stream: its key is one `u64`
    /// drawn from `rng`, and any row of values can be computed on its own, so a design of
    /// `10^8` rows takes no memory.
    pub fn latin_hypercube_stream<R: Rng + ?Sized>(&self, n: usize, rng: &mut R) -> DesignStream {
        DesignStream {
            unit: LatinHypercube::from_rng(n, self.dim(), rng),
            marginals: self.marginals(),
        }
    }

    /// Row and input of the first value of `x` (row-major) outside the bounds, and how many
    /// rows have any value outside.
    pub fn outside(&self, x: &[f64]) -> (usize, Option<(usize, usize)>) {
        let d = self.dim();
        let mut count = 0;
        let mut first = None;
        for (i, row) in x.chunks(d).enumerate() {
            if let Some(k) = row
                .iter()
                .zip(&self.inputs)
                .position(|(v, s)| !s.contains(*v))
            {
                count += 1;
                first.get_or_insert((i, k));
            }
        }
        (count, first)
    }
}

/// A Latin hypercube over a schema, row by row ([`InputSchema::latin_hypercube_stream`]):
/// row `i`'s values are the schema's marginals applied to row `i` of a unit
/// [`LatinHypercube`].
#[derive(Debug, Clone, PartialEq)]
pub struct DesignStream {
    unit: LatinHypercube,
    marginals: Vec<Marginal>,
}

impl DesignStream {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.unit.n()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.unit.n() == 0
    }

    /// Values per row (the schema's dimension).
    pub fn dim(&self) -> usize {
        self.unit.dim()
    }

    /// The design in `[0, 1)^d` behind the values.
    pub fn unit(&self) -> &LatinHypercube {
        &self.unit
    }

    /// Writes the values of row `i` into `out` (`dim` values). Panics if `i >= len` or
    /// `out.len() != dim`.
    pub fn row(&self, i: usize, out: &mut [f64]) {
        self.unit.row(i, out);
        for (v, m) in out.iter_mut().zip(&self.marginals) {
            *v = m.from_unit(*v);
        }
    }

    /// Rows `start..start + count` (clipped to `len`), row-major: one chunk of a stream.
    pub fn chunk(&self, start: usize, count: usize) -> Vec<f64> {
        let end = start.saturating_add(count).min(self.len());
        let d = self.dim();
        let mut x = vec![0.0; end.saturating_sub(start) * d];
        for (r, row) in x.chunks_exact_mut(d.max(1)).enumerate() {
            self.row(start + r, row);
        }
        x
    }

    /// The rows in order, one `Vec` each.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = Vec<f64>> + '_ {
        (0..self.len()).map(|i| {
            let mut r = vec![0.0; self.dim()];
            self.row(i, &mut r);
            r
        })
    }

    /// Every row, row-major.
    pub fn to_vec(&self) -> Vec<f64> {
        self.chunk(0, self.len())
    }
}

fn map_rows(x: &[f64], scales: &[Scale], f: fn(Scale, f64) -> f64) -> Vec<f64> {
    let d = scales.len().max(1);
    x.iter()
        .enumerate()
        .map(|(k, v)| f(scales[k % d], *v))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    const TEXT: &str = r#"(table: "T", inputs: [
        (name: "a", unit: "m", lower: 0.0, upper: 2.0, scale: Linear),
        (name: "b", unit: "Pa", lower: 1.0, upper: 1e6, scale: Log10),
    ])"#;

    fn schema() -> InputSchema {
        InputSchema::from_ron_str(TEXT, Path::new("t.ron")).expect("valid")
    }

    #[test]
    fn coordinates_round_trip_and_lhs_is_stratified_in_the_scale() {
        let s = schema();
        let x = [1.5, 1000.0, 0.25, 10.0];
        let z = s.to_coords(&x);
        assert_eq!(z, vec![1.5, 3.0, 0.25, 1.0]);
        let back = s.to_values(&z);
        for (a, b) in x.iter().zip(&back) {
            assert!((a - b).abs() <= 1e-12 * a.abs());
        }
        let n = 60;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let pts = s.latin_hypercube(n, &mut rng);
        // One point per stratum of each axis, strata equal in log10 for `b`.
        for k in 0..2 {
            let sp = &s.inputs[k];
            let (lo, hi) = (sp.to_coord(sp.lower), sp.to_coord(sp.upper));
            let mut strata: Vec<usize> = pts
                .chunks(2)
                .map(|r| ((sp.to_coord(r[k]) - lo) / (hi - lo) * n as f64) as usize)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "input {k}");
        }
        assert_eq!(s.outside(&pts), (0, None));
        // The stream gives the same rows, each on its own and in chunks.
        let stream = s.latin_hypercube_stream(n, &mut rand_chacha::ChaCha8Rng::seed_from_u64(3));
        assert_eq!((stream.len(), stream.dim()), (n, 2));
        assert_eq!(stream.to_vec(), pts);
        let mut r = [0.0; 2];
        stream.row(n - 1, &mut r);
        assert_eq!(&r[..], &pts[2 * (n - 1)..]);
        assert_eq!(stream.chunk(50, 64), &pts[100..]);
        assert_eq!(stream.rows().nth(7).expect("row 7"), &pts[14..16]);
        assert!(stream.chunk(n, 5).is_empty());
        assert_eq!(
            s.outside(&[1.0, 10.0, 3.0, 10.0, 1.0, 0.5]),
            (2, Some((1, 0)))
        );
    }

    #[test]
    fn bad_schemas_and_mismatches_are_named() {
        let bad = TEXT.replace("lower: 1.0", "lower: 0.0");
        let e = InputSchema::from_ron_str(&bad, Path::new("t.ron")).expect_err("log of 0");
        assert!(e.to_string().contains("b.lower"), "{e}");
        let twice = TEXT.replace("name: \"b\"", "name: \"a\"");
        let e = InputSchema::from_ron_str(&twice, Path::new("t.ron")).expect_err("twice");
        assert!(e.to_string().contains("appears twice"), "{e}");
        let s = schema();
        let e = s
            .expect_names("model m.ron", &["a".into(), "c".into()])
            .expect_err("mismatch");
        let msg = e.to_string();
        assert!(
            msg.contains("model m.ron") && msg.contains("input 1: expected `b`, got `c`"),
            "{msg}"
        );
        assert!(s.clone().with_bounds("a", 0.0, 3.0).is_ok());
        assert!(s.clone().with_bounds("a", 3.0, 0.0).is_err());
        assert!(s.index_of("zz").is_err());
    }
}
