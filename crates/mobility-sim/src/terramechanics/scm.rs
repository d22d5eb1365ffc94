//! A rigid cylinder on soil as Chrono's Soil Contact Model (SCM) treats it, in the steady
//! rolling limit (PHYSICS-NOTES §1-§2; CH `SCMTerrain.cpp`): the wheel's contact is cut into
//! soil columns along the travel direction and each column goes through SCM's history as the
//! wheel passes over it.
//!
//! Angles `theta` are measured from the downward vertical through the axle, positive
//! forward; the wheel point at `theta` is `d(theta) = r (cos theta - cos theta1)` below the
//! original soil surface (`theta1` is where the wheel circle crosses that surface, the
//! sinkage of the lowest point is `z0 = r (1 - cos theta1)`). A column meets the wheel at
//! its front and leaves it at its rear, so it is loaded while `theta` goes from the entry
//! down to 0 and unloaded behind.
//!
//! *Pressure.* A column starts at its rut floor `z_p0` with yield stress `sigma_y0` (0 and
//! 0 on fresh soil). SCM's elastic trial `Ke (d - z_p)` holds while it stays below the yield
//! stress; beyond, the pressure is Bekker's `sigma = (k_c / b_eff + k_phi) d^n` on the
//! column's total sinkage `d`, the yield stress follows it and the plastic sinkage becomes
//! `z_p = d - sigma / Ke`. Behind the lowest point the column unloads elastically,
//! `sigma = Ke (d - z_pf)`, until it leaves the wheel at `d = z_pf`, the rut left behind.
//! The pressure acts along the terrain's reference normal (vertical on level ground), not
//! along the wheel's radius: it carries load and, through its moment about the axle, costs
//! torque, but it has no horizontal component.
//!
//! *Shear.* The wheel surface slides over the soil at `v_x = r omega (q - cos theta)` with
//! `q = V / (r omega)` ([`WongReece::velocity_ratio`]). SCM accumulates the sliding distance
//! of each column, `j += |v_x| dt`, for the column's life, so in steady rolling
//! `j(theta) = j0 + (r / q) int_theta^theta_e |cos t - q| cos t dt` (closed form here) and
//! the Mohr-Coulomb-Janosi shear `tau = (c + sigma tan phi)(1 - exp(-j / K))` acts in the
//! ground plane against the sliding, forward where `cos theta > q`.
//!
//! *Forces* on a strip of width `b_s`, with `dA = b_s r cos theta d theta`:
//! `Fz = int sigma dA`, `DP = int tau dA` (horizontal), and the soil torque against the
//! wheel's rotation `T = int (tau r cos theta + sigma r sin theta) dA`. Power balance:
//! `T omega - DP V = int (|tau| |v_x| + sigma (-v_z)) dA >= 0` with `-v_z = omega r sin
//! theta`: shear always dissipates and the pressure's work on a column is compaction in
//! front, partly returned by the elastic rebound behind. In the terms of
//! [`ContactIntegrals`] the thrust is the shear force, `H = DP`, and there is no horizontal
//! resistance, `R = 0`: compaction shows in the torque, and a towed wheel (`T = 0`) gets its
//! negative drawbar pull from the backward shear that balances the pressure moment. On a
//! soil with neither cohesion nor friction the wheel thus has `DP = 0` and needs torque to
//! turn (a limit of SCM's force model, unlike Wong-Reece's `DP = -Rc`).
//!
//! *1/b.* SCM replaces `1/b` by `perimeter / (2 area)` of each contact patch, the convex hull
//! of the grid nodes whose upward ray meets the body within the test height `h` above the
//! node (0.1 m by default). For a cylinder that is a `b x L` rectangle, `1/b + 1/L`, with `L`
//! the chord over which the wheel is less than `h` above the soil in front of it and behind
//! it (the rut level behind is taken at `z0`; the elastic rebound is well below a
//! millimetre beside `h`). The node grid itself (SCM's `delta`) is taken in its fine limit.
//!
//! *Damping.* After the plastic correction SCM adds `-R v_n` to each column's pressure,
//! `v_n` the velocity of the wheel surface along the terrain normal, unclamped (R = 0 by
//! default in SCM; the PyChrono HMMWV demo sets 3e4 Pa s/m). In steady rolling on level
//! ground the surface point at `theta` moves down at `r omega sin theta`, so the column
//! carries `R r omega sin theta` more in front of the lowest point and less behind it. The
//! extra pressure carries load, adds to the Mohr-Coulomb strength and costs torque like the
//! rest, but it leaves no trace in the soil (the yield stress and plastic sinkage are set
//! before it). It makes the wheel depend on its surface speed `r omega = V / q`; the wheel
//! takes the travel speed `V` ([`ScmWheel::with_travel_speed`], 0 by default: no damping)
//! and reads `q` from the slip. At full slip with `V > 0` the wheel would spin infinitely
//! fast: the surface speed is taken at `q = 1e-3` at most ([`MIN_DAMPING_Q`]).
//!
//! Not modelled: bulldozing (off by default in SCM).

