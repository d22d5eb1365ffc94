//! The Latin hypercube construction, one row at a time: column `k` of row `i` is
//! `(pi_k(i) + U_ik) / n`, where `pi_k` is a keyed pseudo-random bijection of `[0, n)` and
//! `U_ik` a uniform in `[0, 1)` hashed from `(key, i, k)`. Nothing is shuffled or stored, so
//! any row can be produced on its own, in any order, on any thread, and a design of `10^8`
//! rows costs no memory.
//!
//! *The bijection.* A balanced Feistel network on `[0, 4^h)`, the smallest power of four
//! (an even number of bits, `h` in each half) that holds `n`, with [`ROUNDS`] rounds whose
//! round function is a strong 64-bit mixer of the right half and a per-column, per-round key.
//! A Feistel network is a bijection of its domain whatever its round function; cycle-walking
//! (applying it again until the value is below `n`) restricts it to a bijection of `[0, n)`.
//! Since `4^h < 4n`, a walk takes fewer than four steps on average.
//!
//! *The jitter.* `U_ik` is the top 53 bits of SplitMix64 at counter `i` of a per-column
//! stream, i.e. a multiple of `2^-53` in `[0, 1)`.

/// Feistel rounds of the stratum permutation.
pub const ROUNDS: usize = 6;

/// The SplitMix64 increment (the golden ratio in 64 bits).
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// Tag of the permutation keys (rounds are `PERM + 1 + j`).
const PERM: u64 = 0x5045_524D;
/// Tag of the jitter key.
const JITTER: u64 = 0x4A49_5454;

/// The SplitMix64 / Stafford "Mix13" finalizer: a bijection of `u64` with full avalanche.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A key derived from `key`, a column and a tag (distinct `(column, tag)`, unrelated keys).
#[inline]
fn subkey(key: u64, column: u64, tag: u64) -> u64 {
    mix64(mix64(key ^ mix64(tag.wrapping_mul(GOLDEN))).wrapping_add(column.wrapping_mul(GOLDEN)))
}

/// The keys of one column.
#[derive(Debug, Clone, PartialEq, Eq)]
struct ColumnKeys {
    rounds: [u64; ROUNDS],
    jitter: u64,
}

/// A Latin hypercube design of `n` points in `[0, 1)^d` defined by one 64-bit `key` (see the
/// module docs): every column has exactly one point in each stratum `[j/n, (j+1)/n)`, and the
/// columns are independent pseudo-random permutations. Rows are computed on demand
/// ([`LatinHypercube::row`], [`LatinHypercube::rows`]); [`LatinHypercube::to_vec`]
/// materialises the design (the [`crate::doe::lhs`] of a seeded generator).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LatinHypercube {
    n: usize,
    d: usize,
    key: u64,
    /// Bits of each Feistel half (`4^half_bits >= n`; 0 when `n <= 1`).
    half_bits: u32,
    columns: Vec<ColumnKeys>,
}

impl LatinHypercube {
    /// The design of `n` points in `d` dimensions of `key` (empty when `n == 0` or `d == 0`).
    pub fn new(n: usize, d: usize, key: u64) -> Self {
        let d_keys = if n == 0 { 0 } else { d };
        let columns = (0..d_keys as u64)
            .map(|k| ColumnKeys {
                rounds: std::array::from_fn(|j| subkey(key, k, PERM + 1 + j as u64)),
                jitter: subkey(key, k, JITTER),
            })
            .collect();
        LatinHypercube {
            n,
            d,
            key,
            half_bits: half_bits(n),
            columns,
        }
    }

    /// The design of `n` points in `d` dimensions whose key is one `u64` drawn from `rng`.
    pub fn from_rng<R: rand::Rng + ?Sized>(n: usize, d: usize, rng: &mut R) -> Self {
        LatinHypercube::new(n, d, rng.next_u64())
    }

    /// Number of points (rows).
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of dimensions (columns).
    pub fn dim(&self) -> usize {
        self.d
    }

