//! The Wong-Reece rigid wheel (Wong & Reece 1967, J. Terramechanics 4(1) 81-98;
//! PHYSICS-NOTES §3): normal and shear stress over the contact arc as a function of slip,
//! integrated to vertical load, thrust, motion resistance, drawbar pull and driving torque,
//! with the entry angle `theta1` (hence the sinkage) found from vertical equilibrium.
//!
//! Angles are measured from the downward vertical through the axle, positive forward;
//! contact runs from the rear angle `theta2 = 0` to the entry angle `theta1`.
//!
//! * front region `theta_m <= theta <= theta1`: `sigma = k r^n (cos theta - cos theta1)^n`;
//! * rear region `0 <= theta < theta_m`: `sigma = k r^n [cos(theta1 - theta (theta1 -
//!   theta_m)/theta_m) - cos theta1]^n`;
//! * `theta_m = (c1 + c2 i) theta1`;
//! * shear displacement `j = r[(theta1 - theta) - (1 - i)(sin theta1 - sin theta)]`;
//! * Janosi-Hanamoto shear `tau = (c + sigma tan phi)(1 - exp(-j/K))`;
//! * `W = r b int(sigma cos + tau sin)`, `H = r b int tau cos`, `R = r b int sigma sin`,
//!   `DP = H - R`, `T = r^2 b int tau` (all over `d theta`).
//!
//! Quadrature: each region is mapped by `theta = theta1 - (theta1 - theta_m) s^2` (front) or
//! `theta = theta_m s^2` (rear) so that the `(theta1 - theta)^n`, `theta^n` end behaviour
//! becomes smooth in `s`, then integrated with a fixed Gauss-Legendre rule. Under this
//! mapping the rear region's normal stress at node `s` equals the front region's at the same
//! node, so one power per node pair suffices.

use crate::numeric::GaussLegendre;
use crate::numeric::fastmath as fm;
use crate::soil::Soil;
use crate::terramechanics::bekker;

/// Tuning of the Wong-Reece model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WongReeceOptions {
    /// `c1` of `theta_m = (c1 + c2 i) theta1` (Wong & Reece; 0.43 as used in
    /// melanz/wheel-soil, PHYSICS-NOTES §3).
    pub c1: f64,
    /// `c2` of `theta_m = (c1 + c2 i) theta1` (0.32, same source).
    pub c2: f64,
    /// Gauss-Legendre points per contact region (front and rear each).
    pub nodes: usize,
}

impl Default for WongReeceOptions {
    /// `c1 = 0.43`, `c2 = 0.32`, 10 nodes per region (relative quadrature error below
    /// 1e-4 for `n >= 0.5`, see the tests).
    fn default() -> Self {
        WongReeceOptions {
            c1: 0.43,
            c2: 0.32,
            nodes: 10,
        }
    }
}

/// Contact integrals of a rigid wheel at one entry angle and slip, in N and N m.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactIntegrals {
    /// Vertical load carried, `W` (N).
    pub load: f64,
    /// Gross thrust from shear, `H = r b int tau cos(theta)` (N).
    pub thrust: f64,
    /// Motion resistance from normal stress (compaction), `R = r b int sigma sin(theta)` (N).
    pub resistance: f64,
    /// Drawbar pull `DP = H - R` (N).
    pub drawbar_pull: f64,
    /// Driving torque the soil resists, `T = r^2 b int tau` (N m).
    pub torque: f64,
    /// Largest normal stress, at `theta_m` (Pa).
    pub peak_pressure: f64,
}

/// Partial derivatives of `[W, H, R, T]` of [`ContactIntegrals`] (load, thrust,
/// resistance, torque; drawbar pull is `H - R`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactGradient {
    /// With respect to the entry angle `theta1` (per rad).
    pub d_theta1: [f64; 4],
    /// With respect to the slip `i`.
    pub d_slip: [f64; 4],
}

/// A rigid wheel of radius `r` and width `b` on one soil.
#[derive(Debug, Clone)]
pub struct WongReece {
    radius: f64,
    width: f64,
    k_rn: f64,
    n: f64,
    cohesion: f64,
    tan_phi: f64,
    inv_k: f64,
    c1: f64,
    c2: f64,
    theta_cap: f64,
    s: &'static [f64],
    w: &'static [f64],
    soil: Soil,
}

