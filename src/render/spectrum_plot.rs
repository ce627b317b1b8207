//! The alpha spectrum as a picture (`crownshape spectrum --plot`): where along alpha the crown is
//! valid (shaded bands: the manifold test is not monotone, so validity comes and goes), the
//! crown's volume and its boundary faces against alpha, with the searches' alphas marked.
//! Drawn with `plotters`, into our own canvas for PNG (its text in the compiled-in font) or as
//! SVG.

use std::path::{Path, PathBuf};

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters_backend::{
    text_anchor::{HPos, VPos},
    BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind,
};

use super::canvas::{Anchor, Font, Image};
use crate::alpha_search::spectrum::SpectrumRow;
use crate::output::{write_atomically, WriteError};

/// A vertical line at an alpha, labelled.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotMark {
    /// What it is, e.g. "exact 1.749".
    pub label: String,
    /// Where.
    pub alpha: f64,
    /// Its colour (sRGB).
    pub rgb: [u8; 3],
}

/// Why the plot was not written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// Fewer than two sampled alphas, or none positive.
    #[error("{}: the spectrum has too few positive samples to plot ({rows})", .path.display())]
    TooFewRows {
        /// The plot asked for.
        path: PathBuf,
        /// The rows given.
        rows: usize,
    },
    /// The extension is neither `.png` nor `.svg`.
    #[error("{}: the plot is written as .png or .svg", .path.display())]
    Format {
        /// The plot asked for.
        path: PathBuf,
    },
    /// The drawing failed.
    #[error("{}: drawing the plot: {message}", .path.display())]
    Draw {
        /// The plot asked for.
        path: PathBuf,
        /// What the drawing library said.
        message: String,
    },
    /// Writing the file failed.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// What a plot is written as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotFormat {
    /// `.png`: drawn into the crate's own image.
    Png,
    /// `.svg`: plotters' SVG backend, its text as text.
    Svg,
}

impl PlotFormat {
    /// The format `path`'s extension asks for (either case): the one rule [`spectrum_plot`]
    /// applies and a caller can check before the work.
    ///
    /// # Errors
    /// [`PlotError::Format`] for any other extension.
    pub fn of(path: &Path) -> Result<PlotFormat, PlotError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(PlotFormat::Png),
            Some("svg") => Ok(PlotFormat::Svg),
            _ => Err(PlotError::Format {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// Plots `rows` (sorted by alpha) with `marks` into `path` (`.png` or `.svg`), `width` x `height`
/// pixels, atomically.
///
/// # Errors
/// [`PlotError`].
pub fn spectrum_plot(
    path: &Path,
    rows: &[SpectrumRow],
    marks: &[PlotMark],
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    let rows: Vec<&SpectrumRow> = rows.iter().filter(|r| r.alpha > 0.0).collect();
    if rows.len() < 2 {
        return Err(PlotError::TooFewRows {
            path: path.to_path_buf(),
            rows: rows.len(),
        });
    }
    let format = PlotFormat::of(path)?;
    let draw_error = |e: String| PlotError::Draw {
        path: path.to_path_buf(),
        message: e,
    };
    match format {
        PlotFormat::Png => {
            let mut image = Image::new(width, height);
            draw(Canvas(&mut image).into_drawing_area(), &rows, marks)
                .map_err(|e| draw_error(e.to_string()))?;
            image.write_png(path)?;
        }
        PlotFormat::Svg => {
            let mut svg = String::new();
            draw(
                SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area(),
                &rows,
                marks,
            )
            .map_err(|e| draw_error(e.to_string()))?;
            write_atomically(path, |w| w.write_all(svg.as_bytes()))?;
        }
    }
    Ok(())
}

const VALID: RGBColor = RGBColor(150, 210, 150);
const INVALID: RGBColor = RGBColor(240, 190, 190);
const LINE: RGBColor = RGBColor(40, 70, 160);

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    rows: &[&SpectrumRow],
    marks: &[PlotMark],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let (lo, hi) = (rows[0].alpha, rows[rows.len() - 1].alpha);
    let x_range = (lo..hi * 1.0001).log_scale();
    let h = root.dim_in_pixel().1;
    let (top, rest) = root.split_vertically(h / 6);
    let (zoom, rest) = rest.split_vertically(h / 5);
    let (middle, bottom) = rest.split_vertically(rest.dim_in_pixel().1 / 2);
    let font = ("sans-serif", 13).into_font();
    let mark_lines = |chart: &mut ChartContext<DB, _>, y0: f64, y1: f64| -> DrawResult<DB> {
        chart.draw_series(marks.iter().map(|m| {
            let c = RGBColor(m.rgb[0], m.rgb[1], m.rgb[2]);
            PathElement::new(vec![(m.alpha, y0), (m.alpha, y1)], c.stroke_width(2))
        }))?;
        Ok(())
    };

    // Validity: one band per sampled alpha, up to the next; over the whole spectrum, then
    // close up around the marks.
    let (zoom_lo, zoom_hi) = marks.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), m| {
        (lo.min(m.alpha), hi.max(m.alpha))
    });
    let zoom_range = if zoom_lo < zoom_hi {
        (0.9 * zoom_lo).max(lo)..(1.1 * zoom_hi).min(hi)
    } else {
        lo..hi
    };
    let zoomed: Vec<&SpectrumRow> = rows
        .iter()
        .copied()
        .filter(|r| zoom_range.contains(&r.alpha))
        .collect();
    let caption = format!(
        "valid crown (green) along alpha (m): {} sampled values of the spectrum",
        rows.len()
    );
    strip(&top, x_range.clone(), rows, marks, caption, &font)?;
    let caption = format!(
        "close up from {:.4} to {:.4} (linear): {} spectrum values",
        zoom_range.start,
        zoom_range.end,
        zoomed.len()
    );
    strip(&zoom, zoom_range, &zoomed, marks, caption, &font)?;

