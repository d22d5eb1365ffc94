//! The reliability constraints of R-RRT* / MC-RRT* (Sec. 5.2.4) on a small map: every node of
//! a planned tree carries exactly the per-sample survival its root path gives when driven
//! afresh (so rewiring kept the descendants right), every node meets both targets, and the
//! goal path's `MMR_v` and `MMR_a` equal a direct count over the samples written here without
//! the planner's code (the speed at every speed point, the ARX recursion at every step),
//! with rewires bounded to 8 descendants (the default with an acceleration check) and
//! unbounded.

use narx_ensemble::base::{BaseModel, Learner};
use narx_ensemble::{Exogenous, Lags, NarxData, NarxModel, Series};
use planners::rrt::{AccelCheck, Reliable, SpeedCheck};
use planners::{EdgeConstraint, Obstacles, RrtOptions, rrt_star};
use reliability::mmr::{MapSamples, MapSamplesOptions};
use reliability::smr::model::SpeedModel;
use terrain_field::tables::builtin::table_5_1;
use terrain_field::{GeoRef, Grid};

/// `V = 12 - 0.5 slope_deg + 0.05 (phi - 30)`: a closed-form speed model of the Ch. 5 inputs.
struct Linear;

impl SpeedModel for Linear {
    fn dim(&self) -> usize {
        7
    }
    fn predict(
        &self,
        x: &[f64],
        mean: &mut [f64],
        _std: Option<&mut [f64]>,
    ) -> reliability::Result<()> {
        for (m, r) in mean.iter_mut().zip(x.chunks_exact(7)) {
            *m = 12.0 - 0.5 * r[0] + 0.05 * (r[5] - 30.0);
        }
        Ok(())
    }
}

/// A hill of 7 m on a 120 m square (steepest grade about 17 deg), soils 1 and 5.
fn map() -> (Grid<f64>, Grid<i32>) {
    let geo = GeoRef::with_cellsize(1.0);
    let h = Grid::from_fn(120, 120, geo, |c, r| {
        let (x, y) = (c as f64 + 0.5 - 60.0, r as f64 + 0.5 - 60.0);
        7.0 * (-(x * x + y * y) / (2.0 * 15.0 * 15.0)).exp()
    })
    .expect("height");
    let ids = Grid::from_fn(120, 120, geo, |c, _| if c < 60 { 1 } else { 5 }).expect("ids");
    (h, ids)
}

/// The ARX `a_k = 0.6 a_{k-1} - 0.1 a_{k-2} + 4 u_k - u_{k-1}` on increments, fitted
/// exactly from noise-free data.
fn arx() -> NarxModel {
    let lags = Lags::new(2, 2);
    let mut series = Vec::new();
    for s in 0..3u64 {
        let n = 400;
        let u: Vec<f64> = (0..n)
            .map(|k| (0.37 * k as f64 + s as f64).sin() * 0.05 + 0.01 * ((k * 7 + 3) % 5) as f64)
            .collect();
        let mut a = vec![0.0; n];
        for k in 2..n {
            a[k] = 0.6 * a[k - 1] - 0.1 * a[k - 2] + 4.0 * u[k] - u[k - 1];
        }
        series.push(Series { u, a });
    }
    let data = NarxData::build(&series, lags, lags.first_step()).expect("data");
    NarxModel::Single(BaseModel::fit(&Learner::Linear, &data, lags, 0).expect("fit"))
}

