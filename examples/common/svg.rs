//! Small SVG plotting helpers shared by the examples (plotters, SVG backend only, no system
//! fonts): panels of polylines (curves, ellipse boundaries, link chains) with optional equal
//! aspect, a legend and point annotations, laid out side by side under one caption.
//!
//! Include it from an example with `#[path = "common/svg.rs"] mod svg;`.
#![allow(dead_code)]

use std::path::Path;

use plotters::prelude::*;

pub use plotters::chart::SeriesLabelPosition as LegendPos;
pub use plotters::style::RGBColor;

/// Any plotting or I/O failure, as a message.
pub type Error = Box<dyn std::error::Error>;

/// `((x_min, x_max), (y_min, y_max))` in data units.
pub type Range2 = ((f64, f64), (f64, f64));

pub const BLUE_: RGBColor = RGBColor(31, 119, 180);
pub const ORANGE_: RGBColor = RGBColor(230, 120, 20);
pub const GREEN_: RGBColor = RGBColor(44, 160, 44);
pub const RED_: RGBColor = RGBColor(214, 39, 40);
pub const PURPLE_: RGBColor = RGBColor(148, 103, 189);
pub const GREY_: RGBColor = RGBColor(90, 90, 90);
pub const LIGHT_GREY_: RGBColor = RGBColor(190, 190, 190);

const FONT: &str = "sans-serif";

/// Supersampling: plotters snaps coordinates to whole pixels, so everything is drawn `SS`
/// times larger and the SVG's nominal size set back to the requested one (smooth curves).
const SS: u32 = 3;

fn px(v: u32) -> u32 {
    v * SS
}

fn pxi(v: i32) -> i32 {
    v * SS as i32
}

fn font(size: u32) -> f64 {
    f64::from(px(size))
}

/// One polyline (closed or not), optionally in the legend.
#[derive(Debug, Clone)]
pub struct Shape {
    pub points: Vec<(f64, f64)>,
    pub label: Option<String>,
    pub color: RGBColor,
    pub width: u32,
    pub dashed: bool,
    /// Dot radius (px) at every vertex, 0 for none (e.g. joints of a link chain).
    pub dots: u32,
    /// Vertices (indices into `points`) whose dot is drawn hollow, a ring instead of a filled
    /// dot (e.g. samples that are not admissible).
    pub hollow: Vec<usize>,
    /// The legend symbol: a line sample or a hollow ring.
    pub key: Key,
    /// Only a legend entry: `points` are not drawn.
    pub legend_only: bool,
}

/// A shape's legend symbol.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Key {
    Line,
    Ring,
}

impl Shape {
    pub fn line(points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Shape { points, label: None, color, width: 2, dashed: false, dots: 0, hollow: Vec::new(), key: Key::Line, legend_only: false }
    }
    /// Only a legend entry: `key` drawn in `color` (a ring as [`Shape::hollow`] draws those of
    /// 3 px dots, or a line sample of width 3).
    pub fn legend_only(label: impl Into<String>, color: RGBColor, key: Key) -> Self {
        Shape { label: Some(label.into()), width: 3, dots: 3, key, legend_only: true, ..Shape::line(Vec::new(), color) }
    }
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
    pub fn dots(mut self, radius: u32) -> Self {
        self.dots = radius;
        self
    }
    /// Draws the dots of these vertices hollow (needs [`Shape::dots`]).
    pub fn hollow(mut self, vertices: impl IntoIterator<Item = usize>) -> Self {
        self.hollow = vertices.into_iter().collect();
        self
    }
}

/// A text annotation at a data point, offset in pixels, with an optional marker dot.
#[derive(Debug, Clone)]
pub struct Note {
    pub at: (f64, f64),
    pub text: String,
    pub color: RGBColor,
    /// Pixel offset of the text's top-left corner from `at` (+x right, +y down).
    pub offset: (i32, i32),
    /// Marker radius (px), 0 for none.
    pub marker: u32,
}