    for (area, what, value) in [
        (
            &middle,
            "volume (m^3) against alpha",
            (|r: &SpectrumRow| r.volume) as fn(&SpectrumRow) -> f64,
        ),
        (
            &bottom,
            "boundary faces against alpha (m)",
            |r: &SpectrumRow| r.counts.faces as f64,
        ),
    ] {
        let top_value = rows.iter().map(|r| value(r)).fold(0.0, f64::max).max(1e-9) * 1.05;
        let mut chart = ChartBuilder::on(area)
            .caption(what, font.clone())
            .margin(8)
            .x_label_area_size(24)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range.clone(), 0.0..top_value)?;
        chart.configure_mesh().x_labels(8).y_labels(5).draw()?;
        mark_lines(&mut chart, 0.0, top_value)?;
        chart.draw_series(LineSeries::new(
            rows.iter().map(|r| (r.alpha, value(r))),
            LINE.stroke_width(2),
        ))?;
    }
    root.present()?;
    Ok(())
}

/// A strip of validity bands over `x`, one per sampled alpha up to the next, with the marks.
fn strip<DB, X>(
    area: &DrawingArea<DB, Shift>,
    x: X,
    rows: &[&SpectrumRow],
    marks: &[PlotMark],
    caption: String,
    font: &FontDesc<'_>,
) -> DrawResult<DB>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .caption(caption, font.clone())
        .margin(8)
        .x_label_area_size(18)
        .y_label_area_size(70)
        .build_cartesian_2d(x, 0.0..1.0)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .disable_y_axis()
        .x_labels(8)
        .draw()?;
    chart.draw_series(rows.windows(2).map(|w| {
        let colour = if w[0].valid { VALID } else { INVALID };
        Rectangle::new([(w[0].alpha, 0.0), (w[1].alpha, 1.0)], colour.filled())
    }))?;
    for (i, m) in marks.iter().enumerate() {
        let c = RGBColor(m.rgb[0], m.rgb[1], m.rgb[2]);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(m.alpha, 0.0), (m.alpha, 1.0)],
            c.stroke_width(2),
        )))?;
        // The labels stacked, so they do not overlap.
        chart.draw_series(std::iter::once(Text::new(
            format!(" {}", m.label),
            (m.alpha, 0.85 - 0.3 * i as f64),
            font.clone().color(&c),
        )))?;
    }
    Ok(())
}

/// plotters' drawing onto our [`Image`], its text in the compiled-in font.
struct Canvas<'a>(&'a mut Image);

impl DrawingBackend for Canvas<'_> {
    type ErrorType = std::convert::Infallible;

    fn get_size(&self) -> (u32, u32) {
        (self.0.width, self.0.height)
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        (x, y): BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let (r, g, b) = color.rgb;
        self.0
            .blend(i64::from(x), i64::from(y), [r, g, b], color.alpha as f32);
        Ok(())
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        (x, y): BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let font = font_for(style.size());
        let (w, h) = font.size(text);
        let (w, h) = (i64::from(w), i64::from(h));
        let anchor = style.anchor();
        let left = match anchor.h_pos {
            HPos::Left => i64::from(x),
            HPos::Center => i64::from(x) - w / 2,
            HPos::Right => i64::from(x) - w,
        };
        let top = match anchor.v_pos {
            VPos::Top => i64::from(y),
            VPos::Center => i64::from(y) - h / 2,
            VPos::Bottom => i64::from(y) - h,
        };
        let (r, g, b) = style.color().rgb;
        self.0
            .text(text, [left, top], Anchor::TopLeft, font, [r, g, b]);
        Ok(())
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        Ok(font_for(style.size()).size(text))
    }
}

fn font_for(size: f64) -> Font {
    if size >= 15.0 {
        Font::Large
    } else {
        Font::Small
    }
}
