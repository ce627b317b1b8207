//! Renders crownshape's triangle meshes side by side into one PNG, for looking at and comparing
//! reconstructions: a small software rasteriser (orthographic view, z-buffer, flat Lambert
//! shading), no GPU and no graphics crates beyond the PNG encoder.
//!
//! ```text
//! cargo run --release --example render_crowns -- OUT.png MESH1.ply [MESH2.ply ...] \
//!     [--size 800] [--azimuth DEG] [--elevation DEG] [--color-by-alpha] [--supersample N]
//! ```
//!
//! Every panel is seen from the same direction and at the same scale (metres per pixel): the
//! largest mesh, as projected, fills its panel up to a small margin, and each mesh is centred in
//! its own panel. Meshes are expected closed and oriented outward (counter-clockwise seen from
//! outside), so only front faces should be visible; back faces are drawn in a reddish tint, and
//! the share of visible pixels that show a back face is reported, since any is a sign of an open
//! or wrongly oriented mesh.
//!
//! Input: PLY (ASCII or binary, either endianness), OBJ or OFF, read by the library's
//! [`crownshape::output::read_mesh`]: polygons are fanned into triangles, other elements and
//! properties are skipped. An optional per-face PLY scalar `alpha` (as crownshape writes it)
//! drives `--color-by-alpha`: a colour ramp over ln(alpha) whose range is shared by all panels.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{ensure, Context, Result};
use clap::Parser;
use crownshape::output::{read_mesh, Mesh};
use glam::DVec3;

#[derive(Parser)]
#[command(about = "Render triangle meshes (PLY, OBJ, OFF) side by side into one PNG")]
struct Args {
    /// Output image (PNG).
    out: PathBuf,
    /// Meshes to render (PLY, OBJ or OFF), one panel each, left to right.
    #[arg(required = true)]
    meshes: Vec<PathBuf>,
    /// Side of each square panel, in pixels.
    #[arg(long, default_value_t = 800, value_parser = clap::value_parser!(u32).range(16..=4096))]
    size: u32,
    /// Horizontal view angle in degrees, counter-clockwise from the +x axis seen from above: the
    /// direction (from the tree) the viewer stands in.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    azimuth: f64,
    /// View angle above the horizon in degrees, -90 to 90.
    #[arg(long, default_value_t = 15.0, allow_negative_numbers = true)]
    elevation: f64,
    /// Colour faces by their `alpha` property (log scale, range shared by all panels).
    #[arg(long)]
    color_by_alpha: bool,
    /// Samples per pixel along each axis, averaged for anti-aliasing (1 turns it off).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=4))]
    supersample: u32,
}

