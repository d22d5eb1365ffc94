//! Wheel-soil interaction in SCM units: Bekker pressure-sinkage and closed forms
//! ([`bekker`]), the rigid wheel as Chrono's SCM computes it ([`scm`], the default) or as
//! Wong and Reece did ([`wong_reece`]), both behind [`rigid`], the flexible tyre on stiff
//! soil ([`flexible`]) and the per-wheel model that picks between them ([`wheel`]).

pub mod bekker;
pub mod flexible;
pub mod rigid;
pub mod scm;
pub mod wheel;
pub mod wong_reece;
