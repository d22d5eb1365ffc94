//! Lines and markers over a raster map: planned paths, network edges, obstacle outlines.

use std::path::Path;

use plotters::prelude::*;

use crate::raster::{Area, Rgb};
use crate::{FONT, Result, draw_err};

/// A polyline (or a set of points) in world coordinates drawn over a map.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// Vertices in world coordinates (m).
    pub points: Vec<[f64; 2]>,
    /// Colour.
    pub color: Rgb,
    /// Line width in pixels (0: no line, markers only).
    pub width: u32,
    /// Join the last vertex to the first.
    pub closed: bool,
    /// Draw a disc of this radius (pixels) at every vertex (0: none).
    pub marker: u32,
    /// Legend text (`None`: no legend entry).
    pub label: Option<String>,
    /// Draw the polyline as separate segments: vertices 2k and 2k+1 (network edges).
    pub segments: bool,
}

impl Overlay {
    /// A labelled path of width 3.
    pub fn path(points: Vec<[f64; 2]>, color: Rgb, label: impl Into<String>) -> Self {
        Overlay {
            points,
            color,
            width: 3,
            closed: false,
            marker: 0,
            label: Some(label.into()),
            segments: false,
        }
    }

    /// Labelled markers (e.g. starts and goals).
    pub fn markers(
        points: Vec<[f64; 2]>,
        color: Rgb,
        radius: u32,
        label: impl Into<String>,
    ) -> Self {
        Overlay {
            points,
            color,
            width: 0,
            closed: false,
            marker: radius,
            label: Some(label.into()),
            segments: false,
        }
    }
}

/// Where the map sits on the canvas.
pub(crate) struct MapFrame {
    pub left: i32,
    pub top: i32,
    pub size: (u32, u32),
    /// `[xmin, ymin, xmax, ymax]` in world units.
    pub extent: [f64; 4],
}

impl MapFrame {
    fn pixel(&self, p: [f64; 2]) -> (i32, i32) {
        let [x0, y0, x1, y1] = self.extent;
        let (w, h) = (self.size.0 as f64, self.size.1 as f64);
        let px = self.left as f64 + (p[0] - x0) / (x1 - x0) * w;
        let py = self.top as f64 + h - (p[1] - y0) / (y1 - y0) * h;
        (px.round() as i32, py.round() as i32)
    }
}

/// Draws the overlays clipped to nothing (callers give points on the map) and their legend
/// entries from `(lx, ly)` down.
pub(crate) fn draw_overlays(
    root: &Area<'_>,
    frame: &MapFrame,
    overlays: &[Overlay],
    lx: i32,
    mut ly: i32,
    path: &Path,
) -> Result<()> {
    let font = (FONT, 14).into_font().color(&BLACK);
    for o in overlays {
        let c = RGBColor(o.color.0, o.color.1, o.color.2);
        let px: Vec<(i32, i32)> = o.points.iter().map(|&p| frame.pixel(p)).collect();
        if o.width > 0 && px.len() >= 2 {
            let style = c.stroke_width(o.width);
            if o.segments {
                for w in px.chunks_exact(2) {
                    root.draw(&PathElement::new(vec![w[0], w[1]], style))
                        .map_err(|e| draw_err(path, e))?;
                }
            } else {
                let mut line = px.clone();
                if o.closed {
                    line.push(px[0]);
                }
                root.draw(&PathElement::new(line, style))
                    .map_err(|e| draw_err(path, e))?;
            }
        }
        if o.marker > 0 {
            for &q in &px {
                root.draw(&Circle::new(q, o.marker, c.filled()))
                    .map_err(|e| draw_err(path, e))?;
                root.draw(&Circle::new(q, o.marker, BLACK))
                    .map_err(|e| draw_err(path, e))?;
            }
        }
        if let Some(label) = &o.label {
            if o.width > 0 {
                root.draw(&PathElement::new(
                    vec![(lx, ly + 8), (lx + 18, ly + 8)],
                    c.stroke_width(o.width.max(2)),
                ))
                .map_err(|e| draw_err(path, e))?;
            } else {
                root.draw(&Circle::new((lx + 9, ly + 8), o.marker.max(3), c.filled()))
                    .map_err(|e| draw_err(path, e))?;
            }
            root.draw_text(label, &font, (lx + 24, ly + 1))
                .map_err(|e| draw_err(path, e))?;
            ly += 22;
        }
    }
    Ok(())
}
