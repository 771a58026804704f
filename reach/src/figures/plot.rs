//! Panels of line plots on a [`Canvas`]: linear or logarithmic axes with ticks, tick labels and titles,
//! grid lines, a legend in the emptiest corner, optional equal aspect (task-space projections) and, for an
//! oblique 3D view, an axis triad and a scale bar instead of ticks.

use super::canvas::{Align, Canvas, Clip, Dash, Marker, Rgb, TextStyle};

/// Font sizes and strokes, in pixels.
const FONT: f64 = 20.0;
const TITLE_FONT: f64 = 23.0;
const TICK_LEN: f64 = 7.0;
const GRID: Rgb = Rgb(228, 228, 228);
const FRAME: Rgb = Rgb(60, 60, 60);
const TEXT: Rgb = Rgb(20, 20, 20);

/// One curve (and its markers) in data coordinates.
#[derive(Clone, Debug)]
pub struct Line {
    pub label: Option<String>,
    pub points: Vec<(f64, f64)>,
    pub color: Rgb,
    pub width: f64,
    pub dash: Dash,
    /// Markers drawn over the curve, not in the legend.
    pub markers: Vec<((f64, f64), Marker)>,
    /// Their size [px].
    pub marker_size: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    Linear,
    Log,
}

#[derive(Clone, Debug)]
pub struct Axis {
    pub label: String,
    pub scale: Scale,
    /// Fit the data exactly (a time axis) instead of padding it by a few per cent.
    pub tight: bool,
}

/// One plot.
#[derive(Clone, Debug)]
pub struct Panel {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub lines: Vec<Line>,
    /// One data unit is as long on x as on y (task-space projections).
    pub equal_aspect: bool,
    /// No ticks or numbers (an oblique view): instead the projected unit x, y, z axes (view plane, y up)
    /// as a triad and a scale bar of this length and label.
    pub oblique: Option<Oblique>,
    /// Extra legend-only entries (a marker and its meaning: "start", "end").
    pub legend_markers: Vec<(Marker, String)>,
    /// Draw the legend inside the plot (else the layout may draw it below the panels).
    pub legend_inside: bool,
}

#[derive(Clone, Debug)]
pub struct Oblique {
    pub triad: [(f64, f64); 3],
    pub scale_bar: (f64, String),
}

/// A figure: panels on a grid, filled row by row.
#[derive(Clone, Debug)]
pub struct Layout {
    pub width: usize,
    pub height: usize,
    pub title: Option<String>,
    pub cols: usize,
    pub panels: Vec<Panel>,
    /// The first panel's legend entries in one row under all panels.
    pub legend_below: bool,
}

/// Data range → pixels on one axis.
#[derive(Clone, Copy, Debug)]
struct Map {
    lo: f64,
    hi: f64,
    p0: f64,
    p1: f64,
    log: bool,
}

impl Map {
    fn at(&self, v: f64) -> f64 {
        let (v, lo, hi) = if self.log {
            // Non-positive values sit on the bottom of a log axis.
            (if v > 0.0 { v.log10() } else { f64::NEG_INFINITY }, self.lo.log10(), self.hi.log10())
        } else {
            (v, self.lo, self.hi)
        };
        let v = v.max(lo - 0.02 * (hi - lo));
        self.p0 + (v - lo) / (hi - lo) * (self.p1 - self.p0)
    }
}

/// Unrotated text in the text colour.
fn style(size: f64, h: Align, v: Align) -> TextStyle {
    TextStyle { size, h, v, rotated: false, color: TEXT }
}

/// A tick: value, label (markup), major.
type Tick = (f64, String, bool);

fn minus(s: String) -> String {
    match s.strip_prefix('-') {
        Some(rest) => format!("−{rest}"),
        None => s,
    }
}

/// "Nice" ticks (1, 2, 5 × 10^k) covering [lo, hi] with about `n` steps.
fn linear_ticks(lo: f64, hi: f64, n: f64) -> Vec<Tick> {
    let raw = (hi - lo) / n;
    let mag = 10f64.powf(raw.log10().floor());
    let step =
        [1.0, 2.0, 2.5, 5.0, 10.0].into_iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let decimals =
        (-(step.log10().floor()) + if (step / mag - 2.5).abs() < 1e-9 { 1.0 } else { 0.0 }).max(0.0) as usize;
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
            (v, minus(format!("{v:.decimals$}")), true)
        })
        .collect()
}