impl Note {
    pub fn new(at: (f64, f64), text: impl Into<String>, color: RGBColor) -> Self {
        Note { at, text: text.into(), color, offset: (8, -22), marker: 5 }
    }
    pub fn offset(mut self, dx: i32, dy: i32) -> Self {
        self.offset = (dx, dy);
        self
    }
    pub fn marker(mut self, radius: u32) -> Self {
        self.marker = radius;
        self
    }
}

/// One chart.
#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub shapes: Vec<Shape>,
    pub notes: Vec<Note>,
    /// Same data units per pixel on both axes (ellipses stay undistorted).
    pub equal_aspect: bool,
    /// Data range to show at least; `None`: the shapes' bounding box padded by 8 %.
    pub range: Option<Range2>,
    pub legend: Option<LegendPos>,
    /// Thin lines through x = 0 and y = 0.
    pub zero_lines: bool,
    /// Horizontal lines (e.g. the ground) across the whole plotting width, at these y.
    pub hlines: Vec<f64>,
    /// Logarithmic x axis (ticks at the powers of 10; x must be > 0). The default range is
    /// then padded by 8 % of the span of log10 x; `equal_aspect` does not apply.
    pub log_x: bool,
    /// A second y axis on the right with its own shapes (linear x only).
    pub secondary: Option<Secondary>,
}

/// The right-hand y axis of a [`Panel`]: its label, its range and the shapes drawn against it
/// (in the panel's legend with the others).
#[derive(Debug, Clone)]
pub struct Secondary {
    pub y_label: String,
    pub range: (f64, f64),
    pub shapes: Vec<Shape>,
}

impl Panel {
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            shapes: Vec::new(),
            notes: Vec::new(),
            equal_aspect: false,
            range: None,
            legend: None,
            zero_lines: false,
            hlines: Vec::new(),
            log_x: false,
            secondary: None,
        }
    }
}

/// Boundary of the ellipse `center + Σ_k scale·semi_axes[k]·(cos t | sin t)·axes[k]`
/// (`axes[k]` the k-th unit principal direction), `n` segments, closed. Non-finite semi-axes
/// (an unbounded direction) give an empty boundary.
pub fn ellipse_boundary(center: [f64; 2], semi_axes: [f64; 2], axes: [[f64; 2]; 2], scale: f64, n: usize) -> Vec<(f64, f64)> {
    if !semi_axes.iter().all(|s| s.is_finite()) {
        return Vec::new();
    }
    let n = n.max(8);
    (0..=n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let (a, b) = (scale * semi_axes[0] * t.cos(), scale * semi_axes[1] * t.sin());
            (center[0] + a * axes[0][0] + b * axes[1][0], center[1] + a * axes[0][1] + b * axes[1][1])
        })
        .collect()
}

/// Closed outline of a polygon given by its vertices in order (e.g. a polytope's
/// counter-clockwise `boundary_2d`): the vertices, then the first again. Empty for no vertices.
pub fn polygon_outline(vertices: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v = vertices.to_vec();
    if let Some(&first) = vertices.first() {
        v.push(first);
    }
    v
}

/// Segment through `center` along unit `dir`, half-length `len`.
pub fn axis_segment(center: [f64; 2], dir: [f64; 2], len: f64) -> Vec<(f64, f64)> {
    vec![(center[0] - len * dir[0], center[1] - len * dir[1]), (center[0] + len * dir[0], center[1] + len * dir[1])]
}

/// Bounding box of the finite points of `shapes` (and notes), `None` when there are none.
pub fn bbox(shapes: &[Shape], notes: &[Note]) -> Option<Range2> {
    let pts = shapes.iter().flat_map(|s| s.points.iter().copied()).chain(notes.iter().map(|n| n.at));
    let mut r: Option<Range2> = None;
    for (x, y) in pts.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        r = Some(match r {
            None => ((x, x), (y, y)),
            Some(((x0, x1), (y0, y1))) => ((x0.min(x), x1.max(x)), (y0.min(y), y1.max(y))),
        });
    }
    r
}

