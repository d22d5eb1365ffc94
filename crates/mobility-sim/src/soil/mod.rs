//! Deformable-soil parameters in Chrono SCM units (PHYSICS-NOTES §1, §8; dissertation
//! Tables 4.1-4.3): Bekker pressure-sinkage `p = (k_c/b + k_phi) z^n`, Mohr-Coulomb strength
//! `c + sigma tan(phi)` and the Janosi-Hanamoto shear modulus `K`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};
use ormp_core::ron_io::read_ron;

/// Names of the six soil entries of a Table 4.2 input vector, after the slope (taken from
/// [`crate::inputs::TABLE_4_2_INPUTS`]).
pub const SOIL_INPUT_NAMES: [&str; 6] = {
    let t = crate::inputs::TABLE_4_2_INPUTS;
    [t[1], t[2], t[3], t[4], t[5], t[6]]
};

/// One soil: the six SCM parameters of Table 4.1 / 4.2 (`Bekker_Kphi`, `Bekker_Kc`,
/// `Bekker_n`, `Mohr_cohesion`, `Mohr_friction`, `Janosi_shear`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Soil {
    /// Human-readable name.
    pub name: String,
    /// Frictional modulus `k_phi` in N/m^(n+2) = Pa/m^n (SCM `Bekker_Kphi`).
    pub k_phi: f64,
    /// Cohesive modulus `k_c` in N/m^(n+1) = Pa/m^(n-1) (SCM `Bekker_Kc`).
    pub k_c: f64,
    /// Sinkage exponent `n` (SCM `Bekker_n`, dimensionless).
    pub n: f64,
    /// Cohesion `c` in Pa (SCM `Mohr_cohesion`).
    pub cohesion: f64,
    /// Internal friction angle `phi` in degrees (SCM `Mohr_friction`).
    pub friction_angle: f64,
    /// Janosi-Hanamoto shear deformation modulus `K` in m (SCM `Janosi_shear`).
    pub janosi_k: f64,
    /// SCM's elastic stiffness `Ke` in Pa/m (`elastic_K`) for unloading and reloading; when
    /// absent, [`crate::terramechanics::scm::DEFAULT_ELASTIC_K`]. SCM raises it to `k_phi`
    /// where that is larger, and so does [`Soil::elastic_stiffness`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elastic_k: Option<f64>,
    /// SCM's speed-proportional damping `R` in Pa s/m (`damping_R`): each soil column in
    /// contact gets `-R v_n` added to its pressure after the plastic correction (`v_n` the
    /// wheel surface's velocity along the terrain normal; not clamped). Absent means 0, as
    /// in SCM; the PyChrono HMMWV demo uses 3e4 (PHYSICS-NOTES §8).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
}

impl Soil {
    /// A soil from the six soil entries of a Table 4.2 input vector
    /// `[k_phi, k_c, n, c, phi_deg, K]`; `offset` is the index of `k_phi` in the caller's
    /// vector, used only to number the inputs in errors.
    pub fn from_inputs(values: &[f64], offset: usize) -> Result<Self> {
        if values.len() != 6 {
            return Err(SimError::InputLength {
                what: "soil parameters".into(),
                expected: 6,
                got: values.len(),
            });
        }
        let soil = Soil {
            name: "input".into(),
            k_phi: values[0],
            k_c: values[1],
            n: values[2],
            cohesion: values[3],
            friction_angle: values[4],
            janosi_k: values[5],
            elastic_k: None,
            damping: None,
        };
        if let Some((k, reason)) = soil.first_violation() {
            return Err(SimError::InvalidInput {
                index: offset + k,
                name: SOIL_INPUT_NAMES[k].into(),
                value: values[k],
                reason: reason.into(),
            });
        }
        Ok(soil)
    }

    /// The soil's parameters as `[k_phi, k_c, n, c, phi_deg, K]` (the Table 4.2 order).
    pub fn to_inputs(&self) -> [f64; 6] {
        [
            self.k_phi,
            self.k_c,
            self.n,
            self.cohesion,
            self.friction_angle,
            self.janosi_k,
        ]
    }

