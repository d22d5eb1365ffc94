//! An `ormp_viz::html` report with two figures drawn by `ormp-viz`, checked in headless
//! Chromium by `xtask::check_html` (every image loads, the screenshot is not blank), and a
//! report with one deliberately broken image that must fail. Without Chromium both tests
//! print the skip message and pass. Set `ORMP_HTML_TEST_OUT` to a directory to keep the
//! good report and its screenshot there for a look.

use std::path::{Path, PathBuf};

use ormp_viz::html::{Figure, HtmlReport, NoticeLevel, Section, Table};
use ormp_viz::{LegendKind, LineChart, RasterStyle, Series, line_chart, render_raster};
use terrain_field::{GeoRef, Grid};
use xtask::check_html::{self, Outcome, SKIP_MESSAGE};

/// Draws a 60 x 40 height map with a colour bar and a two-curve line chart into `dir`.
fn figures(dir: &Path) -> (PathBuf, PathBuf) {
    let grid = Grid::from_fn(60, 40, GeoRef::with_cellsize(5.0), |c, r| {
        let (x, y) = (c as f64 / 8.0, r as f64 / 6.0);
        2.0 * x.sin() * y.cos() + 0.05 * c as f64
    })
    .expect("grid");
    let style = RasterStyle {
        title: "Terrain height".into(),
        value_label: "height (m)".into(),
        legend: LegendKind::Continuous {
            min: None,
            max: None,
        },
        max_side_px: 480,
    };
    let map = dir.join("height.png");
    render_raster(&grid, &style, &map).expect("raster");
    let curve = |name: &str, v0: f64| Series {
        name: name.into(),
        points: (0..=30)
            .map(|k| (k as f64, (v0 - 0.02 * (k * k) as f64).max(0.0)))
            .collect(),
    };
    let chart = LineChart {
        title: "Maximum attainable speed".into(),
        x_label: "slope (deg)".into(),
        y_label: "speed (m/s)".into(),
        series: vec![curve("LETE sand", 18.0), curve("clay", 14.0)],
        size: (640, 400),
    };
    let speed = dir.join("speed.png");
    line_chart(&chart, &speed).expect("chart");
    (map, speed)
}

fn report(map: &Path, speed: &Path) -> HtmlReport {
    let mut legs = Table::new(["leg", "length (m)", "reliability", "soil"]);
    for (leg, len, r, soil) in [
        ("A-B", "412.5", "0.97", "LETE sand"),
        ("B-C", "1288.0", "0.91", "clay"),
        ("C-D", "96.25", "0.88", "clay"),
    ] {
        legs.push_row([leg, len, r, soil]);
    }
    HtmlReport::new("Mission report: HMMWV, synthetic map")
        .subtitle("Reliability-based path, target 0.90")
        .section(
            Section::new("Summary")
                .paragraph(
                    "The planned path is **1.80 km** long; the figures come from \
                     `ormp-viz` and the numbers from `report.json`.",
                )
                .key_values([("seed", "2024"), ("target", "0.90"), ("MMR", "0.87")])
                .notice(
                    NoticeLevel::Failure,
                    "**Target not met**: the mission mobility reliability is 0.87 < 0.90.",
                )
                .notice(
                    NoticeLevel::Warning,
                    "The surrogate extrapolates on leg C-D.",
                )
                .table(legs),
        )
        .section(
            Section::new("Figures")
                .figure(
                    Figure::from_png_file(map, "Terrain height (m).", "a coloured height map")
                        .expect("map figure"),
                )
                .figure(
                    Figure::from_png_file(speed, "Speed against slope.", "two falling curves")
                        .expect("speed figure"),
                ),
        )
}

/// The test-only hook: `html` with the base64 of its first data URI corrupted (a run of
/// `*`, which is not in the base64 alphabet, in the middle of the payload). The public API
/// cannot produce this: it encodes every figure itself.
fn break_first_image(html: &str) -> String {
    let prefix = "data:image/png;base64,";
    let start = html.find(prefix).expect("a data URI") + prefix.len();
    let len = html[start..].find('"').expect("its closing quote");
    assert!(len > 200, "a payload of {len} characters");
    let mid = start + len / 2;
    format!("{}{}{}", &html[..mid], "*".repeat(40), &html[mid + 40..])
}

#[test]
fn a_report_with_two_figures_loads_and_renders_in_chromium() {
    let dir = tempfile::tempdir().expect("tmp");
    let (map, speed) = figures(dir.path());
    let path = dir.path().join("report.html");
    report(&map, &speed).write(&path).expect("write the report");
    let shot = dir.path().join("report.png");
    match check_html::run(&path, Some(&shot)).expect("the report passes the check") {
        Outcome::Skipped(message) => {
            assert_eq!(message, SKIP_MESSAGE);
            eprintln!("{message}");
        }
        Outcome::Checked(checked) => {
            eprintln!("{checked}");
            assert_eq!((checked.images_loaded, checked.images_total), (2, 2));
            assert_eq!(
                (checked.shot.width, checked.shot.height),
                check_html::WINDOW
            );
            assert_eq!(checked.shot.background, [255, 255, 255]);
            assert_eq!(checked.screenshot.as_deref(), Some(shot.as_path()));
            if let Some(out) = std::env::var_os("ORMP_HTML_TEST_OUT") {
                let out = PathBuf::from(out);
                std::fs::create_dir_all(&out).expect("the kept-output directory");
                std::fs::copy(&path, out.join("report.html")).expect("keep the report");
                std::fs::copy(&shot, out.join("report.png")).expect("keep the screenshot");
            }
        }
    }
}

#[test]
fn a_report_with_a_broken_image_fails_the_images_loaded_check() {
    let dir = tempfile::tempdir().expect("tmp");
    let (map, _) = figures(dir.path());
    let good = HtmlReport::new("Broken figure")
        .section(
            Section::new("One figure").figure(
                Figure::from_png_file(&map, "Its data URI is corrupted below.", "broken")
                    .expect("figure"),
            ),
        )
        .to_string();
    let path = dir.path().join("broken.html");
    std::fs::write(&path, break_first_image(&good)).expect("write the broken report");
    match check_html::run(&path, None) {
        Ok(Outcome::Skipped(message)) => {
            assert_eq!(message, SKIP_MESSAGE);
            eprintln!("{message}");
        }
        Ok(Outcome::Checked(checked)) => panic!("a broken image passed: {checked}"),
        Err(e) => {
            let real = path.canonicalize().expect("canonical path");
            assert_eq!(
                e.to_string(),
                format!(
                    "only 0 of the 1 images of {} loaded (a broken or missing figure)",
                    real.display()
                )
            );
        }
    }
}
