//! Reliability constraints for RRT* (dissertation Sec. 5.2.4): the mission mobility
//! reliability of the path from the root to a node for the speed, `MMR_v` (Eqs. 5.4, 5.10),
//! and for the vertical acceleration, `MMR_a` (Eqs. 5.28-5.29), each at least its target.
//! R-RRT* checks `MMR_v` alone; MC-RRT* (Alg. 5.1) both; MC-RRT*-2 (Alg. 5.2) both after a
//! GO/NO-GO collision check, which is the workspace's job ([`super::Workspace`] for a
//! [`crate::GoMap`]).
//!
//! *Per-sample survival.* Sample `s` is one terrain everywhere ([`MapSamples`]). A node
//! keeps, for every sample, whether it is still mobile (`v >= v_e` at every speed point so
//! far) and whether its acceleration stayed within `a_th`, as bit sets, and each sample's
//! window of recent heights and predicted accelerations for the NARX recursion
//! ([`narx_ensemble::StepWindows`]). Extending a node by an edge steps those along the edge
//! alone: the edge costs its own points whatever the depth of the node. `MMR` is the share
//! of surviving samples (Eq. 5.10 / 5.29).
//!
//! *Points.* An edge of length `L` is checked for speed at `m = ceil(L / spacing)` points
//! equally spaced along it, its end included (the start is its parent's end; the root's own
//! point is not checked), so an edge's speed survival depends on the edge alone and is kept
//! with the node ([`NodeReliability`]): after a rewire upstream a descendant's speed
//! survival is its new parent's AND its own edge's, with no model call
//! ([`EdgeConstraint::reextend`]). Acceleration steps lie every `ds` of arc length from the
//! root (the NARX model's sample spacing), so they and the NARX windows depend on the whole
//! path and are driven again; a rewire may re-drive at most [`Reliable::with_rewire_cap`]
//! descendants (default 8 when the acceleration is checked). Either way a node's state
//! equals the state of its root path driven afresh (tested).
//!
//! *Cost.* An edge reads every sample's fields at all its points in one pass over the
//! sample's KL coefficients ([`MapSamples::load_batch`]), first the heights at its
//! acceleration steps, then, only if the acceleration check passes (the check that refuses
//! most edges, usually at its first steps), the heights and soils at its speed points, whose
//! rows go to the speed model in one call. Survivor counts only fall along an edge, so the
//! order of the checks and where they stop never change which edges are kept.
//!
//! *Speed inputs.* At a speed point the slope is the grade along the edge's heading from
//! the sample's heights at `+-slope_step / 2` (downhill read as level: the surrogate's box
//! starts at 0 and a level road is the harder case), then the sample's soil parameters of
//! the point's soil ID, in the table's order. *Acceleration.* The predicted `|a|` must stay
//! at or below `a_th` (a jolt is a jolt, up or down).

use std::sync::Mutex;

use narx_ensemble::{Exogenous, NarxModel, StepWindows};
use reliability::mmr::{BatchTerms, MapSamples};
use reliability::smr::model::SpeedModel;

use super::EdgeConstraint;

/// The speed constraint (Eqs. 5.4, 5.10).
pub struct SpeedCheck<'a> {
    /// Model of the maximum attainable speed (m/s) on rows `[slope_deg, soil parameters...]`.
    pub model: &'a dyn SpeedModel,
    /// Speed threshold `v_e` (m/s).
    pub threshold: f64,
    /// Target `R_v`.
    pub target: f64,
    /// Arc length between speed points (m).
    pub spacing: f64,
    /// Base of the grade's central difference (m).
    pub slope_step: f64,
}

/// The vertical-acceleration constraint (Eqs. 5.28-5.29).
pub struct AccelCheck<'a> {
    /// A NARX model that can be stepped ([`NarxModel::step_history`]).
    pub model: &'a NarxModel,
    /// Threshold `a_th` (m/s^2).
    pub threshold: f64,
    /// Target `R_a`.
    pub target: f64,
    /// The model's sample spacing (m).
    pub ds: f64,
    /// What the model's input is (heights or their increments; the model file records it).
    pub input: Exogenous,
    /// The samples whose heights the acceleration steps read (`None`: the constraint's
    /// own): the same terrains with another mean function
    /// ([`MapSamples::with_height_mean`]), e.g. the smooth interpolant of a coarse DEM that
    /// the model's training rides drove on. Must hold as many samples.
    pub heights: Option<&'a MapSamples>,
}

