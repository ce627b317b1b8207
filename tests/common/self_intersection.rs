//! An exact self-intersection checker for triangle meshes.
//!
//! Faces are closed triangles. Two faces are allowed to meet only in the
//! vertices they share *by vertex id*:
//!
//! * faces with no common vertex id must be disjoint (touching at a single
//!   point, e.g. two vertex ids at the same position, already counts);
//! * faces with one common vertex id `v` must meet exactly in `{v}`;
//! * faces with two common vertex ids (a common edge) must meet exactly in
//!   that edge;
//! * two faces with the same three vertex ids always count as intersecting.
//!
//! A face whose three corners are collinear (or which repeats a vertex id) is
//! degenerate and is reported as the pair `(i, i)`; it takes part in no other
//! pair test.
//!
//! Every decision is the sign of an exact predicate (Shewchuk's adaptive
//! `orient3d`, and `orient2d` on a coordinate projection for coplanar
//! configurations), or an exact comparison of coordinates; there are no
//! tolerances. (Exact as long as no intermediate value overflows or underflows,
//! which for finite coordinates of sane magnitude it does not.)
//!
//! Candidate pairs come from a uniform grid over the face bounding boxes; only
//! pairs whose boxes overlap (inclusively) are tested, each exactly once.

use glam::DVec3;
use robust::{orient2d, orient3d, Coord, Coord3D};

/// Pairs `(i, j)`, `i < j`, of faces that intersect improperly, plus `(i, i)`
/// for each degenerate face `i`, sorted. At most `max_reports` entries are
/// returned (the search stops once that many are found; `0` returns nothing).
///
/// Panics when a face refers to a vertex that does not exist, or a vertex used
/// by a face is not finite.
pub fn find_self_intersections(
    vertices: &[DVec3],
    faces: &[[u32; 3]],
    max_reports: usize,
) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    if max_reports == 0 {
        return out;
    }
    let info = face_infos(vertices, faces);
    for (i, f) in info.iter().enumerate() {
        if f.degenerate {
            out.push((i, i));
            if out.len() >= max_reports {
                out.sort_unstable();
                return out;
            }
        }
    }
    let checker = Checker {
        vertices,
        faces,
        info: &info,
    };
    checker.search(max_reports, &mut out);
    out.sort_unstable();
    out
}

/// Whether faces `i` and `j` intersect improperly (in the sense of the module
/// documentation). If either face is degenerate, or `i == j`, the answer is
/// `true`.
pub fn faces_intersect_improperly(
    vertices: &[DVec3],
    faces: &[[u32; 3]],
    i: usize,
    j: usize,
) -> bool {
    let fi = faces[i];
    let fj = faces[j];
    let ti = corners(vertices, fi);
    let tj = corners(vertices, fj);
    if face_degenerate(fi, ti) || face_degenerate(fj, tj) {
        return true;
    }
    improper(fi, ti, drop_axis(ti), fj, tj, drop_axis(tj))
}

/// Whether a face repeats a vertex id or has collinear corners (exactly).
pub fn is_degenerate_face(vertices: &[DVec3], face: [u32; 3]) -> bool {
    face_degenerate(face, corners(vertices, face))
}

// ---------------------------------------------------------------------------
// Per-face data and the grid search.

struct FaceInfo {
    lo: DVec3,
    hi: DVec3,
    /// The coordinate dropped for exact 2D work in this face's plane.
    axis: usize,
    degenerate: bool,
}

fn corners(vertices: &[DVec3], f: [u32; 3]) -> [DVec3; 3] {
    f.map(|k| {
        let p = *vertices.get(k as usize).unwrap_or_else(|| {
            panic!(
                "face refers to vertex {k}, but there are {} vertices",
                vertices.len()
            )
        });
        assert!(p.is_finite(), "vertex {k} is not finite: {p}");
        p
    })
}

fn face_degenerate(f: [u32; 3], t: [DVec3; 3]) -> bool {
    f[0] == f[1] || f[1] == f[2] || f[0] == f[2] || normal_signs(t) == [0.0; 3]
}

/// `orient2d` of the triangle projected along each axis (dropping x, y, z):
/// the signs of the components of its normal, exactly.
fn normal_signs(t: [DVec3; 3]) -> [f64; 3] {
    [0, 1, 2].map(|axis| o2(proj(t[0], axis), proj(t[1], axis), proj(t[2], axis)))
}

/// An axis along which the projection of the triangle's plane is one-to-one
/// (the triangle's projection has a non-zero exact orientation). Of the valid
/// ones, the one with the largest (approximate) projected area.
fn drop_axis(t: [DVec3; 3]) -> usize {
    let n = normal_signs(t);
    let mut best = 0;
    for axis in 1..3 {
        if n[axis].abs() > n[best].abs() {
            best = axis;
        }
    }
    best
}

