//! Options of AK-MCS ([`AkMcsOptions`], with the [`Learning`] function and the [`Refit`]
//! schedule) and their checked form ([`ValidAkMcsOptions`]), which is what a run works from.

use serde::{Deserialize, Serialize};
use surrogate_gp::{GpParams, ValidGpParams};

use crate::error::{ReliabilityError, Result};

/// Learning function of AK-MCS.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Learning {
    /// `U = |mu| / sigma`, minimised (Eq. 4.12).
    U,
    /// Expected feasibility function with `eps = 2 sigma`, maximised.
    Eff,
    /// Kriging standard deviation, maximised (variance minimisation).
    Variance,
}

/// When the GP hyperparameters are re-estimated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Refit {
    /// At every iteration.
    Every,
    /// When the design has grown by the factor `ratio > 1` since the last fit (and always
    /// before a stop is accepted); otherwise one-row updates at fixed hyperparameters.
    Geometric {
        /// Growth factor, e.g. 1.1.
        ratio: f64,
    },
}

/// Options of [`AkMcs`](super::AkMcs); every field has a documented default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AkMcsOptions {
    /// Learning function (default [`Learning::U`]).
    pub learning: Learning,
    /// Size of the initial design drawn at random from the population when no design is
    /// given (default 12, as in Echard et al.).
    pub initial: usize,
    /// Also put in the initial design, for every input, the population rows holding its
    /// smallest and its largest value (up to `2 dim` more rows; default `true`; ignored
    /// when a design is given). Failure domains lie in the tails, and a design that never
    /// left the bulk of the population gives the GP no sign that `g` varies along an
    /// input whose failure branch it has not met: the likelihood then pushes that input's
    /// length scale to its upper bound, the variance along it collapses, and `U` stops
    /// the run with the branch missing. On the 5-branch series system
    /// ([`Series`](crate::benchmarks::Series)) random initial designs of 12 rows missed one
    /// or two of the five branches for three seeds out of three (`Pf` 1.6e-3 to 2.1e-3 for
    /// 2.88e-3); with the axial rows all five were found.
    #[serde(default = "yes")]
    pub axial: bool,
    /// Stop when `min U >= u_stop` (default 2).
    pub u_stop: f64,
    /// Stop when `max EFF <= eff_stop` (default 0.001).
    pub eff_stop: f64,
    /// For [`Learning::Variance`]: stop when `max sigma <= variance_stop`; `None` (default)
    /// runs to `max_calls`.
    pub variance_stop: Option<f64>,
    /// Also require `COV(Pf) <= cov_target` to stop (default `None`; Echard et al. use
    /// 0.05). A drawn population is enlarged while it is missed (Echard et al. 2011, stage
    /// 8 of AK-MCS): see [`grown_size`](super::grown_size).
    pub cov_target: Option<f64>,
    /// Rows added to a drawn population each time the COV target is missed (default
    /// `None`: enough rows for `COV(Pf) = cov_target` at the current `Pf` estimate, plus
    /// 10 %, Eq. (4) of Echard et al. solved for `N`).
    pub growth: Option<usize>,
    /// Largest population the COV target may grow to (default 10^7 rows); a population
    /// this large that still misses the target stops the run with
    /// [`StopReason::CovTargetUnmet`](super::StopReason::CovTargetUnmet). Set it to the
    /// population's size for a fixed population.
    pub max_population: usize,
    /// Accept a stop only when the design holds at least one failed and one safe point
    /// (default `true`). With a small initial design that happens to be all safe, the GP
    /// has no evidence of a failure region, and `min U >= 2` then only restates the prior
    /// (its mean far from the data is the mean of the data); learning goes on, at most to
    /// `max_calls`. Turn it off for a system that may be safe everywhere.
    pub require_both_signs: bool,
    /// Most calls of the true model, initial design included (default 1000).
    pub max_calls: usize,
    /// Gaussian-process options (default: [`GpParams::default`], ordinary Kriging with an
    /// anisotropic squared exponential kernel and an estimated nugget, 5 starts).
    pub gp: GpParams,
    /// Hyperparameter schedule (default [`Refit::Every`]).
    pub refit: Refit,
    /// Active-set threshold in units of `U` of the heuristic screen (default 8: a far
    /// point's predicted sign is wrong with probability `Phi(-8) = 6e-16` under the model
    /// of the last full pass). `f64::INFINITY` re-predicts the whole population every
    /// iteration. Used where the bounded screen does not apply (see the module docs).
    pub screen_u: f64,
    /// Full prediction every this many iterations under the heuristic screen (default 10).
    pub full_pass_every: usize,
    /// Full prediction at least every this many iterations under the bounded screen
    /// (default 50); it also makes one at every hyperparameter refit and before every
    /// stop.
    pub refresh_every: usize,
    /// Re-predict the whole population at every iteration (default `false`): the
    /// reference that the screens are tested against.
    pub full_prediction: bool,
    /// Points added per iteration (default 1): `K > 1` chooses `K` points by the kriging
    /// believer (Ginsbourger et al. 2010; see [`batch`](super::batch)) and evaluates them as
    /// one batch of the limit state, for simulators that can run in parallel.
    #[serde(default = "one")]
    pub batch: usize,
    /// Seed of the initial draw, which uses stream 0 of the seed's `akmcs` domain
    /// (`ormp_core::streams`); the GP's own restarts use `gp.seed`. Default 0.
    pub seed: u64,
}

