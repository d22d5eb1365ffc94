//! [`MaxSpeedSimulator`]: the maximum attainable speed of one vehicle as a function of the
//! Table 4.2 inputs `x = [slope_deg, k_phi, k_c, n, c, phi_deg, K]`, output `y = [V m/s]`.

use rayon::prelude::*;

use super::{Simulator, batch_rows};
use crate::error::{Result, SimError};
use crate::powertrain::Powertrain;
use crate::soil::Soil;
use crate::speed::quasi_static::{self, QuasiStaticSolution};
use crate::speed::time_domain::{self, TimeDomainOptions, TimeDomainSolution};
use crate::speed::{Immobility, SpeedProblem};
use crate::terramechanics::wong_reece::WongReeceOptions;
use crate::vehicle::Vehicle;

pub use crate::inputs::TABLE_4_2_INPUTS;

/// How the maximum speed is computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedMethod {
    /// Direct solve of the steady balance ([`quasi_static`]).
    QuasiStatic,
    /// Acceleration from rest until steady ([`time_domain`]).
    TimeDomain(TimeDomainOptions),
}

/// Everything one evaluation found, for reports and tests.
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedReport {
    /// From the quasi-static solver.
    QuasiStatic(Box<QuasiStaticSolution>),
    /// From the time-domain solver.
    TimeDomain(TimeDomainSolution),
}

impl SpeedReport {
    /// The speed (m/s).
    pub fn speed(&self) -> f64 {
        match self {
            SpeedReport::QuasiStatic(s) => s.speed,
            SpeedReport::TimeDomain(s) => s.speed,
        }
    }

    /// The reason for immobility, if any.
    pub fn immobility(&self) -> Option<Immobility> {
        match self {
            SpeedReport::QuasiStatic(s) => s.immobility,
            SpeedReport::TimeDomain(s) => s.immobility,
        }
    }

    /// Gear (1 = first) at the end of the run; `None` when immobile.
    pub fn gear(&self) -> Option<usize> {
        if self.immobility().is_some() {
            return None;
        }
        Some(match self {
            SpeedReport::QuasiStatic(s) => s.gear + 1,
            SpeedReport::TimeDomain(s) => s.gear + 1,
        })
    }

    /// Whether the run reached a steady state: false when a shift schedule hunts between
    /// two gears (quasi-static) or the time-domain run never settled.
    pub fn settled(&self) -> bool {
        match self {
            SpeedReport::QuasiStatic(s) => s.hunting.is_none(),
            SpeedReport::TimeDomain(s) => s.converged,
        }
    }
}

/// Maximum attainable speed on a constant slope in one soil (Fig. 4.7) as a [`Simulator`].
#[derive(Debug, Clone)]
pub struct MaxSpeedSimulator {
    vehicle: Vehicle,
    powertrain: Powertrain,
    method: SpeedMethod,
    wheel: WongReeceOptions,
}

impl MaxSpeedSimulator {
    /// A simulator for `vehicle` (validated when loaded) using `method`.
    pub fn new(vehicle: Vehicle, method: SpeedMethod) -> Result<Self> {
        let powertrain = Powertrain::new(&vehicle)?;
        Ok(MaxSpeedSimulator {
            vehicle,
            powertrain,
            method,
            wheel: WongReeceOptions::default(),
        })
    }

    /// Replaces the Wong-Reece options (quadrature order, `theta_m` coefficients).
    pub fn with_wheel_options(mut self, opt: WongReeceOptions) -> Self {
        self.wheel = opt;
        self
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The method.
    pub fn method(&self) -> SpeedMethod {
        self.method
    }

    /// The same vehicle with another method.
    pub fn with_method(&self, method: SpeedMethod) -> Self {
        MaxSpeedSimulator {
            method,
            ..self.clone()
        }
    }

    /// Full result for slope `slope_deg` (deg) on `soil`. Every error is a
    /// [`SimError::AtInput`] naming the Table 4.2 input vector `[slope_deg, soil]`.
    pub fn run(&self, slope_deg: f64, soil: &Soil) -> Result<SpeedReport> {
        self.solve(slope_deg, soil).map_err(|e| {
            let s = soil.to_inputs();
            let x = [slope_deg, s[0], s[1], s[2], s[3], s[4], s[5]];
            e.at_input(&TABLE_4_2_INPUTS, &x)
        })
    }

    fn solve(&self, slope_deg: f64, soil: &Soil) -> Result<SpeedReport> {
        let p = SpeedProblem::new(&self.vehicle, &self.powertrain, soil, slope_deg, self.wheel)?;
        match &self.method {
            SpeedMethod::QuasiStatic => {
                Ok(SpeedReport::QuasiStatic(Box::new(quasi_static::solve(&p)?)))
            }
            SpeedMethod::TimeDomain(opt) => {
                Ok(SpeedReport::TimeDomain(time_domain::simulate(&p, opt)?))
            }
        }
    }

    /// Full result for a Table 4.2 input vector. Errors other than a wrong length are
    /// [`SimError::AtInput`]s naming `x`.
    pub fn run_inputs(&self, x: &[f64]) -> Result<SpeedReport> {
        if x.len() != 7 {
            return Err(SimError::InputLength {
                what: "MaxSpeedSimulator".into(),
                expected: 7,
                got: x.len(),
            });
        }
        let soil = Soil::from_inputs(&x[1..], 1).map_err(|e| e.at_input(&TABLE_4_2_INPUTS, x))?;
        self.solve(x[0], &soil)
            .map_err(|e| e.at_input(&TABLE_4_2_INPUTS, x))
    }

    /// Full results for a flat row-major batch of Table 4.2 input vectors (the
    /// [`Simulator`] batch convention), in parallel, in row order: the reports behind
    /// [`Simulator::eval_batch`], with the reason for each immobility. The first error in
    /// row order is returned, naming its row ([`SimError::AtInput`]).
    pub fn run_batch(&self, x: &[f64]) -> Result<Vec<SpeedReport>> {
        let d = batch_rows(self, x)?;
        let out: Vec<Result<SpeedReport>> =
            x.par_chunks(d).map(|row| self.run_inputs(row)).collect();
        out.into_iter().collect()
    }
}

impl Simulator for MaxSpeedSimulator {
    fn n_inputs(&self) -> usize {
        7
    }

    fn n_outputs(&self) -> usize {
        1
    }

    fn input_names(&self) -> Vec<String> {
        TABLE_4_2_INPUTS.iter().map(|s| s.to_string()).collect()
    }

    fn output_names(&self) -> Vec<String> {
        vec!["max_speed".into()]
    }

    fn eval(&self, x: &[f64]) -> Result<Vec<f64>> {
        let r = self.run_inputs(x)?;
        let v = r.speed();
        if !v.is_finite() {
            return Err(
                SimError::numerical("maximum speed", format!("non-finite speed {v}"))
                    .at_input(&TABLE_4_2_INPUTS, x),
            );
        }
        Ok(vec![v])
    }
}
