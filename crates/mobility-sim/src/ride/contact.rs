//! Tyre-ground contact geometry of the ride model: the effective ground height a tyre sees.
//!
//! ## Rigid-circle envelope ([`TyreContact::Envelope`], the default)
//!
//! A tyre does not follow the terrain at one point: it bridges a hole narrower than its
//! contact and rolls up onto a bump before its centre reaches it. The effective ground
//! height under a wheel of unloaded radius `r` centred over the horizontal position `p`,
//! heading `u` (unit vector), is the lowest height at which the rigid circle clears the
//! terrain profile `z(s) = z(p + s u)` along the heading, less `r`:
//!
//! ```text
//! h_e(p) = max_{|s| <= r} [ z(p + s u) + sqrt(r^2 - s^2) ] - r
//! ```
//!
//! so `h_e >= z(p)` always (the point `s = 0` is a candidate) and `h_e = z` on level ground.
//! On a plane of slope `m` the circle touches at `s* = r m / sqrt(1 + m^2)` and
//! `h_e = z(p) + r (sqrt(1 + m^2) - 1)`: the wheel centre stands `r / cos(a)` above the
//! ground along the vertical. The radial tyre spring of
//! the [`super::vertical`] model then deflects against `h_e` instead of `z(p)`.
//!
//! The profile is taken from the [`Grid`]'s bilinear surface at the points where the line
//! `p + s u` crosses the grid's node rows and columns (cell centres, spacing `cellsize`),
//! at `s = 0`, at the footprint ends `s = +-r`, and at the midpoint of every interval
//! between those points, so vertices lie at most `cellsize / sqrt(2)` apart (bilinear height
//! along an oblique line is quadratic between crossings, and the midpoints cut the chord
//! error of that quadratic to a quarter; along a grid row or column, or on a plane, the
//! profile is piecewise linear and this polyline is exact). The envelope of the
//! polyline `(s_k, z_k)` is exact: the maximum of the concave function
//! `z(s) + sqrt(r^2 - s^2)` over each segment lies either at a vertex,
//!
//! ```text
//! candidate_k = z_k + sqrt(r^2 - s_k^2) - r,
//! ```
//!
//! or at the tangency point `s* = r m / sqrt(1 + m^2)` of a segment of slope `m` when
//! `s*` lies inside that segment,
//!
//! ```text
//! candidate = z_line(0) + r (sqrt(1 + m^2) - 1),   z_line(0) = z_a - m s_a.
//! ```
//!
//! The footprint is the full circle `|s| <= r` along the heading (1-D: the tyre's width is
//! not enveloped). Footprint points off the map are left out; the wheel centre itself must
//! lie on the map ([`crate::SimError::OffMap`] otherwise).
//!
//! Closed forms (tested in `tests/ride_contact.rs`): a step of height `h` a distance `d`
//! ahead of the centre gives `h_e = max(0, h - (r - sqrt(r^2 - d^2)))` for `d < r`; a convex
//! corner of height `H` reached over a face of slope `m = tan(a)` gives
//! `H - (r - sqrt(r^2 - d^2))` for `d <= r sin(a)` and `H - m d + r (sec(a) - 1)` beyond,
//! floored at the base level.
//!
//! Limits: a rigid circle, so `h_e` has slope jumps where the contact passes from one
//! crest to the next (a real carcass rounds them off, as a tandem-cam or a radial-spring
//! footprint would); the tyre damper sees the backward difference of `h_e`.
//!
//! ## Point contact ([`TyreContact::Point`])
//!
//! `h = z(p)`, the bilinear height under the wheel centre (the original model; it feeds
//! every short-wavelength bump straight into the tyre spring).

use terrain_field::Grid;

/// How the ride model finds the ground height under each tyre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TyreContact {
    /// Rigid-circle envelope of the terrain along the wheel's heading (module docs).
    #[default]
    Envelope,
    /// Bilinear terrain height under the wheel centre.
    Point,
}

impl TyreContact {
    /// Parses `envelope` or `point` (case-insensitive).
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "envelope" => Some(TyreContact::Envelope),
            "point" => Some(TyreContact::Point),
            _ => None,
        }
    }
}