/// Outcome of the vertical-equilibrium solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sinkage {
    /// Equilibrium found at entry angle `theta1` (rad), sinkage `r (1 - cos theta1)`.
    Equilibrium {
        /// Entry angle (rad).
        theta1: f64,
        /// Sinkage `z0` (m).
        sinkage: f64,
        /// Integrals at the solution.
        integrals: ContactIntegrals,
    },
    /// Even the deepest admissible sinkage (the cap) cannot carry the load: the wheel (or
    /// the belly) bottoms out and the vehicle is immobile.
    Bottomed {
        /// Largest load the wheel carries at the cap (N).
        max_load: f64,
    },
}

impl WongReece {
    /// A wheel of `radius` and `width` (m) on `soil`, with sinkage capped at `max_sinkage`
    /// (m, clamped to `(0, radius]`; deeper means bottoming out).
    pub fn new(
        radius: f64,
        width: f64,
        soil: &Soil,
        max_sinkage: f64,
        opt: WongReeceOptions,
    ) -> Self {
        let k = soil.modulus(width);
        let zcap = max_sinkage.clamp(1e-9 * radius, radius);
        let theta_cap = (1.0 - zcap / radius).clamp(-1.0, 1.0).acos();
        let gl = GaussLegendre::cached(opt.nodes.max(2));
        WongReece {
            radius,
            width,
            k_rn: k * radius.powf(soil.n),
            n: soil.n,
            cohesion: soil.cohesion,
            tan_phi: soil.tan_phi(),
            inv_k: 1.0 / soil.janosi_k,
            c1: opt.c1,
            c2: opt.c2,
            theta_cap,
            s: gl.nodes(),
            w: gl.weights(),
            soil: soil.clone(),
        }
    }

    /// Wheel radius (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Wheel width (m).
    pub fn width(&self) -> f64 {
        self.width
    }

    /// The soil.
    pub fn soil(&self) -> &Soil {
        &self.soil
    }

    /// Largest admissible entry angle (rad), set by the sinkage cap.
    pub fn theta_cap(&self) -> f64 {
        self.theta_cap
    }

    /// `theta_m` for entry angle `theta1` and slip `i` (driving slip clamped to `[0, 1]`).
    pub fn theta_m(&self, theta1: f64, slip: f64) -> f64 {
        (self.c1 + self.c2 * slip.clamp(0.0, 1.0)).clamp(0.0, 1.0) * theta1
    }

    /// Shear stress for normal stress `sigma` and signed shear displacement `j`.
    #[inline]
    fn shear(&self, sigma: f64, j: f64) -> f64 {
        let strength = self.cohesion + sigma * self.tan_phi;
        if j >= 0.0 {
            strength * (-(-j * self.inv_k).exp_m1())
        } else {
            -strength * (-(j * self.inv_k).exp_m1())
        }
    }

    /// Velocity ratio `q = V / (r omega)` for slip `i`: `1 - i` when driving (`i >= 0`),
    /// `1 / (1 + i)` when braking (`-1 < i < 0`, PHYSICS-NOTES §2).
    #[inline]
    pub fn velocity_ratio(slip: f64) -> f64 {
        if slip >= 0.0 {
            1.0 - slip.min(1.0)
        } else {
            1.0 / (1.0 + slip.max(-0.999))
        }
    }

    /// Normal and shear stress (Pa) at angle `theta` for entry angle `theta1` and slip `i`.
    pub fn stresses(&self, theta1: f64, slip: f64, theta: f64) -> (f64, f64) {
        if !(theta > 0.0 && theta < theta1) {
            return (0.0, 0.0);
        }
        let tm = self.theta_m(theta1, slip);
        // Angle whose front-region pressure the point carries.
        let psi = if theta >= tm || tm <= 0.0 {
            theta
        } else {
            theta1 - theta / tm * (theta1 - tm)
        };
        let half = 0.5 * (theta1 - psi);
        let gap = (2.0 * (theta1 - half).sin() * half.sin()).max(0.0);
        let sigma = self.k_rn * gap.powf(self.n);
        let q = Self::velocity_ratio(slip);
        let j = self.radius * ((theta1 - theta) - q * (theta1.sin() - theta.sin()));
        (sigma, self.shear(sigma, j))
    }

