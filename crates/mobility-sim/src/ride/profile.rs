//! A target speed along a path that keeps a pure-pursuit driver's lateral acceleration
//! within a limit ([`cornering_profile`]): how a driver takes a planned polyline, slowing
//! for its corners, instead of full throttle through them.
//!
//! At a vertex where the path turns by `theta`, the pure pursuit of [`PurePursuit`] (target
//! point `l = max(l_min, g v)` ahead) rounds the corner into an arc whose chord from the
//! point `l` before the vertex to the point `l` after it subtends `theta`, so its radius is
//! about `R = l / (2 sin(theta / 2))` and the lateral acceleration `v^2 / R`. The corner
//! speed is the largest `v` with `v^2 2 sin(theta / 2) <= a_lat max(l_min, g v)`:
//!
//! - `v = a_lat g / (2 sin(theta / 2))` when that is at least `l_min / g` (the lookahead
//!   grows with the speed, so the arc does);
//! - otherwise `v = sqrt(a_lat l_min / (2 sin(theta / 2)))`.
//!
//! It holds from `l` before the vertex (where the pursuit starts turning) to `2 l` after it
//! (the pursuit overshoots and settles back onto the next segment), the profile is capped at
//! the top speed elsewhere, and a backward pass bounds the deceleration into each corner by
//! the braking limit (`v_k^2 <= v_{k+1}^2 + 2 a_b ds`). Track it with
//! [`super::Drive::SpeedProfile`] and a stiff gain (`kp = 4 /s`: a PI lags a falling target
//! by about `a_b / kp`). Tested on level ground: through a right angle and a 45 deg bend the
//! ride's largest lateral acceleration is within 20 % of the limit, full throttle 7-19 times
//! it (`a_cornering_profile_keeps_the_lateral_acceleration_near_its_limit`).

use super::path::{Path, PurePursuit};
use crate::error::{Result, SimError};

/// The limits of [`cornering_profile`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorneringLimit {
    /// Largest lateral acceleration (m/s^2). Default 3 (0.3 g: an off-road driver, well
    /// below the HMMWV's static rollover threshold).
    pub lateral: f64,
    /// Largest deceleration into a corner (m/s^2). Default 2.5.
    pub braking: f64,
    /// Speed away from corners (m/s). Default 20 (about the full-throttle speed the HMMWV
    /// reaches on the Ch. 5 map).
    pub top: f64,
    /// Spacing of the profile's points (m). Default 1.
    pub ds: f64,
}

impl Default for CorneringLimit {
    fn default() -> Self {
        CorneringLimit {
            lateral: 3.0,
            braking: 2.5,
            top: 20.0,
            ds: 1.0,
        }
    }
}

impl CorneringLimit {
    fn check(&self) -> Result<()> {
        for (field, v) in [
            ("lateral", self.lateral),
            ("braking", self.braking),
            ("top", self.top),
            ("ds", self.ds),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SimError::InvalidRide {
                    field: format!("cornering.{field}"),
                    value: v.to_string(),
                    reason: "must be positive and finite".into(),
                });
            }
        }
        Ok(())
    }

    /// The corner speed for a turn of `chord = 2 sin(theta / 2)` (module docs).
    pub fn corner_speed(&self, chord: f64, pursuit: &PurePursuit) -> f64 {
        if chord <= 1e-12 {
            return self.top;
        }
        let (lmin, g) = (pursuit.lookahead_min, pursuit.lookahead_gain);
        let grown = self.lateral * g / chord;
        let v = if g > 0.0 && grown >= lmin / g {
            grown
        } else {
            (self.lateral * lmin / chord).sqrt()
        };
        v.min(self.top)
    }
}

