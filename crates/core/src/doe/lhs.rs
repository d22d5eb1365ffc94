//! Latin hypercube designs in `[0, 1)^d`: one point per stratum `[i/n, (i+1)/n)` in every
//! dimension, placed uniformly within its stratum; optionally the best of several designs by
//! the maximin (largest smallest pairwise distance) criterion.

use crate::doe::LatinHypercube;
use crate::error::{CoreError, Result};
use rand::Rng;

/// A random Latin hypercube design of `n` points in `d` dimensions, row-major `n x d` in
/// `[0, 1)^d`: column `k` holds `(pi_k(i) + U_ik) / n` for a pseudo-random permutation
/// `pi_k` of the strata and uniforms `U_ik` (the design of Eq. 3.18's `u^(l)`). It is the
/// [`LatinHypercube`] whose key is one `u64` drawn from `rng`, materialised; row `i` of it
/// can be had on its own from `LatinHypercube::new(n, d, key).row(i, ..)`. Empty when
/// `n == 0` or `d == 0`.
pub fn lhs<R: Rng + ?Sized>(n: usize, d: usize, rng: &mut R) -> Vec<f64> {
    LatinHypercube::from_rng(n, d, rng).to_vec()
}

/// The smallest Euclidean distance between two rows of the row-major `n x d` design `x`
/// (`+inf` for fewer than two rows).
pub fn min_distance(x: &[f64], n: usize, d: usize) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..n {
        let a = &x[i * d..(i + 1) * d];
        for j in i + 1..n {
            let b = &x[j * d..(j + 1) * d];
            let s: f64 = a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum();
            best = best.min(s);
        }
    }
    best.sqrt()
}

/// The best of `candidates` random Latin hypercube designs ([`lhs`]) by the maximin
/// criterion ([`min_distance`]; the first best on ties). Costs `candidates * n^2 d / 2`
/// operations. `candidates == 0` is [`CoreError::InvalidParameter`] with name `candidates`.
pub fn lhs_maximin<R: Rng + ?Sized>(
    n: usize,
    d: usize,
    candidates: usize,
    rng: &mut R,
) -> Result<Vec<f64>> {
    if candidates == 0 {
        return Err(CoreError::invalid(
            "candidates",
            0,
            "at least one candidate design is needed",
        ));
    }
    let mut best = lhs(n, d, rng);
    let mut best_d = min_distance(&best, n, d);
    for _ in 1..candidates {
        let cand = lhs(n, d, rng);
        let cd = min_distance(&cand, n, d);
        if cd > best_d {
            best = cand;
            best_d = cd;
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::CoreError;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn every_stratum_holds_exactly_one_point_per_dimension() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for &(n, d) in &[
            (1usize, 1usize),
            (2, 2),
            (3, 4),
            (5, 2),
            (7, 3),
            (17, 3),
            (100, 5),
        ] {
            let x = lhs(n, d, &mut rng);
            assert_eq!(x.len(), n * d);
            for k in 0..d {
                let mut seen = vec![false; n];
                for i in 0..n {
                    let v = x[i * d + k];
                    assert!((0.0..1.0).contains(&v));
                    let s = (v * n as f64).floor() as usize;
                    assert!(!seen[s], "stratum {s} of dim {k} used twice");
                    seen[s] = true;
                }
                assert!(seen.iter().all(|&b| b));
            }
        }
        assert!(lhs(0, 3, &mut rng).is_empty());
        assert!(lhs(5, 0, &mut rng).is_empty());
        assert!(lhs(0, 0, &mut rng).is_empty());
    }

    #[test]
    fn lhs_is_the_streamed_design_of_one_drawn_key() {
        use rand::RngCore as _;
        let x = lhs(1000, 3, &mut ChaCha8Rng::seed_from_u64(8));
        let key = ChaCha8Rng::seed_from_u64(8).next_u64();
        let lh = LatinHypercube::new(1000, 3, key);
        assert_eq!(x, lh.to_vec());
        let mut r = [0.0; 3];
        lh.row(999, &mut r);
        assert_eq!(&r[..], &x[999 * 3..]);
        // One draw per design: consecutive designs of one generator differ.
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        assert_eq!(lhs(1000, 3, &mut rng), x);
        assert_ne!(lhs(1000, 3, &mut rng), x);
    }

    #[test]
    fn maximin_improves_the_smallest_distance_on_average() {
        let (n, d, reps) = (20, 3, 30);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut plain, mut mm) = (0.0, 0.0);
        for _ in 0..reps {
            plain += min_distance(&lhs(n, d, &mut rng), n, d);
            let x = lhs_maximin(n, d, 20, &mut rng).expect("valid");
            mm += min_distance(&x, n, d);
        }
        assert!(mm > 1.2 * plain, "maximin {mm} vs plain {plain}");
    }

    #[test]
    fn zero_candidates_is_rejected() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        assert!(matches!(
            lhs_maximin(5, 2, 0, &mut rng),
            Err(CoreError::InvalidParameter { name, .. }) if name == "candidates"
        ));
    }

    #[test]
    fn same_seed_same_design() {
        let a = lhs(10, 2, &mut ChaCha8Rng::seed_from_u64(5));
        let b = lhs(10, 2, &mut ChaCha8Rng::seed_from_u64(5));
        assert_eq!(a, b);
    }
}
