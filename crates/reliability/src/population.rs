//! Monte Carlo populations: `n` independent draws of a random input vector with independent
//! marginals, row-major, generated in fixed-size chunks so that the result does not depend
//! on the number of threads.
//!
//! *Seed scheme.* Chunk `k` (rows `k * CHUNK ..`) is drawn from stream `k` of the seed's
//! `population` domain (`ormp_core::streams`); a population of `n` rows is a
//! prefix of the population of any larger `n` with the same seed, and [`Population::grow`]
//! appends exactly the rows a larger first draw would have had.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use surrogate_gp::Marginal;

use crate::error::{ReliabilityError, Result};

/// Rows per generation chunk (the unit of parallel work and of the seed scheme).
pub const CHUNK: usize = 4096;

/// Draws one value of a checked marginal: a normal one by the ziggurat method
/// (`mean + std z`), a uniform or log-uniform one by its inverse CDF.
fn draw<R: Rng + ?Sized>(m: &Marginal, rng: &mut R) -> f64 {
    match *m {
        Marginal::Normal { mean, std } => {
            let z: f64 = StandardNormal.sample(rng);
            mean + std * z
        }
        _ => m.from_unit(rng.random::<f64>()),
    }
}

/// The first `rows` rows (`rows <= CHUNK`) of chunk `k` of the population seeded `seed`.
pub(crate) fn draw_chunk(marginals: &[Marginal], seed: u64, k: usize, rows: usize) -> Vec<f64> {
    let mut rng = ormp_core::streams::Streams::new(seed)
        .domain(ormp_core::streams::domains::POPULATION)
        .stream(k as u64);
    draw_chunk_rng(marginals, &mut rng, rows)
}

/// `rows` rows drawn from `rng`, row by row, column by column.
pub(crate) fn draw_chunk_rng<R: Rng + ?Sized>(
    marginals: &[Marginal],
    rng: &mut R,
    rows: usize,
) -> Vec<f64> {
    let mut out = Vec::with_capacity(rows * marginals.len());
    for _ in 0..rows {
        for m in marginals {
            out.push(draw(m, rng));
        }
    }
    out
}

/// Checks every marginal, mapping the GP layer's error to ours with the column named.
pub(crate) fn check_marginals(marginals: &[Marginal]) -> Result<()> {
    if marginals.is_empty() {
        return Err(ReliabilityError::invalid(
            "marginals",
            "[]",
            "at least one random input is needed",
        ));
    }
    for m in marginals {
        m.check()?;
    }
    Ok(())
}

/// A Monte Carlo population (row-major `n x dim`), with the marginals and seed it was drawn
/// from when it was drawn here (so it can grow), or none when it was given.
#[derive(Debug, Clone, PartialEq)]
pub struct Population {
    x: Vec<f64>,
    dim: usize,
    source: Option<(Vec<Marginal>, u64)>,
}

impl Population {
    /// Draws `n` rows from independent `marginals` with `seed` (see the module docs).
    pub fn sample(marginals: &[Marginal], n: usize, seed: u64) -> Result<Population> {
        check_marginals(marginals)?;
        let mut p = Population {
            x: Vec::new(),
            dim: marginals.len(),
            source: Some((marginals.to_vec(), seed)),
        };
        p.grow(n)?;
        Ok(p)
    }