    /// Contact integrals at entry angle `theta1` (rad) and slip `i`.
    pub fn integrate(&self, theta1: f64, slip: f64) -> ContactIntegrals {
        self.eval::<false>(theta1, slip).0
    }

    /// Contact integrals and their partial derivatives with respect to `theta1` and `i`,
    /// differentiated analytically through the quadrature (so Newton solves need one call
    /// per iteration instead of three).
    pub fn integrate_with_gradient(
        &self,
        theta1: f64,
        slip: f64,
    ) -> (ContactIntegrals, ContactGradient) {
        self.eval::<true>(theta1, slip)
    }

    fn eval<const GRAD: bool>(
        &self,
        theta1: f64,
        slip: f64,
    ) -> (ContactIntegrals, ContactGradient) {
        let mut grad = ContactGradient::default();
        if !(theta1 > 0.0) {
            return (ContactIntegrals::default(), grad);
        }
        let theta1 = theta1.min(std::f64::consts::FRAC_PI_2);
        let a_raw = self.c1 + self.c2 * slip.clamp(0.0, 1.0);
        let a = a_raw.clamp(0.0, 1.0);
        // d a / d i: c2 inside the driving range, zero where clamped.
        let da_di = if (0.0..=1.0).contains(&slip) && a == a_raw {
            self.c2
        } else {
            0.0
        };
        let q = Self::velocity_ratio(slip);
        let dq_di = if slip >= 0.0 {
            if slip <= 1.0 { -1.0 } else { 0.0 }
        } else if slip > -0.999 {
            -1.0 / ((1.0 + slip) * (1.0 + slip))
        } else {
            0.0
        };
        let tm = a * theta1;
        let one_a = 1.0 - a;
        let r = self.radius;
        let n = self.n;
        let tanp = self.tan_phi;
        let (sn1, cs1) = (fm::sin(theta1), fm::cos(theta1));
        let mut acc = [0.0f64; 4]; // W, H, R, T
        let mut dth = [0.0f64; 4];
        let mut da = [0.0f64; 4];
        let mut dq = [0.0f64; 4];
        for (&s, &wq) in self.s.iter().zip(self.w) {
            let s2 = s * s;
            let h = 0.5 * one_a * theta1 * s2;
            let (sh, ch) = (fm::sin(h), fm::cos(h));
            // cos(theta_f) - cos(theta1) with theta_f = theta1 - 2h, free of cancellation.
            let g = (2.0 * sh * (sn1 * ch - cs1 * sh)).max(0.0);
            let (s2h, c2h) = (2.0 * sh * ch, 1.0 - 2.0 * sh * sh);
            let sf = sn1 * c2h - cs1 * s2h;
            let cf = cs1 * c2h + sn1 * s2h;
            let sigma = if g > 0.0 { self.k_rn * g.powf(n) } else { 0.0 };
            let strength = self.cohesion + sigma * tanp;
            // Front node.
            let jf = r * (2.0 * h - q * (sn1 - sf));
            let (ff, dff) = self.janosi(jf);
            let tau_f = strength * ff;
            let wt_f = wq * 2.0 * one_a * theta1 * s;
            let i_f = [sigma * cf + tau_f * sf, tau_f * cf, sigma * sf, tau_f];
            // Rear node.
            let th_r = tm * s2;
            let (sr, cr) = (fm::sin(th_r), fm::cos(th_r));
            let jr = r * ((theta1 - th_r) - q * (sn1 - sr));
            let (fr, dfr) = self.janosi(jr);
            let tau_r = strength * fr;
            let wt_r = wq * 2.0 * tm * s;
            let i_r = [sigma * cr + tau_r * sr, tau_r * cr, sigma * sr, tau_r];
            for k in 0..4 {
                acc[k] += wt_f * i_f[k] + wt_r * i_r[k];
            }
            if GRAD {
                // Partials of the half angle h and of g = cos(theta_f) - cos(theta1).
                let h_t = 0.5 * one_a * s2;
                let h_a = -0.5 * theta1 * s2;
                let g_t = 2.0 * sh * (cs1 * ch + sn1 * sh) + 2.0 * sf * h_t;
                let g_a = 2.0 * sf * h_a;
                let (sig_t, sig_a) = if g > 0.0 {
                    (n * sigma * g_t / g, n * sigma * g_a / g)
                } else {
                    (0.0, 0.0)
                };
                let (st_t, st_a) = (tanp * sig_t, tanp * sig_a);
                // Front node angle theta_f = theta1 - 2h.
                let (thf_t, thf_a) = (1.0 - 2.0 * h_t, -2.0 * h_a);
                let jf_t = r * (2.0 * h_t - q * (cs1 - cf * thf_t));
                let jf_a = r * (2.0 * h_a + q * cf * thf_a);
                let jf_q = -r * (sn1 - sf);
                let tf_t = st_t * ff + strength * dff * jf_t;
                let tf_a = st_a * ff + strength * dff * jf_a;
                let tf_q = strength * dff * jf_q;
                let (wf_t, wf_a) = (wt_f / theta1, -wq * 2.0 * theta1 * s);
                let df = |sx: f64, tx: f64, thx: f64| {
                    [
                        sx * cf - sigma * sf * thx + tx * sf + tau_f * cf * thx,
                        tx * cf - tau_f * sf * thx,
                        sx * sf + sigma * cf * thx,
                        tx,
                    ]
                };
                let ft = df(sig_t, tf_t, thf_t);
                let fa = df(sig_a, tf_a, thf_a);
                let fq = df(0.0, tf_q, 0.0);
                // Rear node angle theta_r = a theta1 s^2.
                let (thr_t, thr_a) = (a * s2, theta1 * s2);
                let jr_t = r * ((1.0 - thr_t) - q * (cs1 - cr * thr_t));
                let jr_a = r * (-thr_a + q * cr * thr_a);
                let jr_q = -r * (sn1 - sr);
                let tr_t = st_t * fr + strength * dfr * jr_t;
                let tr_a = st_a * fr + strength * dfr * jr_a;
                let tr_q = strength * dfr * jr_q;
                let (wr_t, wr_a) = (wt_r / theta1, wq * 2.0 * theta1 * s);
                let dr = |sx: f64, tx: f64, thx: f64| {
                    [
                        sx * cr - sigma * sr * thx + tx * sr + tau_r * cr * thx,
                        tx * cr - tau_r * sr * thx,
                        sx * sr + sigma * cr * thx,
                        tx,
                    ]
                };
                let rt = dr(sig_t, tr_t, thr_t);
                let ra = dr(sig_a, tr_a, thr_a);
                let rq = dr(0.0, tr_q, 0.0);
                for k in 0..4 {
                    dth[k] += wf_t * i_f[k] + wt_f * ft[k] + wr_t * i_r[k] + wt_r * rt[k];
                    da[k] += wf_a * i_f[k] + wt_f * fa[k] + wr_a * i_r[k] + wt_r * ra[k];
                    dq[k] += wt_f * fq[k] + wt_r * rq[k];
                }
            }
        }
        let rb = r * self.width;
        let scale = [rb, rb, rb, rb * r];
        let peak_h = 0.5 * one_a * theta1;
        let peak_gap =
            (2.0 * fm::sin(peak_h) * (sn1 * fm::cos(peak_h) - cs1 * fm::sin(peak_h))).max(0.0);
        let out = ContactIntegrals {
            load: scale[0] * acc[0],
            thrust: scale[1] * acc[1],
            resistance: scale[2] * acc[2],
            drawbar_pull: rb * (acc[1] - acc[2]),
            torque: scale[3] * acc[3],
            peak_pressure: self.k_rn * peak_gap.powf(n),
        };
        if GRAD {
            for k in 0..4 {
                grad.d_theta1[k] = scale[k] * dth[k];
                grad.d_slip[k] = scale[k] * (da[k] * da_di + dq[k] * dq_di);
            }
        }
        (out, grad)
    }

