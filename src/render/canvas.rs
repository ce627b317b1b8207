//! The picture every renderer draws into: 8-bit sRGB pixels, with text (fonts compiled in, from
//! `embedded-graphics`), lines, dots and rectangles, written as PNG.

use std::path::Path;

use embedded_graphics::mono_font::{ascii, MonoFont, MonoTextStyle};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::{DrawTarget, OriginDimensions, Pixel, Point, RgbColor, Size};
use embedded_graphics::text::{Alignment, Baseline, Text, TextStyleBuilder};
use embedded_graphics::Drawable;

use crate::output::{write_atomically, WriteError};

/// The background of every picture.
pub const WHITE: [u8; 3] = [255, 255, 255];
/// Text, bars and frames.
pub const INK: [u8; 3] = [30, 30, 30];

/// The text sizes.
#[derive(Debug, Clone, Copy)]
pub enum Font {
    /// 6 x 10 pixels a character.
    Small,
    /// 9 x 15 pixels a character.
    Large,
}

impl Font {
    fn mono(self) -> &'static MonoFont<'static> {
        match self {
            Font::Small => &ascii::FONT_6X10,
            Font::Large => &ascii::FONT_9X15,
        }
    }

    /// Width and height of `text` in pixels.
    pub fn size(self, text: &str) -> (u32, u32) {
        let f = self.mono();
        (
            f.character_size.width * text.chars().count() as u32,
            f.character_size.height,
        )
    }
}

/// Where a text's anchor point is.
#[derive(Debug, Clone, Copy)]
pub enum Anchor {
    /// The text starts at the point (its top left).
    TopLeft,
    /// The text is centred on the point horizontally, its top at the point.
    TopCentre,
    /// The text ends at the point, centred vertically.
    RightMiddle,
    /// The text starts at the point, centred vertically.
    LeftMiddle,
}

/// An RGB picture.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Rows top to bottom, 3 bytes (sRGB) a pixel.
    pub rgb: Vec<u8>,
}

impl Image {
    /// A white picture.
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            rgb: WHITE.repeat(width as usize * height as usize),
        }
    }

    /// The pixel at (x, y).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Sets the pixel at (x, y) where it lies inside the picture.
    pub fn put(&mut self, x: i64, y: i64, rgb: [u8; 3]) {
        self.blend(x, y, rgb, 1.0);
    }

    /// Mixes `rgb` into the pixel at (x, y) by `share` (0 to 1) where it lies inside.
    pub fn blend(&mut self, x: i64, y: i64, rgb: [u8; 3], share: f32) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        for (old, new) in self.rgb[i..i + 3].iter_mut().zip(rgb) {
            let o = f32::from(*old);
            *old = (o + share * (f32::from(new) - o)).round() as u8;
        }
    }

    /// Fills the rectangle of `w` x `h` pixels from (x, y).
    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, rgb: [u8; 3]) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.put(xx, yy, rgb);
            }
        }
    }

    /// A line from `a` to `b` (pixel coordinates), `width` pixels thick.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], rgb: [u8; 3], width: u32) {
        let steps = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as usize).max(1);
        let r = i64::from(width.max(1)) - 1;
        let (lo, hi) = (-(r / 2), r - r / 2);
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let x = (a[0] + t * (b[0] - a[0])).floor() as i64;
            let y = (a[1] + t * (b[1] - a[1])).floor() as i64;
            for dy in lo..=hi {
                for dx in lo..=hi {
                    self.put(x + dx, y + dy, rgb);
                }
            }
        }
    }

    /// `text` at `at` (pixels) in `rgb`.
    pub fn text(&mut self, text: &str, at: [i64; 2], anchor: Anchor, font: Font, rgb: [u8; 3]) {
        let (alignment, baseline) = match anchor {
            Anchor::TopLeft => (Alignment::Left, Baseline::Top),
            Anchor::TopCentre => (Alignment::Center, Baseline::Top),
            Anchor::RightMiddle => (Alignment::Right, Baseline::Middle),
            Anchor::LeftMiddle => (Alignment::Left, Baseline::Middle),
        };
        let style = MonoTextStyle::new(font.mono(), Rgb888::new(rgb[0], rgb[1], rgb[2]));
        let layout = TextStyleBuilder::new()
            .alignment(alignment)
            .baseline(baseline)
            .build();
        let point = Point::new(at[0] as i32, at[1] as i32);
        // Drawing into an image cannot fail: pixels outside are skipped.
        let _ = Text::with_text_style(text, point, style, layout).draw(&mut Target(self));
    }

    /// A scale bar from `at` (its left end, its middle row): a round length (1, 2 or 5 times a
    /// power of ten metres) of about `about_px` pixels at `metres_per_pixel`, ticked at both ends
    /// and labelled.
    pub fn scale_bar(&mut self, at: [i64; 2], about_px: f64, metres_per_pixel: f64) {
        let metres = round_length(about_px * metres_per_pixel);
        let len = (metres / metres_per_pixel).round() as i64;
        let [x, y] = at;
        self.fill_rect(x, y - 1, len, 3, INK);
        self.fill_rect(x, y - 5, 1, 10, INK);
        self.fill_rect(x + len - 1, y - 5, 1, 10, INK);
        let text = format!("{} m", label(metres));
        self.text(
            &text,
            [x + len + 6, y],
            Anchor::LeftMiddle,
            Font::Small,
            INK,
        );
    }

    /// Writes the picture as PNG, atomically.
    ///
    /// # Errors
    /// The target checks and I/O errors of [`write_atomically`].
    pub fn write_png(&self, path: &Path) -> Result<(), WriteError> {
        write_atomically(path, |w| {
            let mut encoder = png::Encoder::new(w, self.width, self.height);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_compression(png::Compression::Balanced);
            let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
            writer
                .write_image_data(&self.rgb)
                .map_err(std::io::Error::other)?;
            writer.finish().map_err(std::io::Error::other)
        })
    }
}

