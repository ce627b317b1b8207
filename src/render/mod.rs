//! Pictures: crowns rendered in software (no GPU, no display), the alpha spectrum as a plot,
//! and a forest's top view with every crown outlined. A caller of the library's types (meshes,
//! spectrum rows, projections), not a stage of the pipeline.
//!
//! [`render`] draws one or several meshes in one scene, seen from one or several [`View`]s side
//! by side at one scale, shaded, coloured as a [`Colouring`] says, optionally with the cloud's
//! points over them; under the views a strip names them and holds a scale bar in metres and,
//! where colour means something, a colour bar. [`Panel::to_pixel`] says where a point lands, so
//! a caller (or a test) can check the picture against the geometry.

pub mod canvas;
mod preview;
mod raster;
mod spectrum_plot;

use std::fmt;
use std::str::FromStr;

use glam::DVec3;

use crate::appearance::{finite_range, ramp, Colouring, FaceValues};
use crate::boundary::Mesh;
use canvas::{label, Anchor, Font, Image, INK};
pub use preview::{forest_preview, PreviewTree};
pub use raster::Camera;
pub use spectrum_plot::{spectrum_plot, PlotError, PlotFormat, PlotMark};

/// A direction to look from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// From the south (looking north), level: x to the right, z up.
    Side,
    /// From straight above: x to the right, y (north) up.
    Top,
    /// From the south-south-west, 30 degrees above the horizon.
    Iso,
}

impl View {
    /// Every view, in the order `all` lays them out.
    pub const ALL: [View; 3] = [View::Side, View::Top, View::Iso];

    /// Its camera.
    pub fn camera(self) -> Camera {
        match self {
            View::Side => Camera::new(-90.0, 0.0),
            View::Top => Camera::new(-90.0, 90.0),
            View::Iso => Camera::new(-60.0, 30.0),
        }
    }

    /// Its name, as `--view` takes it.
    pub fn name(self) -> &'static str {
        match self {
            View::Side => "side",
            View::Top => "top",
            View::Iso => "iso",
        }
    }
}

impl fmt::Display for View {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for View {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        View::ALL
            .into_iter()
            .find(|v| v.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("unknown view `{s}`: expected side, top, iso or all"))
    }
}

/// What [`render`] draws and how big.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// The views, left to right.
    pub views: Vec<View>,
    /// The whole picture's width in pixels.
    pub width: u32,
    /// The whole picture's height in pixels, the legend strip included.
    pub height: u32,
    /// How faces are coloured.
    pub colour: Colouring,
    /// Samples per pixel along each axis, averaged (1: none, exact coverage at pixel centres).
    pub supersample: u32,
    /// Each mesh in views of its own, side by side (to compare crowns), instead of all in one
    /// scene.
    pub apart: bool,
    /// A name per mesh, shown under its views when `apart` (empty: none).
    pub names: Vec<String>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            views: vec![View::Iso],
            width: 800,
            height: 600,
            colour: Colouring::default(),
            supersample: 2,
            apart: false,
            names: Vec::new(),
        }
    }
}

/// One view's place in the picture and its mapping from the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The view.
    pub view: View,
    /// Left column, in pixels.
    pub x: u32,
    /// Top row, in pixels.
    pub y: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The scale, shared by every panel.
    pub metres_per_pixel: f64,
    /// The meshes drawn in it (indices into the meshes given).
    pub meshes: Vec<usize>,
    camera: Camera,
    centre: [f64; 2],
}

impl Panel {
    /// Where `p` lands in the picture, in pixels (x right, y down; pixel (i, j) covers
    /// [i, i+1) x [j, j+1), its centre at (i + 1/2, j + 1/2)).
    pub fn to_pixel(&self, p: DVec3) -> [f64; 2] {
        let [u, v] = self.camera.project(p);
        [
            f64::from(self.x)
                + 0.5 * f64::from(self.width)
                + (u - self.centre[0]) / self.metres_per_pixel,
            f64::from(self.y) + 0.5 * f64::from(self.height)
                - (v - self.centre[1]) / self.metres_per_pixel,
        ]
    }

    /// Whether the pixel (x, y) belongs to this panel.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x && x < self.x + self.width && y >= self.y && y < self.y + self.height
    }
}

/// A rendered picture and how it maps the scene.
#[derive(Debug, Clone)]
pub struct Picture {
    /// The pixels.
    pub image: Image,
    /// The views, left to right.
    pub panels: Vec<Panel>,
    /// The largest share, over the views, of the covered pixels showing a back face (see
    /// [`Picture::BACK_FACE_WARNING`]).
    pub back_share: f64,
    /// The colour bar's range (alpha or height, in metres), where colour means something.
    pub colour_range: Option<(f64, f64)>,
}

impl Picture {
    /// A back-face share above which a mesh looks open or inside out: along silhouettes front
    /// and back faces meet edge-on, and a few samples lose the depth test there.
    pub const BACK_FACE_WARNING: f64 = 1e-3;
}

