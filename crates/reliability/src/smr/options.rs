//! Options of the SMR estimators ([`SmrOptions`]) and their checked form
//! ([`ValidSmrOptions`]), which is all the estimators below the public entry points take.

use serde::{Deserialize, Serialize};

use crate::error::{ReliabilityError, Result};

/// How a speed sample counts towards SMR.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SmrMode {
    /// The indicator `I(mu >= e)` of the model's mean (Eq. 4.8 with the surrogate in place
    /// of the simulator).
    Mean,
    /// `Pr{V >= e} = Phi((mu - e) / sigma)` under the surrogate's predictive normal (Eq.
    /// 4.11), averaged over the samples: SMR that also carries the surrogate's own
    /// uncertainty (the indicator where `sigma = 0`).
    Predictive,
}

/// Options of the SMR estimators. Every field has a documented default
/// ([`SmrOptions::default`]); [`SmrOptions::check`] gives the [`ValidSmrOptions`] that the
/// estimators work from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SmrOptions {
    /// Mobility threshold `e` (m/s): mobile when `V >= e` (Sec. 4.3.2 uses 2 m/s).
    pub threshold: f64,
    /// Monte Carlo samples per ID combination or cell (`N_MCS` of Eq. 4.8; 10^4 in Sec.
    /// 4.3.2).
    pub n_mcs: usize,
    /// Seed (see the module docs of [`crate::smr`]).
    pub seed: u64,
    /// Indicator of the mean, or predictive probability.
    pub mode: SmrMode,
}

impl Default for SmrOptions {
    fn default() -> Self {
        SmrOptions {
            threshold: 2.0,
            n_mcs: 10_000,
            seed: 0,
            mode: SmrMode::Mean,
        }
    }
}

/// [`SmrOptions`] that passed [`SmrOptions::check`]. It serializes as the options it holds,
/// so a manifest can record the options a run actually used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(transparent)]
pub struct ValidSmrOptions(SmrOptions);

impl ValidSmrOptions {
    /// The checked options.
    pub fn options(&self) -> &SmrOptions {
        &self.0
    }
}

impl SmrOptions {
    /// Checks the options (finite threshold, at least one sample); the error names the
    /// first bad field ([`ReliabilityError::InvalidParameter`]).
    pub fn check(&self) -> Result<ValidSmrOptions> {
        if !self.threshold.is_finite() {
            return Err(ReliabilityError::invalid(
                "threshold",
                self.threshold,
                "must be finite",
            ));
        }
        if self.n_mcs == 0 {
            return Err(ReliabilityError::invalid(
                "n_mcs",
                0,
                "needs at least one sample",
            ));
        }
        Ok(ValidSmrOptions(*self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ormp_core::ron_io::{parse_ron, to_ron_string};
    use std::path::Path;

    fn bad_field(o: SmrOptions) -> &'static str {
        match o.check() {
            Err(ReliabilityError::InvalidParameter { name, .. }) => name,
            other => panic!("{o:?} accepted or wrong error: {other:?}"),
        }
    }

    #[test]
    fn smr_options_check_rejects_bad_fields_by_name() {
        let ok = SmrOptions::default();
        assert_eq!(bad_field(SmrOptions { n_mcs: 0, ..ok }), "n_mcs");
        for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(bad_field(SmrOptions { threshold: t, ..ok }), "threshold");
        }
    }

    #[test]
    fn smr_options_round_trip_through_check() {
        let o = SmrOptions {
            threshold: 1.5,
            n_mcs: 37,
            seed: 9,
            mode: SmrMode::Predictive,
        };
        let v = o.check().expect("valid");
        assert_eq!(*v.options(), o);
        // Serializes exactly as the options it holds, and reads back as them.
        let text = to_ron_string(&v).expect("ron");
        assert_eq!(text, to_ron_string(&o).expect("ron"));
        let back: SmrOptions = parse_ron(&text, Path::new("manifest")).expect("parse");
        assert_eq!(back, o);
    }
}
