//! The analytic mobility model of the Ch. 3 case study (Eq. 3.42).

use crate::error::{ReliabilityError, Result};
use crate::smr::model::SpeedModel;

/// Eq. 3.42: `V = exp(0.013 Y2^2 + 0.8 cos(pi (0.5 Y1 - 1.5 Y3) / 180) + sin(pi Y4 / 45))
/// + Y3 Y4 - 0.207` with `Y1` the slope (deg), `Y2` the cohesive strength, `Y3` the friction
/// coefficient and `Y4` the bulk density (Table 3.1's parameters, in its order).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Eq342;

impl Eq342 {
    /// The speed at `y = [Y1, Y2, Y3, Y4]`.
    pub fn speed(y: &[f64; 4]) -> f64 {
        use std::f64::consts::PI;
        let [y1, y2, y3, y4] = *y;
        (0.013 * y2 * y2
            + 0.8 * (PI * (0.5 * y1 - 1.5 * y3) / 180.0).cos()
            + (PI * y4 / 45.0).sin())
        .exp()
            + y3 * y4
            - 0.207
    }
}

impl SpeedModel for Eq342 {
    fn dim(&self) -> usize {
        4
    }

    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()> {
        if x.len() != 4 * mean.len() {
            return Err(ReliabilityError::DimensionMismatch {
                what: "Eq. 3.42 rows (4 inputs each)",
                expected: 4 * mean.len(),
                got: x.len(),
            });
        }
        for (m, row) in mean.iter_mut().zip(x.chunks_exact(4)) {
            *m = Eq342::speed(&[row[0], row[1], row[2], row[3]]);
        }
        if let Some(s) = std {
            s.fill(0.0);
        }
        Ok(())
    }
}