/// Union of two ranges.
pub fn union(a: Range2, b: Range2) -> Range2 {
    ((a.0.0.min(b.0.0), a.0.1.max(b.0.1)), (a.1.0.min(b.1.0), a.1.1.max(b.1.1)))
}

/// `r` grown by `frac` of its extent on every side (a degenerate side gets ±0.5).
pub fn pad(r: Range2, frac: f64) -> Range2 {
    let grow = |(a, b): (f64, f64)| {
        let d = b - a;
        if d > 0.0 { (a - frac * d, b + frac * d) } else { (a - 0.5, b + 0.5) }
    };
    (grow(r.0), grow(r.1))
}

/// `r` widened along one axis so one data unit spans the same number of pixels on both axes
/// of a `w × h` px plotting area.
pub fn equal_aspect(r: Range2, (w, h): (u32, u32)) -> Range2 {
    let ((x0, x1), (y0, y1)) = r;
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let (dx, dy) = (x1 - x0, y1 - y0);
    if dx / w > dy / h {
        let half = 0.5 * dx * h / w;
        let c = 0.5 * (y0 + y1);
        ((x0, x1), (c - half, c + half))
    } else {
        let half = 0.5 * dy * w / h;
        let c = 0.5 * (x0 + x1);
        ((c - half, c + half), (y0, y1))
    }
}

/// A "nice" factor (1, 2 or 5 × 10ᵏ) no larger than `target / max_len`, so that a length of
/// `max_len` drawn at that scale is at most `target`.
pub fn nice_scale(max_len: f64, target: f64) -> f64 {
    if !(max_len.is_finite() && max_len > 0.0 && target > 0.0) {
        return 1.0;
    }
    let raw = target / max_len;
    let p = 10f64.powf(raw.log10().floor());
    [5.0, 2.0, 1.0].iter().map(|m| m * p).find(|&s| s <= raw).unwrap_or(p)
}

/// Renders `panels` side by side (one row) under `caption` into an SVG document.
pub fn render(size: (u32, u32), caption: &str, panels: &[Panel]) -> Result<String, Error> {
    let mut buf = String::new();
    let big = (px(size.0), px(size.1));
    {
        let root = SVGBackend::with_string(&mut buf, big).into_drawing_area();
        root.fill(&WHITE)?;
        let body = if caption.is_empty() {
            root.clone()
        } else {
            root.margin(px(8), 0, 0, 0).titled(caption, (FONT, font(20)).into_font().color(&BLACK))?.margin(px(6), 0, 0, 0)
        };
        let cells = body.split_evenly((1, panels.len().max(1)));
        for (cell, panel) in cells.iter().zip(panels) {
            draw_panel(cell, panel)?;
        }
        root.present()?;
    }
    let from = format!("<svg width=\"{}\" height=\"{}\"", big.0, big.1);
    let to = format!("<svg width=\"{}\" height=\"{}\"", size.0, size.1);
    Ok(buf.replacen(&from, &to, 1))
}