/// `MMR_v` and / or `MMR_a` as an RRT* edge constraint (module docs).
pub struct Reliable<'a> {
    samples: &'a MapSamples,
    speed: Option<SpeedCheck<'a>>,
    accel: Option<AccelCheck<'a>>,
    error: Mutex<Option<String>>,
    rewire_cap: Option<usize>,
    /// Require the Wilson 95 % lower bound of an MMR (not its estimate) to reach the target.
    lower_bound: bool,
    /// The fewest survivors that meet `R_v` and `R_a` (from the targets and `lower_bound`).
    need: (usize, usize),
    /// Edges driven (new edges, and edges re-driven after a rewire upstream).
    edges: std::sync::atomic::AtomicUsize,
}

/// What a node carries (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct NodeReliability {
    /// Arc length of the root path (m).
    pub length: f64,
    /// Samples mobile at every speed point of the node's own edge (all samples evaluated).
    edge_v: Vec<u64>,
    /// Arc length of the next acceleration step.
    next_a: f64,
    /// Samples still mobile, one bit each.
    alive_v: Vec<u64>,
    /// Samples whose acceleration stayed within the threshold.
    alive_a: Vec<u64>,
    /// Survivors of each.
    pub survivors_v: usize,
    /// Survivors of the acceleration check.
    pub survivors_a: usize,
    /// Samples.
    pub n: usize,
    windows: Option<StepWindows>,
    /// Each sample's height at the last acceleration step (for an increments model).
    last_h: Vec<f64>,
}

impl NodeReliability {
    /// `MMR_v` of the root path (1 without a speed check).
    pub fn mmr_v(&self) -> f64 {
        self.survivors_v as f64 / self.n as f64
    }
    /// `MMR_a` of the root path (1 without an acceleration check).
    pub fn mmr_a(&self) -> f64 {
        self.survivors_a as f64 / self.n as f64
    }
    /// Whether sample `s` is still mobile.
    pub fn mobile(&self, s: usize) -> bool {
        self.alive_v[s / 64] >> (s % 64) & 1 == 1
    }
    /// Whether sample `s`'s acceleration stayed within the threshold.
    pub fn smooth(&self, s: usize) -> bool {
        self.alive_a[s / 64] >> (s % 64) & 1 == 1
    }
}

impl<'a> Reliable<'a> {
    /// A constraint on `samples` with the given checks (at least one).
    pub fn new(
        samples: &'a MapSamples,
        speed: Option<SpeedCheck<'a>>,
        accel: Option<AccelCheck<'a>>,
    ) -> crate::Result<Self> {
        let bad = |m: String| Err(crate::PlanError::InvalidOption(m));
        if speed.is_none() && accel.is_none() {
            return bad("a reliability constraint needs a speed or an acceleration check".into());
        }
        if let Some(s) = &speed {
            let dim = 1 + samples.soil_parameters().len();
            if s.model.dim() != dim {
                return bad(format!(
                    "the speed model takes {} inputs, the map gives slope + {} soil parameters",
                    s.model.dim(),
                    dim - 1
                ));
            }
            for (name, v) in [("speed spacing", s.spacing), ("slope step", s.slope_step)] {
                if !(v > 0.0 && v.is_finite()) {
                    return bad(format!("{name} {v} must be positive"));
                }
            }
            check_target("R_v", s.target)?;
        }
        if let Some(a) = &accel {
            a.model
                .step_history()
                .map_err(|e| crate::PlanError::InvalidOption(e.to_string()))?;
            if !(a.ds > 0.0 && a.ds.is_finite()) {
                return bad(format!("acceleration step {} must be positive", a.ds));
            }
            check_target("R_a", a.target)?;
            if let Some(h) = a.heights
                && (h.samples() != samples.samples()
                    || h.expansion_terms() != samples.expansion_terms())
            {
                return bad(
                    "the acceleration check's heights must be the same samples (same count and \
                     expansions) with another mean"
                        .into(),
                );
            }
        }
        let rewire_cap = accel.as_ref().map(|_| 8);
        Ok(Reliable {
            samples,
            speed,
            accel,
            error: Mutex::new(None),
            rewire_cap,
            lower_bound: false,
            need: (0, 0),
            edges: std::sync::atomic::AtomicUsize::new(0),
        }
        .with_needs())
    }