/// Decades (labelled 10^k) and, when there are few decades, 2..9 × 10^k minor ticks.
fn log_ticks(lo: f64, hi: f64) -> Vec<Tick> {
    let (d0, d1) = (lo.log10().round() as i32, hi.log10().round() as i32);
    let every = ((d1 - d0) as f64 / 7.0).ceil().max(1.0) as i32;
    let mut ticks = Vec::new();
    for d in d0..=d1 {
        let v = 10f64.powi(d);
        let label =
            if (d - d0) % every == 0 { format!("10^{{{}}}", minus(d.to_string())) } else { String::new() };
        ticks.push((v, label, true));
        if d1 - d0 <= 6 && d < d1 {
            ticks.extend((2..10).map(|m| (m as f64 * v, String::new(), false)));
        }
    }
    ticks
}

/// Data range of one axis over every line and marker.
fn data_range(panel: &Panel, pick: impl Fn(&(f64, f64)) -> f64, log: bool) -> (f64, f64) {
    let mut values: Vec<f64> = panel
        .lines
        .iter()
        .flat_map(|l| l.points.iter().chain(l.markers.iter().map(|(p, _)| p)))
        .map(&pick)
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .collect();
    if values.is_empty() {
        return if log { (1e-6, 1.0) } else { (0.0, 1.0) };
    }
    values.sort_by(f64::total_cmp);
    let max = values[values.len() - 1];
    let min = if log {
        // The first per cent of the positive values sets the bottom, but no more than six decades below
        // the top: an e(t) of exactly 0 or 1e-15 at the start would otherwise squash the plot.
        values[values.len() / 100].max(max * 1e-6)
    } else {
        values[0]
    };
    (min, max)
}

fn axis_range(axis: &Axis, (min, max): (f64, f64)) -> (f64, f64) {
    match axis.scale {
        Scale::Log => {
            let lo = 10f64.powf(min.log10().floor());
            let mut hi = 10f64.powf(max.log10().ceil());
            if hi <= lo {
                hi = lo * 10.0;
            }
            (lo, hi)
        }
        Scale::Linear => {
            let (mut lo, mut hi) = (min, max);
            if hi - lo < 1e-12 * lo.abs().max(1.0) {
                lo -= 0.5 * lo.abs().max(1e-3);
                hi += 0.5 * hi.abs().max(1e-3);
            }
            if !axis.tight {
                let pad = 0.04 * (hi - lo);
                (lo - pad, hi + pad)
            } else {
                (lo, hi)
            }
        }
    }
}

fn ticks(axis: &Axis, lo: f64, hi: f64, n: f64) -> Vec<Tick> {
    match axis.scale {
        Scale::Log => log_ticks(lo, hi),
        Scale::Linear => linear_ticks(lo, hi, n),
    }
}

/// Draws the layout onto a new canvas.
pub fn render(layout: &Layout) -> Canvas {
    let mut c = Canvas::new(layout.width, layout.height);
    let top = match &layout.title {
        Some(t) => {
            c.text(
                t,
                (layout.width as f64 / 2.0, 12.0),
                style(TITLE_FONT * 1.1, Align::Center, Align::Start),
            );
            TITLE_FONT * 1.1 * 1.6 + 12.0
        }
        None => 0.0,
    };
    let cols = layout.cols.max(1);
    let rows = layout.panels.len().div_ceil(cols).max(1);
    let below = if layout.legend_below && !layout.panels.is_empty() {
        let row = c.text_size("Hg", FONT).1 * 1.3 + 12.0;
        legend_row(&mut c, &layout.panels[0], layout.height as f64 - row - 10.0, row);
        row + 14.0
    } else {
        0.0
    };
    let cell_w = layout.width as f64 / cols as f64;
    let cell_h = (layout.height as f64 - top - below) / rows as f64;
    for (i, panel) in layout.panels.iter().enumerate() {
        let (r, k) = (i / cols, i % cols);
        let cell = Clip {
            x0: k as f64 * cell_w,
            y0: top + r as f64 * cell_h,
            x1: (k + 1) as f64 * cell_w,
            y1: top + (r + 1) as f64 * cell_h,
        };
        draw_panel(&mut c, panel, cell);
    }
    c
}