fn face_infos(vertices: &[DVec3], faces: &[[u32; 3]]) -> Vec<FaceInfo> {
    faces
        .iter()
        .map(|&f| {
            let t = corners(vertices, f);
            FaceInfo {
                lo: t[0].min(t[1]).min(t[2]),
                hi: t[0].max(t[1]).max(t[2]),
                axis: drop_axis(t),
                degenerate: face_degenerate(f, t),
            }
        })
        .collect()
}

/// A face whose box covers more grid cells than this is tested against every
/// face instead of being put into the grid.
const MAX_CELLS_PER_FACE: i64 = 256;
/// Cap on the number of cells along one axis (so keys fit in 60 bits).
const MAX_DIM: i64 = 1 << 20;

struct Grid {
    origin: DVec3,
    inv: f64,
    dims: [i64; 3],
}

impl Grid {
    /// Monotone in `v` (every step is), which the pair de-duplication needs.
    fn coord(&self, v: f64, axis: usize) -> i64 {
        let t = ((v - self.origin[axis]) * self.inv).floor();
        let last = self.dims[axis] - 1;
        if t <= 0.0 {
            0
        } else if t >= last as f64 {
            last
        } else {
            t as i64
        }
    }

    fn cell(&self, p: DVec3) -> [i64; 3] {
        [self.coord(p.x, 0), self.coord(p.y, 1), self.coord(p.z, 2)]
    }

    fn key(&self, c: [i64; 3]) -> u64 {
        (c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])) as u64
    }
}

struct Checker<'a> {
    vertices: &'a [DVec3],
    faces: &'a [[u32; 3]],
    info: &'a [FaceInfo],
}