    /// The most descendants one rewire may re-drive (`None`: any number). Without an
    /// acceleration check a rewire costs no model call and the default is `None`.
    pub fn with_rewire_cap(self, cap: Option<usize>) -> Self {
        Reliable {
            rewire_cap: cap,
            ..self
        }
    }

    /// With `on`, a path meets a target `R` only when the Wilson 95 % lower bound of its MMR
    /// on the samples is at least `R` (a margin for the sampling error of the planning
    /// samples, which a search that picks the best of many paths otherwise exploits).
    pub fn with_lower_bound(self, on: bool) -> Self {
        Reliable {
            lower_bound: on,
            ..self
        }
        .with_needs()
    }

    /// Computes the survivor counts the targets need once, outside the edge loops.
    fn with_needs(self) -> Self {
        let need = (
            self.speed.as_ref().map_or(0, |s| self.needed(s.target)),
            self.accel.as_ref().map_or(0, |a| self.needed(a.target)),
        );
        Reliable { need, ..self }
    }

    /// The fewest survivors of `n` samples that meet `target`.
    fn needed(&self, target: f64) -> usize {
        let n = self.samples.samples();
        let est = (target * n as f64).ceil() as usize;
        if !self.lower_bound {
            return est;
        }
        (est..=n)
            .find(|&s| {
                let e = reliability::mc::Estimate::from_counts((n - s) as u64, n as u64);
                1.0 - e.ci95.1 >= target
            })
            .unwrap_or(n + 1)
    }

