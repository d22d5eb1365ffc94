//! Multi-pass in the time domain: the rear wheels reach, one wheelbase after the front
//! wheels, the soil the front wheels left ([`SpeedProblem::with_front_rut`] for the steady
//! state). The front wheels' rut is recorded against the distance travelled, every
//! [`RECORD_EVERY`] metres, and the rear wheel model is rebuilt when the rear axle reaches
//! the next record; before the vehicle has moved a wheelbase the rear runs on fresh soil.

use std::collections::VecDeque;
use std::sync::Arc;

use super::SpeedProblem;
use crate::terramechanics::scm::{Rut, Strip};
use crate::terramechanics::wheel::{WheelSoil, WheelState};

/// Distance (m) between two recorded front ruts.
pub(super) const RECORD_EVERY: f64 = 0.02;

/// The ruts between the axles and the rear wheel model they give.
#[derive(Debug, Clone)]
pub(super) struct RutTrack {
    /// Overlap width of each rear tyre with the front tyre's path (0: no multi-pass).
    overlap: f64,
    /// Distance travelled by the vehicle (m).
    x: f64,
    /// Recorded front ruts `(x at the front axle, rut)`, oldest first; `None` where the
    /// front left no rut state (lifted, flexible or blended contact): fresh soil for the rear.
    ruts: VecDeque<(f64, Option<Rut>)>,
    /// Where the next record is due.
    next: f64,
    /// The rear wheel model for the rut under the rear axle (`None`: fresh soil).
    rear: Option<Arc<WheelSoil>>,
}

impl RutTrack {
    /// No ruts yet; multi-pass only when the vehicle has it on and the tyres overlap.
    pub(super) fn new(p: &SpeedProblem) -> RutTrack {
        let overlap = if p.vehicle.multipass {
            p.vehicle.rut_overlap().min(p.wheels[1].rigid().width())
        } else {
            0.0
        };
        RutTrack {
            overlap,
            x: 0.0,
            ruts: VecDeque::new(),
            next: 0.0,
            rear: None,
        }
    }

    /// The rear wheel model now.
    pub(super) fn rear(&self) -> Option<Arc<WheelSoil>> {
        self.rear.clone()
    }

    /// The vehicle moved by `dx` with the front wheels in state `front` (`None`: lifted or
    /// no state): records the front rut when due and updates the rear model when the rear
    /// axle reaches a recorded rut.
    pub(super) fn advance(&mut self, p: &SpeedProblem, front: Option<&WheelState>, dx: f64) {
        if !(self.overlap > 0.0) {
            return;
        }
        if self.x >= self.next {
            let rut = front.and_then(|f| p.wheels[0].rut_left(f));
            self.ruts.push_back((self.x, rut));
            self.next = self.x + RECORD_EVERY;
        }
        self.x += dx.max(0.0);
        let rear_at = self.x - p.vehicle.wheelbase;
        let mut reached = None;
        while let Some(&(xr, rut)) = self.ruts.front() {
            if xr > rear_at {
                break;
            }
            reached = Some(rut);
            self.ruts.pop_front();
        }
        if let Some(rut) = reached {
            self.rear = rut.map(|rut| {
                Arc::new(p.wheels[1].with_strips(&[Strip {
                    width: self.overlap,
                    rut,
                }]))
            });
        }
    }
}
