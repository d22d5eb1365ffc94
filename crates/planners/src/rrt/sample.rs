//! Samples for RRT*: the goal with probability `goal_bias`, otherwise a free point drawn
//! uniformly from the bounds or, once a path is known and `informed` is set, from the part of
//! the bounds inside the informed ellipse (Gammell et al. 2014).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::workspace::Workspace;

/// Draws per iteration before the iteration is given up.
pub(crate) const ATTEMPTS: usize = 1000;

/// The prolate ellipse `{x : |x - s| + |x - g| <= c}`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ellipse {
    centre: [f64; 2],
    /// Unit vector from the start to the goal (x axis if they coincide).
    axis: [f64; 2],
    /// Semi-axes along and across `axis`.
    a: f64,
    b: f64,
    foci: [[f64; 2]; 2],
    c: f64,
}

impl Ellipse {
    /// The ellipse with foci `s`, `g` and transverse diameter `c` (at least `|g - s|`).
    pub(crate) fn new(s: [f64; 2], g: [f64; 2], c: f64) -> Self {
        let d = [g[0] - s[0], g[1] - s[1]];
        let cmin = d[0].hypot(d[1]);
        let axis = if cmin > 0.0 {
            [d[0] / cmin, d[1] / cmin]
        } else {
            [1.0, 0.0]
        };
        let c = c.max(cmin);
        Ellipse {
            centre: [0.5 * (s[0] + g[0]), 0.5 * (s[1] + g[1])],
            axis,
            a: 0.5 * c,
            b: 0.5 * (c * c - cmin * cmin).max(0.0).sqrt(),
            foci: [s, g],
            c,
        }
    }

    pub(crate) fn area(&self) -> f64 {
        std::f64::consts::PI * self.a * self.b
    }

    pub(crate) fn contains(&self, p: [f64; 2]) -> bool {
        let [s, g] = self.foci;
        (p[0] - s[0]).hypot(p[1] - s[1]) + (p[0] - g[0]).hypot(p[1] - g[1]) <= self.c
    }

    /// A uniform point of the ellipse: a uniform point of the unit disc, stretched and
    /// rotated.
    pub(crate) fn draw(&self, rng: &mut ChaCha8Rng) -> [f64; 2] {
        let rho = rng.random::<f64>().sqrt();
        let th = std::f64::consts::TAU * rng.random::<f64>();
        let (u, v) = (self.a * rho * th.cos(), self.b * rho * th.sin());
        let [ex, ey] = self.axis;
        [
            self.centre[0] + ex * u - ey * v,
            self.centre[1] + ey * u + ex * v,
        ]
    }
}

/// The sampler of one run.
pub(crate) struct Sampler {
    rng: ChaCha8Rng,
    bounds: [f64; 4],
    start: [f64; 2],
    goal: [f64; 2],
    goal_bias: f64,
    informed: bool,
    /// Added to the best cost for the ellipse (a goal region of this radius).
    goal_radius: f64,
    /// Samples that were not free (or outside the informed set).
    pub(crate) rejected: usize,
}

impl Sampler {
    pub(crate) fn new(
        seed: u64,
        bounds: [f64; 4],
        start: [f64; 2],
        goal: [f64; 2],
        opts: &super::RrtOptions,
    ) -> Self {
        Sampler {
            rng: ChaCha8Rng::seed_from_u64(seed),
            bounds,
            start,
            goal,
            goal_bias: opts.goal_bias,
            informed: opts.informed,
            goal_radius: opts.goal_radius,
            rejected: 0,
        }
    }

    fn uniform(&mut self) -> [f64; 2] {
        let [x0, y0, x1, y1] = self.bounds;
        [
            x0 + (x1 - x0) * self.rng.random::<f64>(),
            y0 + (y1 - y0) * self.rng.random::<f64>(),
        ]
    }

    /// The next sample, `None` when [`ATTEMPTS`] draws found no free point. `best` is the
    /// cost of the best path so far (`INFINITY` if none).
    pub(crate) fn next<W: Workspace + ?Sized>(&mut self, ws: &W, best: f64) -> Option<[f64; 2]> {
        if self.goal_bias > 0.0 && self.rng.random::<f64>() < self.goal_bias {
            return Some(self.goal);
        }
        let ellipse = (self.informed && best.is_finite())
            .then(|| Ellipse::new(self.start, self.goal, best + self.goal_radius));
        let [x0, y0, x1, y1] = self.bounds;
        let box_area = (x1 - x0) * (y1 - y0);
        for _ in 0..ATTEMPTS {
            let p = match ellipse {
                // Uniform on ellipse ∩ bounds: draw from the smaller of the two and reject
                // what falls outside the other.
                Some(e) if e.area() < box_area => {
                    let p = e.draw(&mut self.rng);
                    if !(p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1) {
                        self.rejected += 1;
                        continue;
                    }
                    p
                }
                Some(e) => {
                    let p = self.uniform();
                    if !e.contains(p) {
                        self.rejected += 1;
                        continue;
                    }
                    p
                }
                None => self.uniform(),
            };
            if ws.point_free(p) {
                return Some(p);
            }
            self.rejected += 1;
        }
        None
    }
}