/// Exact rigid-circle envelope of a polyline profile (module docs): `profile` holds
/// `(s, z)` vertices with non-decreasing `s` relative to the wheel centre; vertices with
/// `|s| > r` are ignored and segments are clipped to `|s| <= r`. Returns the effective ground
/// height `h_e` (same datum as `z`), or `None` if no vertex lies within the footprint.
pub fn envelope_of_profile(profile: &[(f64, f64)], r: f64) -> Option<f64> {
    let mut best: Option<f64> = None;
    let mut take = |v: f64| {
        if v.is_finite() {
            best = Some(best.map_or(v, |b: f64| b.max(v)));
        }
    };
    for &(s, z) in profile {
        if s.abs() <= r {
            take(z + (r * r - s * s).max(0.0).sqrt() - r);
        }
    }
    for w in profile.windows(2) {
        let ((sa, za), (sb, zb)) = (w[0], w[1]);
        let ds = sb - sa;
        if !(ds > 0.0) {
            continue;
        }
        let m = (zb - za) / ds;
        let q = (1.0 + m * m).sqrt();
        let st = r * m / q;
        if st >= sa.max(-r) && st <= sb.min(r) {
            take(za - m * sa + r * (q - 1.0));
        }
    }
    best
}

/// Reusable buffers and the envelope of a [`Grid`]'s bilinear surface along a heading.
#[derive(Debug, Clone, Default)]
pub struct Envelope {
    stations: Vec<f64>,
    profile: Vec<(f64, f64)>,
}

impl Envelope {
    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Effective ground height under a wheel of radius `r` centred over `(x, y)` with
    /// heading `(cos, sin) = (u[0], u[1])` (unit vector), per the module docs. `None` when
    /// the wheel centre is off the map (or on NODATA).
    pub fn height(&mut self, grid: &Grid<f64>, x: f64, y: f64, u: [f64; 2], r: f64) -> Option<f64> {
        let z0 = grid.sample_bilinear(x, y)?;
        if !(r > 0.0) {
            return Some(z0);
        }
        let geo = grid.geo();
        let cs = geo.cellsize;
        self.stations.clear();
        self.stations.extend([-r, 0.0, r]);
        // Crossings of the node columns x = xll + (i + 1/2) cs and rows y = yll + (j + 1/2) cs.
        for (p, o, du) in [(x, geo.xll, u[0]), (y, geo.yll, u[1])] {
            if du.abs() < 1e-12 {
                continue;
            }
            let (a, b) = (p - r * du.abs(), p + r * du.abs());
            let first = ((a - o) / cs - 0.5).ceil() as i64;
            let last = ((b - o) / cs - 0.5).floor() as i64;
            for i in first..=last {
                let s = (o + (i as f64 + 0.5) * cs - p) / du;
                if s.abs() < r {
                    self.stations.push(s);
                }
            }
        }
        self.stations.sort_by(f64::total_cmp);
        self.stations.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * r);
        self.profile.clear();
        let mut prev: Option<f64> = None;
        for k in 0..self.stations.len() {
            let s = self.stations[k];
            if let Some(sp) = prev {
                let mid = 0.5 * (sp + s);
                self.push(grid, x, y, u, mid, z0);
            }
            self.push(grid, x, y, u, s, z0);
            prev = Some(s);
        }
        Some(envelope_of_profile(&self.profile, r).unwrap_or(z0).max(z0))
    }

    fn push(&mut self, grid: &Grid<f64>, x: f64, y: f64, u: [f64; 2], s: f64, z0: f64) {
        let z = if s == 0.0 {
            Some(z0)
        } else {
            grid.sample_bilinear(x + s * u[0], y + s * u[1])
        };
        match z {
            Some(z) => self.profile.push((s, z)),
            // An off-map point breaks the polyline: a NaN vertex makes both neighbouring
            // segments fail the tangency test and is skipped as a vertex.
            None => self.profile.push((s, f64::NAN)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plane_gives_the_tangent_circle() {
        let (r, m) = (0.5, 0.3);
        let prof: Vec<(f64, f64)> = (-10..=10)
            .map(|k| (0.05 * k as f64, m * 0.05 * k as f64))
            .collect();
        let h = envelope_of_profile(&prof, r).unwrap_or(f64::NAN);
        assert!((h - r * ((1.0 + m * m).sqrt() - 1.0)).abs() < 1e-12);
        assert_eq!(TyreContact::parse("Point"), Some(TyreContact::Point));
        assert_eq!(TyreContact::parse("x"), None);
    }
}
