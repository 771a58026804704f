//! A small RGB raster: anti-aliased thick polylines (solid or dashed), filled markers and rectangles, and
//! text in DejaVu Sans (embedded from the `dejavu` crate, rasterised by `ab_glyph`) with simple `_{sub}` /
//! `^{sup}` markup — everything the figures draw, nothing more. Encoded with the `png` crate.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    pub const WHITE: Rgb = Rgb(255, 255, 255);
    pub const BLACK: Rgb = Rgb(0, 0, 0);
}

/// How a line is stroked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dash {
    Solid,
    /// On and off lengths in pixels.
    Dashed(f64, f64),
}

/// A marker shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    Circle,
    Square,
}

/// Where the anchor point of a text is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    Start,
    Center,
    End,
}

/// Size [px], anchor, orientation and colour of a text.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextStyle {
    pub size: f64,
    /// Alignment along the text.
    pub h: Align,
    /// Alignment across the text (of the line box, ascent to descent).
    pub v: Align,
    /// Turned 90° counter-clockwise (a y-axis title).
    pub rotated: bool,
    pub color: Rgb,
}

/// A coverage layer: each primitive of one stroke takes the maximum coverage, so overlapping segments of
/// a polyline do not darken each other; the layer is composited once.
struct Mask {
    width: usize,
    height: usize,
    cover: Vec<f32>,
    /// Dirty box (x0, y0, x1, y1), inclusive-exclusive.
    dirty: (usize, usize, usize, usize),
}

impl Mask {
    fn new(width: usize, height: usize) -> Self {
        Self { width, height, cover: vec![0.0; width * height], dirty: (width, height, 0, 0) }
    }

    fn clear(&mut self) {
        let (x0, y0, x1, y1) = self.dirty;
        for y in y0..y1 {
            self.cover[y * self.width + x0..y * self.width + x1].fill(0.0);
        }
        self.dirty = (self.width, self.height, 0, 0);
    }

    fn touch(&mut self, x0: usize, y0: usize, x1: usize, y1: usize) {
        let d = &mut self.dirty;
        *d = (d.0.min(x0), d.1.min(y0), d.2.max(x1), d.3.max(y1));
    }

    /// Pixel box of [lo, hi] clipped to the clip rectangle.
    fn span(lo: f64, hi: f64, clip_lo: f64, clip_hi: f64) -> Option<(usize, usize)> {
        let lo = lo.max(clip_lo).floor();
        let hi = hi.min(clip_hi).ceil();
        (hi > lo).then_some((lo as usize, hi as usize))
    }

    /// A segment of half-width `hw` with round caps, clipped to `clip`.
    fn segment(&mut self, a: (f64, f64), b: (f64, f64), hw: f64, clip: Clip) {
        let r = hw + 1.0;
        let Some((x0, x1)) = Self::span(a.0.min(b.0) - r, a.0.max(b.0) + r, clip.x0, clip.x1) else {
            return;
        };
        let Some((y0, y1)) = Self::span(a.1.min(b.1) - r, a.1.max(b.1) + r, clip.y0, clip.y1) else {
            return;
        };
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        // Distance from the segment only matters near it: skip rows of a long diagonal quickly.
        for y in y0..y1 {
            let py = y as f64 + 0.5;
            for x in x0..x1 {
                let px = x as f64 + 0.5;
                let t = if len2 > 0.0 {
                    (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (cx, cy) = (a.0 + t * dx - px, a.1 + t * dy - py);
                let d = (cx * cx + cy * cy).sqrt();
                let c = (hw + 0.5 - d).clamp(0.0, 1.0) as f32;
                if c > 0.0 {
                    let cell = &mut self.cover[y * self.width + x];
                    *cell = cell.max(c);
                }
            }
        }
        self.touch(x0, y0, x1, y1);
    }
}

/// A clip rectangle in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clip {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

/// An RGB image being drawn.
pub struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
    mask: Mask,
    font: FontRef<'static>,
}

impl Canvas {
    /// A white canvas.
    pub fn new(width: usize, height: usize) -> Self {
        let font = FontRef::try_from_slice(dejavu::sans::regular())
            .expect("DejaVu Sans from the dejavu crate parses");
        Self { width, height, rgb: vec![255; width * height * 3], mask: Mask::new(width, height), font }
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// The whole canvas as a clip rectangle.
    pub fn full(&self) -> Clip {
        Clip { x0: 0.0, y0: 0.0, x1: self.width as f64, y1: self.height as f64 }
    }

    /// Row-major RGB bytes.
    pub fn into_rgb(self) -> Vec<u8> {
        self.rgb
    }

    fn blend(&mut self, x: usize, y: usize, color: Rgb, alpha: f32) {
        let i = (y * self.width + x) * 3;
        for (k, c) in [color.0, color.1, color.2].into_iter().enumerate() {
            let old = self.rgb[i + k] as f32;
            self.rgb[i + k] = (old + (c as f32 - old) * alpha).round() as u8;
        }
    }

    fn composite(&mut self, color: Rgb) {
        let (x0, y0, x1, y1) = self.mask.dirty;
        for y in y0..y1 {
            for x in x0..x1 {
                let c = self.mask.cover[y * self.width + x];
                if c > 0.0 {
                    self.blend(x, y, color, c);
                }
            }
        }
        self.mask.clear();
    }

    /// A filled axis-aligned rectangle (pixel-exact).
    pub fn fill_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, color: Rgb) {
        let xs = (x0.max(0.0).round() as usize, x1.min(self.width as f64).round() as usize);
        let ys = (y0.max(0.0).round() as usize, y1.min(self.height as f64).round() as usize);
        for y in ys.0..ys.1 {
            for x in xs.0..xs.1 {
                let i = (y * self.width + x) * 3;
                self.rgb[i..i + 3].copy_from_slice(&[color.0, color.1, color.2]);
            }
        }
    }