/// [`render`] and write to `path`.
pub fn write(path: &Path, size: (u32, u32), caption: &str, panels: &[Panel]) -> Result<(), Error> {
    let svg = render(size, caption, panels)?;
    std::fs::write(path, svg).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(cell: &DrawingArea<DB, plotters::coord::Shift>, panel: &Panel) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    let area =
        if panel.title.is_empty() { cell.clone() } else { cell.margin(px(4), 0, 0, 0).titled(&panel.title, (FONT, font(15)).into_font().color(&BLACK))? };
    let (margin, x_lab, y_lab) = (px(12), px(45), px(62));
    let builder = || {
        let mut b = ChartBuilder::on(&area);
        b.margin(margin).margin_right(margin + px(14)).x_label_area_size(x_lab).y_label_area_size(y_lab);
        b
    };
    if panel.log_x {
        let r = panel.range.or_else(|| log_x_bbox(&panel.shapes, &panel.notes)).unwrap_or(((1.0, 10.0), (0.0, 1.0)));
        let ((x0, x1), (y0, y1)) = r;
        let mut chart = builder().build_cartesian_2d((x0..x1).log_scale(), y0..y1)?;
        return draw_chart(&mut chart, panel, r, &|v: &f64| log_tick(*v));
    }
    let mut r = match (panel.range, bbox(&panel.shapes, &panel.notes)) {
        (Some(r), _) => r,
        (None, Some(b)) => pad(b, 0.08),
        (None, None) => ((0.0, 1.0), (0.0, 1.0)),
    };
    if panel.equal_aspect {
        // Measure the plotting area first (building a chart without a caption draws nothing).
        let probe = builder().build_cartesian_2d(0f64..1f64, 0f64..1f64)?;
        r = equal_aspect(r, probe.plotting_area().dim_in_pixel());
    }
    let ((x0, x1), (y0, y1)) = r;
    let fx = |v: &f64| tick(*v, x1 - x0);
    let Some(sec) = &panel.secondary else {
        let mut chart = builder().build_cartesian_2d(x0..x1, y0..y1)?;
        return draw_chart(&mut chart, panel, r, &fx);
    };
    let mut b = builder();
    b.right_y_label_area_size(y_lab);
    let (s0, s1) = sec.range;
    let mut chart = b.build_cartesian_2d(x0..x1, y0..y1)?.set_secondary_coord(x0..x1, s0..s1);
    let fs = |v: &f64| tick(*v, s1 - s0);
    chart
        .configure_secondary_axes()
        .y_desc(sec.y_label.as_str())
        .label_style((FONT, font(13)))
        .axis_desc_style((FONT, font(15)))
        .axis_style(GREY_.stroke_width(px(1)))
        .y_label_formatter(&fs)
        .y_labels(8)
        .draw()?;
    for s in sec.shapes.iter().filter(|s| !s.points.is_empty()) {
        let style = s.color.stroke_width(px(s.width));
        let drawn = if s.dashed {
            chart.draw_secondary_series(DashedLineSeries::new(s.points.iter().copied(), pxi(6), pxi(4), style))?
        } else {
            chart.draw_secondary_series(LineSeries::new(s.points.iter().copied(), style))?
        };
        if let Some(l) = &s.label {
            drawn.label(l.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + pxi(22), y)], style));
        }
    }
    draw_chart(&mut chart, panel, r, &fx)
}

/// The default range of a panel with a log x axis: the bounding box of the points with x > 0,
/// padded by 8 % of its extent in log10 x and in y.
fn log_x_bbox(shapes: &[Shape], notes: &[Note]) -> Option<Range2> {
    let log = |(x, y): (f64, f64)| (x.log10(), y);
    let shapes: Vec<Shape> = shapes.iter().map(|s| Shape { points: s.points.iter().copied().filter(|p| p.0 > 0.0).map(log).collect(), ..s.clone() }).collect();
    let notes: Vec<Note> = notes.iter().filter(|n| n.at.0 > 0.0).map(|n| Note { at: log(n.at), ..n.clone() }).collect();
    let ((lx0, lx1), y) = pad(bbox(&shapes, &notes)?, 0.08);
    Some(((10f64.powf(lx0), 10f64.powf(lx1)), y))
}