impl Default for AkMcsOptions {
    fn default() -> Self {
        AkMcsOptions {
            learning: Learning::U,
            initial: 12,
            axial: true,
            u_stop: 2.0,
            eff_stop: 1e-3,
            variance_stop: None,
            cov_target: None,
            growth: None,
            max_population: 10_000_000,
            require_both_signs: true,
            max_calls: 1000,
            gp: GpParams::default(),
            refit: Refit::Every,
            screen_u: 8.0,
            full_pass_every: 10,
            refresh_every: 50,
            full_prediction: false,
            batch: 1,
            seed: 0,
        }
    }
}

/// The default batch size of options read from a file written before batches existed.
fn one() -> usize {
    1
}

/// The default `axial` of options read from a file written before it existed.
fn yes() -> bool {
    true
}

/// [`AkMcsOptions`] that passed [`AkMcsOptions::check`], with the GP options' own checked
/// form ([`ValidGpParams`]). It serializes as the options it holds, so a manifest can record
/// the options a run actually used.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidAkMcsOptions {
    options: AkMcsOptions,
    gp: ValidGpParams,
}

impl ValidAkMcsOptions {
    /// The checked options.
    pub fn options(&self) -> &AkMcsOptions {
        &self.options
    }

    /// The checked GP options (`options().gp`).
    pub fn gp(&self) -> &ValidGpParams {
        &self.gp
    }
}

impl Serialize for ValidAkMcsOptions {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.options.serialize(s)
    }
}

