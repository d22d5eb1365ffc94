//! Line charts (e.g. maximum attainable speed against slope, acceleration traces).

use std::path::Path;

use plotters::prelude::*;

use crate::palette::categorical_color;
use crate::{
    FONT, MIN_CHART_PX, Result, VizError, canvas, check_png_path, check_side, draw_err,
    ensure_font, save_png,
};

/// One named curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// `(x, y)` points in drawing order.
    pub points: Vec<(f64, f64)>,
}

/// A line chart description.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// Title.
    pub title: String,
    /// X-axis label.
    pub x_label: String,
    /// Y-axis label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Size in pixels `(width, height)`, each between [`crate::MIN_CHART_PX`] and
    /// [`crate::MAX_SIDE_PX`].
    pub size: (u32, u32),
}

/// Draws `chart` as a PNG at `path`, written atomically (no half-written file on failure).
/// Errors ([`VizError::Invalid`]) when `path` does not end in `.png` or a side of
/// [`LineChart::size`] is out of range; [`VizError::Write`] when the file cannot be written.
pub fn line_chart(chart: &LineChart, path: &Path) -> Result<()> {
    check_png_path(path)?;
    check_side(path, "the chart width", chart.size.0, MIN_CHART_PX)?;
    check_side(path, "the chart height", chart.size.1, MIN_CHART_PX)?;
    ensure_font();
    let pts = || {
        chart
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    if pts().next().is_none() {
        return Err(VizError::Empty {
            path: path.to_path_buf(),
            message: "no finite points".into(),
        });
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts() {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = if y1 > y0 { 0.05 * (y1 - y0) } else { 1.0 };
    let (y0, y1) = (y0 - pad, y1 + pad);

    let (width, height) = chart.size;
    let mut buf = canvas(path, width, height)?;
    {
        let backend = BitMapBackend::<plotters::backend::RGBPixel>::with_buffer_and_format(
            &mut buf,
            (width, height),
        )
        .map_err(|e| draw_err(path, e))?;
        draw_chart(chart, backend.into_drawing_area(), (x0..x1, y0..y1), path)?;
    }
    save_png(path, &buf, width, height)
}

/// Draws the axes, the curves and the legend of `chart` on `root` over the ranges given.
fn draw_chart(
    chart: &LineChart,
    root: DrawingArea<BitMapBackend<'_, plotters::backend::RGBPixel>, plotters::coord::Shift>,
    (xs, ys): (std::ops::Range<f64>, std::ops::Range<f64>),
    path: &Path,
) -> Result<()> {
    root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
    let mut ctx = ChartBuilder::on(&root)
        .caption(&chart.title, (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(xs, ys)
        .map_err(|e| draw_err(path, e))?;
    ctx.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .draw()
        .map_err(|e| draw_err(path, e))?;
    for (k, s) in chart.series.iter().enumerate() {
        let (r, g, b) = categorical_color(k);
        let color = RGBColor(r, g, b);
        ctx.draw_series(LineSeries::new(
            s.points.iter().copied(),
            color.stroke_width(2),
        ))
        .map_err(|e| draw_err(path, e))?
        .label(&s.name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
    }
    if chart.series.len() > 1 || chart.series.first().is_some_and(|s| !s.name.is_empty()) {
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .draw()
            .map_err(|e| draw_err(path, e))?;
    }
    root.present().map_err(|e| draw_err(path, e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_a_chart_file() {
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("c.png");
        let chart = LineChart {
            title: "test".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                name: "sin".into(),
                points: (0..50)
                    .map(|i| (i as f64, (i as f64 / 5.0).sin()))
                    .collect(),
            }],
            size: (400, 300),
        };
        line_chart(&chart, &path).expect("draw");
        assert!(std::fs::metadata(&path).expect("file").len() > 1000);
        let small = LineChart {
            size: (MIN_CHART_PX, MIN_CHART_PX),
            ..chart.clone()
        };
        line_chart(&small, &path).expect("the smallest chart draws");
        for size in [(0, 300), (400, 1), (400, 100_000)] {
            let bad = LineChart {
                size,
                ..chart.clone()
            };
            let e = line_chart(&bad, &path).expect_err("size").to_string();
            assert!(e.contains("between 120 and 10000 px"), "{e}");
        }
        let e = line_chart(&chart, &dir.path().join("c.svg"))
            .expect_err("not png")
            .to_string();
        assert!(e.contains("must end in `.png`"), "{e}");
        let e = line_chart(&chart, &dir.path().join("missing/c.png"))
            .expect_err("no dir")
            .to_string();
        assert!(e.contains("does not exist"), "{e}");
        let empty = LineChart {
            series: vec![],
            ..chart
        };
        assert!(matches!(
            line_chart(&empty, &path),
            Err(VizError::Empty { .. })
        ));
    }
}