    /// Edges driven so far (new and re-driven): the unit of a reliability planner's cost.
    pub fn edges_driven(&self) -> usize {
        self.edges.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// The first model error met while extending (a model that returned an error makes
    /// [`EdgeConstraint::extend`] refuse the edge); callers report it.
    pub fn take_error(&self) -> Option<String> {
        self.error.lock().map_or(None, |mut e| e.take())
    }

    fn record(&self, e: String) {
        if let Ok(mut g) = self.error.lock() {
            g.get_or_insert(e);
        }
    }

    /// The state of a path driven afresh from its first point (for checks and for the
    /// reliability of a final path): `None` when it violates a target.
    pub fn drive(&self, path: &[[f64; 2]]) -> Option<NodeReliability> {
        let mut st = self.root(*path.first()?);
        for w in path.windows(2) {
            st = self.extend(&st, w[0], w[1])?;
        }
        Some(st)
    }

    /// Like [`Reliable::drive`] but never stops at a target: the survivors of the whole path.
    pub fn drive_all(&self, path: &[[f64; 2]]) -> Option<NodeReliability> {
        let mut st = self.root(*path.first()?);
        for w in path.windows(2) {
            st = self.step_edge(&st, w[0], w[1], false, None)?;
        }
        Some(st)
    }

    fn step_edge(
        &self,
        parent: &NodeReliability,
        from: [f64; 2],
        to: [f64; 2],
        enforce: bool,
        old: Option<&NodeReliability>,
    ) -> Option<NodeReliability> {
        self.edges
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let d = [to[0] - from[0], to[1] - from[1]];
        let len = d[0].hypot(d[1]);
        let dir = if len > 0.0 {
            [d[0] / len, d[1] / len]
        } else {
            [1.0, 0.0]
        };
        let end = parent.length + len;
        let mut st = parent.clone();
        st.length = end;
        let at = |s: f64| {
            let t = s - parent.length;
            [from[0] + t * dir[0], from[1] + t * dir[1]]
        };
        // The acceleration first: it is the check that refuses edges, usually at its first
        // steps. The survivor counts only fall along an edge, so where a check stops does
        // not change whether the edge is kept. Every sample's heights at all the steps come
        // from one pass over its coefficients.
        let n = self.samples.samples();
        let mut buf = Buffers::new(self.samples);
        if let Some(ac) = &self.accel {
            let mut pts = Vec::new();
            let mut s = st.next_a;
            while s <= end + 1e-9 {
                pts.push(at(s));
                s += ac.ds;
            }
            if let Err(e) = self.read_heights(ac.heights.unwrap_or(self.samples), &pts, &mut buf) {
                self.record(e);
                return None;
            }
            for j in 0..pts.len() {
                if let Err(e) = self.accel_step(ac, &mut buf.h[j * n..(j + 1) * n], &mut st) {
                    self.record(e);
                    return None;
                }
                st.next_a += ac.ds;
                if enforce && st.survivors_a < self.need.1 {
                    return None;
                }
            }
        }
        if let Some(sc) = &self.speed {
            match old {
                Some(o) => st.edge_v.clone_from(&o.edge_v),
                None => {
                    // Per speed point its centre and the two ends of its grade.
                    let m = (len / sc.spacing).ceil().max(1.0) as usize;
                    let h = 0.5 * sc.slope_step;
                    let mut pts = Vec::with_capacity(3 * m);
                    for j in 1..=m {
                        let p = at(parent.length + len * j as f64 / m as f64);
                        pts.push(p);
                        pts.push([p[0] + h * dir[0], p[1] + h * dir[1]]);
                        pts.push([p[0] - h * dir[0], p[1] - h * dir[1]]);
                    }
                    st.edge_v.fill(u64::MAX);
                    let r = self
                        .read_heights(self.samples, &pts, &mut buf)
                        .and_then(|()| self.speed_points(sc, m, &mut st.edge_v, &mut buf));
                    if let Err(e) = r {
                        self.record(e);
                        return None;
                    }
                }
            }
            for (a, (&p, &e)) in st
                .alive_v
                .iter_mut()
                .zip(parent.alive_v.iter().zip(&st.edge_v))
            {
                *a = p & e;
            }
            st.survivors_v = st.alive_v.iter().map(|w| w.count_ones() as usize).sum();
            if enforce && st.survivors_v < self.need.0 {
                return None;
            }
        }
        Some(st)
    }

    /// Every sample's heights at `pts`, point-major into `b.h` (one pass over the
    /// coefficients; the points stay loaded in `b.terms`).
    /// The heights of `src` (the constraint's samples or the acceleration check's, which
    /// share their expansions) at `pts` into `b.h`.
    fn read_heights(
        &self,
        src: &MapSamples,
        pts: &[[f64; 2]],
        b: &mut Buffers,
    ) -> Result<(), String> {
        b.h.resize(pts.len() * src.samples(), 0.0);
        src.load_batch(pts, &mut b.terms);
        src.heights_batch(&b.terms, &mut b.h)
            .map_err(|e| e.to_string())
    }

    /// Clears in `bits` the samples that are not mobile at one of the `m` speed points
    /// loaded in `b.terms` (centre, ahead, behind each; their heights in `b.h`). All rows
    /// go to the speed model in one call.
    fn speed_points(
        &self,
        sc: &SpeedCheck<'_>,
        m: usize,
        bits: &mut [u64],
        b: &mut Buffers,
    ) -> Result<(), String> {
        let ms = self.samples;
        let n = ms.samples();
        let dim = sc.model.dim();
        let mut ids = Vec::with_capacity(m);
        for j in 0..m {
            let p = b.terms.points()[3 * j];
            ids.push(ms.soil_at(p).ok_or_else(|| {
                format!(
                    "({:.2}, {:.2}) has no soil fields (off the map?)",
                    p[0], p[1]
                )
            })?);
        }
        b.rows.clear();
        b.rows.resize(m * n * dim, 0.0);
        for j in 0..m {
            let (h1, h0) = (3 * j + 1, 3 * j + 2);
            for s in 0..n {
                let grade = (b.h[h1 * n + s] - b.h[h0 * n + s]) / sc.slope_step;
                b.rows[(j * n + s) * dim] = grade.max(0.0).atan().to_degrees();
            }
        }
        // The soil fields, one pass per soil ID and parameter over the points of that ID.
        let mut distinct = ids.clone();
        distinct.sort_unstable();
        distinct.dedup();
        for id in distinct {
            let js: Vec<usize> = (0..m).filter(|&j| ids[j] == id).collect();
            let which: Vec<usize> = js.iter().map(|&j| 3 * j).collect();
            b.v.resize(which.len() * n, 0.0);
            for k in 0..dim - 1 {
                ms.soil_values_batch(id, k, &b.terms, &which, &mut b.v)
                    .map_err(|e| e.to_string())?;
                for (i, &j) in js.iter().enumerate() {
                    for s in 0..n {
                        b.rows[(j * n + s) * dim + 1 + k] = b.v[i * n + s];
                    }
                }
            }
        }
        let mut mean = vec![0.0; m * n];
        sc.model
            .predict(&b.rows, &mut mean, None)
            .map_err(|e| e.to_string())?;
        for (i, &v) in mean.iter().enumerate() {
            if !v.is_finite() {
                return Err(format!("the speed model returned {v}"));
            }
            let s = i % n;
            if v < sc.threshold {
                bits[s / 64] &= !(1u64 << (s % 64));
            }
        }
        Ok(())
    }

    /// Steps every sample's NARX window to the point with heights `h` (turned into
    /// increments in place for an increments model) and checks the smooth ones.
    fn accel_step(
        &self,
        ac: &AccelCheck<'_>,
        h: &mut [f64],
        st: &mut NodeReliability,
    ) -> Result<(), String> {
        let w = st
            .windows
            .as_mut()
            .ok_or_else(|| "acceleration windows missing".to_string())?;
        if ac.input == Exogenous::Increments {
            for (h, last) in h.iter_mut().zip(st.last_h.iter_mut()) {
                let d = *h - *last;
                *last = *h;
                *h = d;
            }
        }
        let mut out = vec![0.0; st.n];
        ac.model
            .step_batch(w, h, &mut out)
            .map_err(|e| e.to_string())?;
        for (s, a) in out.iter().enumerate() {
            if st.smooth(s) && !(a.abs() <= ac.threshold) {
                st.alive_a[s / 64] &= !(1u64 << (s % 64));
                st.survivors_a -= 1;
            }
        }
        Ok(())
    }
}

fn check_target(name: &str, t: f64) -> crate::Result<()> {
    if t > 0.0 && t < 1.0 {
        Ok(())
    } else {
        Err(crate::PlanError::InvalidOption(format!(
            "reliability target {name} = {t} must lie in (0, 1)"
        )))
    }
}

/// Per-edge buffers.
struct Buffers {
    terms: BatchTerms,
    /// `points x samples` heights.
    h: Vec<f64>,
    v: Vec<f64>,
    rows: Vec<f64>,
}

impl Buffers {
    fn new(ms: &MapSamples) -> Buffers {
        Buffers {
            terms: ms.batch_terms(),
            h: Vec::new(),
            v: Vec::new(),
            rows: Vec::new(),
        }
    }
}

impl EdgeConstraint for Reliable<'_> {
    type State = NodeReliability;

