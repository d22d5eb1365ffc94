//! The human reports of a mission run: `report.md` and `report.html` say the same things,
//! the numbers and what they mean, from one list of sections ([`sections`]).

use std::path::Path;

use ormp_viz::html::{Figure, HtmlReport, NoticeLevel, Section};

use crate::error::{MissionError, Result};
use crate::outputs::{MissionReport, TargetCheck, figures};
use crate::pipeline::Outcome;
use crate::spec::PlannerKind;
use crate::verify::Share;

/// One block of a report section.
enum Block {
    Text(String),
    Pairs(Vec<(String, String)>),
    Notice(NoticeLevel, String),
}

fn share(s: &Share) -> String {
    format!(
        "{:.4} (95 % interval {:.4}-{:.4}, {} samples)",
        s.value, s.ci95.0, s.ci95.1, s.samples
    )
}

fn verdict(name: &str, t: &TargetCheck, unverified: &str) -> Block {
    match (t.estimate, t.met, t.met_with_95_confidence) {
        (Some(e), Some(true), Some(true)) => Block::Notice(
            NoticeLevel::Info,
            format!(
                "**{name} target met**: {:.4} >= {} (even the 95 % lower bound {:.4} is).",
                e.value, t.target, e.ci95.0
            ),
        ),
        (Some(e), Some(true), _) => Block::Notice(
            NoticeLevel::Warning,
            format!(
                "**{name} target met by the estimate but not with 95 % confidence**: {:.4} >= \
                 {}, lower bound {:.4}. More samples would tell.",
                e.value, t.target, e.ci95.0
            ),
        ),
        (Some(e), _, _) => Block::Notice(
            NoticeLevel::Failure,
            format!(
                "**{name} target not met**: {:.4} < {} (95 % interval {:.4}-{:.4}).",
                e.value, t.target, e.ci95.0, e.ci95.1
            ),
        ),
        _ => Block::Notice(
            NoticeLevel::Warning,
            format!("**{name} not verified** ({unverified})."),
        ),
    }
}

/// The verification's section: MMR_v on fresh samples and the physics re-check.
fn verification_section(o: &Outcome, r: &MissionReport<'_>) -> (String, Vec<Block>) {
    let s = &o.mission.spec;
    let vr = r.verification;
    let add_up = if vr.mmr_v.value < vr.min_point_smr {
        " Failures at many correlated points add up: the path's MMR_v is below its weakest \
         point's SMR."
    } else {
        ""
    };
    let mut v = vec![Block::Text(format!(
        "MMR_v is the probability that the vehicle stays above {} m/s at every point of the \
         path (Eq. 5.10). On {} fresh samples of the {} fields, which the planner never saw, \
         it is {}. The weakest single point has an SMR of {:.4}.{add_up}",
        s.thresholds.speed,
        vr.mmr_v.samples,
        if s.height.is_some() {
            "height and soil"
        } else {
            "slope- and soil-ID (Eq. 3.28)"
        },
        share(&vr.mmr_v),
        vr.min_point_smr
    ))];
    if let Some(m) = r.path.planning_mmr_v {
        v.push(Block::Text(format!(
            "On the planner's own {} samples the path's MMR_v was {m:.4}{}.",
            s.monte_carlo.planning,
            r.path
                .planning_mmr_a
                .map(|a| format!(" and its MMR_a by the acceleration model {a:.4}"))
                .unwrap_or_default()
        )));
    }
    if let Some(p) = r.physics {
        v.push(Block::Text(format!(
            "The physics re-check drove the path on {} fresh terrains (grid-sampled heights, \
             fresh soils) with the simulators themselves: mobile at every speed point on {} \
             by the speed simulator against {} by the surrogate (the two agree at {:.1} % of \
             the points); the ride with a cornering speed profile kept |a| <= {} m/s^2 to the \
             end on {} terrains (MMR_a {}, |a| averaged over each {} m of travel), median \
             largest |a| {:.2} m/s^2, worst {:.2}; in the raw 200 Hz record median largest \
             {:.2}, worst {:.2}{}.",
            p.terrains,
            share(&p.mmr_v_simulator),
            share(&p.mmr_v_surrogate),
            100.0 * p.point_agreement,
            s.thresholds.accel,
            (p.mmr_a.value * p.terrains as f64).round(),
            share(&p.mmr_a),
            s.ride.ds,
            p.max_accel.0,
            p.max_accel.1,
            p.max_raw_accel.0,
            p.max_raw_accel.1,
            if p.rides_incomplete > 0 {
                format!("; {} rides did not reach the end", p.rides_incomplete)
            } else {
                String::new()
            }
        )));
    }
    v.extend(model_disagrees(r));
    ("Verification".to_string(), v)
}