    /// A given population (e.g. read from a file): `x` row-major with `dim` columns. Every
    /// entry must be finite.
    pub fn from_rows(x: Vec<f64>, dim: usize) -> Result<Population> {
        if dim == 0 {
            return Err(ReliabilityError::invalid("dim", 0, "must be at least 1"));
        }
        if x.len() % dim != 0 {
            return Err(ReliabilityError::DimensionMismatch {
                what: "population entries (a multiple of dim)",
                expected: (x.len() / dim + 1) * dim,
                got: x.len(),
            });
        }
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ReliabilityError::NonFinite {
                what: format!("population row {} column {}", i / dim, i % dim),
                value: *v,
                point: x[(i / dim) * dim..(i / dim + 1) * dim].to_vec(),
            });
        }
        Ok(Population {
            x,
            dim,
            source: None,
        })
    }

    /// Appends `extra` rows drawn from the population's marginals, continuing its chunk
    /// sequence. Error for a given population (nothing to draw from). Rows are appended in
    /// whole-chunk order, so `sample(m, a, s)` then `grow(b)` equals `sample(m, a + b, s)`.
    pub fn grow(&mut self, extra: usize) -> Result<()> {
        let Some((marginals, seed)) = &self.source else {
            return Err(ReliabilityError::invalid(
                "population",
                "given rows",
                "a given population cannot grow; draw it from marginals instead",
            ));
        };
        let start = self.len();
        let end = start + extra;
        if extra == 0 {
            return Ok(());
        }
        let first_chunk = start / CHUNK;
        let last_chunk = (end - 1) / CHUNK;
        // Regenerate the partially filled first chunk from its start so that its rows stay
        // exactly those of the chunk's stream.
        let chunks: Vec<Vec<f64>> = (first_chunk..=last_chunk)
            .into_par_iter()
            .map(|k| draw_chunk(marginals, *seed, k, CHUNK.min(end - k * CHUNK)))
            .collect();
        self.x.truncate(first_chunk * CHUNK * self.dim);
        for c in chunks {
            self.x.extend_from_slice(&c);
        }
        debug_assert_eq!(self.x.len(), end * self.dim);
        Ok(())
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.x.len() / self.dim
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Number of columns.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.x[i * self.dim..(i + 1) * self.dim]
    }

    /// All rows, row-major.
    pub fn as_slice(&self) -> &[f64] {
        &self.x
    }

    /// The marginals it was drawn from, if it was drawn here.
    pub fn marginals(&self) -> Option<&[Marginal]> {
        self.source.as_ref().map(|(m, _)| m.as_slice())
    }

    /// Smallest and largest value of each column (`(lower, upper)` per column).
    pub fn bounds(&self) -> Vec<(f64, f64)> {
        let mut b = vec![(f64::INFINITY, f64::NEG_INFINITY); self.dim];
        for row in self.x.chunks(self.dim) {
            for (bk, v) in b.iter_mut().zip(row) {
                bk.0 = bk.0.min(*v);
                bk.1 = bk.1.max(*v);
            }
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SN: Marginal = Marginal::STANDARD_NORMAL;

    #[test]
    fn growing_equals_drawing_more_at_once() {
        let m = [
            SN,
            Marginal::Uniform {
                lower: 2.0,
                upper: 3.0,
            },
        ];
        let all = Population::sample(&m, 3 * CHUNK + 17, 9).expect("sample");
        let mut p = Population::sample(&m, CHUNK + 5, 9).expect("sample");
        p.grow(2 * CHUNK + 12).expect("grow");
        assert_eq!(p, all);
        let prefix = Population::sample(&m, 100, 9).expect("sample");
        assert_eq!(prefix.as_slice(), &all.as_slice()[..200]);
    }

    #[test]
    fn moments_match_the_marginals() {
        let m = [
            Marginal::Normal {
                mean: 3.0,
                std: 2.0,
            },
            Marginal::Uniform {
                lower: -1.0,
                upper: 5.0,
            },
            Marginal::LogUniform {
                lower: 1.0,
                upper: 100.0,
            },
        ];
        let n = 200_000;
        let p = Population::sample(&m, n, 1).expect("sample");
        let mean = |k: usize, f: &dyn Fn(f64) -> f64| {
            (0..n).map(|i| f(p.row(i)[k])).sum::<f64>() / n as f64
        };
        let m0 = mean(0, &|v| v);
        let v0 = mean(0, &|v| (v - 3.0).powi(2));
        // Standard errors: 2/sqrt(n) = 0.0045 for the mean; the variance's is 4 sqrt(2/n).
        assert!((m0 - 3.0).abs() < 0.02, "{m0}");
        assert!((v0 - 4.0).abs() < 0.05, "{v0}");
        assert!((mean(1, &|v| v) - 2.0).abs() < 0.02);
        // ln X uniform on [0, ln 100]: E[ln X] = ln 10.
        assert!((mean(2, &|v| v.ln()) - 10f64.ln()).abs() < 0.01);
        let b = p.bounds();
        assert!(b[1].0 >= -1.0 && b[1].1 <= 5.0 && b[2].0 >= 1.0 && b[2].1 <= 100.0);
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(Population::sample(&[], 10, 1).is_err());
        assert!(
            Population::sample(
                &[Marginal::Normal {
                    mean: 0.0,
                    std: -1.0
                }],
                10,
                1
            )
            .is_err()
        );
        assert!(Population::from_rows(vec![1.0, 2.0, 3.0], 2).is_err());
        assert!(Population::from_rows(vec![1.0, f64::NAN], 2).is_err());
        let mut given = Population::from_rows(vec![1.0, 2.0], 2).expect("rows");
        assert!(given.grow(1).is_err());
    }
}
