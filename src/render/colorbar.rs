//! The colour bar: the map's gradient with tick labels and the quantity's name and unit.
//!
//! The gradient is a rectangle of `height` rows; row `r` (0 at the top) has the map's colour
//! at `t = 1 - 2 (r + 1/2) / height`, so the top row shows the scale's `hi` end and the bottom
//! row its `lo` end, with `t = 0` (the value 0) at the middle. A tick for the value `v` is drawn
//! at the boundary row `(1 - t(v)) / 2 * height` with `t` from [`ColourScale::t`].

use super::colour::{diverging, ColourScale};
use super::font::{draw_text, text_width, GLYPH_HEIGHT};
use super::Image;

/// Colour of the bar's frame, ticks and labels.
pub const INK: [u8; 3] = [30, 30, 30];

/// The placement of a colour bar's gradient in a picture (pixels).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BarLayout {
    /// Left column of the gradient.
    pub x: i64,
    /// Top row of the gradient.
    pub y: i64,
    /// Width of the gradient.
    pub width: i64,
    /// Height of the gradient (rows).
    pub height: i64,
    /// Scale of the font (see [`super::font`]).
    pub font_scale: usize,
}

/// The tick values of `scale`: its ends, their halves and zero (the negative ones only when
/// `lo < 0`).
pub fn ticks(scale: &ColourScale) -> Vec<f64> {
    let mut t = vec![scale.hi, scale.hi / 2.0, 0.0];
    if scale.lo < 0.0 {
        t.extend([scale.lo / 2.0, scale.lo]);
    }
    t
}

/// A tick label: three significant digits, plain notation between 0.01 and 10000, scientific
/// otherwise; `0` for zero.
pub fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (0.01..10000.0).contains(&a) {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.2e}")
    }
}

/// The row where the tick of `v` is drawn.
pub fn tick_row(layout: &BarLayout, scale: &ColourScale, v: f64) -> i64 {
    let t = scale.t(v);
    layout.y + ((1.0 - t) / 2.0 * layout.height as f64).round() as i64
}

/// The width in pixels that a bar of gradient width `bar_width` with its tick labels needs
/// (gradient, tick marks, the widest label, margins).
pub fn strip_width(scale: &ColourScale, label: &str, bar_width: i64, font_scale: usize) -> i64 {
    let fs = font_scale as i64;
    let widest = ticks(scale)
        .iter()
        .map(|&v| text_width(&tick_label(v), font_scale) as i64)
        .max()
        .unwrap_or(0);
    let labels = bar_width + 3 * fs + widest + 4 * fs;
    labels.max(text_width(label, font_scale) as i64 + 4 * fs) + 4 * fs
}

/// Draws the bar: the gradient, a frame, tick notches on the gradient with labels to its
/// right, and `label` (the quantity and unit) above it.
pub fn draw(img: &mut Image, layout: &BarLayout, scale: &ColourScale, label: &str) {
    let fs = layout.font_scale as i64;
    for r in 0..layout.height {
        let t = 1.0 - 2.0 * (r as f64 + 0.5) / layout.height as f64;
        img.fill_rect(layout.x, layout.y + r, layout.width, 1, diverging(t));
    }
    // frame
    let (x0, y0, w, h) = (
        layout.x - 1,
        layout.y - 1,
        layout.width + 2,
        layout.height + 2,
    );
    img.fill_rect(x0, y0, w, 1, INK);
    img.fill_rect(x0, y0 + h - 1, w, 1, INK);
    img.fill_rect(x0, y0, 1, h, INK);
    img.fill_rect(x0 + w - 1, y0, 1, h, INK);
    // ticks are notches across the right third of the gradient (a mark outside the bar would
    // read as a minus sign before its label)
    let notch = (layout.width / 3).max(2);
    for v in ticks(scale) {
        let row = tick_row(layout, scale, v);
        let x = layout.x + layout.width;
        img.fill_rect(x - notch, row - fs / 2, notch, fs.max(1), INK);
        let text_y = row - (GLYPH_HEIGHT as i64 * fs) / 2;
        let text = tick_label(v);
        draw_text(img, &text, x + 3 * fs, text_y, layout.font_scale, INK);
    }
    let label_y = layout.y - (GLYPH_HEIGHT as i64 + 10) * fs;
    draw_text(img, label, layout.x, label_y, layout.font_scale, INK);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::colour::STOPS;

    #[test]
    fn tick_labels_have_three_significant_digits() {
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(1.2345), "1.23");
        assert_eq!(tick_label(-0.5), "-0.5");
        assert_eq!(tick_label(250.0), "250");
        assert_eq!(tick_label(0.0123), "0.0123");
        assert_eq!(tick_label(1.5e-4), "1.50e-4");
    }

    #[test]
    fn the_gradient_shows_the_scale_at_known_rows() {
        // a 100-row bar on [-2, 4]: row r shows t = 1 - (2 r + 1) / 100, so row 0 is t = 0.99
        // (value 3.96), the rows 49 and 50 straddle zero (t = +-0.01), row 99 is t = -0.99
        // (value -1.98); a row's colour is the map at its t exactly
        let scale = ColourScale::new(-2.0, 4.0).unwrap();
        let layout = BarLayout {
            x: 10,
            y: 20,
            width: 8,
            height: 100,
            font_scale: 1,
        };
        let mut img = Image::new(120, 140, [255; 3]);
        draw(&mut img, &layout, &scale, "H (1/length)");
        assert_eq!(img.get(12, 20), diverging(0.99));
        assert_eq!(img.get(12, 20), scale.colour(Some(3.96)));
        assert_eq!(img.get(12, 119), scale.colour(Some(-1.98)));
        assert_eq!(img.get(14, 69), diverging(0.01));
        assert_eq!(img.get(14, 70), diverging(-0.01));
        // t = +-0.01 is within 0.05 of 0, where the map is within a rounding of STOPS[5]
        for (a, b) in img.get(14, 69).iter().zip(STOPS[5]) {
            assert!((*a as i32 - b as i32).abs() <= 2);
        }
        // ticks at value 4 (row 20), 0 (row 70) and -2 (row 120): notches over the gradient's
        // right third (columns 16 and 17), the gradient untouched left of them and between
        assert_eq!(tick_row(&layout, &scale, 4.0), 20);
        assert_eq!(tick_row(&layout, &scale, 0.0), 70);
        assert_eq!(tick_row(&layout, &scale, -1.0), 95);
        assert_eq!(img.get(17, 70), INK);
        assert_eq!(img.get(16, 95), INK);
        assert_eq!(img.get(15, 95), diverging(1.0 - 2.0 * 75.5 / 100.0));
        assert_eq!(img.get(17, 60), diverging(1.0 - 2.0 * 40.5 / 100.0));
        assert_eq!(img.get(19, 60), [255; 3]);
        // the frame
        assert_eq!(img.get(9, 50), INK);
    }
}