impl Checker<'_> {
    fn boxes_overlap(&self, i: usize, j: usize) -> bool {
        let (a, b) = (&self.info[i], &self.info[j]);
        a.lo.cmple(b.hi).all() && b.lo.cmple(a.hi).all()
    }

    /// Tests one candidate pair (both faces non-degenerate), recording it if
    /// it intersects. Returns `false` once `max_reports` is reached.
    fn test(&self, i: usize, j: usize, max_reports: usize, out: &mut Vec<(usize, usize)>) -> bool {
        let (fi, fj) = (self.faces[i], self.faces[j]);
        let ti = fi.map(|k| self.vertices[k as usize]);
        let tj = fj.map(|k| self.vertices[k as usize]);
        if improper(fi, ti, self.info[i].axis, fj, tj, self.info[j].axis) {
            out.push((i.min(j), i.max(j)));
            if out.len() >= max_reports {
                return false;
            }
        }
        true
    }

    fn search(&self, max_reports: usize, out: &mut Vec<(usize, usize)>) {
        let live: Vec<usize> = (0..self.info.len())
            .filter(|&i| !self.info[i].degenerate)
            .collect();
        if live.len() < 2 {
            return;
        }
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut extent_sum = 0.0;
        for &i in &live {
            let f = &self.info[i];
            lo = lo.min(f.lo);
            hi = hi.max(f.hi);
            extent_sum += (f.hi - f.lo).max_element();
        }
        let span = (hi - lo).max_element();
        let mut cell = extent_sum / live.len() as f64;
        cell = cell.max(span / (MAX_DIM - 1) as f64);
        if !(cell > 0.0 && cell.is_finite()) {
            cell = 1.0;
        }
        let inv = 1.0 / cell;
        let dims = [0, 1, 2].map(|a| {
            let d = ((hi[a] - lo[a]) * inv).floor();
            if d >= (MAX_DIM - 1) as f64 {
                MAX_DIM
            } else {
                d as i64 + 1
            }
        });
        let grid = Grid {
            origin: lo,
            inv,
            dims,
        };

        // Bin faces; faces covering too many cells are handled separately.
        let mut entries: Vec<(u64, u32)> = Vec::with_capacity(live.len() * 4);
        let mut large = Vec::new();
        for &i in &live {
            let (c0, c1) = (grid.cell(self.info[i].lo), grid.cell(self.info[i].hi));
            let count = (0..3).map(|a| c1[a] - c0[a] + 1).product::<i64>();
            if count > MAX_CELLS_PER_FACE {
                large.push(i);
                continue;
            }
            for z in c0[2]..=c1[2] {
                for y in c0[1]..=c1[1] {
                    for x in c0[0]..=c1[0] {
                        entries.push((grid.key([x, y, z]), i as u32));
                    }
                }
            }
        }
        entries.sort_unstable();

        // Each overlapping pair shares the cell holding the component-wise
        // maximum of the two lower box corners; test it only there.
        let mut start = 0;
        while start < entries.len() {
            let key = entries[start].0;
            let mut end = start + 1;
            while end < entries.len() && entries[end].0 == key {
                end += 1;
            }
            let run = &entries[start..end];
            for (n, &(_, a)) in run.iter().enumerate() {
                let a = a as usize;
                for &(_, b) in &run[n + 1..] {
                    let b = b as usize;
                    if !self.boxes_overlap(a, b) {
                        continue;
                    }
                    let corner = self.info[a].lo.max(self.info[b].lo);
                    if grid.key(grid.cell(corner)) != key {
                        continue;
                    }
                    if !self.test(a, b, max_reports, out) {
                        return;
                    }
                }
            }
            start = end;
        }

        // `large` is sorted; a pair of two large faces is tested from the
        // smaller index only.
        for &a in &large {
            for &b in &live {
                if b == a || (b < a && large.binary_search(&b).is_ok()) {
                    continue;
                }
                if self.boxes_overlap(a, b) && !self.test(a, b, max_reports, out) {
                    return;
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Exact predicates.

fn c3(p: DVec3) -> Coord3D<f64> {
    Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// Sign convention irrelevant here: only compared with signs of the same call
/// shape (`robust` returns > 0 when `d` is below the plane `a b c`).
fn o3(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    orient3d(c3(a), c3(b), c3(c), c3(d))
}

fn o2(a: Coord<f64>, b: Coord<f64>, c: Coord<f64>) -> f64 {
    orient2d(a, b, c)
}

/// Drops coordinate `axis` (exact). Cyclic order, so that `orient2d` of the
/// projection is the sign of the normal's `axis` component.
fn proj(p: DVec3, axis: usize) -> Coord<f64> {
    match axis {
        0 => Coord { x: p.y, y: p.z },
        1 => Coord { x: p.z, y: p.x },
        _ => Coord { x: p.x, y: p.y },
    }
}

/// Strictly opposite signs.
fn opposite(a: f64, b: f64) -> bool {
    (a > 0.0 && b < 0.0) || (a < 0.0 && b > 0.0)
}

/// Not all of them are zero-or-positive nor all zero-or-negative.
fn mixed(s: [f64; 3]) -> bool {
    s.iter().any(|&x| x > 0.0) && s.iter().any(|&x| x < 0.0)
}

/// The pair test for two non-degenerate faces.
fn improper(
    fi: [u32; 3],
    ti: [DVec3; 3],
    axis_i: usize,
    fj: [u32; 3],
    tj: [DVec3; 3],
    axis_j: usize,
) -> bool {
    // Which corners of `fi` are shared with `fj`, and where they are in `fj`.
    let mut shared = [None; 3];
    let mut count = 0;
    for (k, &v) in fi.iter().enumerate() {
        if let Some(l) = fj.iter().position(|&w| w == v) {
            shared[k] = Some(l);
            count += 1;
        }
    }
    match count {
        0 => triangles_intersect(ti, axis_i, tj, axis_j),
        1 => {
            // Rotate so that the shared vertex comes first in both.
            let k = shared.iter().position(|s| s.is_some()).unwrap();
            let l = shared[k].unwrap();
            let a = [ti[k], ti[(k + 1) % 3], ti[(k + 2) % 3]];
            let b = [tj[l], tj[(l + 1) % 3], tj[(l + 2) % 3]];
            shared_vertex_improper(a, axis_i, b, axis_j)
        }
        2 => {
            let k = shared.iter().position(|s| s.is_none()).unwrap();
            let l = (0..3).find(|&l| !fi.contains(&fj[l])).unwrap();
            let (u, w) = (ti[(k + 1) % 3], ti[(k + 2) % 3]);
            shared_edge_improper(u, w, ti[k], tj[l], axis_i)
        }
        // The same face twice.
        _ => true,
    }
}

/// Faces `(u, w, a)` and `(w, u, b)` sharing the edge `u w`. Non-coplanar
/// triangles through a common edge meet exactly in that edge (each meets the
/// other's plane only on the line `u w`, and a triangle meets the line of one
/// of its edges only in that edge). Coplanar ones overlap iff `a` and `b` lie
/// on the same side of the line `u w`.
fn shared_edge_improper(u: DVec3, w: DVec3, a: DVec3, b: DVec3, axis: usize) -> bool {
    if o3(u, w, a, b) != 0.0 {
        return false;
    }
    let (u, w) = (proj(u, axis), proj(w, axis));
    let sa = o2(u, w, proj(a, axis));
    let sb = o2(u, w, proj(b, axis));
    // `sa` is non-zero by the choice of axis, and so is `sb` as the faces are
    // coplanar and `(u, w, b)` is not degenerate.
    !opposite(sa, sb)
}

/// Faces `(v, a, b)` and `(v, c, d)` sharing only the vertex `v`. Their
/// intersection is a convex set containing `v`; it is more than `{v}` iff the
/// edge `a b` meets the second triangle or the edge `c d` meets the first.
/// (If it contains `x != v`, it contains the segment `v x`; follow that ray
/// from `v` until it leaves one of the triangles: the exit point is in both
/// triangles and lies on the edge opposite `v` of the one it leaves, since a
/// ray from a vertex into a triangle leaves it through the opposite edge.
/// Conversely neither opposite edge contains `v`.)
fn shared_vertex_improper(t1: [DVec3; 3], axis1: usize, t2: [DVec3; 3], axis2: usize) -> bool {
    segment_meets_triangle(t1[1], t1[2], t2, axis2)
        || segment_meets_triangle(t2[1], t2[2], t1, axis1)
}

/// Two closed non-degenerate triangles with no shared vertex id. They
/// intersect iff an edge of one meets the other: an extreme point of the
/// (convex) intersection lies on the boundary of one of them.
fn triangles_intersect(t1: [DVec3; 3], axis1: usize, t2: [DVec3; 3], axis2: usize) -> bool {
    let s2 = t2.map(|q| o3(t1[0], t1[1], t1[2], q));
    if s2.iter().all(|&s| s > 0.0) || s2.iter().all(|&s| s < 0.0) {
        return false;
    }
    let s1 = t1.map(|p| o3(t2[0], t2[1], t2[2], p));
    if s1.iter().all(|&s| s > 0.0) || s1.iter().all(|&s| s < 0.0) {
        return false;
    }
    (0..3).any(|k| segment_meets_triangle(t1[k], t1[(k + 1) % 3], t2, axis2))
        || (0..3).any(|k| segment_meets_triangle(t2[k], t2[(k + 1) % 3], t1, axis1))
}

/// Whether the closed segment `p q` (`p != q`) meets the closed
/// non-degenerate triangle `t`; `axis` is `t`'s projection axis.
fn segment_meets_triangle(p: DVec3, q: DVec3, t: [DVec3; 3], axis: usize) -> bool {
    let [a, b, c] = t;
    let sp = o3(a, b, c, p);
    let sq = o3(a, b, c, q);
    if (sp > 0.0 && sq > 0.0) || (sp < 0.0 && sq < 0.0) {
        return false;
    }
    if sp == 0.0 && sq == 0.0 {
        let pr = |x: DVec3| proj(x, axis);
        return segment_meets_triangle_2d(pr(p), pr(q), [pr(a), pr(b), pr(c)]);
    }
    // The segment meets the plane in exactly one point x, and its line is not
    // parallel to the plane. orient3d(p, q, a, b) does not change when p, q
    // slide along their line, so its sign is (sign of the line's direction
    // against the normal) x (side of x relative to the edge line a b): x is in
    // the triangle iff the three edge signs are not mixed.
    !mixed([o3(p, q, a, b), o3(p, q, b, c), o3(p, q, c, a)])
}

/// Closed segment `p q` (`p != q`) against a closed non-degenerate triangle,
/// in 2D.
fn segment_meets_triangle_2d(p: Coord<f64>, q: Coord<f64>, t: [Coord<f64>; 3]) -> bool {
    point_in_triangle_2d(p, t)
        || point_in_triangle_2d(q, t)
        || (0..3).any(|k| segments_meet_2d(p, q, t[k], t[(k + 1) % 3]))
}

fn point_in_triangle_2d(x: Coord<f64>, t: [Coord<f64>; 3]) -> bool {
    !mixed([o2(t[0], t[1], x), o2(t[1], t[2], x), o2(t[2], t[0], x)])
}

/// Closed segments `p q` and `a b`, both non-degenerate.
fn segments_meet_2d(p: Coord<f64>, q: Coord<f64>, a: Coord<f64>, b: Coord<f64>) -> bool {
    let d1 = o2(p, q, a);
    let d2 = o2(p, q, b);
    let d3 = o2(a, b, p);
    let d4 = o2(a, b, q);
    if opposite(d1, d2) && opposite(d3, d4) {
        return true;
    }
    (d1 == 0.0 && in_box(p, q, a))
        || (d2 == 0.0 && in_box(p, q, b))
        || (d3 == 0.0 && in_box(a, b, p))
        || (d4 == 0.0 && in_box(a, b, q))
}

/// For `x` collinear with `p q`: whether it is on the closed segment.
fn in_box(p: Coord<f64>, q: Coord<f64>, x: Coord<f64>) -> bool {
    p.x.min(q.x) <= x.x && x.x <= p.x.max(q.x) && p.y.min(q.y) <= x.y && x.y <= p.y.max(q.y)
}
