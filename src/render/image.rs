//! An 8-bit RGB picture and its PNG encoding.

use crate::io::WriteError;
use std::path::Path;

/// An RGB picture, `width x height` pixels stored row by row from the top-left corner.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height` colours, row-major, row 0 at the top.
    pub pixels: Vec<[u8; 3]>,
}

impl Image {
    /// A picture filled with `colour`.
    pub fn new(width: usize, height: usize, colour: [u8; 3]) -> Self {
        Self {
            width,
            height,
            pixels: vec![colour; width * height],
        }
    }

    /// The colour at column `x`, row `y` (panics outside the picture, like slice indexing).
    pub fn get(&self, x: usize, y: usize) -> [u8; 3] {
        self.pixels[y * self.width + x]
    }

    /// Sets the colour at `(x, y)`; does nothing outside the picture.
    pub fn set(&mut self, x: i64, y: i64, colour: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = colour;
        }
    }

    /// Fills the rectangle `[x0, x0 + w) x [y0, y0 + h)` (clipped to the picture).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, w: i64, h: i64, colour: [u8; 3]) {
        for y in y0.max(0)..(y0 + h).min(self.height as i64) {
            for x in x0.max(0)..(x0 + w).min(self.width as i64) {
                self.pixels[y as usize * self.width + x as usize] = colour;
            }
        }
    }

    /// Copies `other` with its top-left corner at `(x0, y0)` (clipped).
    pub fn blit(&mut self, other: &Image, x0: i64, y0: i64) {
        for y in 0..other.height {
            for x in 0..other.width {
                self.set(x0 + x as i64, y0 + y as i64, other.get(x, y));
            }
        }
    }

    /// The picture shrunk by an integer `factor` in each direction, each output pixel the
    /// rounded mean of its `factor x factor` block (a box filter: the supersampling
    /// anti-aliasing of [`crate::render::SceneOptions::supersample`]). Trailing rows and
    /// columns that do not fill a block are dropped.
    pub fn downsample(&self, factor: usize) -> Image {
        let f = factor.max(1);
        let (w, h) = (self.width / f, self.height / f);
        let mut out = Image::new(w, h, [0; 3]);
        let n = (f * f) as u32;
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0u32; 3];
                for dy in 0..f {
                    for dx in 0..f {
                        let c = self.get(x * f + dx, y * f + dy);
                        for k in 0..3 {
                            acc[k] += c[k] as u32;
                        }
                    }
                }
                out.pixels[y * w + x] = acc.map(|a| ((a + n / 2) / n) as u8);
            }
        }
        out
    }

    /// The PNG encoding (8-bit RGB, no metadata chunks, so equal pictures give equal bytes).
    pub fn to_png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_compression(png::Compression::Best);
            let mut writer = enc
                .write_header()
                .expect("writing a PNG header to memory cannot fail");
            let data: Vec<u8> = self.pixels.iter().flatten().copied().collect();
            writer
                .write_image_data(&data)
                .expect("the buffer holds exactly width x height RGB pixels");
        }
        out
    }

    /// Writes the PNG encoding to `path`.
    pub fn write_png(&self, path: &Path) -> Result<(), WriteError> {
        std::fs::write(path, self.to_png()).map_err(|error| WriteError {
            path: path.to_path_buf(),
            error,
        })
    }

    /// Decodes an 8-bit RGB or RGBA PNG (the golden-image tests read their fixtures with it).
    pub fn from_png(bytes: &[u8]) -> Result<Image, String> {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().map_err(|e| e.to_string())?;
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
        let channels = match (info.color_type, info.bit_depth) {
            (png::ColorType::Rgb, png::BitDepth::Eight) => 3,
            (png::ColorType::Rgba, png::BitDepth::Eight) => 4,
            (c, d) => return Err(format!("unsupported PNG layout {c:?} {d:?}")),
        };
        let (w, h) = (info.width as usize, info.height as usize);
        let mut img = Image::new(w, h, [0; 3]);
        for y in 0..h {
            for x in 0..w {
                let o = y * info.line_size + x * channels;
                img.pixels[y * w + x] = [buf[o], buf[o + 1], buf[o + 2]];
            }
        }
        Ok(img)
    }
}