    /// The key.
    pub fn key(&self) -> u64 {
        self.key
    }

    /// Whether the design has no values (`n == 0` or `d == 0`).
    pub fn is_empty(&self) -> bool {
        self.n == 0 || self.d == 0
    }

    /// The stratum `pi_k(i)` of row `i` in column `k`: for each `k`, a bijection of
    /// `[0, n)`. Panics if `i >= n` or `k >= d`.
    pub fn stratum(&self, i: usize, k: usize) -> usize {
        assert!(
            i < self.n && k < self.d,
            "row {i}, column {k} outside an {} x {} design",
            self.n,
            self.d
        );
        if self.n == 1 {
            return 0;
        }
        let keys = &self.columns[k].rounds;
        let n = self.n as u64;
        let mut x = i as u64;
        // Cycle-walking: `x` starts in [0, n), so the walk meets [0, n) again.
        loop {
            x = feistel(x, self.half_bits, keys);
            if x < n {
                return x as usize;
            }
        }
    }

    /// The jitter `U_ik` in `[0, 1)` (a multiple of `2^-53`). Panics if `k >= d`.
    pub fn jitter(&self, i: usize, k: usize) -> f64 {
        let z = mix64(
            self.columns[k]
                .jitter
                .wrapping_add((i as u64).wrapping_add(1).wrapping_mul(GOLDEN)),
        );
        (z >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// The value of row `i`, column `k`: `(pi_k(i) + U_ik) / n`, in `[0, 1)` and, in floating
    /// point, with `floor(value * n) == pi_k(i)`. Panics if `i >= n` or `k >= d`.
    pub fn value(&self, i: usize, k: usize) -> f64 {
        let p = self.stratum(i, k);
        in_stratum((p as f64 + self.jitter(i, k)) / self.n as f64, p, self.n)
    }

    /// Writes row `i` into `out` (`d` values). Panics if `i >= n` or `out.len() != d`.
    pub fn row(&self, i: usize, out: &mut [f64]) {
        assert_eq!(
            out.len(),
            self.d,
            "a row of this design has {} values",
            self.d
        );
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.value(i, k);
        }
    }

    /// Writes rows `start, start + 1, ...` into `out`, row-major, as many as `out` holds
    /// (`out.len()` a multiple of `d`). Panics if a row index reaches `n`.
    pub fn fill(&self, start: usize, out: &mut [f64]) {
        if self.d == 0 {
            return;
        }
        assert_eq!(out.len() % self.d, 0, "a whole number of rows");
        for (r, row) in out.chunks_exact_mut(self.d).enumerate() {
            self.row(start + r, row);
        }
    }

    /// The rows in order, one `Vec` each.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = Vec<f64>> + '_ {
        (0..self.n).map(|i| {
            let mut r = vec![0.0; self.d];
            self.row(i, &mut r);
            r
        })
    }

    /// The whole design, row-major `n x d`.
    pub fn to_vec(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.n * self.d];
        self.fill(0, &mut x);
        x
    }
}

/// Bits of each half of the smallest `4^h >= n` (0 for `n <= 1`).
fn half_bits(n: usize) -> u32 {
    if n <= 1 {
        return 0;
    }
    let bits = u64::BITS - ((n - 1) as u64).leading_zeros();
    bits.div_ceil(2)
}

/// One pass of the balanced Feistel network on `[0, 4^h)` (`h` in `1..=32`).
#[inline]
fn feistel(x: u64, h: u32, keys: &[u64; ROUNDS]) -> u64 {
    let mask = if h == 32 {
        u64::from(u32::MAX)
    } else {
        (1 << h) - 1
    };
    let (mut l, mut r) = (x >> h, x & mask);
    for &k in keys {
        let f = mix64(r ^ k) >> (64 - h);
        (l, r) = (r, l ^ f);
    }
    (l << h) | r
}

