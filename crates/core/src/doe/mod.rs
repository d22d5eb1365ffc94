//! Design of experiments: Latin hypercube sampling (the initial training points of Eq. 5.7
//! and Sec. 3.3's `u^(l)` in Eq. 3.18) with an optional maximin criterion, and transforms
//! from the unit hypercube to uniform, log-uniform and normal marginals. The one LHS of the
//! workspace: the simulator sweeps, the GP designs and the case studies all use it, either
//! materialised ([`lhs`]) or row by row ([`LatinHypercube`], for designs too large to hold).

mod hypercube;
mod lhs;
mod marginal;

pub use hypercube::LatinHypercube;
pub use lhs::{lhs, lhs_maximin, min_distance};
pub use marginal::{Marginal, transform};
