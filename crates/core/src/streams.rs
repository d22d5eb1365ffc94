//! One seed namespace for the whole workspace: named, collision-free random streams.
//!
//! A run has one user seed. Every random consumer asks for its own *domain* (a short
//! name such as `"population"`) and, inside it, for stream `k` (a chunk, a realization, an
//! ID combination). The generator is ChaCha8 (rand_chacha): its 256-bit key is the seed
//! (8 bytes, little-endian) followed by the domain name padded with zeros (up to 24 bytes),
//! and its 64-bit stream number is `k`. Distinct `(seed, domain, k)` triples therefore give
//! distinct keys or streams of one cipher, i.e. independent sequences, by construction
//! rather than by the luck of a hash: no two domains can collide, and no two items of one
//! domain share numbers. Item `k` draws the same numbers whatever the thread count and
//! whatever else the run draws, which is what makes batches thread-count independent.
//!
//! ```
//! use ormp_core::streams::{Streams, domains};
//! use rand::Rng;
//! let s = Streams::new(7);
//! let a: f64 = s.domain(domains::POPULATION).stream(3).random();
//! let b: f64 = s.domain(domains::POPULATION).stream(3).random();
//! assert_eq!(a, b);
//! ```

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Longest domain name in bytes (the key has 24 bytes after the seed).
pub const MAX_DOMAIN_LEN: usize = 24;

/// A domain name: non-empty printable ASCII of at most [`MAX_DOMAIN_LEN`] bytes, checked
/// when the constant is built (a bad name does not compile).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Domain(&'static str);

impl Domain {
    /// A domain named `name`; panics at compile time (in a `const`) if the name is empty,
    /// longer than [`MAX_DOMAIN_LEN`] bytes or not printable ASCII.
    pub const fn new(name: &'static str) -> Domain {
        let b = name.as_bytes();
        assert!(
            !b.is_empty() && b.len() <= MAX_DOMAIN_LEN,
            "domain names have 1 to 24 bytes"
        );
        let mut i = 0;
        while i < b.len() {
            assert!(
                b[i] > b' ' && b[i] < 0x7f,
                "domain names are printable ASCII"
            );
            i += 1;
        }
        Domain(name)
    }

    /// The name.
    pub const fn name(self) -> &'static str {
        self.0
    }
}

/// Every domain of the workspace, in one list so that a name is never used twice for two
/// purposes (a test checks they are distinct).
pub mod domains {
    use super::Domain;

    /// Realizations of a random field (`FieldSpec::sample`): stream = realization index.
    pub const FIELD_REALIZATION: Domain = Domain::new("field-realization");
    /// Synthetic ID and height maps of the case studies: stream = map layer.
    pub const SYNTH_MAPS: Domain = Domain::new("synth-maps");
    /// Piecewise (per-ID) field realizations: stream = region or realization.
    pub const PIECEWISE_FIELD: Domain = Domain::new("piecewise-field");
    /// Conditional field realizations: stream = realization index.
    pub const CONDITIONAL_FIELD: Domain = Domain::new("conditional-field");
    /// Latin-hypercube sweeps of a simulator (`ormp sim sweep`).
    pub const SWEEP: Domain = Domain::new("sweep");
    /// Monte Carlo populations: stream = 4096-row chunk index.
    pub const POPULATION: Domain = Domain::new("population");
    /// Initial designs of AK-MCS and other adaptive methods.
    pub const INITIAL_DESIGN: Domain = Domain::new("initial-design");
    /// Designs of global (one-shot) surrogates.
    pub const GLOBAL_DESIGN: Domain = Domain::new("global-design");
    /// Random choices inside AK-MCS (e.g. a design drawn when none is given).
    pub const AKMCS: Domain = Domain::new("akmcs");
    /// Start points of GP hyperparameter optimisation.
    pub const GP_STARTS: Domain = Domain::new("gp-starts");
    /// SMR samples of one (slope ID, soil ID) combination: stream = combination key.
    pub const SMR_COMBO: Domain = Domain::new("smr-combo");
    /// SMR common random numbers of one soil ID on per-cell maps: stream = soil ID.
    pub const SMR_SOIL: Domain = Domain::new("smr-soil");
    /// Map refinement's samples of the map's combinations (kept apart from the final maps').
    pub const MAP_REFINE: Domain = Domain::new("map-refine");
    /// Normals of the per-ID fields at a path's points (MMR): stream = field key and point.
    pub const MMR_PATH: Domain = Domain::new("mmr-path");
    /// Particle-filter resampling (stream `2k`) and rejuvenation jitter (`2k + 1`).
    pub const PARTICLE_FILTER: Domain = Domain::new("particle-filter");
    /// SILK's initial design (stream 0: the Latin hypercube of IDs and unit values).
    pub const SILK: Domain = Domain::new("silk");
    /// During-mission updating of a path: the fresh normals of a point's prior (stream =
    /// step and field) and of each forecast of the unfinished path.
    pub const PATH_UPDATE: Domain = Domain::new("path-update");
    /// Map-wide realizations of every field for a tree search (stream = field): the KL
    /// coefficients of each Monte Carlo sample, drawn sample after sample.
    pub const MAP_SAMPLES: Domain = Domain::new("map-samples");
    /// A mission's runs (`mission` crate; stream = step): the seeds of its planning
    /// samples, verification samples, physics terrains and tree search.
    pub const MISSION: Domain = Domain::new("mission");