fn main() -> std::process::ExitCode {
    match run(Args::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("render_crowns: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run(args: Args) -> Result<()> {
    ensure!(
        !["ply", "obj", "off"]
            .iter()
            .any(|e| has_extension(&args.out, e)),
        "the first argument is the output image, but {} looks like a mesh \
         (usage: render_crowns OUT.png MESH.ply [MESH.ply ...])",
        args.out.display()
    );
    ensure!(
        args.azimuth.is_finite() && args.elevation.is_finite() && args.elevation.abs() <= 90.0,
        "--azimuth must be finite and --elevation between -90 and 90 degrees"
    );

    let mut meshes = Vec::with_capacity(args.meshes.len());
    for path in &args.meshes {
        let start = Instant::now();
        let mesh = read_mesh(path)?;
        eprintln!(
            "{}: {} vertices, {} triangles{} (read in {:.2} s)",
            path.display(),
            mesh.vertices.len(),
            mesh.faces.len(),
            if mesh.face_alpha.is_some() {
                ", per-face alpha"
            } else {
                ""
            },
            start.elapsed().as_secs_f64()
        );
        if mesh.faces.is_empty() {
            eprintln!("render_crowns: warning: {} has no faces", path.display());
        }
        meshes.push(mesh);
    }

    let start = Instant::now();
    let view = View::new(args.azimuth, args.elevation);
    let colouring = Colouring::new(&meshes, args.color_by_alpha, &args.meshes);
    let ss = args.supersample as usize;
    let panel = args.size as usize;
    let samples = panel * ss;

    // One scale for all panels: the largest projected extent fills the panel less a margin.
    let extents: Vec<Option<Extent>> = meshes.iter().map(|m| view.extent(m)).collect();
    let span = extents
        .iter()
        .flatten()
        .map(|e| (e.max[0] - e.min[0]).max(e.max[1] - e.min[1]))
        .fold(0.0, f64::max);
    let px_per_metre = if span > 0.0 {
        samples as f64 * (1.0 - 2.0 * MARGIN) / span
    } else {
        1.0
    };

    let width = meshes.len() * panel + (meshes.len() - 1) * SEPARATOR;
    let mut image = vec![255u8; width * panel * 3];
    let mut target = Target::new(samples);
    for (i, (mesh, extent)) in meshes.iter().zip(&extents).enumerate() {
        target.clear();
        if let Some(extent) = extent {
            let centre = [
                0.5 * (extent.min[0] + extent.max[0]),
                0.5 * (extent.min[1] + extent.max[1]),
            ];
            draw_mesh(&mut target, mesh, &view, &colouring, centre, px_per_metre);
        }
        let (covered, back) = target.coverage();
        let back_share = back as f64 / covered.max(1) as f64;
        // A few samples along silhouettes, where front and back faces meet edge-on, can lose the
        // depth test to rounding; more than that means back faces really are exposed.
        if back_share > BACK_SHARE_WARNING {
            eprintln!(
                "render_crowns: warning: {}: back faces visible on {:.2}% of the covered pixels \
                 (open or wrongly oriented mesh?)",
                args.meshes[i].display(),
                100.0 * back_share
            );
        }
        let x0 = i * (panel + SEPARATOR);
        target.resolve_into(&mut image, width, x0, ss);
        if i > 0 {
            for y in 0..panel {
                for x in x0 - SEPARATOR..x0 {
                    image[(y * width + x) * 3..][..3].copy_from_slice(&SEPARATOR_RGB);
                }
            }
        }
    }
    let render_time = start.elapsed().as_secs_f64();

    write_png(&args.out, &image, width, panel)
        .with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!(
        "wrote {} ({width} x {panel} px, {:.4} m per pixel; rendered in {render_time:.2} s)",
        args.out.display(),
        1.0 / px_per_metre * ss as f64
    );
    Ok(())
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

// ---------------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------------

/// Share of the panel left empty on each side around the largest mesh.
const MARGIN: f64 = 0.04;
/// Width of the separator between panels, in pixels, and its colour.
const SEPARATOR: usize = 2;
const SEPARATOR_RGB: [u8; 3] = [170, 170, 170];
/// Sub-pixel precision of the rasteriser: vertex positions are snapped to 1/256 of a sample.
const SUBPIXEL_BITS: u32 = 8;
const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;
/// Share of covered samples showing back faces above which a mesh is reported as suspect.
const BACK_SHARE_WARNING: f64 = 1e-3;
/// Lighting: share of ambient light, the rest is diffuse from one directional light.
const AMBIENT: f32 = 0.28;

/// An orthographic camera: screen axes `right` and `up`, and `toward_viewer`, the direction from
/// the scene to the viewer (depth grows toward the viewer).
struct View {
    right: DVec3,
    up: DVec3,
    toward_viewer: DVec3,
    /// Unit vector toward the light.
    light: DVec3,
}

impl View {
    fn new(azimuth_deg: f64, elevation_deg: f64) -> Self {
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        let toward_viewer = DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        // Horizontal, so z stays up on screen at any elevation (even straight down).
        let right = DVec3::new(-az.sin(), az.cos(), 0.0);
        let up = toward_viewer.cross(right);
        // Light from the viewer's upper left, so the silhouette's sides read differently.
        let light = (0.55 * toward_viewer + 0.65 * up - 0.5 * right).normalize();
        View {
            right,
            up,
            toward_viewer,
            light,
        }
    }

    /// Screen-plane coordinates (metres) of a point.
    fn project(&self, p: DVec3) -> [f64; 2] {
        [p.dot(self.right), p.dot(self.up)]
    }

    /// Bounding box on the screen plane of the vertices used by faces; `None` without faces.
    fn extent(&self, mesh: &Mesh) -> Option<Extent> {
        let mut used = vec![false; mesh.vertices.len()];
        for t in &mesh.faces {
            for &v in t {
                used[v as usize] = true;
            }
        }
        let mut extent: Option<Extent> = None;
        for (p, _) in mesh.vertices.iter().zip(&used).filter(|(_, &u)| u) {
            let q = self.project(*p);
            let e = extent.get_or_insert(Extent { min: q, max: q });
            e.min = [e.min[0].min(q[0]), e.min[1].min(q[1])];
            e.max = [e.max[0].max(q[0]), e.max[1].max(q[1])];
        }
        extent
    }
}

struct Extent {
    min: [f64; 2],
    max: [f64; 2],
}

/// How faces are coloured: one colour, or a ramp over ln(alpha) shared by all meshes.
struct Colouring {
    /// `Some((lo, hi))`: the ln(alpha) range mapped onto the ramp.
    log_alpha_range: Option<(f64, f64)>,
}

/// Uniform face colour (sRGB): a foliage green.
const GREEN: [u8; 3] = [96, 168, 72];
/// Colour of faces whose alpha has no logarithm (zero, negative, not finite).
const NO_ALPHA: [u8; 3] = [150, 150, 150];
/// Back faces are mixed half and half with this (sRGB).
const BACK_TINT: [u8; 3] = [220, 40, 90];

impl Colouring {
    fn new(meshes: &[Mesh], by_alpha: bool, paths: &[PathBuf]) -> Self {
        if !by_alpha {
            return Colouring {
                log_alpha_range: None,
            };
        }
        let mut range: Option<(f64, f64)> = None;
        for (mesh, path) in meshes.iter().zip(paths) {
            let Some(alpha) = &mesh.face_alpha else {
                eprintln!(
                    "render_crowns: {} has no per-face alpha: drawn in uniform green",
                    path.display()
                );
                continue;
            };
            for a in alpha.iter().filter(|a| **a > 0.0 && a.is_finite()) {
                let l = a.ln();
                let r = range.get_or_insert((l, l));
                r.0 = r.0.min(l);
                r.1 = r.1.max(l);
            }
        }
        if let Some((lo, hi)) = range {
            eprintln!(
                "colour ramp (dark blue to yellow) over ln(alpha): alpha from {:.4} to {:.4}",
                lo.exp(),
                hi.exp()
            );
        }
        Colouring {
            log_alpha_range: range,
        }
    }

    /// sRGB colour of face `face` of `mesh`.
    fn face_colour(&self, mesh: &Mesh, face: usize) -> [u8; 3] {
        match (&mesh.face_alpha, self.log_alpha_range) {
            (Some(alpha), Some((lo, hi))) => {
                let a = alpha[face];
                if !(a > 0.0 && a.is_finite()) {
                    return NO_ALPHA;
                }
                let t = if hi > lo {
                    (a.ln() - lo) / (hi - lo)
                } else {
                    0.5
                };
                ramp(t.clamp(0.0, 1.0))
            }
            _ => GREEN,
        }
    }
}

/// A viridis-like colour ramp (sRGB) for t in [0, 1]: roughly even in lightness, readable in grey
/// and by most colour-blind viewers.
fn ramp(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let mut c = [0u8; 3];
    for k in 0..3 {
        c[k] = (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    }
    c
}

fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// What a sample shows.
#[derive(Clone, Copy, PartialEq)]
enum Hit {
    Nothing,
    Front,
    Back,
}

/// A square render target of `n` x `n` samples: linear RGB, depth, and what was hit.
struct Target {
    n: usize,
    colour: Vec<[f32; 3]>,
    depth: Vec<f64>,
    hit: Vec<Hit>,
}

impl Target {
    fn new(n: usize) -> Self {
        Target {
            n,
            colour: vec![[1.0; 3]; n * n],
            depth: vec![f64::NEG_INFINITY; n * n],
            hit: vec![Hit::Nothing; n * n],
        }
    }

    fn clear(&mut self) {
        self.colour.fill([1.0; 3]);
        self.depth.fill(f64::NEG_INFINITY);
        self.hit.fill(Hit::Nothing);
    }

    /// (samples covered, samples showing a back face).
    fn coverage(&self) -> (usize, usize) {
        let covered = self.hit.iter().filter(|h| **h != Hit::Nothing).count();
        let back = self.hit.iter().filter(|h| **h == Hit::Back).count();
        (covered, back)
    }

    /// Averages each `ss` x `ss` block of samples (in linear light) into one sRGB pixel of
    /// `image` (`width` pixels wide), the panel's left edge at column `x0`.
    fn resolve_into(&self, image: &mut [u8], width: usize, x0: usize, ss: usize) {
        let panel = self.n / ss;
        let norm = 1.0 / (ss * ss) as f32;
        for y in 0..panel {
            for x in 0..panel {
                let mut sum = [0.0f32; 3];
                for sy in 0..ss {
                    let row = (y * ss + sy) * self.n;
                    for sx in 0..ss {
                        let c = self.colour[row + x * ss + sx];
                        for k in 0..3 {
                            sum[k] += c[k];
                        }
                    }
                }
                let out = &mut image[(y * width + x0 + x) * 3..][..3];
                for k in 0..3 {
                    out[k] = linear_to_srgb(sum[k] * norm);
                }
            }
        }
    }
}

/// A vertex on the sample grid: fixed-point position (x right, y down, in 1/`SUBPIXEL` of a
/// sample) and depth (metres, larger is nearer).
#[derive(Clone, Copy)]
struct ScreenVertex {
    x: i64,
    y: i64,
    depth: f64,
}

/// Draws every triangle of `mesh` into `target`, the screen-plane point `centre` at the middle.
fn draw_mesh(
    target: &mut Target,
    mesh: &Mesh,
    view: &View,
    colouring: &Colouring,
    centre: [f64; 2],
    px_per_metre: f64,
) {
    let half = target.n as f64 / 2.0;
    let screen: Vec<ScreenVertex> = mesh
        .vertices
        .iter()
        .map(|&p| {
            let [u, v] = view.project(p);
            let sx = half + (u - centre[0]) * px_per_metre;
            let sy = half - (v - centre[1]) * px_per_metre;
            // Every vertex used by a face lies inside the panel, so these stay small; the clamp
            // only keeps unused far-away vertices from overflowing.
            let fix = |s: f64| (s * SUBPIXEL as f64).round().clamp(-1e12, 1e12) as i64;
            ScreenVertex {
                x: fix(sx),
                y: fix(sy),
                depth: p.dot(view.toward_viewer),
            }
        })
        .collect();

    let back_tint = BACK_TINT.map(srgb_to_linear);
    for (f, tri) in mesh.faces.iter().enumerate() {
        let [a, b, c] = tri.map(|v| mesh.vertices[v as usize]);
        let normal = (b - a).cross(c - a).normalize_or_zero();
        let front = normal.dot(view.toward_viewer) >= 0.0;
        // Shade the side that faces the viewer.
        let facing = if front { normal } else { -normal };
        let light = AMBIENT + (1.0 - AMBIENT) * facing.dot(view.light).max(0.0) as f32;
        let base = colouring.face_colour(mesh, f).map(srgb_to_linear);
        let mut colour = [0.0f32; 3];
        for k in 0..3 {
            let albedo = if front {
                base[k]
            } else {
                0.5 * (base[k] + back_tint[k])
            };
            colour[k] = albedo * light;
        }
        let hit = if front { Hit::Front } else { Hit::Back };
        rasterise(target, tri.map(|v| screen[v as usize]), colour, hit);
    }
}

/// Fills the samples whose centres lie inside the triangle and that are nearer than what is
/// there already.
///
/// Exact integer edge functions with the top-left rule: a sample on an edge shared by two
/// triangles is drawn by exactly one of them, so adjacent triangles leave neither gaps nor
/// double-drawn seams, whatever their order.
fn rasterise(target: &mut Target, v: [ScreenVertex; 3], colour: [f32; 3], hit: Hit) {
    let [a, mut b, mut c] = v;
    // Twice the signed area, with y pointing down; make it positive (clockwise on screen).
    let mut area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if area == 0 {
        return;
    }
    if area < 0 {
        std::mem::swap(&mut b, &mut c);
        area = -area;
    }

    // Sample grid range covered by the bounding box; sample (i, j) is at ((i + 1/2), (j + 1/2)).
    let n = target.n as i64;
    let half = SUBPIXEL / 2;
    let first = |lo: i64| ((lo - half) as f64 / SUBPIXEL as f64).ceil().max(0.0) as i64;
    let last = |hi: i64| {
        ((hi - half) as f64 / SUBPIXEL as f64)
            .floor()
            .min((n - 1) as f64) as i64
    };
    let (x0, x1) = (first(a.x.min(b.x).min(c.x)), last(a.x.max(b.x).max(c.x)));
    let (y0, y1) = (first(a.y.min(b.y).min(c.y)), last(a.y.max(b.y).max(c.y)));
    if x0 > x1 || y0 > y1 {
        return;
    }

    // Edge function of edge p -> q at sample s: positive inside. With this winding an edge is
    // "top" if horizontal going right, "left" if going up (dy < 0); samples exactly on other
    // edges are left to the neighbour, which is what the -1 bias does.
    struct Edge {
        value: i64,
        step_x: i64,
        step_y: i64,
    }
    let edge = |p: ScreenVertex, q: ScreenVertex| {
        let (dx, dy) = (q.x - p.x, q.y - p.y);
        let top_left = (dy == 0 && dx > 0) || dy < 0;
        let sx = x0 * SUBPIXEL + half;
        let sy = y0 * SUBPIXEL + half;
        let value = dx * (sy - p.y) - dy * (sx - p.x) - i64::from(!top_left);
        Edge {
            value,
            step_x: -dy * SUBPIXEL,
            step_y: dx * SUBPIXEL,
        }
    };
    // e_bc weighs a, e_ca weighs b, e_ab weighs c (barycentric coordinates times `area`).
    let (mut e_bc, mut e_ca, mut e_ab) = (edge(b, c), edge(c, a), edge(a, b));
    // The bias makes values off by at most 1 unit: negligible for depth interpolation.
    let inv_area = 1.0 / area as f64;

    for y in y0..=y1 {
        let (mut w_a, mut w_b, mut w_c) = (e_bc.value, e_ca.value, e_ab.value);
        let row = y as usize * target.n;
        for x in x0..=x1 {
            if (w_a | w_b | w_c) >= 0 {
                let depth =
                    (w_a as f64 * a.depth + w_b as f64 * b.depth + w_c as f64 * c.depth) * inv_area;
                let i = row + x as usize;
                if depth > target.depth[i] {
                    target.depth[i] = depth;
                    target.colour[i] = colour;
                    target.hit[i] = hit;
                }
            }
            w_a += e_bc.step_x;
            w_b += e_ca.step_x;
            w_c += e_ab.step_x;
        }
        e_bc.value += e_bc.step_y;
        e_ca.value += e_ca.step_y;
        e_ab.value += e_ab.step_y;
    }
}

fn write_png(path: &Path, rgb: &[u8], width: usize, height: usize) -> Result<()> {
    let file = File::create(path)?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(())
}
