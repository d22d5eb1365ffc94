//! Drawing helpers of the `ch5` study: contour lines by marching squares (drawn as overlay
//! segments over a colour-ramped raster), raster figures with overlays, and line charts.

use std::path::Path;

use anyhow::Context as _;
use ormp_viz::{LegendKind, LineChart, Overlay, RasterStyle, Rgb, Series, line_chart};
use terrain_field::Grid;

/// Dark grey of the contour lines.
pub(crate) const CONTOUR: Rgb = (70, 70, 70);
/// Red of the START / GOAL markers.
pub(crate) const ENDPOINTS: Rgb = (220, 30, 30);

/// The segments (pairs of world points, for [`Overlay::segments`]) of the contour lines of
/// `grid` at `levels`, by marching squares between the centres of every `stride`-th cell.
/// A saddle square joins its crossings in edge order (either reading is a valid contour).
pub(crate) fn contour_segments(grid: &Grid<f64>, levels: &[f64], stride: usize) -> Vec<[f64; 2]> {
    let s = stride.max(1);
    let (nc, nr) = (grid.ncols(), grid.nrows());
    let mut out = Vec::new();
    if nc <= s || nr <= s {
        return out;
    }
    let v = |c: usize, r: usize| grid.data()[grid.index(c, r)];
    let mut c = 0;
    while c + s < nc {
        let mut r = 0;
        while r + s < nr {
            let corners = [(c, r), (c + s, r), (c + s, r + s), (c, r + s)];
            let vals = corners.map(|(c, r)| v(c, r));
            if vals.iter().all(|x| !grid.is_nodata(*x)) {
                let pts = corners.map(|(c, r)| grid.cell_center(c, r));
                for &level in levels {
                    square_segments(&pts, &vals, level, &mut out);
                }
            }
            r += s;
        }
        c += s;
    }
    out
}

/// The contour segments of one square (corners counter-clockwise from the south-west).
fn square_segments(pts: &[[f64; 2]; 4], vals: &[f64; 4], level: f64, out: &mut Vec<[f64; 2]>) {
    let mut cross: Vec<[f64; 2]> = Vec::with_capacity(4);
    for k in 0..4 {
        let (a, b) = (k, (k + 1) % 4);
        let (va, vb) = (vals[a], vals[b]);
        if (va >= level) != (vb >= level) {
            let t = (level - va) / (vb - va);
            cross.push([
                pts[a][0] + t * (pts[b][0] - pts[a][0]),
                pts[a][1] + t * (pts[b][1] - pts[a][1]),
            ]);
        }
    }
    for pair in cross.chunks_exact(2) {
        out.push(pair[0]);
        out.push(pair[1]);
    }
}

/// Levels every `step` between the grid's extremes.
pub(crate) fn levels(grid: &Grid<f64>, step: f64) -> Vec<f64> {
    let Some((lo, hi)) = grid.min_max() else {
        return Vec::new();
    };
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi && out.len() < 1000 {
        out.push(v);
        v += step;
    }
    out
}

/// An overlay of contour segments.
pub(crate) fn contour_overlay(grid: &Grid<f64>, step: f64, stride: usize, label: &str) -> Overlay {
    Overlay {
        points: contour_segments(grid, &levels(grid, step), stride),
        color: CONTOUR,
        width: 1,
        closed: false,
        marker: 0,
        label: Some(label.to_string()),
        segments: true,
    }
}

/// START and GOAL as markers.
pub(crate) fn endpoints(start: [f64; 2], goal: [f64; 2]) -> Overlay {
    Overlay::markers(vec![start, goal], ENDPOINTS, 6, "START, GOAL")
}

/// A continuous-ramp raster figure with overlays.
pub(crate) fn raster(
    grid: &Grid<f64>,
    title: &str,
    value_label: &str,
    legend: LegendKind,
    overlays: &[Overlay],
    path: &Path,
) -> anyhow::Result<()> {
    let style = RasterStyle {
        title: title.into(),
        value_label: value_label.into(),
        legend,
        max_side_px: 800,
    };
    ormp_viz::render_raster_with(grid, &style, overlays, path)
        .with_context(|| format!("drawing {}", path.display()))
}

/// A line chart.
pub(crate) fn chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: Vec<Series>,
) -> anyhow::Result<()> {
    line_chart(
        &LineChart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            size: (1000, 520),
        },
        path,
    )
    .with_context(|| format!("drawing {}", path.display()))
}

/// `values[k]` against `k * dx`, from index `from` on.
pub(crate) fn series(name: &str, dx: f64, values: &[f64], from: usize) -> Series {
    Series {
        name: name.into(),
        points: values
            .iter()
            .enumerate()
            .skip(from)
            .map(|(k, v)| (k as f64 * dx, *v))
            .collect(),
    }
}

/// Records `name` in the output list.
pub(crate) fn push(outputs: &mut Vec<String>, name: &str) {
    outputs.push(name.to_string());
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_field::GeoRef;

    #[test]
    fn contours_of_a_cone_are_closed_rings_at_the_right_radius() {
        // h = 10 - r on 1 m cells centred on (20, 20): the 5 m contour is the circle r = 5.
        let g = Grid::from_fn(41, 41, GeoRef::with_cellsize(1.0), |c, r| {
            let (x, y) = (c as f64 + 0.5 - 20.5, r as f64 + 0.5 - 20.5);
            10.0 - x.hypot(y)
        })
        .expect("grid");
        let seg = contour_segments(&g, &[5.0], 1);
        assert!(seg.len() >= 40 && seg.len() % 2 == 0, "{}", seg.len());
        for p in &seg {
            let r = (p[0] - 20.5).hypot(p[1] - 20.5);
            assert!((r - 5.0).abs() < 0.1, "r = {r}");
        }
        assert_eq!(levels(&g, 2.0).first().copied(), Some(-18.0));
    }
}