    fn root(&self, start: [f64; 2]) -> NodeReliability {
        let n = self.samples.samples();
        let words = n.div_ceil(64);
        let mut full = vec![u64::MAX; words];
        if n % 64 != 0 {
            full[words - 1] = (1u64 << (n % 64)) - 1;
        }
        let mut last_h = Vec::new();
        let windows = self.accel.as_ref().and_then(|ac| {
            // The start's heights from the samples the steps read (AccelCheck::heights).
            let src = ac.heights.unwrap_or(self.samples);
            let mut t = src.point_terms();
            let mut h = vec![0.0; n];
            src.load(start, &mut t);
            if let Err(e) = src.heights(&t, &mut h) {
                self.record(e.to_string());
                return None;
            }
            // A history of level ground at the start's height (no increments before it).
            let u0 = match ac.input {
                Exogenous::Increments => vec![0.0; n],
                Exogenous::Heights => h.clone(),
            };
            last_h = h;
            match ac.model.start_windows(&u0) {
                Ok(w) => Some(w),
                Err(e) => {
                    self.record(e.to_string());
                    None
                }
            }
        });
        NodeReliability {
            length: 0.0,
            edge_v: full.clone(),
            next_a: self.accel.as_ref().map_or(f64::INFINITY, |a| a.ds),
            alive_v: full.clone(),
            alive_a: full,
            survivors_v: n,
            survivors_a: n,
            n,
            windows,
            last_h,
        }
    }

    fn extend(
        &self,
        parent: &NodeReliability,
        from: [f64; 2],
        to: [f64; 2],
    ) -> Option<NodeReliability> {
        self.step_edge(parent, from, to, true, None)
    }

    fn reextend(
        &self,
        parent: &NodeReliability,
        from: [f64; 2],
        to: [f64; 2],
        old: &NodeReliability,
    ) -> Option<NodeReliability> {
        self.step_edge(parent, from, to, true, Some(old))
    }

    fn max_rewire_subtree(&self) -> Option<usize> {
        self.rewire_cap
    }
}
