//! A small software rasteriser: an orthographic camera, a z-buffer of samples, flat Lambert
//! shading, exact integer edge functions with the top-left rule (a sample on an edge shared by
//! two triangles is drawn by exactly one of them, whatever their order).

use glam::DVec3;

use crate::appearance::{linear_to_srgb, srgb_to_linear};

/// Vertex positions are snapped to 1/256 of a sample.
const SUBPIXEL_BITS: u32 = 8;
const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;
/// Lighting: share of ambient light, the rest diffuse from one directional light.
const AMBIENT: f32 = 0.28;
/// Back faces (an open or inside-out mesh) are mixed half and half with this (sRGB).
const BACK_TINT: [u8; 3] = [220, 40, 90];

/// An orthographic camera: screen axes `right` and `up`, and `toward_viewer`, the direction from
/// the scene to the viewer (depth grows toward the viewer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The screen's x axis in the scene.
    pub right: DVec3,
    /// The screen's y axis in the scene (up on the picture).
    pub up: DVec3,
    /// From the scene toward the viewer.
    pub toward_viewer: DVec3,
    light: DVec3,
}

impl Camera {
    /// The viewer at `azimuth` degrees counter-clockwise from +x seen from above, `elevation`
    /// degrees above the horizon (-90 to 90). z stays up on screen at any elevation; straight
    /// down, x points right for azimuth -90.
    pub fn new(azimuth_deg: f64, elevation_deg: f64) -> Camera {
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        let toward_viewer = DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let right = DVec3::new(-az.sin(), az.cos(), 0.0);
        let up = toward_viewer.cross(right);
        // Light from the viewer's upper left, so the silhouette's sides read differently.
        let light = (0.55 * toward_viewer + 0.65 * up - 0.5 * right).normalize();
        Camera {
            right,
            up,
            toward_viewer,
            light,
        }
    }

    /// Screen-plane coordinates (metres) of a point.
    pub fn project(&self, p: DVec3) -> [f64; 2] {
        [p.dot(self.right), p.dot(self.up)]
    }
}

/// A render target of `w` x `h` samples: linear RGB, depth, whether a sample shows a face.
pub struct Target {
    pub w: usize,
    pub h: usize,
    colour: Vec<[f32; 3]>,
    depth: Vec<f64>,
    /// Per sample: 0 nothing, 1 a front face, 2 a back face.
    hit: Vec<u8>,
}

impl Target {
    pub fn new(w: usize, h: usize) -> Target {
        Target {
            w,
            h,
            colour: vec![[1.0; 3]; w * h],
            depth: vec![f64::NEG_INFINITY; w * h],
            hit: vec![0; w * h],
        }
    }

    /// The share of the covered samples that show a back face: above a few per thousand (along
    /// silhouettes front and back faces meet edge-on), a sign of an open or inside-out mesh.
    pub fn back_share(&self) -> f64 {
        let covered = self.hit.iter().filter(|&&h| h != 0).count();
        let back = self.hit.iter().filter(|&&h| h == 2).count();
        back as f64 / covered.max(1) as f64
    }