/// `v` moved by the fewest ulps so that `floor(v * n) == p` and `v < 1` (rounding of
/// `(p + u) / n` can land on the next stratum's edge).
/// Beyond `2^53` rows strata are narrower than an ulp: then only `v < 1` is kept.
fn in_stratum(mut v: f64, p: usize, n: usize) -> f64 {
    if n as u64 > 1 << 53 {
        return v.min(1.0 - f64::EPSILON / 2.0);
    }
    let nf = n as f64;
    let stratum = |v: f64| (v * nf).floor();
    let pf = p as f64;
    while v >= 1.0 || stratum(v) > pf {
        v = f64::from_bits(v.to_bits() - 1);
    }
    while stratum(v) < pf {
        v = f64::from_bits(v.to_bits() + 1);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIZES: [usize; 9] = [1, 2, 3, 4, 5, 16, 17, 1000, 4097];

    #[test]
    fn each_column_permutation_is_a_bijection_of_the_rows() {
        for &n in &SIZES {
            for key in [0u64, 1, 0xDEAD_BEEF, u64::MAX] {
                let lh = LatinHypercube::new(n, 3, key);
                for k in 0..3 {
                    let mut hit = vec![false; n];
                    for i in 0..n {
                        let p = lh.stratum(i, k);
                        assert!(p < n, "n {n}: pi({i}) = {p}");
                        assert!(!hit[p], "n {n}, key {key}, column {k}: {p} twice");
                        hit[p] = true;
                    }
                    assert!(hit.iter().all(|&h| h));
                }
            }
        }
    }

    #[test]
    fn every_stratum_of_every_column_holds_exactly_one_point() {
        for &n in &SIZES {
            let lh = LatinHypercube::new(n, 4, 42);
            let x = lh.to_vec();
            assert_eq!(x.len(), 4 * n);
            for k in 0..4 {
                let mut strata: Vec<usize> = (0..n)
                    .map(|i| {
                        let v = x[i * 4 + k];
                        assert!((0.0..1.0).contains(&v), "n {n}: {v}");
                        (v * n as f64).floor() as usize
                    })
                    .collect();
                strata.sort_unstable();
                assert_eq!(strata, (0..n).collect::<Vec<_>>(), "n {n}, column {k}");
            }
        }
    }

    #[test]
    fn a_row_on_its_own_equals_the_materialised_row() {
        let lh = LatinHypercube::new(4097, 5, 7);
        let x = lh.to_vec();
        let mut r = [0.0; 5];
        for i in [0, 1, 2048, 4095, 4096, 17] {
            lh.row(i, &mut r);
            assert_eq!(&r[..], &x[i * 5..(i + 1) * 5], "row {i}");
        }
        let rows: Vec<Vec<f64>> = lh.rows().collect();
        assert_eq!(rows.concat(), x);
        let mut chunk = vec![0.0; 64 * 5];
        lh.fill(4000, &mut chunk);
        assert_eq!(&chunk[..], &x[4000 * 5..4064 * 5]);
    }

    #[test]
    fn rows_do_not_depend_on_the_thread_that_computes_them() {
        let lh = LatinHypercube::new(5000, 3, 11);
        let x = lh.to_vec();
        let parts: Vec<Vec<(usize, Vec<f64>)>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..4)
                .map(|t| {
                    let lh = &lh;
                    s.spawn(move || {
                        (t..5000)
                            .step_by(4)
                            .rev()
                            .map(|i| {
                                let mut r = vec![0.0; 3];
                                lh.row(i, &mut r);
                                (i, r)
                            })
                            .collect()
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("thread"))
                .collect()
        });
        let mut seen = 0;
        for (i, r) in parts.into_iter().flatten() {
            assert_eq!(&r[..], &x[3 * i..3 * i + 3], "row {i}");
            seen += 1;
        }
        assert_eq!(seen, 5000);
    }

    #[test]
    fn columns_are_uncorrelated_and_the_jitter_is_uniform() {
        let n = 10_000;
        let lh = LatinHypercube::new(n, 3, 2024);
        let x = lh.to_vec();
        let col = |k: usize| (0..n).map(|i| x[i * 3 + k]).collect::<Vec<f64>>();
        let corr = |a: &[f64], b: &[f64]| {
            let (ma, mb) = (
                a.iter().sum::<f64>() / n as f64,
                b.iter().sum::<f64>() / n as f64,
            );
            let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
            for (p, q) in a.iter().zip(b) {
                sab += (p - ma) * (q - mb);
                saa += (p - ma) * (p - ma);
                sbb += (q - mb) * (q - mb);
            }
            sab / (saa * sbb).sqrt()
        };
        let bound = 4.0 / (n as f64).sqrt();
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            let r = corr(&col(a), &col(b));
            assert!(r.abs() < bound, "columns {a}, {b}: correlation {r}");
        }
        // Row index and stratum are unrelated too (the permutation is not near the identity).
        let idx: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let r = corr(&idx, &col(0));
        assert!(r.abs() < bound, "index vs column 0: {r}");
        // Jitter: mean 1/2 and variance 1/12 within a few standard errors.
        let u: Vec<f64> = (0..n)
            .flat_map(|i| (0..3).map(move |k| (i, k)))
            .map(|(i, k)| lh.jitter(i, k))
            .collect();
        let m = u.iter().sum::<f64>() / u.len() as f64;
        let se = (1.0 / 12.0 / u.len() as f64).sqrt();
        assert!((m - 0.5).abs() < 4.0 * se, "jitter mean {m}");
        let var = u.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / u.len() as f64;
        assert!((var - 1.0 / 12.0).abs() < 0.003, "jitter variance {var}");
        assert!(u.iter().all(|v| (0.0..1.0).contains(v)));
    }

    #[test]
    fn keys_give_different_designs_and_the_same_key_the_same() {
        let a = LatinHypercube::new(100, 2, 1).to_vec();
        assert_eq!(a, LatinHypercube::new(100, 2, 1).to_vec());
        let b = LatinHypercube::new(100, 2, 2).to_vec();
        let same = a.iter().zip(&b).filter(|(p, q)| p == q).count();
        assert_eq!(same, 0, "{same} equal values under another key");
        // Columns of one design differ from each other.
        let c0: Vec<usize> = (0..100).map(|i| (a[2 * i] * 100.0) as usize).collect();
        let c1: Vec<usize> = (0..100).map(|i| (a[2 * i + 1] * 100.0) as usize).collect();
        assert_ne!(c0, c1);
    }

    #[test]
    fn huge_designs_cost_nothing_and_stay_in_their_strata() {
        // 10^12 rows: the permutation is still a map into [0, n), computed in microseconds.
        let n = 1_000_000_000_000usize;
        let lh = LatinHypercube::new(n, 2, 9);
        let mut r = [0.0; 2];
        for i in [0, 1, n / 2, n - 1] {
            lh.row(i, &mut r);
            for (k, v) in r.iter().enumerate() {
                assert!((0.0..1.0).contains(v));
                assert_eq!((v * n as f64).floor() as usize, lh.stratum(i, k));
            }
        }
        assert_eq!(half_bits(n), 20);
        assert_eq!(half_bits(usize::MAX), 32);
        // The full 64-bit domain: the Feistel pass is a bijection there too (spot check).
        let big = LatinHypercube::new(usize::MAX, 1, 3);
        assert!(big.stratum(usize::MAX - 1, 0) < usize::MAX);
    }

    #[test]
    fn rounding_is_kept_inside_the_stratum() {
        // (2 + (1 - 2^-53)) / 3 rounds to 1.0: pulled back below the edge.
        let v = in_stratum((2.0 + (1.0 - f64::EPSILON / 2.0)) / 3.0, 2, 3);
        assert!(v < 1.0 && (v * 3.0).floor() == 2.0, "{v}");
        assert_eq!(in_stratum(0.25, 1, 4), 0.25);
    }
}
