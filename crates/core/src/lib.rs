//! The common base of ORMP, below every other crate: what they all need once.
//!
//! - [`streams`]: the one seed namespace (named ChaCha8 streams, `Streams::new(seed)
//!   .domain(d).stream(k)`).
//! - [`doe`]: the one Latin hypercube (Eq. 3.18's `u^(l)`): [`doe::LatinHypercube`] computes
//!   any row on its own from a 64-bit key (designs of any size stream in O(1) memory),
//!   [`doe::lhs`] materialises it for a key drawn from a generator; and the marginal
//!   distributions designs and populations are drawn from.
//! - [`normal`]: the standard normal density, distribution function and quantile.
//! - [`schema`]: typed descriptions of a model's inputs (name, unit, bounds, scale) and
//!   their Latin hypercubes, whole or streamed ([`schema::DesignStream`]).
//! - [`ron_io`] and [`table`]: RON and CSV readers whose errors name file, line and column.
//! - [`simd`]: a guard against a faer kernel's SIMD-state slowdown.
//! - [`budget`]: refuse work whose memory would exceed a limit, before allocating.
//! - [`fsio`]: output files written to a temporary and renamed, never left half-written.
//!
//! ```
//! use ormp_core::schema::{InputSchema, InputSpec, Scale};
//! use ormp_core::streams::{Streams, domains};
//! let schema = InputSchema {
//!     table: "demo".into(),
//!     inputs: vec![InputSpec { name: "k".into(), unit: "Pa".into(), lower: 1.0,
//!                              upper: 1e4, scale: Scale::Log10 }],
//! };
//! let x = schema.latin_hypercube(10, &mut Streams::new(1).domain(domains::SWEEP).stream(0));
//! assert!(x.iter().all(|v| (1.0..=1e4).contains(v)));
//! ```

pub mod budget;
pub mod doe;
pub mod error;
pub mod fsio;
pub mod normal;
pub mod ron_io;
pub mod schema;
pub mod simd;
pub mod streams;
pub mod table;

pub use error::{CoreError, Result};