    /// The outline of a rectangle, `width` pixels wide, inside [x0, x1] × [y0, y1].
    pub fn stroke_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, width: f64, color: Rgb) {
        self.fill_rect(x0, y0, x1, y0 + width, color);
        self.fill_rect(x0, y1 - width, x1, y1, color);
        self.fill_rect(x0, y0, x0 + width, y1, color);
        self.fill_rect(x1 - width, y0, x1, y1, color);
    }

    /// A polyline through `points` (pixels), `width` wide, clipped to `clip`. Non-finite points break the
    /// line.
    pub fn polyline(&mut self, points: &[(f64, f64)], width: f64, dash: Dash, color: Rgb, clip: Clip) {
        let hw = width / 2.0;
        let mut along = 0.0; // arc length into the dash pattern
        for w in points.windows(2) {
            let (a, b) = (w[0], w[1]);
            if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
                continue;
            }
            match dash {
                Dash::Solid => self.mask.segment(a, b, hw, clip),
                Dash::Dashed(on, off) => {
                    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                    let period = on + off;
                    let mut s = 0.0;
                    while s < len {
                        let phase = (along + s) % period;
                        let (is_on, left) =
                            if phase < on { (true, on - phase) } else { (false, period - phase) };
                        let e = (s + left).min(len);
                        if is_on && len > 0.0 {
                            let p = |u: f64| (a.0 + (b.0 - a.0) * u / len, a.1 + (b.1 - a.1) * u / len);
                            self.mask.segment(p(s), p(e), hw, clip);
                        }
                        s = e;
                    }
                    along += len;
                }
            }
        }
        self.composite(color);
    }

    /// A filled marker of `size` pixels (diameter / side) centred at `at`, with a white rim for contrast.
    pub fn marker(&mut self, at: (f64, f64), size: f64, shape: Marker, color: Rgb) {
        for (grow, c) in [(2.0, Rgb::WHITE), (0.0, color)] {
            let r = size / 2.0 + grow;
            let (x0, x1) =
                ((at.0 - r - 1.0).max(0.0) as usize, ((at.0 + r + 1.0).max(0.0) as usize).min(self.width));
            let (y0, y1) =
                ((at.1 - r - 1.0).max(0.0) as usize, ((at.1 + r + 1.0).max(0.0) as usize).min(self.height));
            for y in y0..y1 {
                for x in x0..x1 {
                    let (dx, dy) = (x as f64 + 0.5 - at.0, y as f64 + 0.5 - at.1);
                    let d = match shape {
                        Marker::Circle => (dx * dx + dy * dy).sqrt(),
                        Marker::Square => dx.abs().max(dy.abs()),
                    };
                    let cover = (r + 0.5 - d).clamp(0.0, 1.0) as f32;
                    if cover > 0.0 {
                        self.mask.cover[y * self.width + x] = cover;
                    }
                }
            }
            self.mask.touch(x0, y0, x1.max(x0), y1.max(y0));
            self.composite(c);
        }
    }

    /// Width and height (ascent + descent) of `text` at `size` pixels.
    pub fn text_size(&self, text: &str, size: f64) -> (f64, f64) {
        let runs = parse_markup(text);
        let font = self.font.as_scaled(PxScale::from(size as f32));
        let mut w = 0.0;
        for run in &runs {
            let f = self.font.as_scaled(PxScale::from((size * run.scale()) as f32));
            for ch in run.text.chars() {
                w += f.h_advance(f.glyph_id(ch)) as f64;
            }
        }
        (w, (font.ascent() - font.descent()) as f64)
    }

    /// Draws `text` with its anchor at `at` in `style`.
    pub fn text(&mut self, text: &str, at: (f64, f64), style: TextStyle) {
        let TextStyle { size, h, v, rotated, color } = style;
        let (w, hgt) = self.text_size(text, size);
        let ascent = self.font.as_scaled(PxScale::from(size as f32)).ascent() as f64;
        let shift = |a: Align, extent: f64| match a {
            Align::Start => 0.0,
            Align::Center => -extent / 2.0,
            Align::End => -extent,
        };
        // Origin of the text box's top-left corner in text coordinates (u along, v down the line).
        let (du, dv) = (shift(h, w), shift(v, hgt));
        let mut pen = 0.0;
        for run in parse_markup(text) {
            let scale = PxScale::from((size * run.scale()) as f32);
            let f = self.font.as_scaled(scale);
            let baseline = ascent + run.rise() * size;
            for ch in run.text.chars() {
                let id = f.glyph_id(ch);
                let glyph = id.with_scale_and_position(scale, ab_glyph::point(pen as f32, baseline as f32));
                pen += f.h_advance(id) as f64;
                let Some(outline) = self.font.outline_glyph(glyph) else { continue };
                let bounds = outline.px_bounds();
                let mut pixels = Vec::new();
                outline.draw(|gx, gy, c| {
                    if c > 0.0 {
                        let u = bounds.min.x as f64 + gx as f64 + du;
                        let vv = bounds.min.y as f64 + gy as f64 + dv;
                        pixels.push((u, vv, c.min(1.0)));
                    }
                });
                for (u, vv, c) in pixels {
                    let (x, y) = if rotated { (at.0 + vv, at.1 - u - 1.0) } else { (at.0 + u, at.1 + vv) };
                    let (x, y) = (x.round(), y.round());
                    if x >= 0.0 && y >= 0.0 && (x as usize) < self.width && (y as usize) < self.height {
                        let cell = &mut self.mask.cover[y as usize * self.width + x as usize];
                        *cell = cell.max(c);
                        self.mask.touch(x as usize, y as usize, x as usize + 1, y as usize + 1);
                    }
                }
            }
        }
        self.composite(color);
    }

    /// The image as PNG bytes (8-bit RGB).
    pub fn to_png(&self) -> Result<Vec<u8>, png::EncodingError> {
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(&self.rgb)?;
        }
        Ok(out)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Script {
    Normal,
    Sub,
    Sup,
}