    /// Janosi-Hanamoto mobilisation `F(j) = sign(j) (1 - exp(-|j|/K))` and `dF/dj`.
    #[inline]
    fn janosi(&self, j: f64) -> (f64, f64) {
        let e = (-(j.abs()) * self.inv_k).exp();
        ((1.0 - e).copysign(j), e * self.inv_k)
    }

    /// Vertical load and compaction resistance of the front arc alone with no shear
    /// (Bekker's assumptions, PHYSICS-NOTES §4): `W = r b int_0^theta1 sigma cos`,
    /// `Rc = r b int_0^theta1 sigma sin` with the front-region pressure over the whole arc.
    /// Mathematically identical to the plate-pressure integral of
    /// [`bekker::plate_integral_load`]; the tests use that to check the quadrature.
    pub fn front_arc_no_shear(&self, theta1: f64) -> (f64, f64) {
        if !(theta1 > 0.0) {
            return (0.0, 0.0);
        }
        let (mut wv, mut rc) = (0.0, 0.0);
        for (&s, &wq) in self.s.iter().zip(self.w) {
            let half = 0.5 * theta1 * s * s;
            let gap = (2.0 * (theta1 - half).sin() * half.sin()).max(0.0);
            let sigma = self.k_rn * gap.powf(self.n);
            let (st, ct) = (theta1 - 2.0 * half).sin_cos();
            let wt = wq * 2.0 * theta1 * s;
            wv += wt * sigma * ct;
            rc += wt * sigma * st;
        }
        let rb = self.radius * self.width;
        (rb * wv, rb * rc)
    }