use crate::numeric::GaussLegendre;
use crate::numeric::fastmath as fm;
use crate::soil::Soil;
use crate::terramechanics::wong_reece::{ContactGradient, ContactIntegrals, WongReece};

/// Half-width of the slip band around `i = 0` where [`ScmWheel::integrate_with_gradient`]
/// returns chord slopes instead of the analytic derivatives (the pull has a square-root
/// onset at `i = 0+`).
const KINK_BAND: f64 = 1e-5;

/// Smallest velocity ratio `q = V / (r omega)` at which the damping's surface speed
/// `V / q` is evaluated (module docs): slips beyond `1 - 1e-3` spin at a thousand times the
/// travel speed.
pub const MIN_DAMPING_Q: f64 = 1e-3;

/// SCM's default ray-test height above a node (m).
pub const TEST_HEIGHT: f64 = 0.1;

/// Default elastic stiffness `Ke` (Pa/m) when the soil gives none: that of the PyChrono HMMWV
/// demo (PHYSICS-NOTES §8), raised to `k_phi` where that is larger (as SCM does).
pub const DEFAULT_ELASTIC_K: f64 = 2e8;

/// Tuning of the SCM wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScmOptions {
    /// Gauss-Legendre points per contact segment (up to five segments).
    pub nodes: usize,
    /// Ray-test height `h` of the contact patch (m).
    pub test_height: f64,
}

impl Default for ScmOptions {
    /// 8 points per segment, SCM's 0.1 m test height.
    fn default() -> Self {
        ScmOptions {
            nodes: 8,
            test_height: TEST_HEIGHT,
        }
    }
}

/// The state of the soil columns a strip of the wheel runs over, left by earlier passes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rut {
    /// Plastic sinkage of the rut floor below the original surface, `z_p0` (m).
    pub depth: f64,
    /// Yield stress the columns reached, `sigma_y0` (Pa).
    pub yield_stress: f64,
    /// Accumulated shear displacement `j0` (m).
    pub shear: f64,
}

/// A strip of the wheel's width running over one soil state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strip {
    /// Width of the strip (m).
    pub width: f64,
    /// The soil state under it.
    pub rut: Rut,
}

/// What the pass leaves in one strip's columns (the input of the wheel behind).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PassOutcome {
    /// The rut left: plastic sinkage, yield stress and accumulated shear after the pass.
    pub rut: Rut,
    /// Largest pressure in the strip (Pa).
    pub peak_pressure: f64,
}

/// A rigid cylinder of radius `r` and width `b` on one soil, SCM style.
#[derive(Debug, Clone)]
pub struct ScmWheel {
    radius: f64,
    width: f64,
    k_phi: f64,
    k_c: f64,
    n: f64,
    cohesion: f64,
    tan_phi: f64,
    inv_k: f64,
    ke: f64,
    damping: f64,
    travel_speed: f64,
    test_height: f64,
    theta_cap: f64,
    strips: Vec<Strip>,
    s: &'static [f64],
    w: &'static [f64],
    soil: Soil,
}

