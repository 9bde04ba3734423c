//! Pictures of several panels sharing one colour scale: a grid of titled panels with one
//! colour bar at the right.

use super::colorbar::{self, BarLayout, INK};
use super::colour::ColourScale;
use super::font::{draw_text, text_width, GLYPH_HEIGHT};
use super::Image;
use crate::{Error, Result};

/// One panel: a picture and the title drawn above it.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// The title (one line).
    pub title: String,
    /// The picture; every panel of a figure has the same size.
    pub image: Image,
}

/// A grid of panels in `columns` columns (row by row), a heading, and one colour bar for the
/// shared `scale`, labelled with the quantity and its unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row (at least 1).
    pub columns: usize,
    /// The shared colour scale.
    pub scale: ColourScale,
    /// The colour bar's label: quantity and unit.
    pub label: String,
    /// A heading above the grid, if any.
    pub heading: Option<String>,
    /// The font scale of titles and labels (1: 7-pixel capitals).
    pub font_scale: usize,
}

impl Figure {
    /// A figure of `panels` in `columns` columns with the default font scale (chosen from the
    /// panel height `h`: `(h + 100) / 250` rounded down, at least 1; 2 at 400 pixels, 4 at
    /// 1024).
    pub fn new(panels: Vec<Panel>, columns: usize, scale: ColourScale, label: &str) -> Self {
        let h = panels.first().map_or(256, |p| p.image.height);
        Self {
            panels,
            columns: columns.max(1),
            scale,
            label: label.to_string(),
            heading: None,
            font_scale: ((h + 100) / 250).max(1),
        }
    }

    /// Sets the heading.
    pub fn with_heading(mut self, heading: impl Into<String>) -> Self {
        self.heading = Some(heading.into());
        self
    }

    /// Draws the figure: a heading row (if any), then rows of panels each under a title row,
    /// then the colour bar, vertically centred on the grid, in a strip at the right. Titles
    /// wider than their panel are clipped by the next panel.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if there is no panel or the panels differ in size.
    pub fn draw(&self) -> Result<Image> {
        let first = self.panels.first().ok_or_else(|| Error::InvalidParameter {
            name: "panels",
            reason: "a figure needs at least one panel".into(),
        })?;
        let (pw, ph) = (first.image.width as i64, first.image.height as i64);
        if let Some(p) = self
            .panels
            .iter()
            .find(|p| (p.image.width as i64, p.image.height as i64) != (pw, ph))
        {
            return Err(Error::InvalidParameter {
                name: "panels",
                reason: format!(
                    "panel `{}` is {} x {}, the first is {pw} x {ph}",
                    p.title, p.image.width, p.image.height
                ),
            });
        }
        let fs = self.font_scale.max(1);
        let line = (GLYPH_HEIGHT as i64 + 7) * fs as i64; // a text row with its margins
        let heading_h = if self.heading.is_some() { line } else { 0 };
        let cols = self.columns.min(self.panels.len()) as i64;
        let rows = self.panels.len().div_ceil(self.columns) as i64;
        let bar_w = (ph / 20).max(8);
        let strip = colorbar::strip_width(&self.scale, &self.label, bar_w, fs);
        let grid_h = rows * (line + ph);
        let width = cols * pw + strip;
        let height = heading_h + grid_h;
        let mut img = Image::new(width as usize, height as usize, [255; 3]);
        if let Some(hd) = &self.heading {
            let x = ((cols * pw - text_width(hd, fs) as i64) / 2).max(4);
            draw_text(&mut img, hd, x, 4 * fs as i64, fs, INK);
        }
        for (k, p) in self.panels.iter().enumerate() {
            let (r, c) = ((k / self.columns) as i64, (k % self.columns) as i64);
            let x = c * pw;
            let y = heading_h + r * (line + ph);
            let tx = x + ((pw - text_width(&p.title, fs) as i64) / 2).max(2);
            draw_text(&mut img, &p.title, tx, y + 4 * fs as i64, fs, INK);
            img.blit(&p.image, x, y + line);
        }
        // the bar: 60% of the grid's height, leaving at least three text rows for its label
        // and end ticks
        let bar_h = (grid_h * 6 / 10).max(40).min(height - 3 * line);
        let layout = BarLayout {
            x: cols * pw + 2 * fs as i64,
            y: heading_h + (grid_h - bar_h) / 2 + line,
            width: bar_w,
            height: bar_h,
            font_scale: fs,
        };
        colorbar::draw(&mut img, &layout, &self.scale, &self.label);
        Ok(img)
    }
}