/// Why nothing was drawn.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The picture is too small for its views.
    #[error(
        "a picture of {views} view(s) needs at least {min_width} x {min_height} pixels, not \
         {width} x {height}"
    )]
    TooSmall {
        /// The views asked for.
        views: usize,
        /// The size asked for.
        width: u32,
        /// The size asked for.
        height: u32,
        /// The smallest width for that many views.
        min_width: u32,
        /// The smallest height.
        min_height: u32,
    },
    /// No view was asked for.
    #[error("no view to draw")]
    NoViews,
    /// No mesh has a face and there are no points.
    #[error("nothing to draw: no mesh has a face, and no points were given")]
    Empty,
}

/// The strip under the views: their names, a scale bar, a colour bar (pixels).
pub const LEGEND: u32 = 44;
/// Between two views.
const SEPARATOR: u32 = 2;
const SEPARATOR_RGB: [u8; 3] = [170, 170, 170];
/// The smallest view, in pixels.
const MIN_PANEL: u32 = 48;
/// Share of a view left empty on each side.
const MARGIN: f64 = 0.04;
/// Points drawn over the meshes: this colour, mixed in by this share.
const POINT_RGB: [u8; 3] = [25, 25, 25];
const POINT_SHARE: f32 = 0.45;

/// Renders `meshes` (in one scene) and, over them, `points`.
///
/// # Errors
/// [`RenderError`] for a picture too small for its views, no views, or nothing to draw.
pub fn render(
    meshes: &[&Mesh],
    points: Option<&[DVec3]>,
    opts: &RenderOptions,
) -> Result<Picture, RenderError> {
    if opts.views.is_empty() {
        return Err(RenderError::NoViews);
    }
    // What each panel shows: every mesh in every view, or each mesh in every view on its own.
    let groups: Vec<Vec<usize>> = if opts.apart && meshes.len() > 1 {
        (0..meshes.len()).map(|i| vec![i]).collect()
    } else {
        vec![(0..meshes.len()).collect()]
    };
    let slots: Vec<(View, &Vec<usize>)> = groups
        .iter()
        .flat_map(|g| opts.views.iter().map(move |&v| (v, g)))
        .collect();
    let k = slots.len() as u32;
    let (min_width, min_height) = (k * MIN_PANEL + (k - 1) * SEPARATOR, MIN_PANEL + LEGEND);
    if opts.width < min_width || opts.height < min_height {
        return Err(RenderError::TooSmall {
            views: k as usize,
            width: opts.width,
            height: opts.height,
            min_width,
            min_height,
        });
    }
    // Each view's extent on its screen plane, over its meshes' faces and the points, in one pass
    // (empty: lo above hi).
    let extent = |camera: Camera, group: &[usize]| {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut widen = |p: DVec3| {
            let q = camera.project(p);
            lo = [lo[0].min(q[0]), lo[1].min(q[1])];
            hi = [hi[0].max(q[0]), hi[1].max(q[1])];
        };
        for &i in group {
            let m = meshes[i];
            m.faces
                .iter()
                .flatten()
                .for_each(|&v| widen(m.vertices[v as usize]));
        }
        points.into_iter().flatten().for_each(|&p| widen(p));
        (lo, hi)
    };
    let extents: Vec<([f64; 2], [f64; 2])> = slots
        .iter()
        .map(|(v, group)| extent(v.camera(), group))
        .collect();
    if extents.iter().all(|(lo, hi)| lo[0] > hi[0]) {
        return Err(RenderError::Empty);
    }
    let panel_w = (opts.width - (k - 1) * SEPARATOR) / k;
    let panel_h = opts.height - LEGEND;
    // One scale for every view: the largest extent fits its view less the margins.
    let usable = |n: u32| f64::from(n) * (1.0 - 2.0 * MARGIN);
    let metres_per_pixel = extents
        .iter()
        .filter(|(lo, hi)| lo[0] <= hi[0])
        .map(|(lo, hi)| ((hi[0] - lo[0]) / usable(panel_w)).max((hi[1] - lo[1]) / usable(panel_h)))
        .fold(0.0, f64::max);
    // A single point: any scale shows it.
    let metres_per_pixel = if metres_per_pixel > 0.0 {
        metres_per_pixel
    } else {
        1.0
    };
    let panels: Vec<Panel> = slots
        .iter()
        .zip(&extents)
        .enumerate()
        .map(|(i, ((view, group), (lo, hi)))| Panel {
            view: *view,
            x: i as u32 * (panel_w + SEPARATOR),
            y: 0,
            width: panel_w,
            height: panel_h,
            metres_per_pixel,
            meshes: group.to_vec(),
            camera: view.camera(),
            centre: if lo[0] <= hi[0] {
                [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])]
            } else {
                [0.0; 2]
            },
        })
        .collect();

    // Colours: one range over every mesh's values.
    let values: Vec<Option<FaceValues>> = meshes
        .iter()
        .map(|m| FaceValues::of(m, opts.colour))
        .collect();
    let range = finite_range(values.iter().flatten().flat_map(|v| [v.range.0, v.range.1]));
    let log = values.iter().flatten().any(|v| v.log);
    let uniform = match opts.colour {
        Colouring::Uniform(rgb) => rgb,
        _ => Colouring::DEFAULT_RGB,
    };

    let mut image = Image::new(opts.width, opts.height);
    let ss = opts.supersample.clamp(1, 4) as usize;
    let mut back_share: f64 = 0.0;
    for panel in &panels {
        let mut target = raster::Target::new(panel_w as usize * ss, panel_h as usize * ss);
        let (x0, y0) = (f64::from(panel.x), f64::from(panel.y));
        let to_sample = |p: DVec3| {
            let [px, py] = panel.to_pixel(p);
            [(px - x0) * ss as f64, (py - y0) * ss as f64]
        };
        for &i in &panel.meshes {
            let (mesh, values) = (meshes[i], &values[i]);
            let colour = |f: usize| match (values, range) {
                (Some(v), Some(r)) => {
                    let x = v.values[f];
                    ramp(if x.is_finite() {
                        FaceValues::position(x, r)
                    } else {
                        f64::NAN
                    })
                }
                _ => uniform,
            };
            raster::draw_triangles(
                &mut target,
                &panel.camera,
                &mesh.vertices,
                &mesh.faces,
                to_sample,
                colour,
            );
        }
        back_share = back_share.max(target.back_share());
        target.resolve_into(&mut image.rgb, opts.width as usize, panel.x as usize, 0, ss);
        for p in points.into_iter().flatten() {
            let [px, py] = panel.to_pixel(*p);
            let (x, y) = (px.floor(), py.floor());
            if x >= x0 && y >= y0 && x < x0 + f64::from(panel_w) && y < y0 + f64::from(panel_h) {
                image.blend(x as i64, y as i64, POINT_RGB, POINT_SHARE);
            }
        }
        if panel.x > 0 {
            let x = i64::from(panel.x) - i64::from(SEPARATOR);
            image.fill_rect(
                x,
                0,
                i64::from(SEPARATOR),
                i64::from(panel_h),
                SEPARATOR_RGB,
            );
        }
    }
    let names: Vec<String> = panels
        .iter()
        .map(
            |p| match (opts.apart && meshes.len() > 1, p.meshes.first()) {
                (true, Some(&i)) => match opts.names.get(i) {
                    Some(name) => format!("{name}: {}", p.view.name()),
                    None => format!("{}: {}", i + 1, p.view.name()),
                },
                _ => p.view.name().to_owned(),
            },
        )
        .collect();
    legend(&mut image, &panels, &names, range.map(|r| (r, log)));
    let colour_range = range.map(|(lo, hi)| if log { (lo.exp(), hi.exp()) } else { (lo, hi) });
    Ok(Picture {
        image,
        panels,
        back_share,
        colour_range,
    })
}