/// One contact segment `[a, b]` of `theta` and its pressure law.
#[derive(Debug, Clone, Copy)]
struct Segment {
    a: f64,
    b: f64,
    law: Law,
    /// Cluster the nodes at `b` (`theta = b - (b - a) s^2`) where the pressure starts like
    /// `(b - theta)^n`.
    cluster_top: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Law {
    /// Behind the lowest point: `Ke (d - z_pf)`.
    Unload { zpf: f64 },
    /// Bekker on the total sinkage.
    Plastic,
    /// Elastic reload of a rut: `Ke (d - z_p0)`.
    Reload { zp0: f64 },
}

/// The sliding integrals of one velocity ratio `q` from a point `t` up to the entry `te`:
/// `A(t) = int_t^te |cos u - q| cos u du` (the shear displacement is `j0 + (r/q) A`) and
/// `dA/dq = -int_t^te sgn(cos u - q) cos u du`, in closed form with the antiderivative
/// `F(u) = u/2 + sin u cos u / 2 - q sin u` of `(cos u - q) cos u`, split where
/// `cos u = q` (at `+-tq`).
#[derive(Debug, Clone, Copy)]
struct Slide {
    q: f64,
    tq: f64,
    /// `F(tq)` (`F` is odd) and `sin tq`.
    f_tq: f64,
    s_tq: f64,
    te: f64,
    f_te: f64,
    s_te: f64,
}

impl Slide {
    fn new(q: f64, te: f64) -> Slide {
        let (tq, s_tq, c_tq) = if q < 1.0 {
            let c = q.max(-1.0);
            (c.acos(), (1.0 - c * c).max(0.0).sqrt(), c)
        } else {
            (0.0, 0.0, 1.0)
        };
        let (s_te, c_te) = te.sin_cos();
        let f = |u: f64, su: f64, cu: f64| 0.5 * u + 0.5 * su * cu - q * su;
        Slide {
            q,
            tq,
            f_tq: f(tq, s_tq, c_tq),
            s_tq,
            te,
            f_te: f(te, s_te, c_te),
            s_te,
        }
    }

    /// `(A(t), dA/dq)` at a point `t <= te` with `sin t = st`, `cos t = ct`.
    fn at(&self, t: f64, st: f64, ct: f64) -> (f64, f64) {
        let q = self.q;
        let (mut a, mut da) = (0.0, 0.0);
        let (mut lo, mut f_lo, mut s_lo) = (t, 0.5 * t + 0.5 * st * ct - q * st, st);
        let sign = |mid: f64| if mid.abs() < self.tq { 1.0 } else { -1.0 };
        for (c, f_c, s_c) in [
            (-self.tq, -self.f_tq, -self.s_tq),
            (self.tq, self.f_tq, self.s_tq),
        ] {
            if c > lo && c < self.te {
                let sg = sign(0.5 * (lo + c));
                a += sg * (f_c - f_lo);
                da -= sg * (s_c - s_lo);
                (lo, f_lo, s_lo) = (c, f_c, s_c);
            }
        }
        let sg = sign(0.5 * (lo + self.te));
        a += sg * (self.f_te - f_lo);
        da -= sg * (self.s_te - s_lo);
        (a, da)
    }
}

impl ScmWheel {
    /// A wheel of `radius` and `width` (m) on fresh `soil`, sinkage capped at `max_sinkage`
    /// (m, clamped to `(0, radius]`).
    pub fn new(radius: f64, width: f64, soil: &Soil, max_sinkage: f64, opt: ScmOptions) -> Self {
        let zcap = max_sinkage.clamp(1e-9 * radius, radius);
        let gl = GaussLegendre::cached(opt.nodes.max(2));
        ScmWheel {
            radius,
            width,
            k_phi: soil.k_phi,
            k_c: soil.k_c,
            n: soil.n,
            cohesion: soil.cohesion,
            tan_phi: soil.tan_phi(),
            inv_k: 1.0 / soil.janosi_k,
            ke: soil.elastic_stiffness(),
            damping: soil.damping(),
            travel_speed: 0.0,
            test_height: opt.test_height.max(0.0),
            theta_cap: (1.0 - zcap / radius).clamp(-1.0, 1.0).acos(),
            strips: vec![Strip {
                width,
                rut: Rut::default(),
            }],
            s: gl.nodes(),
            w: gl.weights(),
            soil: soil.clone(),
        }
    }