/// A notice when the acceleration model passed the path on the planning samples but the ride
/// simulator fails it on the fresh terrains, clearly (the upper end of the 95 % interval is
/// below the target): the model, not the sampling, is then at fault.
fn model_disagrees(r: &MissionReport<'_>) -> Option<Block> {
    let (Some(m), Some(p)) = (r.path.planning_mmr_a, r.physics) else {
        return None;
    };
    let target = r.targets.accel.target;
    if m < target || p.mmr_a.ci95.1 >= target {
        return None;
    }
    let peaks = r
        .accel_model
        .as_ref()
        .map(|a| {
            format!(
                " On its held-out ride the model's largest |a| was {:.2} m/s^2 against {:.2} \
                 by the simulator.",
                a.score.test_max_predicted, a.score.test_max_true
            )
        })
        .unwrap_or_default();
    Some(Block::Notice(
        NoticeLevel::Failure,
        format!(
            "**The acceleration model is optimistic on this path**: it gave MMR_a {m:.4} on \
             the planning samples, the ride simulator {:.4} (95 % interval {:.4}-{:.4}), \
             with a median largest |a| of {:.2} m/s^2 over the fresh terrains.{peaks} A \
             model trained on more rides (`accel.rides`) may fit the peaks better.",
            p.mmr_a.value, p.mmr_a.ci95.0, p.mmr_a.ci95.1, p.max_accel.0
        ),
    ))
}

/// The acceleration model's section (MC-RRT* only).
fn accel_section(o: &Outcome, r: &MissionReport<'_>) -> Option<(String, Vec<Block>)> {
    let (Some(a), Some(stage)) = (&r.accel_model, &o.accel) else {
        return None;
    };
    let sc = a.score;
    Some((
        "Acceleration model".to_string(),
        vec![Block::Text(format!(
            "MC-RRT* stepped a {} model of the vertical acceleration (Eq. 5.11: lags of \
                 the height increments and of its own output, every {} m) along its edges, \
                 {}; {} training rows, output delay {}. On a held-out ride of {} samples, \
                 recursing from rest as the planner does, its error is {:.3} m/s^2 rms against \
                 {:.3} for predicting 0; largest |a| {:.2} m/s^2 predicted, {:.2} by the \
                 simulator. {}",
            sc.method,
            a.ds,
            sc.source,
            sc.training_rows,
            a.output_delay,
            sc.test_samples,
            sc.test_rmse_from_rest,
            sc.test_rms_true,
            sc.test_max_predicted,
            sc.test_max_true,
            if stage.cached {
                "Taken from the cache."
            } else {
                "Built in this run."
            }
        ))],
    ))
}

fn sections(o: &Outcome, r: &MissionReport<'_>) -> Vec<(String, Vec<Block>)> {
    let s = &o.mission.spec;
    let mut out = Vec::new();
    out.push((
        "Result".to_string(),
        vec![
            Block::Text(format!(
                "{} found a path of **{:.0} m** from ({}, {}) to ({}, {}) (straight line {:.0} \
                 m), {} vertices, in `path.csv`.",
                s.planner.kind.name(),
                r.path.length,
                s.start[0],
                s.start[1],
                s.goal[0],
                s.goal[1],
                (s.goal[0] - s.start[0]).hypot(s.goal[1] - s.start[1]),
                r.path.path.len()
            )),
            verdict("MMR_v", &r.targets.speed, "no verification samples"),
            verdict(
                "MMR_a",
                &r.targets.accel,
                if s.height.is_some() {
                    "physics_terrains is 0"
                } else {
                    "a slope-ID map has no heights to ride"
                },
            ),
        ],
    ));
    out.push(verification_section(o, r));
    out.push(maps_section(r, s.targets.speed));
    let su = &r.surrogate;
    out.push((
        "Speed surrogate".to_string(),
        vec![Block::Text(format!(
            "A Kriging model of the maximum attainable speed, learnt by AK-MCS with U \
             learning (Eqs. 5.7-5.9) from {} simulator calls ({}); final least U {}; {:.2} % of \
             its {} population rows lie below the threshold. {}",
            su.calls,
            su.stop,
            su.final_min_u.map_or("-".into(), |u| format!("{u:.2}")),
            100.0 * su.pf_population,
            su.population,
            if o.speed.cached {
                "Taken from the cache."
            } else {
                "Trained in this run."
            }
        ))],
    ));
    out.extend(accel_section(o, r));
    out.push((
        "Settings".to_string(),
        vec![Block::Pairs(vec![
            ("planner".into(), s.planner.kind.name().into()),
            (
                "iterations".into(),
                if matches!(s.planner.kind, PlannerKind::AStar | PlannerKind::Dijkstra) {
                    "none (a graph search)".into()
                } else {
                    r.path.iterations.to_string()
                },
            ),
            ("tree / graph nodes".into(), r.path.nodes.to_string()),
            (
                "speed points every".into(),
                format!("{} m", r.settings.speed_spacing),
            ),
            if s.height.is_some() {
                ("grade over".into(), format!("{} m", r.settings.slope_step))
            } else {
                ("slope".into(), "the slope ID's field (no heights)".into())
            },
            (
                "Monte Carlo".into(),
                if s.height.is_some() {
                    format!(
                        "{} planning, {} verification samples, {} physics terrains",
                        s.monte_carlo.planning,
                        s.monte_carlo.verification,
                        s.monte_carlo.physics_terrains
                    )
                } else {
                    format!(
                        "{} samples per ID pair (SMR), {} verification samples",
                        s.monte_carlo.planning, s.monte_carlo.verification,
                    )
                },
            ),
            ("seed".into(), s.seed.to_string()),
        ])],
    ));
    out
}