fn draw_panel(c: &mut Canvas, panel: &Panel, cell: Clip) {
    let log_x = panel.x.scale == Scale::Log;
    let log_y = panel.y.scale == Scale::Log;
    let (mut xlo, mut xhi) = axis_range(&panel.x, data_range(panel, |p| p.0, log_x));
    let (mut ylo, mut yhi) = axis_range(&panel.y, data_range(panel, |p| p.1, log_y));

    // Margins: the y tick labels' width is known only once the ticks are, which do not depend on it.
    let line_h = c.text_size("Hg", FONT).1;
    let title_h = if panel.title.is_empty() { 8.0 } else { c.text_size(&panel.title, TITLE_FONT).1 + 14.0 };
    let mut y_ticks = ticks(&panel.y, ylo, yhi, 5.0);
    let tick_w = if panel.oblique.is_some() {
        0.0
    } else {
        y_ticks.iter().map(|t| c.text_size(&t.1, FONT).0).fold(0.0, f64::max) + TICK_LEN + 8.0
    };
    let ylabel_w = if panel.y.label.is_empty() { 0.0 } else { line_h + 10.0 };
    let xlabel_h = if panel.x.label.is_empty() { 0.0 } else { line_h + 6.0 };
    let xtick_h = if panel.oblique.is_some() { 0.0 } else { line_h * 1.25 + TICK_LEN };
    let area = Clip {
        x0: cell.x0 + 14.0 + ylabel_w + tick_w,
        y0: cell.y0 + title_h,
        x1: cell.x1 - 24.0,
        y1: cell.y1 - 14.0 - xlabel_h - xtick_h,
    };
    if panel.equal_aspect {
        // Widen the range of the shorter side so that one unit is as many pixels on both axes, centred.
        let (w, h) = (area.x1 - area.x0, area.y1 - area.y0);
        let per = ((xhi - xlo) / w).max((yhi - ylo) / h);
        let (cx, cy) = ((xlo + xhi) / 2.0, (ylo + yhi) / 2.0);
        (xlo, xhi) = (cx - per * w / 2.0, cx + per * w / 2.0);
        (ylo, yhi) = (cy - per * h / 2.0, cy + per * h / 2.0);
        y_ticks = ticks(&panel.y, ylo, yhi, 5.0);
    }
    let mx = Map { lo: xlo, hi: xhi, p0: area.x0, p1: area.x1, log: log_x };
    let my = Map { lo: ylo, hi: yhi, p0: area.y1, p1: area.y0, log: log_y };
    let x_ticks = ticks(&panel.x, xlo, xhi, ((area.x1 - area.x0) / 110.0).clamp(3.0, 10.0));

    // Title, grid, curves, frame, ticks, labels, legend.
    if !panel.title.is_empty() {
        c.text(
            &panel.title,
            ((area.x0 + area.x1) / 2.0, cell.y0 + 6.0),
            style(TITLE_FONT, Align::Center, Align::Start),
        );
    }
    let inside = |p: f64, a: f64, b: f64| p >= a.min(b) - 0.5 && p <= a.max(b) + 0.5;
    if panel.oblique.is_none() {
        for (v, _, major) in &x_ticks {
            let x = mx.at(*v);
            if *major && inside(x, area.x0, area.x1) {
                c.fill_rect(x - 0.5, area.y0, x + 0.5, area.y1, GRID);
            }
        }
        for (v, _, major) in &y_ticks {
            let y = my.at(*v);
            if *major && inside(y, area.y0, area.y1) {
                c.fill_rect(area.x0, y - 0.5, area.x1, y + 0.5, GRID);
            }
        }
    }
    let to_px = |p: &(f64, f64)| (mx.at(p.0), my.at(p.1));
    let mut pixels: Vec<(f64, f64)> = Vec::new();
    for line in &panel.lines {
        let pts: Vec<(f64, f64)> = line.points.iter().map(to_px).collect();
        c.polyline(&pts, line.width, line.dash, line.color, area);
        pixels.extend(pts);
    }
    for line in &panel.lines {
        for (p, m) in &line.markers {
            let at = to_px(p);
            c.marker(at, line.marker_size, *m, line.color);
            // A legend must not hide a marker: weigh it as much as a stretch of curve.
            pixels.extend(std::iter::repeat_n(at, 50));
        }
    }
    c.stroke_rect(area.x0 - 1.0, area.y0 - 1.0, area.x1 + 1.0, area.y1 + 1.0, 1.3, FRAME);
    if panel.oblique.is_none() {
        for (v, label, major) in &x_ticks {
            let x = mx.at(*v);
            if !inside(x, area.x0, area.x1) {
                continue;
            }
            let len = if *major { TICK_LEN } else { TICK_LEN * 0.55 };
            c.fill_rect(x - 0.6, area.y1, x + 0.6, area.y1 + len, FRAME);
            if !label.is_empty() {
                c.text(label, (x, area.y1 + TICK_LEN + 4.0), style(FONT, Align::Center, Align::Start));
            }
        }
        for (v, label, major) in &y_ticks {
            let y = my.at(*v);
            if !inside(y, area.y0, area.y1) {
                continue;
            }
            let len = if *major { TICK_LEN } else { TICK_LEN * 0.55 };
            c.fill_rect(area.x0 - len, y - 0.6, area.x0, y + 0.6, FRAME);
            if !label.is_empty() {
                c.text(label, (area.x0 - TICK_LEN - 5.0, y), style(FONT, Align::End, Align::Center));
            }
        }
    }
    if !panel.x.label.is_empty() {
        let y = area.y1 + xtick_h + 6.0;
        c.text(&panel.x.label, ((area.x0 + area.x1) / 2.0, y), style(FONT, Align::Center, Align::Start));
    }
    if !panel.y.label.is_empty() {
        let x = cell.x0 + 10.0;
        c.text(
            &panel.y.label,
            (x, (area.y0 + area.y1) / 2.0),
            TextStyle { size: FONT, h: Align::Center, v: Align::Start, rotated: true, color: TEXT },
        );
    }
    if let Some(o) = &panel.oblique {
        draw_triad(c, o, area);
        draw_scale_bar(c, o, area, (mx.p1 - mx.p0) / (mx.hi - mx.lo));
    }
    if panel.legend_inside {
        draw_legend(c, panel, area, &pixels);
    }
}