    /// The same wheel running over `strips` (widths summing to at most the wheel's width;
    /// the rest of the width runs on fresh soil).
    pub fn with_strips(&self, strips: &[Strip]) -> Self {
        let used: f64 = strips.iter().map(|s| s.width.max(0.0)).sum();
        let mut all: Vec<Strip> = strips.iter().filter(|s| s.width > 0.0).copied().collect();
        if used < self.width {
            all.push(Strip {
                width: self.width - used,
                rut: Rut::default(),
            });
        }
        ScmWheel {
            strips: all,
            ..self.clone()
        }
    }

    /// The same wheel travelling at `v` (m/s, clamped at 0), the speed its damping is
    /// evaluated at (module docs).
    pub fn with_travel_speed(&self, v: f64) -> Self {
        ScmWheel {
            travel_speed: if v.is_finite() { v.max(0.0) } else { 0.0 },
            ..self.clone()
        }
    }

    /// Whether the wheel's forces depend on its travel speed (the soil has damping).
    pub fn speed_dependent(&self) -> bool {
        self.damping > 0.0
    }

    /// Whether the load (and so the sinkage at a given load) is the same at every slip: no
    /// damping at this travel speed.
    pub fn load_independent_of_slip(&self) -> bool {
        !(self.damping > 0.0 && self.travel_speed > 0.0)
    }

    /// The travel speed the damping is evaluated at (m/s).
    pub fn travel_speed(&self) -> f64 {
        self.travel_speed
    }