    /// All of the above.
    pub const ALL: [Domain; 19] = [
        FIELD_REALIZATION,
        SYNTH_MAPS,
        PIECEWISE_FIELD,
        CONDITIONAL_FIELD,
        SWEEP,
        POPULATION,
        INITIAL_DESIGN,
        GLOBAL_DESIGN,
        AKMCS,
        GP_STARTS,
        SMR_COMBO,
        SMR_SOIL,
        MAP_REFINE,
        MMR_PATH,
        PARTICLE_FILTER,
        SILK,
        PATH_UPDATE,
        MAP_SAMPLES,
        MISSION,
    ];
}

/// The random streams of one seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Streams {
    seed: u64,
}

impl Streams {
    /// The streams of `seed`.
    pub const fn new(seed: u64) -> Streams {
        Streams { seed }
    }

    /// The seed.
    pub const fn seed(self) -> u64 {
        self.seed
    }

    /// The streams of one domain.
    pub fn domain(self, domain: Domain) -> DomainStreams {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&self.seed.to_le_bytes());
        let name = domain.name().as_bytes();
        key[8..8 + name.len()].copy_from_slice(name);
        DomainStreams { key }
    }
}

/// The streams of one `(seed, domain)` pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DomainStreams {
    key: [u8; 32],
}

impl DomainStreams {
    /// Generator of item `k`.
    pub fn stream(&self, k: u64) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::from_seed(self.key);
        rng.set_stream(k);
        rng
    }

    /// Item `k`'s generator when items are keyed by two 32-bit numbers (e.g. a slope ID and
    /// a soil ID): stream `(a as u32) << 32 | b as u32`, one-to-one on `i32` pairs.
    pub fn stream2(&self, a: i32, b: i32) -> ChaCha8Rng {
        self.stream(((a as u32 as u64) << 32) | b as u32 as u64)
    }

    /// A 64-bit seed for an API that takes a plain `u64` seed (e.g. a GP's start points),
    /// drawn from stream `k`.
    pub fn seed_for(&self, k: u64) -> u64 {
        use rand::RngCore;
        self.stream(k).next_u64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngCore;

    fn first(r: &mut ChaCha8Rng) -> [u64; 4] {
        [r.next_u64(), r.next_u64(), r.next_u64(), r.next_u64()]
    }

    #[test]
    fn same_triple_same_numbers_and_distinct_triples_differ() {
        let s = Streams::new(42);
        let a = first(&mut s.domain(domains::POPULATION).stream(5));
        assert_eq!(a, first(&mut s.domain(domains::POPULATION).stream(5)));
        let others = [
            first(&mut s.domain(domains::POPULATION).stream(6)),
            first(&mut s.domain(domains::SWEEP).stream(5)),
            first(&mut Streams::new(43).domain(domains::POPULATION).stream(5)),
        ];
        for o in others {
            assert_ne!(a, o);
        }
    }

    #[test]
    fn domains_are_distinct_and_keys_are_one_to_one() {
        let mut names: Vec<&str> = domains::ALL.iter().map(|d| d.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(
            names.len(),
            domains::ALL.len(),
            "a domain name is used twice"
        );
        // Distinct names give distinct keys (zero padding cannot alias: names have no NUL).
        let s = Streams::new(0);
        let mut keys: Vec<[u8; 32]> = domains::ALL.iter().map(|d| s.domain(*d).key).collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), domains::ALL.len());
        // A prefix is not the same domain.
        assert_ne!(
            s.domain(Domain::new("smr")).key,
            s.domain(Domain::new("smr-combo")).key
        );
    }

    #[test]
    fn stream2_is_one_to_one_on_id_pairs() {
        let d = Streams::new(1).domain(domains::SMR_COMBO);
        let a = first(&mut d.stream2(1, 2));
        assert_ne!(a, first(&mut d.stream2(2, 1)));
        assert_ne!(a, first(&mut d.stream2(-1, 2)));
        assert_eq!(a, first(&mut d.stream((1u64 << 32) | 2)));
    }
}