fn draw_triad(c: &mut Canvas, o: &Oblique, area: Clip) {
    let origin = (area.x0 + 60.0, area.y1 - 60.0);
    for ((dx, dy), name) in o.triad.iter().zip(["x", "y", "z"]) {
        let end = (origin.0 + 42.0 * dx, origin.1 - 42.0 * dy);
        c.polyline(&[origin, end], 2.0, Dash::Solid, FRAME, area);
        let label = (origin.0 + 56.0 * dx, origin.1 - 56.0 * dy);
        c.text(name, label, style(FONT * 0.9, Align::Center, Align::Center));
    }
}

fn draw_scale_bar(c: &mut Canvas, o: &Oblique, area: Clip, px_per_unit: f64) {
    let len = o.scale_bar.0 * px_per_unit;
    let (x1, y) = (area.x1 - 30.0, area.y1 - 30.0);
    c.fill_rect(x1 - len, y - 1.5, x1, y + 1.5, FRAME);
    c.fill_rect(x1 - len, y - 7.0, x1 - len + 2.0, y + 7.0, FRAME);
    c.fill_rect(x1 - 2.0, y - 7.0, x1, y + 7.0, FRAME);
    c.text(&o.scale_bar.1, (x1 - len / 2.0, y - 10.0), style(FONT * 0.9, Align::Center, Align::End));
}

/// The legend entries of a panel: its labelled lines, then its legend-only markers.
fn legend_entries(panel: &Panel) -> Vec<(Option<&Line>, Option<Marker>, &str)> {
    let mut entries: Vec<(Option<&Line>, Option<Marker>, &str)> =
        panel.lines.iter().filter_map(|l| l.label.as_deref().map(|s| (Some(l), None, s))).collect();
    entries.extend(panel.legend_markers.iter().map(|(m, s)| (None, Some(*m), s.as_str())));
    entries
}

const SAMPLE: f64 = 38.0;

fn legend_entry(c: &mut Canvas, entry: &(Option<&Line>, Option<Marker>, &str), x: f64, y: f64) {
    let (line, marker, label) = entry;
    let (sx0, sx1) = (x, x + SAMPLE);
    if let Some(l) = line {
        let full = c.full();
        c.polyline(&[(sx0, y), (sx1, y)], l.width.max(2.5), l.dash, l.color, full);
    }
    if let Some(m) = marker {
        c.marker(((sx0 + sx1) / 2.0, y), 12.0, *m, Rgb(90, 90, 90));
    }
    c.text(label, (sx1 + 12.0, y), style(FONT, Align::Start, Align::Center));
}