#[test]
fn every_node_carries_what_its_path_gives_and_the_goal_path_matches_a_direct_count() {
    let (h, ids) = map();
    let ms = MapSamples::new(
        &table_5_1(),
        Some(&h),
        &ids,
        &MapSamplesOptions {
            n: 200,
            seed: 4,
            energy: 0.99,
            node_spacing: 1.0,
        },
    )
    .expect("samples");
    let model = arx();
    let speed = || SpeedCheck {
        model: &Linear,
        threshold: 4.5,
        target: 0.9,
        spacing: 2.0,
        slope_step: 1.0,
    };
    let accel = || AccelCheck {
        model: &model,
        threshold: 1.2,
        target: 0.9,
        ds: 1.0,
        input: Exogenous::Increments,
        heights: None,
    };
    for cap in [Some(8), None] {
        let rel = Reliable::new(&ms, Some(speed()), Some(accel()))
            .expect("constraint")
            .with_rewire_cap(cap);
        let ws = Obstacles::new([0.5, 0.5, 119.5, 119.5], vec![], vec![]).expect("ws");
        let opts = RrtOptions {
            iterations: 600,
            range: 8.0,
            goal_bias: 0.1,
            seed: 2,
            ..RrtOptions::default()
        };
        let (start, goal) = ([10.0, 60.0], [110.0, 60.0]);
        let res = rrt_star(&ws, &rel, start, goal, &opts).expect("plan");
        assert!(rel.take_error().is_none());
        let probe = rel.drive_all(&[start, goal]).expect("drive");
        let probe2 = rel.drive_all(&[start, [60.0, 110.0], goal]).expect("drive");
        assert!(
            res.found(),
            "no path in {} iterations, {} nodes; straight {} {}; around {} {}",
            res.iterations,
            res.nodes,
            probe.mmr_v(),
            probe.mmr_a(),
            probe2.mmr_v(),
            probe2.mmr_a()
        );
        // Every node: its state is its root path driven afresh, bit for bit, and meets both targets.
        for (i, st) in res.states.iter().enumerate() {
            let mut path = vec![res.tree[i].p];
            let mut k = i;
            while let Some(p) = res.tree[k].parent {
                path.push(res.tree[p].p);
                k = p;
            }
            path.reverse();
            let fresh = rel
                .drive(&path)
                .expect("a tree node's path meets the targets");
            assert_eq!(&fresh, st, "node {i}");
            assert!(st.mmr_v() >= 0.9 && st.mmr_a() >= 0.9);
        }
        // The straight line crosses the hill's steep flanks: the planner must have gone round.
        // Shortcutting keeps both targets, and its end state is its path driven afresh.
        let (short, st) = planners::rrt::shortcut(&ws, &rel, &res.path);
        let st = st.expect("the planned path itself is accepted");
        assert_eq!(rel.drive(&short).as_ref(), Some(&st));
        assert!(st.mmr_v() >= 0.9 && st.mmr_a() >= 0.9);
        let short_len: f64 = short
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        assert!(short_len <= res.cost + 1e-9);
        let straight = rel.drive_all(&[start, goal]).expect("drive");
        let goal_state = res.goal_state.clone().expect("state");
        assert!(
            straight.mmr_v() < 0.9,
            "straight MMR_v {}",
            straight.mmr_v()
        );
        assert!(res.cost > 100.0);
        // A direct count on the goal path.
        let (mv, ma) = direct_count(&ms, &model, &res.path);
        assert_eq!(mv, goal_state.survivors_v, "MMR_v");
        assert_eq!(ma, goal_state.survivors_a, "MMR_a");
    }
    let rel = Reliable::new(&ms, Some(speed()), Some(accel())).expect("constraint");
    // Root state of an acceleration check starts every sample alive.
    let root = rel.root([10.0, 60.0]);
    assert_eq!((root.survivors_v, root.survivors_a), (200, 200));
}