/// The `(arc length, target speed)` points of a path (module docs).
pub fn cornering_profile(
    path: &Path,
    pursuit: &PurePursuit,
    limit: &CorneringLimit,
) -> Result<Vec<(f64, f64)>> {
    limit.check()?;
    pursuit.check()?;
    let len = path.length();
    let n = (len / limit.ds).ceil().max(1.0) as usize;
    let s: Vec<f64> = (0..=n).map(|k| (k as f64 * limit.ds).min(len)).collect();
    let mut v = vec![limit.top; s.len()];
    let pts = path.points();
    let mut at = 0.0;
    for w in pts.windows(3) {
        let d = |a: [f64; 2], b: [f64; 2]| {
            let l = (b[0] - a[0]).hypot(b[1] - a[1]);
            ([(b[0] - a[0]) / l, (b[1] - a[1]) / l], l)
        };
        let ((din, lin), (dout, _)) = (d(w[0], w[1]), d(w[1], w[2]));
        at += lin;
        let chord = (dout[0] - din[0]).hypot(dout[1] - din[1]);
        let vc = limit.corner_speed(chord, pursuit);
        let l = pursuit.lookahead_min.max(pursuit.lookahead_gain * vc);
        for (k, &sk) in s.iter().enumerate() {
            if sk >= at - l && sk <= at + 2.0 * l {
                v[k] = v[k].min(vc);
            }
        }
    }
    for k in (0..s.len() - 1).rev() {
        let ds = s[k + 1] - s[k];
        v[k] = v[k].min((v[k + 1] * v[k + 1] + 2.0 * limit.braking * ds).sqrt());
    }
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(s.len());
    for (sk, vk) in s.into_iter().zip(v) {
        if out.last().is_none_or(|&(p, _)| sk > p) {
            out.push((sk, vk));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_speeds_follow_the_two_regimes() {
        let pp = PurePursuit::default();
        let lim = CorneringLimit::default();
        // 90 deg: chord sqrt(2); grown = 3 * 0.5 / 1.414 = 1.06 < 4 / 0.5 = 8, so the
        // minimum lookahead rules: sqrt(3 * 4 / 1.414) = 2.913 m/s.
        let v = lim.corner_speed(2f64.sqrt(), &pp);
        assert!((v - (12.0 / 2f64.sqrt()).sqrt()).abs() < 1e-12, "{v}");
        // A slight bend: chord 0.05 gives 30 m/s > 8 and is capped at the top speed.
        assert_eq!(lim.corner_speed(0.05, &pp), 20.0);
        let fast = CorneringLimit { top: 100.0, ..lim };
        assert!((fast.corner_speed(0.05, &pp) - 30.0).abs() < 1e-12);
        // A straight line keeps the top speed.
        let line = Path::new(&[[0.0, 0.0], [50.0, 0.0], [100.0, 0.0]]).expect("path");
        let p = cornering_profile(&line, &pp, &lim).expect("profile");
        assert_eq!(p.len(), 101);
        assert!(p.iter().all(|&(_, v)| v == 20.0));
        assert!(
            cornering_profile(
                &line,
                &pp,
                &CorneringLimit {
                    lateral: 0.0,
                    ..lim
                }
            )
            .is_err()
        );
    }

    #[test]
    fn braking_into_a_corner_is_bounded() {
        let pp = PurePursuit::default();
        let lim = CorneringLimit::default();
        let path = Path::new(&[[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]]).expect("path");
        let p = cornering_profile(&path, &pp, &lim).expect("profile");
        let vc = lim.corner_speed(2f64.sqrt(), &pp);
        let at = |s: f64| p.iter().find(|q| q.0 >= s).map(|q| q.1).expect("point");
        assert_eq!(at(100.0), vc);
        assert_eq!(at(97.0), vc);
        assert_eq!(at(107.0), vc);
        // 20 m before the held arc: sqrt(vc^2 + 2 * 2.5 * 20).
        let want = (vc * vc + 100.0f64).sqrt();
        assert!((at(76.0) - want).abs() < 1e-9, "{} vs {want}", at(76.0));
        for w in p.windows(2) {
            let dv2 = w[0].1 * w[0].1 - w[1].1 * w[1].1;
            assert!(dv2 <= 2.0 * 2.5 * (w[1].0 - w[0].0) + 1e-9);
        }
    }
}