impl AkMcsOptions {
    /// Checks every option (the GP's through [`GpParams::check`]); the error names the first
    /// bad field ([`ReliabilityError::InvalidParameter`], or the GP layer's own error).
    pub fn check(&self) -> Result<ValidAkMcsOptions> {
        if !(self.u_stop > 0.0 && self.u_stop.is_finite()) {
            return Err(ReliabilityError::invalid(
                "u_stop",
                self.u_stop,
                "must be positive and finite",
            ));
        }
        if !(self.eff_stop > 0.0 && self.eff_stop.is_finite()) {
            return Err(ReliabilityError::invalid(
                "eff_stop",
                self.eff_stop,
                "must be positive and finite",
            ));
        }
        if let Some(v) = self.variance_stop {
            if !(v > 0.0) {
                return Err(ReliabilityError::invalid(
                    "variance_stop",
                    v,
                    "must be positive",
                ));
            }
        }
        if let Some(c) = self.cov_target {
            if !(c > 0.0 && c.is_finite()) {
                return Err(ReliabilityError::invalid(
                    "cov_target",
                    c,
                    "must be positive and finite",
                ));
            }
        }
        if self.growth == Some(0) {
            return Err(ReliabilityError::invalid("growth", 0, "must be at least 1"));
        }
        if let Refit::Geometric { ratio } = self.refit {
            if !(ratio > 1.0 && ratio.is_finite()) {
                return Err(ReliabilityError::invalid(
                    "refit.ratio",
                    ratio,
                    "must be finite and > 1",
                ));
            }
        }
        if !(self.screen_u > self.u_stop) {
            return Err(ReliabilityError::invalid(
                "screen_u",
                self.screen_u,
                "must exceed u_stop (points near the stop level must stay active)",
            ));
        }
        if self.full_pass_every == 0 {
            return Err(ReliabilityError::invalid(
                "full_pass_every",
                0,
                "must be at least 1",
            ));
        }
        if self.refresh_every == 0 {
            return Err(ReliabilityError::invalid(
                "refresh_every",
                0,
                "must be at least 1",
            ));
        }
        if self.batch == 0 {
            return Err(ReliabilityError::invalid("batch", 0, "must be at least 1"));
        }
        let gp = self.gp.check()?;
        Ok(ValidAkMcsOptions {
            options: self.clone(),
            gp,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ormp_core::ron_io::{parse_ron, to_ron_string};
    use std::path::Path;

    fn bad_field(o: &AkMcsOptions) -> String {
        match o.check() {
            Err(ReliabilityError::InvalidParameter { name, .. }) => name.to_string(),
            Err(ReliabilityError::Gp(surrogate_gp::GpError::InvalidParameter { name, .. })) => {
                format!("gp.{name}")
            }
            other => panic!("{o:?} accepted or wrong error: {other:?}"),
        }
    }

    #[test]
    fn akmcs_options_check_rejects_bad_fields_by_name() {
        let ok = AkMcsOptions::default();
        let cases: [(AkMcsOptions, &str); 10] = [
            (
                AkMcsOptions {
                    u_stop: -1.0,
                    ..ok.clone()
                },
                "u_stop",
            ),
            (
                AkMcsOptions {
                    eff_stop: 0.0,
                    ..ok.clone()
                },
                "eff_stop",
            ),
            (
                AkMcsOptions {
                    variance_stop: Some(-1.0),
                    ..ok.clone()
                },
                "variance_stop",
            ),
            (
                AkMcsOptions {
                    cov_target: Some(f64::NAN),
                    ..ok.clone()
                },
                "cov_target",
            ),
            (
                AkMcsOptions {
                    growth: Some(0),
                    ..ok.clone()
                },
                "growth",
            ),
            (
                AkMcsOptions {
                    refit: Refit::Geometric { ratio: 1.0 },
                    ..ok.clone()
                },
                "refit.ratio",
            ),
            (
                AkMcsOptions {
                    screen_u: 2.0,
                    ..ok.clone()
                },
                "screen_u",
            ),
            (
                AkMcsOptions {
                    full_pass_every: 0,
                    ..ok.clone()
                },
                "full_pass_every",
            ),
            (
                AkMcsOptions {
                    refresh_every: 0,
                    ..ok.clone()
                },
                "refresh_every",
            ),
            (
                AkMcsOptions {
                    batch: 0,
                    ..ok.clone()
                },
                "batch",
            ),
        ];
        for (o, field) in &cases {
            assert_eq!(bad_field(o), *field);
        }
        // A bad GP option is the GP layer's error, naming its field.
        let bad_gp = AkMcsOptions {
            gp: GpParams {
                restarts: 0,
                ..GpParams::default()
            },
            ..ok
        };
        assert_eq!(bad_field(&bad_gp), "gp.restarts");
    }

    #[test]
    fn akmcs_options_round_trip_through_check() {
        let o = AkMcsOptions {
            learning: Learning::Eff,
            initial: 20,
            cov_target: Some(0.05),
            refit: Refit::Geometric { ratio: 1.2 },
            batch: 4,
            seed: 11,
            ..AkMcsOptions::default()
        };
        let v = o.check().expect("valid");
        assert_eq!(v.options(), &o);
        assert_eq!(v.gp(), &o.gp.check().expect("valid gp"));
        assert_eq!(v.clone(), v);
        // Serializes exactly as the options it holds, and reads back as them.
        let text = to_ron_string(&v).expect("ron");
        assert_eq!(text, to_ron_string(&o).expect("ron"));
        let back: AkMcsOptions = parse_ron(&text, Path::new("manifest")).expect("parse");
        assert_eq!(back, o);
    }
}