#[derive(Debug, PartialEq)]
struct Run {
    text: String,
    script: Script,
}

impl Run {
    fn scale(&self) -> f64 {
        if self.script == Script::Normal {
            1.0
        } else {
            0.7
        }
    }
    /// Baseline shift as a fraction of the font size (positive is down).
    fn rise(&self) -> f64 {
        match self.script {
            Script::Normal => 0.0,
            Script::Sub => 0.22,
            Script::Sup => -0.38,
        }
    }
}

/// Splits `C_{low} + τ_{ff}`, `10^{-3}` or `x_1` into runs of normal, subscript and superscript text.
fn parse_markup(text: &str) -> Vec<Run> {
    let mut runs = Vec::new();
    let mut normal = String::new();
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        let script = match c {
            '_' => Script::Sub,
            '^' => Script::Sup,
            _ => {
                normal.push(c);
                continue;
            }
        };
        let mut inner = String::new();
        if chars.peek() == Some(&'{') {
            chars.next();
            for c in chars.by_ref() {
                if c == '}' {
                    break;
                }
                inner.push(c);
            }
        } else if let Some(c) = chars.next() {
            inner.push(c);
        }
        if !normal.is_empty() {
            runs.push(Run { text: std::mem::take(&mut normal), script: Script::Normal });
        }
        runs.push(Run { text: inner, script });
    }
    if !normal.is_empty() {
        runs.push(Run { text: normal, script: Script::Normal });
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_splits_sub_and_superscripts() {
        let runs = parse_markup("C_{low} + τ_{ff}, 10^{-3}, q_1");
        let texts: Vec<(&str, Script)> = runs.iter().map(|r| (r.text.as_str(), r.script)).collect();
        assert_eq!(
            texts,
            vec![
                ("C", Script::Normal),
                ("low", Script::Sub),
                (" + τ", Script::Normal),
                ("ff", Script::Sub),
                (", 10", Script::Normal),
                ("-3", Script::Sup),
                (", q", Script::Normal),
                ("1", Script::Sub),
            ]
        );
    }

    #[test]
    fn a_thick_line_has_its_colour_along_its_centre_and_none_elsewhere() {
        let mut c = Canvas::new(50, 20);
        let red = Rgb(200, 10, 10);
        let clip = c.full();
        c.polyline(&[(5.0, 10.0), (45.0, 10.0)], 3.0, Dash::Solid, red, clip);
        let at = |x: usize, y: usize| {
            let i = (y * 50 + x) * 3;
            let rgb = c.rgb[i..i + 3].to_vec();
            Rgb(rgb[0], rgb[1], rgb[2])
        };
        assert_eq!(at(25, 10), red);
        assert_eq!(at(25, 2), Rgb::WHITE);
        assert_eq!(at(48, 10), Rgb::WHITE);
    }

    #[test]
    fn text_is_drawn_in_its_colour() {
        let mut c = Canvas::new(200, 60);
        c.text(
            "Aκτ_{ff}",
            (10.0, 30.0),
            TextStyle { size: 30.0, h: Align::Start, v: Align::Center, rotated: false, color: Rgb::BLACK },
        );
        let dark = c.rgb.chunks(3).filter(|p| p[0] < 60).count();
        assert!(dark > 100, "{dark} dark pixels");
        let (w, h) = c.text_size("Aκτ_{ff}", 30.0);
        assert!(w > 40.0 && w < 150.0 && h > 25.0, "{w} × {h}");
    }
}