/// The legend of `panel` as one centred row in a box of height `h` from `y0`.
fn legend_row(c: &mut Canvas, panel: &Panel, y0: f64, h: f64) {
    let entries = legend_entries(panel);
    if entries.is_empty() {
        return;
    }
    let gap = 30.0;
    let widths: Vec<f64> = entries.iter().map(|e| SAMPLE + 12.0 + c.text_size(e.2, FONT).0).collect();
    let total = widths.iter().sum::<f64>() + gap * (widths.len() - 1) as f64 + 2.0 * 14.0;
    let x0 = (c.width() as f64 - total) / 2.0;
    c.fill_rect(x0, y0, x0 + total, y0 + h, Rgb::WHITE);
    c.stroke_rect(x0, y0, x0 + total, y0 + h, 1.0, Rgb(170, 170, 170));
    let mut x = x0 + 14.0;
    for (e, w) in entries.iter().zip(widths) {
        legend_entry(c, e, x, y0 + h / 2.0);
        x += w + gap;
    }
}

/// The legend in whichever corner of the plot covers the fewest curve points.
fn draw_legend(c: &mut Canvas, panel: &Panel, area: Clip, pixels: &[(f64, f64)]) {
    let entries = legend_entries(panel);
    if entries.is_empty() {
        return;
    }
    let row = c.text_size("Hg", FONT).1 * 1.3;
    let sample = SAMPLE;
    let text_w = entries.iter().map(|e| c.text_size(e.2, FONT).0).fold(0.0, f64::max);
    let (w, h) = (sample + 24.0 + text_w + 8.0, row * entries.len() as f64 + 12.0);
    let margin = 10.0;
    let corners = [
        (area.x1 - margin - w, area.y0 + margin),
        (area.x0 + margin, area.y0 + margin),
        (area.x1 - margin - w, area.y1 - margin - h),
        (area.x0 + margin, area.y1 - margin - h),
    ];
    let covered = |&(x0, y0): &(f64, f64)| {
        pixels
            .iter()
            .filter(|p| p.0 >= x0 - 4.0 && p.0 <= x0 + w + 4.0 && p.1 >= y0 - 4.0 && p.1 <= y0 + h + 4.0)
            .count()
    };
    let (x0, y0) = corners.iter().copied().min_by_key(covered).expect("four corners");
    c.fill_rect(x0, y0, x0 + w, y0 + h, Rgb::WHITE);
    c.stroke_rect(x0, y0, x0 + w, y0 + h, 1.0, Rgb(170, 170, 170));
    for (i, e) in entries.iter().enumerate() {
        legend_entry(c, e, x0 + 10.0, y0 + 6.0 + row * (i as f64 + 0.5));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_are_round_numbers_inside_the_range() {
        let t = linear_ticks(0.0, 2.4, 5.0);
        let labels: Vec<&str> = t.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["0.0", "0.5", "1.0", "1.5", "2.0"]);
        let t = linear_ticks(-0.31, 0.52, 5.0);
        assert_eq!(t.first().unwrap().1, "−0.2");
        assert!(t.iter().all(|(v, _, _)| *v >= -0.31 && *v <= 0.52));
    }

    #[test]
    fn log_ticks_label_decades() {
        let t = log_ticks(1e-6, 1e-2);
        let labels: Vec<&str> = t.iter().filter(|t| !t.1.is_empty()).map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["10^{−6}", "10^{−5}", "10^{−4}", "10^{−3}", "10^{−2}"]);
        assert_eq!(t.iter().filter(|t| !t.2).count(), 4 * 8);
    }

    #[test]
    fn a_log_range_spans_whole_decades_and_ignores_zeros() {
        let axis = Axis { label: String::new(), scale: Scale::Log, tight: false };
        assert_eq!(axis_range(&axis, (3e-5, 2e-3)), (1e-5, 1e-2));
        let panel = Panel {
            title: String::new(),
            x: axis.clone(),
            y: axis.clone(),
            lines: vec![Line {
                label: None,
                points: (0..1000).map(|k| (k as f64, if k < 5 { 0.0 } else { 1e-3 })).collect(),
                color: Rgb::BLACK,
                width: 1.0,
                dash: Dash::Solid,
                markers: vec![],
                marker_size: 0.0,
            }],
            equal_aspect: false,
            oblique: None,
            legend_markers: vec![],
            legend_inside: true,
        };
        assert_eq!(data_range(&panel, |p| p.1, true), (1e-3, 1e-3));
    }
}