/// Survivors of the speed check (points every 2 m from the start) and of the acceleration
/// check (steps every 1 m), counted sample by sample.
fn direct_count(ms: &MapSamples, model: &NarxModel, path: &[[f64; 2]]) -> (usize, usize) {
    let n = ms.samples();
    let heights_at = |p: [f64; 2]| -> Vec<f64> {
        let mut t = ms.point_terms();
        let mut buf = vec![0.0; n];
        ms.load(p, &mut t);
        ms.heights(&t, &mut buf).expect("h");
        buf
    };
    let mut t_terms = ms.point_terms();
    // Points by arc length, with the heading of the segment each lies on.
    let total: f64 = path
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    let locate = |s: f64| -> ([f64; 2], [f64; 2]) {
        let mut acc = 0.0;
        for w in path.windows(2) {
            let l = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            if s <= acc + l + 1e-9 {
                let d = [(w[1][0] - w[0][0]) / l, (w[1][1] - w[0][1]) / l];
                let t = s - acc;
                return ([w[0][0] + t * d[0], w[0][1] + t * d[1]], d);
            }
            acc += l;
        }
        (path[path.len() - 1], [1.0, 0.0])
    };
    // Speed: on every edge of length L, ceil(L / 2) points equally spaced, the end included.
    let mut mobile = vec![true; n];
    for w in path.windows(2) {
        let l = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        let d = [(w[1][0] - w[0][0]) / l, (w[1][1] - w[0][1]) / l];
        let m = (l / 2.0).ceil().max(1.0) as usize;
        for j in 1..=m {
            let t = l * j as f64 / m as f64;
            let p = [w[0][0] + t * d[0], w[0][1] + t * d[1]];
            let hi = heights_at([p[0] + 0.5 * d[0], p[1] + 0.5 * d[1]]);
            let lo = heights_at([p[0] - 0.5 * d[0], p[1] - 0.5 * d[1]]);
            let id = ms.soil_at(p).expect("soil");
            ms.load(p, &mut t_terms);
            let mut phi = vec![0.0; n];
            ms.soil_values(id, 4, &t_terms, &mut phi).expect("phi");
            for k in 0..n {
                let slope = (hi[k] - lo[k]).max(0.0).atan().to_degrees();
                if 12.0 - 0.5 * slope + 0.05 * (phi[k] - 30.0) < 4.5 {
                    mobile[k] = false;
                }
            }
        }
    }
    // The ARX recursion per sample from rest on level ground.
    let mut smooth = vec![true; n];
    let mut last = heights_at(path[0]);
    let (mut a1, mut a2, mut u1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut s = 1.0;
    while s <= total + 1e-9 {
        let h = heights_at(locate(s).0);
        for j in 0..n {
            let u = h[j] - last[j];
            let a = 0.6 * a1[j] - 0.1 * a2[j] + 4.0 * u - u1[j];
            if a.abs() > 1.2 {
                smooth[j] = false;
            }
            (a2[j], a1[j], u1[j], last[j]) = (a1[j], a, u, h[j]);
        }
        s += 1.0;
    }
    let _ = model;
    (
        mobile.iter().filter(|&&m| m).count(),
        smooth.iter().filter(|&&m| m).count(),
    )
}

/// The acceleration check reads its heights from `AccelCheck::heights` when given: the same
/// samples with the mean lifted by 40 m give the same per-sample acceleration survival as
/// the samples themselves (an increments model does not see a constant offset), whereas a
/// mean tilted along the path changes it; samples of another count are refused.
#[test]
fn the_acceleration_check_reads_the_heights_it_is_given() {
    let (h, ids) = map();
    let opts = MapSamplesOptions {
        n: 100,
        seed: 4,
        energy: 0.99,
        node_spacing: 1.0,
    };
    let ms = MapSamples::new(&table_5_1(), Some(&h), &ids, &opts).expect("samples");
    let lifted = ms
        .with_height_mean(h.map(|v| v + 40.0))
        .expect("lifted mean");
    let tilted = ms
        .with_height_mean(
            Grid::from_fn(120, 120, *h.geo(), |c, r| {
                h.data()[r * 120 + c] + 0.3 * c as f64
            })
            .expect("tilted"),
        )
        .expect("tilted mean");
    let model = arx();
    let check = |heights: Option<&MapSamples>| {
        let ac = AccelCheck {
            model: &model,
            threshold: 1.7,
            target: 0.5,
            ds: 1.0,
            input: Exogenous::Increments,
            heights,
        };
        let rel = Reliable::new(&ms, None, Some(ac)).expect("constraint");
        let st = rel
            .drive_all(&[[10.0, 60.0], [110.0, 60.0]])
            .expect("drive");
        (0..100).map(|s| st.smooth(s)).collect::<Vec<bool>>()
    };
    let own = check(None);
    let some = own.iter().filter(|b| **b).count();
    assert!(some > 0 && some < 100, "{some} of 100 survive the hill");
    assert_eq!(check(Some(&lifted)), own);
    assert_ne!(check(Some(&tilted)), own);
    let fewer = MapSamples::new(
        &table_5_1(),
        Some(&h),
        &ids,
        &MapSamplesOptions { n: 50, ..opts },
    )
    .expect("samples");
    let ac = AccelCheck {
        model: &model,
        threshold: 1.2,
        target: 0.5,
        ds: 1.0,
        input: Exogenous::Increments,
        heights: Some(&fewer),
    };
    assert!(Reliable::new(&ms, None, Some(ac)).is_err());
}