    /// The damping pressure amplitude `p_d = R r omega = R V / q` (Pa) at velocity ratio
    /// `q` and its derivative with respect to `q`: the column at `theta` carries
    /// `p_d sin theta` (module docs).
    fn damping_pressure(&self, q: f64) -> (f64, f64) {
        if !(self.damping > 0.0 && self.travel_speed > 0.0) {
            return (0.0, 0.0);
        }
        let rv = self.damping * self.travel_speed;
        if q >= MIN_DAMPING_Q {
            (rv / q, -rv / (q * q))
        } else {
            (rv / MIN_DAMPING_Q, 0.0)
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

    /// The elastic stiffness `Ke` in use (Pa/m).
    pub fn elastic_stiffness(&self) -> f64 {
        self.ke
    }

    /// Largest admissible `theta1` (rad), set by the sinkage cap.
    pub fn theta_cap(&self) -> f64 {
        self.theta_cap
    }

    /// Entry angle for sinkage `z` (m).
    pub fn theta_for_sinkage(&self, z: f64) -> f64 {
        (1.0 - (z / self.radius).clamp(0.0, 1.0)).acos()
    }

    /// Sinkage (m) for `theta1`.
    pub fn sinkage_for_theta(&self, theta1: f64) -> f64 {
        self.radius * (1.0 - theta1.cos())
    }

    /// Bekker's effective `1/b` of the patch at `theta1`: `1/b + 1/L` (module docs).
    pub fn inverse_width(&self, theta1: f64) -> f64 {
        let (r, h) = (self.radius, self.test_height);
        let c1 = theta1.cos();
        // Front: the wheel is within h above the highest strip surface.
        let level = self
            .strips
            .iter()
            .map(|s| s.rut.depth)
            .fold(f64::INFINITY, f64::min)
            .max(0.0);
        // sin(acos c) = sqrt(1 - c^2), the half-chord over r (at most r, above the axle).
        let chord = |cos_lim: f64| {
            if cos_lim >= 1.0 {
                0.0
            } else {
                let c = cos_lim.max(0.0);
                r * (1.0 - c * c).sqrt()
            }
        };
        let front = chord(c1 + (level - h) / r);
        let rear = chord(1.0 - h / r);
        let len = front + rear;
        1.0 / self.width + if len > 0.0 { 1.0 / len } else { 0.0 }
    }

    /// Bekker's modulus `k = k_c / b_eff + k_phi` at `theta1`.
    pub fn modulus(&self, theta1: f64) -> f64 {
        if self.k_c == 0.0 {
            return self.k_phi;
        }
        self.k_c * self.inverse_width(theta1) + self.k_phi
    }

    /// A starting `theta1` for load `fz`: Bekker's parabolic sinkage.
    pub fn initial_theta(&self, fz: f64) -> f64 {
        crate::terramechanics::wong_reece::parabolic_start(
            &self.soil,
            self.width,
            self.radius,
            self.theta_cap,
            fz,
        )
    }

    /// The contact segments of a strip at `theta1` with pressure modulus `k`, and what the
    /// pass leaves behind; `None` when the wheel does not reach the strip's floor.
    fn segments(
        &self,
        theta1: f64,
        k: f64,
        rut: &Rut,
    ) -> Option<([Segment; 3], usize, PassOutcome)> {
        let r = self.radius;
        let c1 = theta1.cos();
        let z0 = r * (1.0 - c1);
        let zp0 = rut.depth.max(0.0);
        if !(z0 > zp0) {
            return None;
        }
        let te = (c1 + zp0 / r).min(1.0).acos();
        let dy = zp0 + rut.yield_stress.max(0.0) / self.ke;
        let (ty, sigma_max) = if dy < z0 {
            ((c1 + dy / r).min(1.0).acos(), k * z0.powf(self.n))
        } else {
            (0.0, self.ke * (z0 - zp0))
        };
        let zpf = if dy < z0 {
            (z0 - sigma_max / self.ke).clamp(zp0, z0)
        } else {
            zp0
        };
        let tr = -(c1 + zpf / r).min(1.0).acos();
        let mut seg = [Segment {
            a: 0.0,
            b: 0.0,
            law: Law::Plastic,
            cluster_top: false,
        }; 3];
        let mut m = 0;
        if tr < 0.0 {
            seg[m] = Segment {
                a: tr,
                b: 0.0,
                law: Law::Unload { zpf },
                cluster_top: false,
            };
            m += 1;
        }
        if ty > 0.0 {
            seg[m] = Segment {
                a: 0.0,
                b: ty,
                law: Law::Plastic,
                // Fresh soil: the pressure starts like (theta_e - theta)^n.
                cluster_top: ty >= te,
            };
            m += 1;
        }
        if te > ty {
            seg[m] = Segment {
                a: ty,
                b: te,
                law: Law::Reload { zp0 },
                cluster_top: false,
            };
            m += 1;
        }
        let out = PassOutcome {
            rut: Rut {
                depth: zpf,
                yield_stress: sigma_max.max(rut.yield_stress),
                shear: 0.0,
            },
            peak_pressure: sigma_max,
        };
        Some((seg, m, out))
    }

    /// Integrals of one strip at `theta1`, velocity ratio `q`, modulus `k` and damping
    /// pressure `pd = (p_d, dp_d/dq)`; adds to `acc` the per-`(b r)` sums
    /// `[W, DP, pressure moment / r, T / r]` and to `dq` the derivatives of `[W, DP, T / r]`
    /// with respect to `q` (the soil's own pressure does not depend on it, the damping's
    /// does), and returns the pass outcome.
    ///
    /// `d/dq` of the shear sums: under the integral `dtau/dj dj/dq` with
    /// `dj/dq = -(r/q^2) A + (r/q) dA/dq`, plus the damping's `tan phi dp_d/dq sin theta`
    /// in the strength; and where `tau` changes sign at `cos theta = q` (inside the contact
    /// at `+-tq`), the moving cut adds `2 |tau| g(tq) dtq/dq` per cut, `dtq/dq = -1 / sin tq`
    /// (`g` the weight of the sum).
    fn strip(
        &self,
        theta1: f64,
        q: f64,
        (k, pd): (f64, (f64, f64)),
        strip: &Strip,
        acc: &mut [f64; 4],
        dq: &mut [f64; 3],
    ) -> PassOutcome {
        let Some((seg, m, mut out)) = self.segments(theta1, k, &strip.rut) else {
            return PassOutcome {
                rut: strip.rut,
                peak_pressure: 0.0,
            };
        };
        let r = self.radius;
        let c1 = theta1.cos();
        let te = seg[m - 1].b;
        let j0 = strip.rut.shear.max(0.0);
        let full_slip = !(q > 1e-12);
        let scale = strip.width / self.width;
        let slide = Slide::new(q, te);
        let sigma_at = |law: Law, d: f64| {
            match law {
                Law::Unload { zpf } => self.ke * (d - zpf),
                Law::Plastic => k * fm::pow_nonneg(d, self.n),
                Law::Reload { zp0 } => self.ke * (d - zp0),
            }
            .max(0.0)
        };
        let mut sums = [0.0; 4];
        let mut dsums = [0.0; 3];
        let tq = if q < 1.0 { slide.tq } else { f64::INFINITY };
        for sg in &seg[..m] {
            // Split at the sliding-direction change cos t = q, where tau flips sign.
            let mut cuts = [sg.a, sg.b, sg.b, sg.b];
            let mut nc = 1;
            for t in [-tq, tq] {
                if t > sg.a && t < sg.b {
                    cuts[nc] = t;
                    nc += 1;
                    if !full_slip {
                        // The moving cut: 2 |tau(t)| (cos t, cos^2 t) dtq/dq (doc above).
                        let (st, ct) = t.sin_cos();
                        let sigma = sigma_at(sg.law, r * (ct - c1)) + pd.0 * st;
                        let (a, _) = slide.at(t, st, ct);
                        let j = j0 + r / q * a;
                        let tau =
                            (self.cohesion + sigma * self.tan_phi) * -(-j * self.inv_k).exp_m1();
                        let dtq = -1.0 / slide.s_tq;
                        dsums[1] += 2.0 * tau * ct * dtq;
                        dsums[2] += 2.0 * tau * ct * ct * dtq;
                    }
                }
            }
            cuts[nc] = sg.b;
            for w in cuts[..=nc].windows(2) {
                let (a, b) = (w[0], w[1]);
                if !(b > a) {
                    continue;
                }
                let top = sg.cluster_top && b >= sg.b;
                for (&s, &wq) in self.s.iter().zip(self.w) {
                    let (t, jac) = if top {
                        (b - (b - a) * s * s, 2.0 * (b - a) * s)
                    } else {
                        (a + (b - a) * s, b - a)
                    };
                    let (st, ct) = (fm::sin(t), fm::cos(t));
                    let sigma = sigma_at(sg.law, r * (ct - c1)) + pd.0 * st;
                    let dsigma = pd.1 * st;
                    let strength = self.cohesion + sigma * self.tan_phi;
                    let sgn = if ct > q { 1.0 } else { -1.0 };
                    let wt = wq * jac * ct;
                    let tau = if full_slip {
                        sgn * strength
                    } else {
                        let (a_t, da_t) = slide.at(t, st, ct);
                        let e = (-(j0 + r / q * a_t) * self.inv_k).exp();
                        let dj = -r / (q * q) * a_t + r / q * da_t;
                        let dtau = sgn
                            * (strength * e * self.inv_k * dj + self.tan_phi * dsigma * (1.0 - e));
                        dsums[0] += wt * dsigma;
                        dsums[1] += wt * dtau;
                        dsums[2] += wt * (dtau * ct + dsigma * st);
                        sgn * strength * (1.0 - e)
                    };
                    sums[0] += wt * sigma;
                    sums[1] += wt * tau;
                    sums[2] += wt * sigma * st;
                    sums[3] += wt * (tau * ct + sigma * st);
                }
            }
        }
        for (a, s) in acc.iter_mut().zip(sums) {
            *a += scale * s;
        }
        for (a, s) in dq.iter_mut().zip(dsums) {
            *a += scale * s;
        }
        let rear = seg[0].a.min(0.0);
        out.rut.shear = if full_slip {
            f64::INFINITY
        } else {
            let (sr, cr) = rear.sin_cos();
            j0 + r / q * slide.at(rear, sr, cr).0
        };
        out
    }

    /// The vertical load `W(theta1)` at slip `i` alone (no shear: the pressure is vertical;
    /// it depends on slip only through the damping's surface speed) and `dW/dtheta1` from
    /// the pressure's own derivative `d sigma / d theta1` (plastic: `k n d^(n-1) r sin
    /// theta1`; unloading: that of the peak pressure; elastic reload: `Ke r sin theta1`;
    /// damping: the moves of the contact's ends). The derivative leaves out the patch
    /// modulus' own change with `theta1` (through `1/L`) and the step where a rut's reload
    /// turns plastic, so it is for Newton steps only; the vertical solve is safeguarded by
    /// its bracket.
    pub fn load_only(&self, theta1: f64, slip: f64) -> (f64, f64) {
        if !(theta1 > 0.0) {
            return (0.0, 0.0);
        }
        let r = self.radius;
        let (s1, c1) = theta1.sin_cos();
        let k = self.modulus(theta1);
        let pd = self.damping_pressure(WongReece::velocity_ratio(slip)).0;
        let z0 = r * (1.0 - c1);
        let (mut w, mut dw) = (0.0, 0.0);
        for strip in &self.strips {
            let Some((seg, m, _)) = self.segments(theta1, k, &strip.rut) else {
                continue;
            };
            // The peak is Bekker's when the wheel goes past the rut's elastic range.
            let rut = &strip.rut;
            let plastic_peak = rut.depth.max(0.0) + rut.yield_stress.max(0.0) / self.ke < z0;
            let dpeak = if plastic_peak {
                k * self.n * z0.powf(self.n - 1.0) * r * s1
            } else {
                self.ke * r * s1
            };
            let (mut ws, mut dws) = (0.0, 0.0);
            for sg in &seg[..m] {
                let (a, b) = (sg.a, sg.b);
                for (&s, &wq) in self.s.iter().zip(self.w) {
                    let (t, jac) = if sg.cluster_top {
                        (b - (b - a) * s * s, 2.0 * (b - a) * s)
                    } else {
                        (a + (b - a) * s, b - a)
                    };
                    let (st, ct) = (fm::sin(t), fm::cos(t));
                    let d = r * (ct - c1);
                    let (sigma, dsigma) = match sg.law {
                        Law::Unload { zpf } => (self.ke * (d - zpf), dpeak),
                        Law::Plastic => {
                            let dn1 = fm::pow_nonneg(d, self.n - 1.0);
                            (k * dn1 * d.max(0.0), k * self.n * dn1 * r * s1)
                        }
                        Law::Reload { zp0 } => (self.ke * (d - zp0), self.ke * r * s1),
                    };
                    let wt = wq * jac * ct;
                    if sigma > 0.0 {
                        ws += wt * sigma;
                        dws += wt * dsigma;
                    }
                    ws += wt * pd * st;
                }
            }
            if pd != 0.0 {
                // d/dtheta1 of p_d (sin^2 te - sin^2 tr) / 2: the entry moves with
                // cos te = cos theta1 + z_p0 / r, the rear end of the rebound with
                // cos tr = cos theta1 + z_pf / r, z_pf = z0 - sigma_max / Ke.
                let te = seg[m - 1].b;
                dws += pd * te.cos() * s1;
                if let Law::Unload { .. } = seg[0].law {
                    dws -= pd * seg[0].a.cos() * dpeak / (self.ke * r);
                }
            }
            let scale = strip.width / self.width;
            w += scale * ws;
            dw += scale * dws;
        }
        let rb = r * self.width;
        (rb * w, rb * dw)
    }

    /// The torque at `theta1` and slip `i` and its analytic slip derivative `dT/di` at that
    /// entry angle, from one integration (the derivative of `strip`; no special treatment
    /// of the kink at `i = 0`).
    pub fn torque_and_slip_slope(&self, theta1: f64, slip: f64) -> (f64, f64) {
        let (c, d, _) = self.eval(theta1, slip);
        (c.torque, d[2])
    }

    /// Contact integrals at `theta1` and slip `i` over every strip.
    pub fn integrate(&self, theta1: f64, slip: f64) -> ContactIntegrals {
        self.integrate_with_outcome(theta1, slip).0
    }

    /// As [`ScmWheel::integrate`], also returning what the pass leaves in each strip (in
    /// the order of the strips, the fresh remainder last).
    pub fn integrate_with_outcome(
        &self,
        theta1: f64,
        slip: f64,
    ) -> (ContactIntegrals, Vec<PassOutcome>) {
        let (c, _, outs) = self.eval(theta1, slip);
        (c, outs)
    }

    /// Integrals, their derivatives `[dW/di, dDP/di, dT/di]` and the pass outcomes.
    fn eval(&self, theta1: f64, slip: f64) -> (ContactIntegrals, [f64; 3], Vec<PassOutcome>) {
        if !(theta1 > 0.0) {
            return (
                ContactIntegrals::default(),
                [0.0; 3],
                vec![PassOutcome::default(); self.strips.len()],
            );
        }
        let q = WongReece::velocity_ratio(slip);
        // dq/di: -1 when driving (q = 1 - i), -q^2 when braking (q = 1 / (1 + i)).
        let dq_di = if slip >= 0.0 { -1.0 } else { -q * q };
        let k = self.modulus(theta1);
        let pd = self.damping_pressure(q);
        let mut acc = [0.0; 4];
        let mut dq = [0.0; 3];
        let mut outs = Vec::with_capacity(self.strips.len());
        let mut peak: f64 = 0.0;
        for st in &self.strips {
            let o = self.strip(theta1, q, (k, pd), st, &mut acc, &mut dq);
            peak = peak.max(o.peak_pressure);
            outs.push(o);
        }
        let rb = self.radius * self.width;
        let c = ContactIntegrals {
            load: rb * acc[0],
            thrust: rb * acc[1],
            resistance: 0.0,
            drawbar_pull: rb * acc[1],
            torque: rb * self.radius * acc[3],
            peak_pressure: peak,
        };
        let d = [
            rb * dq[0] * dq_di,
            rb * dq[1] * dq_di,
            rb * self.radius * dq[2] * dq_di,
        ];
        (c, d, outs)
    }

    /// Integrals and their derivatives: with respect to slip analytically (see `strip`)
    /// except within `1e-5` of `i = 0`, where the pull has a square-root onset and the chord
    /// slope over `+-1e-6` is returned; with respect to `theta1` by a forward difference of
    /// step `1e-7 theta1`.
    pub fn integrate_with_gradient(
        &self,
        theta1: f64,
        slip: f64,
    ) -> (ContactIntegrals, ContactGradient) {
        let (c, ds, _) = self.eval(theta1, slip);
        let pick = |c: &ContactIntegrals| [c.load, c.thrust, c.resistance, c.torque];
        // Forward difference: one integration where a central one takes two; with the step
        // near sqrt(eps) theta1 the error is about 1e-8 relative, ample for the Newton
        // Jacobians and linearisations that use it (tested against central differences).
        let ht = 1e-7 * theta1.max(1e-3);
        let (a, b) = (pick(&c), pick(&self.integrate(theta1 + ht, slip)));
        let h = ht;
        let d_theta1 = [
            (b[0] - a[0]) / h,
            (b[1] - a[1]) / h,
            (b[2] - a[2]) / h,
            (b[3] - a[3]) / h,
        ];
        // [W, H, R, T]: H = DP, R = 0; W depends on slip through the damping only.
        let mut d_slip = [ds[0], ds[1], 0.0, ds[2]];
        if slip.abs() < KINK_BAND {
            // At i = 0 the pull is not differentiable: for i > 0 the point where the shear
            // turns forward enters the contact at theta_q = acos(1 - i) ~ sqrt(2 i), so
            // dDP/di grows like 1/sqrt(i) on the driving side and stays finite on the
            // braking side. Across the kink the solvers get the chord slope over +-1e-6.
            let h = 1e-6;
            let (slo, shi) = (slip - h, slip + h);
            let (a, b) = (
                pick(&self.integrate(theta1, slo)),
                pick(&self.integrate(theta1, shi)),
            );
            d_slip = [
                (b[0] - a[0]) / (shi - slo),
                (b[1] - a[1]) / (shi - slo),
                0.0,
                (b[3] - a[3]) / (shi - slo),
            ];
        }
        (c, ContactGradient { d_theta1, d_slip })
    }
}