    /// Averages each `ss` x `ss` block of samples (in linear light) into one sRGB pixel of the
    /// `width`-pixel-wide `rgb`, the target's top left at pixel (x0, y0).
    pub fn resolve_into(&self, rgb: &mut [u8], width: usize, x0: usize, y0: usize, ss: usize) {
        let norm = 1.0 / (ss * ss) as f32;
        for y in 0..self.h / ss {
            for x in 0..self.w / ss {
                let mut sum = [0.0f32; 3];
                for sy in 0..ss {
                    let row = (y * ss + sy) * self.w;
                    for sx in 0..ss {
                        let c = self.colour[row + x * ss + sx];
                        for k in 0..3 {
                            sum[k] += c[k];
                        }
                    }
                }
                let out = &mut rgb[((y0 + y) * width + x0 + x) * 3..][..3];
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

/// Draws triangles into `target`: `to_sample` maps a scene point to sample coordinates,
/// `colour(f)` is face f's sRGB colour.
pub fn draw_triangles(
    target: &mut Target,
    camera: &Camera,
    vertices: &[DVec3],
    faces: &[[u32; 3]],
    to_sample: impl Fn(DVec3) -> [f64; 2],
    colour: impl Fn(usize) -> [u8; 3],
) {
    let screen: Vec<ScreenVertex> = vertices
        .iter()
        .map(|&p| {
            let [sx, sy] = to_sample(p);
            // The clamp only keeps far-away vertices (of no face in view) from overflowing.
            let fix = |s: f64| (s * SUBPIXEL as f64).round().clamp(-1e12, 1e12) as i64;
            ScreenVertex {
                x: fix(sx),
                y: fix(sy),
                depth: p.dot(camera.toward_viewer),
            }
        })
        .collect();
    let back_tint = BACK_TINT.map(srgb_to_linear);
    for (f, tri) in faces.iter().enumerate() {
        let [a, b, c] = tri.map(|v| vertices[v as usize]);
        let normal = (b - a).cross(c - a).normalize_or_zero();
        let front = normal.dot(camera.toward_viewer) >= 0.0;
        // Shade the side that faces the viewer.
        let facing = if front { normal } else { -normal };
        let light = AMBIENT + (1.0 - AMBIENT) * facing.dot(camera.light).max(0.0) as f32;
        let base = colour(f).map(srgb_to_linear);
        let shaded: [f32; 3] = std::array::from_fn(|k| {
            let albedo = if front {
                base[k]
            } else {
                0.5 * (base[k] + back_tint[k])
            };
            albedo * light
        });
        rasterise(target, tri.map(|v| screen[v as usize]), shaded, front);
    }
}

/// Fills the samples whose centres lie inside the triangle and that are nearer than what is
/// there already.
fn rasterise(target: &mut Target, v: [ScreenVertex; 3], colour: [f32; 3], front: bool) {
    let [a, mut b, mut c] = v;
    // Twice the signed area, with y pointing down; make it positive.
    let mut area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if area == 0 {
        return;
    }
    if area < 0 {
        std::mem::swap(&mut b, &mut c);
        area = -area;
    }
    // Sample (i, j) is at (i + 1/2, j + 1/2).
    let half = SUBPIXEL / 2;
    let first = |lo: i64| ((lo - half) as f64 / SUBPIXEL as f64).ceil().max(0.0) as i64;
    let last = |hi: i64, n: usize| {
        ((hi - half) as f64 / SUBPIXEL as f64)
            .floor()
            .min((n as i64 - 1) as f64) as i64
    };
    let (x0, x1) = (
        first(a.x.min(b.x).min(c.x)),
        last(a.x.max(b.x).max(c.x), target.w),
    );
    let (y0, y1) = (
        first(a.y.min(b.y).min(c.y)),
        last(a.y.max(b.y).max(c.y), target.h),
    );
    if x0 > x1 || y0 > y1 {
        return;
    }
    // Edge function of p -> q at a sample: positive inside. With this winding an edge is "top"
    // if horizontal going right, "left" if going up (dy < 0); samples exactly on other edges
    // are left to the neighbour, which is what the -1 bias does.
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
        Edge {
            value: dx * (sy - p.y) - dy * (sx - p.x) - i64::from(!top_left),
            step_x: -dy * SUBPIXEL,
            step_y: dx * SUBPIXEL,
        }
    };
    // e_bc weighs a, e_ca weighs b, e_ab weighs c (barycentric coordinates times `area`).
    let (mut e_bc, mut e_ca, mut e_ab) = (edge(b, c), edge(c, a), edge(a, b));
    let inv_area = 1.0 / area as f64;
    for y in y0..=y1 {
        let (mut w_a, mut w_b, mut w_c) = (e_bc.value, e_ca.value, e_ab.value);
        let row = y as usize * target.w;
        for x in x0..=x1 {
            if (w_a | w_b | w_c) >= 0 {
                let depth =
                    (w_a as f64 * a.depth + w_b as f64 * b.depth + w_c as f64 * c.depth) * inv_area;
                let i = row + x as usize;
                if depth > target.depth[i] {
                    target.depth[i] = depth;
                    target.colour[i] = colour;
                    target.hit[i] = if front { 1 } else { 2 };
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