/// The image as an `embedded-graphics` target, for its text.
struct Target<'a>(&'a mut Image);

impl OriginDimensions for Target<'_> {
    fn size(&self) -> Size {
        Size::new(self.0.width, self.0.height)
    }
}

impl DrawTarget for Target<'_> {
    type Color = Rgb888;
    type Error = std::convert::Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Pixel<Self::Color>>,
    {
        for Pixel(p, c) in pixels {
            self.0
                .put(i64::from(p.x), i64::from(p.y), [c.r(), c.g(), c.b()]);
        }
        Ok(())
    }
}

/// A round length for a scale bar: 1, 2 or 5 times a power of ten, at most `most`.
pub fn round_length(most: f64) -> f64 {
    if most.is_nan() || most <= 0.0 {
        return 0.0;
    }
    let p = 10f64.powf(most.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&l| l <= most)
        .unwrap_or(p)
}

/// A number for a label: few digits, no trailing zeros.
pub fn label(v: f64) -> String {
    let a = v.abs();
    let s = if a >= 100.0 || a == 0.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 0.1 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    };
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_lengths_and_labels() {
        assert_eq!(round_length(7.3), 5.0);
        assert_eq!(round_length(4.0), 2.0);
        assert_eq!(round_length(1.5), 1.0);
        assert_eq!(round_length(0.27), 0.2);
        assert_eq!(round_length(0.0), 0.0);
        assert_eq!(label(5.0), "5");
        assert_eq!(label(0.25), "0.25");
        assert_eq!(label(12.34), "12.3");
        assert_eq!(label(0.0412), "0.041");
        assert_eq!(label(1234.4), "1234");
    }

    #[test]
    fn text_marks_pixels_inside_and_nothing_outside() {
        let mut image = Image::new(60, 20);
        image.text("5 m", [2, 2], Anchor::TopLeft, Font::Small, INK);
        let inked = image.rgb.chunks(3).filter(|p| p != &WHITE).count();
        assert!(inked > 10, "{inked}");
        // Past the edge: clipped, not a panic.
        image.text("far away", [55, 15], Anchor::TopLeft, Font::Large, INK);
        assert_eq!(Font::Large.size("abc"), (27, 15));
    }
}