fn maps_section(r: &MissionReport<'_>, target: f64) -> (String, Vec<Block>) {
    (
        "Maps".to_string(),
        vec![
            Block::Pairs(
                vec![
                    (
                        "grid".into(),
                        format!(
                            "{} x {} cells of {} m",
                            r.maps.size.0, r.maps.size.1, r.maps.cellsize
                        ),
                    ),
                    match (r.maps.height_range, &r.maps.slope_cells) {
                        (Some((lo, hi)), _) => (
                            "height".into(),
                            format!("{lo:.1}-{hi:.1} m ({} NODATA cells)", r.maps.height_nodata),
                        ),
                        (None, Some(c)) => (
                            "slope cells".into(),
                            c.iter()
                                .map(|(k, v)| format!("{k}: {v}"))
                                .collect::<Vec<_>>()
                                .join(", "),
                        ),
                        (None, None) => ("height".into(), "none".into()),
                    },
                    ("table".into(), r.maps.table.clone()),
                    (
                        "soil cells".into(),
                        r.maps
                            .soil_cells
                            .iter()
                            .map(|(k, v)| format!("{k}: {v}"))
                            .collect::<Vec<_>>()
                            .join(", "),
                    ),
                    (
                        "GO cells".into(),
                        format!(
                            "{} of {} ({:.1} %), cells of {} m, R_v = {}",
                            r.gonogo.go,
                            r.gonogo.cells,
                            100.0 * r.gonogo.go as f64 / r.gonogo.cells.max(1) as f64,
                            r.gonogo.cellsize,
                            target
                        ),
                    ),
                ]
                .into_iter()
                .chain((!r.kl_terms.is_empty()).then(|| {
                    (
                        "KL terms".into(),
                        format!(
                            "{} (one expansion per correlation length, the heights' first)",
                            r.kl_terms
                                .iter()
                                .map(usize::to_string)
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                }))
                .collect(),
            ),
            Block::Text(if r.maps.slope_cells.is_some() {
                "A cell is GO when the vehicle reaches the speed threshold in at least R_v of \
                 the planning samples of its slope ID's and soil ID's distributions (Eqs. \
                 4.8, 4.15)."
                    .into()
            } else {
                "A cell is GO when the vehicle reaches the speed threshold on its steepest \
                 grade in at least R_v of the planning samples (Eqs. 5.33-5.36)."
                    .into()
            }),
        ],
    )
}

/// `report.md`.
pub fn markdown(o: &Outcome, r: &MissionReport<'_>) -> String {
    let mut md = format!("# Mission `{}`\n\n", o.mission.spec.name);
    for (h, blocks) in sections(o, r) {
        md.push_str(&format!("## {h}\n\n"));
        for b in blocks {
            match b {
                Block::Text(t) => md.push_str(&format!("{t}\n\n")),
                Block::Notice(_, t) => md.push_str(&format!("> {t}\n\n")),
                Block::Pairs(p) => {
                    md.push_str("| | |\n|---|---|\n");
                    for (k, v) in p {
                        md.push_str(&format!("| {k} | {v} |\n"));
                    }
                    md.push('\n');
                }
            }
        }
    }
    md.push_str("## Figures\n\n");
    for (f, caption) in figures(r.maps.slope_cells.is_some()) {
        md.push_str(&format!("![{f}]({f})\n\n*{caption}*\n\n"));
    }
    md
}

/// `report.html`, with the figures of `dir` embedded.
pub fn write_html(o: &Outcome, r: &MissionReport<'_>, dir: &Path) -> Result<()> {
    let mut rep = HtmlReport::new(format!("Mission {}", o.mission.spec.name)).subtitle(format!(
        "ORMP {}: {} from ({}, {}) to ({}, {})",
        env!("CARGO_PKG_VERSION"),
        o.mission.spec.planner.kind.name(),
        o.mission.spec.start[0],
        o.mission.spec.start[1],
        o.mission.spec.goal[0],
        o.mission.spec.goal[1]
    ));
    for (h, blocks) in sections(o, r) {
        let mut sec = Section::new(h);
        for b in blocks {
            sec = match b {
                Block::Text(t) => sec.paragraph(t),
                Block::Notice(l, t) => sec.notice(l, t),
                Block::Pairs(p) => sec.key_values(p),
            };
        }
        rep.push_section(sec);
    }
    let mut figs = Section::new("Figures");
    for (f, caption) in figures(r.maps.slope_cells.is_some()) {
        let fig =
            Figure::from_png_file(dir.join(f), caption, f).map_err(|e| MissionError::Figure {
                path: dir.join(f),
                source: e,
            })?;
        figs = figs.figure(fig);
    }
    rep.push_section(figs);
    let path = dir.join("report.html");
    rep.write(&path)
        .map_err(|e| MissionError::Figure { path, source: e })
}