    /// Entry angle for sinkage `z` (m).
    pub fn theta_for_sinkage(&self, z: f64) -> f64 {
        (1.0 - (z / self.radius).clamp(0.0, 1.0)).acos()
    }

    /// Sinkage (m) for entry angle `theta1`.
    pub fn sinkage_for_theta(&self, theta1: f64) -> f64 {
        self.radius * (1.0 - theta1.cos())
    }

    /// A starting entry angle for load `fz`: Bekker's parabolic sinkage (all `n`).
    pub fn initial_theta(&self, fz: f64) -> f64 {
        parabolic_start(&self.soil, self.width, self.radius, self.theta_cap, fz)
    }

    /// Solves `W(theta1) = fz` at slip `i`: Newton steps on the analytic `dW/dtheta1`,
    /// safeguarded by a bracket that starts as `(0, theta_cap]` (since `W(0) = 0`) and is
    /// narrowed by every evaluation, with bisection whenever a Newton step leaves it. Starts
    /// from `guess` (the previous solution, when the caller caches one) or Bekker's
    /// parabolic sinkage. Converges to a load residual of `1e-9 fz`.
    pub fn solve(&self, fz: f64, slip: f64, guess: Option<f64>) -> Sinkage {
        self.solve_with_gradient(fz, slip, guess).0
    }

    /// As [`WongReece::solve`], also returning the gradient at the solution (zero when
    /// bottomed).
    pub fn solve_with_gradient(
        &self,
        fz: f64,
        slip: f64,
        guess: Option<f64>,
    ) -> (Sinkage, ContactGradient) {
        let start = match guess {
            Some(g) if g > 0.0 && g.is_finite() => g.min(self.theta_cap),
            _ => self.initial_theta(fz),
        };
        solve_vertical(fz, self.theta_cap, start, self.radius, |th| {
            self.integrate_with_gradient(th, slip)
        })
    }
}

/// A starting `theta1` for load `fz` on a rigid wheel of `width` and `radius`: Bekker's
/// parabolic sinkage ([`bekker::parabolic_sinkage`], all `n`), clamped to `(0, theta_cap]`.
/// Shared by the Wong-Reece and the SCM wheels.
pub fn parabolic_start(soil: &Soil, width: f64, radius: f64, theta_cap: f64, fz: f64) -> f64 {
    let z = bekker::parabolic_sinkage(soil, width, 2.0 * radius, fz);
    if z.is_finite() {
        (1.0 - (z / radius).clamp(0.0, 1.0))
            .acos()
            .clamp(1e-6, theta_cap)
    } else {
        theta_cap
    }
}

