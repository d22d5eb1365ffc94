//! Building blocks of seeded synthetic maps: smooth Gaussian random fields and their
//! quantisation into ID maps. The chapter maps of the case studies (Figs. 3.10, 4.14, 5.8),
//! standing in for the dissertation's maps, which are not published as data, are made from
//! these blocks in `xtask` (`xtask/src/synth/`).
//!
//! ID maps are made by quantising smooth Gaussian random fields. Slope IDs are ordered (each
//! ID is a slope interval), so one field is cut at its empirical quantiles ([`quantise`]):
//! every ID covers an equal share and neighbouring regions have neighbouring slopes. Soil IDs
//! are unordered categories, so each soil gets its own independent field and a cell takes the
//! soil whose field is highest there ([`argmax_classes`]): any soil can border any other, and
//! by symmetry each covers the same share in expectation. Every block is deterministic; the
//! random ones take a seed and a stream of the `synth-maps` domain ([`ormp_core::streams`]).

use crate::error::{FieldError, Result};
use crate::kernel::Kernel;
use crate::sampler::{GridMethod, GridSampler};
use ormp_core::streams::{Streams, domains};

/// The exact sampler of a unit-variance field with an isotropic squared-exponential
/// correlation of length `length` (m) on `ncols x nrows` cells of side `cellsize`.
pub fn smooth_sampler(
    ncols: usize,
    nrows: usize,
    cellsize: f64,
    length: f64,
) -> Result<GridSampler> {
    let kernel = Kernel::SquaredExponential {
        lx: length,
        ly: length,
    };
    GridSampler::new(ncols, nrows, cellsize, kernel, GridMethod::Auto)
}

/// A smooth unit-variance field on `ncols x nrows` cells of side `cellsize` with an isotropic
/// squared-exponential correlation of length `length` (m), from stream `stream` of the
/// [`domains::SYNTH_MAPS`] domain of `seed` (one stream per map layer).
pub fn smooth_field(
    ncols: usize,
    nrows: usize,
    cellsize: f64,
    length: f64,
    seed: u64,
    stream: u64,
) -> Result<Vec<f64>> {
    let mut rng = Streams::new(seed)
        .domain(domains::SYNTH_MAPS)
        .stream(stream);
    Ok(smooth_sampler(ncols, nrows, cellsize, length)?.sample(&mut rng))
}

/// Quantises `values` into `n_classes` classes `first, first+1, ...` of equal area: class
/// boundaries at the empirical `k / n_classes` quantiles. Ties go to the lower class.
pub fn quantise(values: &[f64], n_classes: usize, first: i32) -> Result<Vec<i32>> {
    if n_classes == 0 {
        return Err(FieldError::invalid(
            "n_classes",
            0,
            "need at least one class",
        ));
    }
    if values.iter().any(|v| !v.is_finite()) {
        return Err(FieldError::invalid(
            "values",
            "NaN/inf",
            "cannot quantise non-finite values",
        ));
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let cuts: Vec<f64> = (1..n_classes)
        .map(|k| sorted[(k * sorted.len()) / n_classes])
        .collect();
    Ok(values
        .iter()
        .map(|v| first + cuts.partition_point(|c| c <= v) as i32)
        .collect())
}

/// Categorical map from `fields` (each of the same length): cell `i` gets class
/// `first + argmax_k fields[k][i]`.
pub fn argmax_classes(fields: &[Vec<f64>], first: i32) -> Result<Vec<i32>> {
    let Some(n) = fields.first().map(Vec::len) else {
        return Err(FieldError::invalid("fields", 0, "need at least one field"));
    };
    if let Some((k, f)) = fields.iter().enumerate().find(|(_, f)| f.len() != n) {
        return Err(FieldError::dims(
            format!("field {k} of the argmax"),
            n,
            f.len(),
        ));
    }
    Ok((0..n)
        .map(|i| {
            let mut best = 0;
            for k in 1..fields.len() {
                if fields[k][i] > fields[best][i] {
                    best = k;
                }
            }
            first + best as i32
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantise_makes_equal_areas() {
        let v: Vec<f64> = (0..1000).map(|i| ((i * 7919) % 1000) as f64).collect();
        let q = quantise(&v, 4, 1).expect("ok");
        for class in 1..=4 {
            assert_eq!(q.iter().filter(|&&c| c == class).count(), 250);
        }
        assert_eq!(q[v.iter().position(|&x| x == 0.0).expect("0")], 1);
        assert_eq!(q[v.iter().position(|&x| x == 999.0).expect("999")], 4);
        assert!(quantise(&[1.0, f64::NAN], 2, 0).is_err());
    }

    #[test]
    fn argmax_picks_the_highest_field() {
        let f = vec![
            vec![0.0, 5.0, -1.0],
            vec![1.0, 2.0, -3.0],
            vec![0.5, 9.0, -2.0],
        ];
        assert_eq!(argmax_classes(&f, 1).expect("ok"), vec![2, 3, 1]);
        assert!(argmax_classes(&[vec![0.0], vec![]], 1).is_err());
    }
}