    /// Reads and validates a soil RON file.
    pub fn from_ron_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let soil: Soil = read_ron(path)?;
        soil.validate(path)?;
        Ok(soil)
    }

    /// Parses and validates soil RON text; `path` only labels errors.
    pub fn from_ron_str(text: &str, path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let soil: Soil = ormp_core::ron_io::parse_ron(text, path)?;
        soil.validate(path)?;
        Ok(soil)
    }

    /// Checks every parameter; the error names the field.
    pub fn validate(&self, path: &Path) -> Result<()> {
        if let Some((k, reason)) = self.first_violation() {
            return Err(SimError::field(
                path,
                SOIL_INPUT_NAMES[k],
                self.to_inputs()[k],
                reason,
            ));
        }
        match self.elastic_k {
            Some(ke) if !(ke.is_finite() && ke > 0.0) => Err(SimError::field(
                path,
                "elastic_k",
                ke,
                "must be a positive finite number (Pa/m)",
            )),
            _ => Ok(()),
        }?;
        match self.damping {
            Some(r) if !(r.is_finite() && r >= 0.0) => Err(SimError::field(
                path,
                "damping",
                r,
                "must be a finite number >= 0 (Pa s/m)",
            )),
            _ => Ok(()),
        }
    }

    /// Index (in [`SOIL_INPUT_NAMES`]) and reason of the first invalid parameter.
    fn first_violation(&self) -> Option<(usize, &'static str)> {
        let v = self.to_inputs();
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            return Some((k, "must be a finite number"));
        }
        if self.k_phi < 0.0 {
            return Some((0, "must be >= 0 (N/m^(n+2))"));
        }
        if self.k_c < 0.0 {
            return Some((1, "must be >= 0 (N/m^(n+1))"));
        }
        if !(self.n > 0.0 && self.n <= 5.0) {
            return Some((2, "must lie in (0, 5]"));
        }
        if self.cohesion < 0.0 {
            return Some((3, "must be >= 0 (Pa)"));
        }
        if !(0.0..90.0).contains(&self.friction_angle) {
            return Some((4, "must lie in [0, 90) degrees"));
        }
        if self.janosi_k <= 0.0 {
            return Some((5, "must be > 0 (m)"));
        }
        None
    }

    /// SCM's `Ke` in use: the given or default value, at least `k_phi` (Pa/m).
    pub fn elastic_stiffness(&self) -> f64 {
        self.elastic_k
            .unwrap_or(crate::terramechanics::scm::DEFAULT_ELASTIC_K)
            .max(self.k_phi)
    }

    /// SCM's damping `R` in use (Pa s/m): the given value or 0.
    pub fn damping(&self) -> f64 {
        self.damping.unwrap_or(0.0)
    }

    /// `tan(phi)`.
    pub fn tan_phi(&self) -> f64 {
        self.friction_angle.to_radians().tan()
    }

    /// Bekker's combined modulus `k = k_c/b + k_phi` (Pa/m^n) for a contact of width `b`
    /// (TGV ch. 2; SCM uses `1/b = perimeter/(2 area)` of each patch instead, PHYSICS-NOTES §1).
    pub fn modulus(&self, width: f64) -> f64 {
        self.k_c / width + self.k_phi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_roundtrip_and_errors_name_the_input() {
        let s = Soil::from_inputs(&[2e6, 0.0, 1.1, 0.0, 30.0, 0.01], 1).expect("valid");
        assert_eq!(s.to_inputs(), [2e6, 0.0, 1.1, 0.0, 30.0, 0.01]);
        let e = Soil::from_inputs(&[2e6, 0.0, 1.1, 0.0, 30.0, 0.0], 1).expect_err("K = 0");
        match e {
            SimError::InvalidInput { index, name, .. } => {
                assert_eq!(index, 6);
                assert_eq!(name, "janosi_k");
            }
            other => panic!("{other:?}"),
        }
        let e = Soil::from_inputs(&[f64::NAN, 0.0, 1.1, 0.0, 30.0, 0.01], 1).expect_err("NaN");
        assert!(e.to_string().contains("k_phi"), "{e}");
        let e = Soil::from_inputs(&[1.0, 1.0, 1.1, 0.0, 95.0, 0.01], 1).expect_err("phi");
        assert!(e.to_string().contains("friction_angle"), "{e}");
    }
}