/// Draws the mesh, the shapes, the notes and the legend of `panel` on `chart` (linear or log x).
fn draw_chart<'a, DB, X>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, plotters::coord::types::RangedCoordf64>>,
    panel: &Panel,
    r: Range2,
    fx: &dyn Fn(&f64) -> String,
) -> Result<(), Error>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let ((x0, x1), (y0, y1)) = r;
    let fy = |v: &f64| tick(*v, y1 - y0);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style((FONT, font(13)))
        .axis_desc_style((FONT, font(15)))
        .light_line_style(RGBColor(240, 240, 240).stroke_width(px(1)))
        .bold_line_style(RGBColor(215, 215, 215).stroke_width(px(1)))
        .axis_style(GREY_.stroke_width(px(1)))
        .set_all_tick_mark_size(px(4))
        .x_label_formatter(fx)
        .y_label_formatter(&fy)
        .x_labels(8)
        .y_labels(8)
        .max_light_lines(4)
        .draw()?;
    for &y in &panel.hlines {
        if y0 <= y && y <= y1 {
            chart.draw_series(LineSeries::new([(x0, y), (x1, y)], LIGHT_GREY_.stroke_width(px(2))))?;
        }
    }
    if panel.zero_lines {
        let style = LIGHT_GREY_.stroke_width(px(1));
        if y0 < 0.0 && 0.0 < y1 {
            chart.draw_series(LineSeries::new([(x0, 0.0), (x1, 0.0)], style))?;
        }
        if x0 < 0.0 && 0.0 < x1 {
            chart.draw_series(LineSeries::new([(0.0, y0), (0.0, y1)], style))?;
        }
    }
    let mut any_label = false;
    for s in &panel.shapes {
        if s.legend_only {
            if let Some(l) = &s.label {
                any_label = true;
                let (r, c, style) = (hollow_radius(s.dots), s.color, s.color.stroke_width(px(s.width)));
                let entry = chart.draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?.label(l.as_str());
                match s.key {
                    Key::Ring => entry.legend(move |(x, y)| {
                        EmptyElement::at((x + pxi(11), y)) + Circle::new((0, 0), r, WHITE.filled()) + Circle::new((0, 0), r, c.stroke_width(px(2)))
                    }),
                    Key::Line => entry.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + pxi(22), y)], style)),
                };
            }
            continue;
        }
        if s.points.is_empty() {
            continue;
        }
        let style = s.color.stroke_width(px(s.width));
        let drawn = if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), pxi(6), pxi(4), style))?
        } else {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), style))?
        };
        if let Some(l) = &s.label {
            any_label = true;
            drawn.label(l.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + pxi(22), y)], style));
        }
        if s.dots > 0 {
            let r = px(s.dots);
            let c = s.color;
            let filled = s.points.iter().enumerate().filter(|(i, _)| !s.hollow.contains(i));
            chart.draw_series(filled.map(|(_, &p)| Circle::new(p, r, c.filled())))?;
            // Hollow: a white disc under a ring, so the line does not show through.
            let r = hollow_radius(s.dots);
            let hollow = s.hollow.iter().filter_map(|&i| s.points.get(i).copied());
            chart.draw_series(hollow.map(|p| EmptyElement::at(p) + Circle::new((0, 0), r, WHITE.filled()) + Circle::new((0, 0), r, c.stroke_width(px(2)))))?;
        }
    }
    for n in &panel.notes {
        let style = (FONT, font(14)).into_font().color(&n.color);
        let c = n.color;
        let offset = (pxi(n.offset.0), pxi(n.offset.1));
        let el = EmptyElement::at(n.at) + Circle::new((0, 0), px(n.marker), c.filled()) + Text::new(n.text.clone(), offset, style);
        chart.draw_series(std::iter::once(el))?;
    }
    if let (Some(pos), true) = (panel.legend.clone(), any_label) {
        chart
            .configure_series_labels()
            .position(pos)
            .margin(px(8))
            .legend_area_size(px(30))
            .label_font((FONT, font(14)))
            .background_style(WHITE.mix(0.9))
            .border_style(GREY_.stroke_width(px(1)))
            .draw()?;
    }
    Ok(())
}

/// Radius (px, supersampled) of the ring that replaces a dot of radius `dots` (nominal px).
fn hollow_radius(dots: u32) -> u32 {
    px(dots + 1)
}

/// Tick label of a log axis: the value without trailing zeros (10, 100, 1000; 0.5).
fn log_tick(v: f64) -> String {
    let t = format!("{v:.6}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Tick label: the fewest decimals (at least one) that show `v` exactly at the scale of the
/// axis span, and never "-0.0".
fn tick(v: f64, span: f64) -> String {
    let eps = 1e-9 * span.abs().max(f64::MIN_POSITIVE);
    let v = if v.abs() < eps { 0.0 } else { v };
    for d in 1..=6 {
        let p = 10f64.powi(d);
        if ((v * p).round() / p - v).abs() < eps {
            return format!("{v:.*}", d as usize);
        }
    }
    format!("{v:.6}")
}
