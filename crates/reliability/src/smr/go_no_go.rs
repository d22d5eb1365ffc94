//! GO/NO-GO maps (Eqs. 4.15-4.16, 5.34-5.35, Fig. 4.18): an SMR map thresholded at a
//! reliability target.

use terrain_field::Grid;

use crate::error::{ReliabilityError, Result};

/// Cell values of a GO/NO-GO map.
pub const GO: u8 = 1;
/// See [`GO`].
pub const NO_GO: u8 = 0;
/// A cell without data in a GO/NO-GO map.
pub const NO_DATA: u8 = 255;

/// The GO/NO-GO map at reliability target `r_t` (Eqs. 4.15-4.16, 5.34-5.35): [`GO`] where
/// `SMR >= r_t`, [`NO_GO`] where below, [`NO_DATA`] where the SMR map has none.
pub fn go_no_go(smr: &Grid<f64>, r_t: f64) -> Result<Grid<u8>> {
    if !(0.0..=1.0).contains(&r_t) {
        return Err(ReliabilityError::invalid("r_t", r_t, "must be in [0, 1]"));
    }
    Ok(smr.map(|&v| {
        if smr.is_nodata(v) || v.is_nan() {
            NO_DATA
        } else if v >= r_t {
            GO
        } else {
            NO_GO
        }
    }))
}