/// The strip under the views: each view's `names`, a scale bar, and the colour bar of `range`
/// (ln(alpha) when `log`, else heights).
fn legend(
    image: &mut Image,
    panels: &[Panel],
    names: &[String],
    range: Option<((f64, f64), bool)>,
) {
    let top = i64::from(panels[0].height);
    image.fill_rect(0, top, i64::from(image.width), 1, SEPARATOR_RGB);
    for (p, name) in panels.iter().zip(names) {
        let centre = i64::from(p.x + p.width / 2);
        image.text(name, [centre, top + 4], Anchor::TopCentre, Font::Small, INK);
    }
    // Scale bar: a round length about a quarter of a view wide.
    let y = top + 30;
    image.scale_bar(
        [10, y],
        0.25 * f64::from(panels[0].width),
        panels[0].metres_per_pixel,
    );
    let Some(((lo, hi), log)) = range else {
        return;
    };
    // Colour bar at the right: the ramp, its ends labelled in metres.
    let width = i64::from(image.width);
    let bar = (width / 4).clamp(40, 220);
    let (right, x0) = (width - 50, width - 50 - bar);
    for i in 0..bar {
        let rgb = ramp(i as f64 / (bar - 1).max(1) as f64);
        image.fill_rect(x0 + i, y - 5, 1, 10, rgb);
    }
    let show = |v: f64| label(if log { v.exp() } else { v });
    let title = if log { "alpha (m)" } else { "height z (m)" };
    let low = format!("{title}  {}", show(lo));
    image.text(&low, [x0 - 4, y], Anchor::RightMiddle, Font::Small, INK);
    image.text(
        &show(hi),
        [right + 4, y],
        Anchor::LeftMiddle,
        Font::Small,
        INK,
    );
}