/// Solves `W(theta1) = fz` for a contact whose integrals and gradient at `theta1` are
/// `eval(theta1)`, with `W` increasing from `W(0) = 0` up to the cap `theta_cap`: Newton
/// steps on `dW/dtheta1`, safeguarded by a bracket that starts as `(0, theta_cap]` and is
/// narrowed by every evaluation, with bisection whenever a Newton step leaves it. Starts from
/// `start`; converges to a load residual of `1e-9 fz`. Shared by the Wong-Reece and the SCM
/// wheels.
pub fn solve_vertical(
    fz: f64,
    theta_cap: f64,
    start: f64,
    radius: f64,
    eval: impl Fn(f64) -> (ContactIntegrals, ContactGradient),
) -> (Sinkage, ContactGradient) {
    let sinkage_for_theta = |th: f64| radius * (1.0 - th.cos());
    if !(fz > 0.0) {
        let s = Sinkage::Equilibrium {
            theta1: 0.0,
            sinkage: 0.0,
            integrals: ContactIntegrals::default(),
        };
        return (s, ContactGradient::default());
    }
    let cap = theta_cap;
    let mut x = start.clamp(0.0, cap);
    let tol = 1e-9 * fz;
    let (mut lo, mut hi) = (0.0, f64::NAN);
    let mut cap_checked = false;
    for _ in 0..100 {
        let (c, g) = eval(x);
        let f = c.load - fz;
        let df = g.d_theta1[0];
        // A Newton step this small leaves a residual of order (step/x)^2 W: take it
        // to first order instead of evaluating again.
        if f.abs() > tol && df > 0.0 && (f / df).abs() <= 1e-5 * x && x - f / df <= cap {
            let dx = -f / df;
            let th = x + dx;
            let corrected = ContactIntegrals {
                load: fz,
                thrust: c.thrust + g.d_theta1[1] * dx,
                resistance: c.resistance + g.d_theta1[2] * dx,
                drawbar_pull: c.drawbar_pull + (g.d_theta1[1] - g.d_theta1[2]) * dx,
                torque: c.torque + g.d_theta1[3] * dx,
                peak_pressure: c.peak_pressure,
            };
            let s = Sinkage::Equilibrium {
                theta1: th,
                sinkage: sinkage_for_theta(th),
                integrals: corrected,
            };
            return (s, g);
        }
        if f.abs() <= tol || (hi - lo).abs() < 1e-15 {
            let s = Sinkage::Equilibrium {
                theta1: x,
                sinkage: sinkage_for_theta(x),
                integrals: c,
            };
            return (s, g);
        }
        if f < 0.0 {
            lo = x;
            if x >= cap {
                return (
                    Sinkage::Bottomed { max_load: c.load },
                    ContactGradient::default(),
                );
            }
        } else {
            hi = x;
        }
        let upper = if hi.is_nan() { cap } else { hi };
        let newton = x - f / df;
        x = if df > 0.0 && newton > lo && newton < upper {
            newton
        } else if hi.is_nan() {
            // No upper bound yet: try the cap once, then bisect towards it.
            if cap_checked {
                0.5 * (lo + cap)
            } else {
                cap_checked = true;
                cap
            }
        } else {
            0.5 * (lo + hi)
        };
    }
    let c = eval(x).0;
    (
        Sinkage::Equilibrium {
            theta1: x,
            sinkage: sinkage_for_theta(x),
            integrals: c,
        },
        ContactGradient::default(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::quadrature::adaptive_simpson;

    fn soil(k_phi: f64, k_c: f64, n: f64, c: f64, phi: f64, k: f64) -> Soil {
        Soil {
            name: "t".into(),
            k_phi,
            k_c,
            n,
            cohesion: c,
            friction_angle: phi,
            janosi_k: k,
            elastic_k: None,
            damping: None,
        }
    }

    /// Reference integrals by adaptive Simpson directly in `theta` on the published formulas.
    fn reference(wr: &WongReece, theta1: f64, slip: f64) -> ContactIntegrals {
        let rb = wr.radius * wr.width;
        let tm = wr.theta_m(theta1, slip);
        let f = |g: &dyn Fn(f64, f64, f64) -> f64| {
            let h = |th: f64| {
                let (s, t) = wr.stresses(theta1, slip, th);
                g(th, s, t)
            };
            adaptive_simpson(1e-15, tm, 1e-12, &h) + adaptive_simpson(tm, theta1, 1e-12, &h)
        };
        let load = rb * f(&|th, s, t| s * th.cos() + t * th.sin());
        let thrust = rb * f(&|th, _s, t| t * th.cos());
        let resistance = rb * f(&|th, s, _t| s * th.sin());
        let torque = rb * wr.radius * f(&|_th, _s, t| t);
        ContactIntegrals {
            load,
            thrust,
            resistance,
            drawbar_pull: thrust - resistance,
            torque,
            peak_pressure: 0.0,
        }
    }

    #[test]
    fn quadrature_matches_adaptive_reference() {
        for (sl, n) in [(0.0, 0.8), (0.2, 1.1), (0.6, 2.0), (1.0, 2.8), (-0.3, 0.5)] {
            let s = soil(2e6, 1e4, n, 500.0, 30.0, 0.01);
            let wr = WongReece::new(0.467, 0.254, &s, 0.467, WongReeceOptions::default());
            for theta1 in [0.05, 0.3, 0.8] {
                let a = wr.integrate(theta1, sl);
                let b = reference(&wr, theta1, sl);
                for (x, y, what) in [
                    (a.load, b.load, "W"),
                    (a.thrust, b.thrust, "H"),
                    (a.resistance, b.resistance, "R"),
                    (a.torque, b.torque, "T"),
                ] {
                    let scale = b.load.abs().max(1e-300);
                    let scale = if what == "T" {
                        scale * wr.radius
                    } else {
                        scale
                    };
                    assert!(
                        (x - y).abs() <= 1e-4 * scale,
                        "n={n} i={sl} th={theta1} {what}: {x} vs {y}"
                    );
                }
            }
        }
    }

    #[test]
    fn analytic_gradient_matches_finite_differences() {
        for (sl, n) in [(0.05, 0.8), (0.3, 1.3), (0.9, 2.2), (-0.2, 1.0)] {
            let s = soil(3e6, 2e4, n, 300.0, 28.0, 0.02);
            let wr = WongReece::new(0.467, 0.254, &s, 0.467, WongReeceOptions::default());
            for theta1 in [0.1, 0.4] {
                let (c, g) = wr.integrate_with_gradient(theta1, sl);
                let vals = |c: ContactIntegrals| [c.load, c.thrust, c.resistance, c.torque];
                let h = 1e-6;
                let cp = vals(wr.integrate(theta1 + h, sl));
                let cm = vals(wr.integrate(theta1 - h, sl));
                let sp = vals(wr.integrate(theta1, sl + h));
                let sm = vals(wr.integrate(theta1, sl - h));
                let scale = c.load.abs().max(1.0);
                for k in 0..4 {
                    let fd_t = (cp[k] - cm[k]) / (2.0 * h);
                    let fd_i = (sp[k] - sm[k]) / (2.0 * h);
                    assert!(
                        (g.d_theta1[k] - fd_t).abs() < 1e-5 * scale / theta1,
                        "k={k} n={n} i={sl}: {} vs {fd_t}",
                        g.d_theta1[k]
                    );
                    assert!(
                        (g.d_slip[k] - fd_i).abs() < 1e-5 * scale,
                        "k={k} n={n} i={sl}: {} vs {fd_i}",
                        g.d_slip[k]
                    );
                }
            }
        }
    }

    #[test]
    fn sinkage_solve_returns_the_load() {
        let s = soil(2e6, 0.0, 1.1, 0.0, 30.0, 0.01);
        let wr = WongReece::new(0.467, 0.254, &s, 0.467, WongReeceOptions::default());
        for slip in [0.0, 0.1, 0.5, 1.0] {
            match wr.solve(6300.0, slip, None) {
                Sinkage::Equilibrium {
                    integrals, sinkage, ..
                } => {
                    assert!(
                        (integrals.load - 6300.0).abs() < 1e-6 * 6300.0,
                        "{integrals:?}"
                    );
                    assert!(sinkage > 0.02 && sinkage < 0.2, "{sinkage}");
                }
                other => panic!("{other:?}"),
            }
        }
        // A soil that cannot carry the load bottoms out.
        let mush = soil(1.0, 1.0, 2.0, 0.0, 30.0, 0.01);
        let wr = WongReece::new(0.467, 0.254, &mush, 0.4, WongReeceOptions::default());
        assert!(matches!(
            wr.solve(6300.0, 0.2, None),
            Sinkage::Bottomed { .. }
        ));
    }
}
