//! Tests of the exact self-intersection checker in `tests/common`.

mod common;

use std::collections::{BTreeSet, HashMap};
use std::time::Instant;

use common::self_intersection::*;
use common::synthetic::SplitMix64;
use glam::DVec3;

// ---------------------------------------------------------------------------
// Helpers.

struct Soup {
    vertices: Vec<DVec3>,
    faces: Vec<[u32; 3]>,
}

impl Soup {
    fn new() -> Self {
        Soup {
            vertices: Vec::new(),
            faces: Vec::new(),
        }
    }

    fn vertex(&mut self, p: DVec3) -> u32 {
        self.vertices.push(p);
        (self.vertices.len() - 1) as u32
    }

    /// Appends a mesh (its vertices get new ids).
    fn append(&mut self, vertices: &[DVec3], faces: &[[u32; 3]]) {
        let base = self.vertices.len() as u32;
        self.vertices.extend_from_slice(vertices);
        self.faces.extend(faces.iter().map(|f| f.map(|k| k + base)));
    }

    fn check(&self, max_reports: usize) -> Vec<(usize, usize)> {
        find_self_intersections(&self.vertices, &self.faces, max_reports)
    }
}

fn tetrahedron(center: DVec3, size: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let v = [
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(1.0, -1.0, -1.0),
        DVec3::new(-1.0, 1.0, -1.0),
        DVec3::new(-1.0, -1.0, 1.0),
    ]
    .map(|p| center + size * p);
    (v.to_vec(), vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
}

/// An octahedron with the given distances of its six corners from `center`
/// along +x, -x, +y, -y, +z, -z.
fn octahedron(center: DVec3, r: [f64; 6]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let v = vec![
        center + DVec3::new(r[0], 0.0, 0.0),
        center - DVec3::new(r[1], 0.0, 0.0),
        center + DVec3::new(0.0, r[2], 0.0),
        center - DVec3::new(0.0, r[3], 0.0),
        center + DVec3::new(0.0, 0.0, r[4]),
        center - DVec3::new(0.0, 0.0, r[5]),
    ];
    let mut f = Vec::new();
    for (x, y) in [(0, 2), (2, 1), (1, 3), (3, 0)] {
        f.push([x, y, 4]);
        f.push([y, x, 5]);
    }
    (v, f)
}

/// An icosahedron subdivided `levels` times, projected onto the unit sphere.
fn icosphere(levels: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(f.len() * 4);
        for &[a, b, c] in &f {
            let mut m = |p: u32, q: u32| {
                *mid.entry((p.min(q), p.max(q))).or_insert_with(|| {
                    v.push(((v[p as usize] + v[q as usize]) / 2.0).normalize());
                    (v.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    (v, f)
}

/// A closed latitude/longitude sphere (`rings` rings of `segments` vertices
/// plus two poles), each vertex at radius `radius()` (called once per vertex).
fn uv_sphere(
    rings: u32,
    segments: u32,
    mut radius: impl FnMut() -> f64,
) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    use std::f64::consts::PI;
    let mut v = vec![DVec3::Z * radius()];
    for i in 1..=rings {
        let theta = PI * i as f64 / (rings + 1) as f64;
        for j in 0..segments {
            let phi = 2.0 * PI * j as f64 / segments as f64;
            let dir = DVec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            v.push(dir * radius());
        }
    }
    v.push(-DVec3::Z * radius());
    let south = (v.len() - 1) as u32;
    let at = |i: u32, j: u32| 1 + (i - 1) * segments + j % segments;
    let mut f = Vec::new();
    for j in 0..segments {
        f.push([0, at(1, j), at(1, j + 1)]);
        for i in 1..rings {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            f.push([a, b, c]);
            f.push([a, c, d]);
        }
        f.push([south, at(rings, j + 1), at(rings, j)]);
    }
    (v, f)
}

/// Checks that a mesh is closed and 2-manifold by edges (each undirected
/// edge used exactly twice, once in each direction), so that the "closed
/// mesh" fixtures really are closed.
fn assert_closed(faces: &[[u32; 3]]) {
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for f in faces {
        for k in 0..3 {
            *directed.entry((f[k], f[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        assert_eq!(n, 1, "directed edge {a}->{b} used {n} times");
        assert_eq!(directed.get(&(b, a)), Some(&1), "edge {a}-{b} is a border");
    }
}

fn d(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// Two faces `[0, 1, 2]` and `second` over the given vertices; whether the
/// checker reports them (and agrees with the pair predicate either way
/// round, under rotations and reversal of the faces).
fn pair_reported(vertices: &[DVec3], first: [u32; 3], second: [u32; 3]) -> bool {
    let faces = [first, second];
    let found = find_self_intersections(vertices, &faces, 10);
    assert!(found.is_empty() || found == [(0, 1)], "{found:?}");
    let reported = !found.is_empty();
    for r in 0..3 {
        for flip in [false, true] {
            let g = |f: [u32; 3]| {
                let f = [f[r], f[(r + 1) % 3], f[(r + 2) % 3]];
                if flip {
                    [f[0], f[2], f[1]]
                } else {
                    f
                }
            };
            let faces = [g(second), g(first)];
            assert_eq!(faces_intersect_improperly(vertices, &faces, 0, 1), reported);
            assert_eq!(faces_intersect_improperly(vertices, &faces, 1, 0), reported);
        }
    }
    reported
}

// ---------------------------------------------------------------------------
// Closed meshes without intersections.

#[test]
fn tetrahedron_is_clean() {
    let (v, f) = tetrahedron(DVec3::ZERO, 1.0);
    assert_closed(&f);
    assert!(find_self_intersections(&v, &f, 10).is_empty());
}

#[test]
fn octahedron_is_clean() {
    let (v, f) = octahedron(d(1181234.567, 2861234.89, 0.3), [1.0; 6]);
    assert_closed(&f);
    assert!(find_self_intersections(&v, &f, 10).is_empty());
}

#[test]
fn icosphere_is_clean() {
    for levels in 0..=4 {
        let (v, f) = icosphere(levels);
        assert_closed(&f);
        assert_eq!(f.len(), 20 << (2 * levels));
        assert!(find_self_intersections(&v, &f, 10).is_empty());
    }
}

#[test]
fn flat_fans_are_clean() {
    // A non-convex double pyramid over a star-shaped 12-gon in z = 0: all
    // ring vertices exactly coplanar, faces around each apex meeting only
    // there.
    let n = 12;
    let mut v = vec![d(0.0, 0.0, 1.0), d(0.0, 0.0, -1.0)];
    for j in 0..n {
        let a = std::f64::consts::TAU * j as f64 / n as f64;
        let r = if j % 2 == 0 { 1.0 } else { 0.5 };
        v.push(d(r * a.cos(), r * a.sin(), 0.0));
    }
    let ring = |j: u32| 2 + j % n;
    let mut f = Vec::new();
    for j in 0..n {
        f.push([0, ring(j), ring(j + 1)]);
        f.push([1, ring(j + 1), ring(j)]);
    }
    assert_closed(&f);
    assert!(find_self_intersections(&v, &f, 10).is_empty());
}

// ---------------------------------------------------------------------------
// Intersections.

#[test]
fn interpenetrating_tetrahedra_are_reported() {
    let mut s = Soup::new();
    let (v, f) = tetrahedron(DVec3::ZERO, 1.0);
    s.append(&v, &f);
    let (v, f) = tetrahedron(d(0.5, 0.3, 0.2), 1.0);
    s.append(&v, &f);
    let found = s.check(usize::MAX);
    assert!(!found.is_empty());
    for &(i, j) in &found {
        assert!(i < 4 && j >= 4, "{found:?}");
    }
    assert_eq!(s.check(1).len(), 1);
    assert!(s.check(0).is_empty());
}

#[test]
fn tetrahedra_touching_at_one_vertex_position() {
    // Point reflection through a vertex: the two tets meet exactly in it.
    let (v, f) = tetrahedron(DVec3::ZERO, 1.0);
    let p = v[0];
    let mirrored: Vec<DVec3> = v.iter().map(|&q| 2.0 * p - q).collect();
    let mut s = Soup::new();
    s.append(&v, &f);
    s.append(&mirrored, &f);
    // Separate vertex ids at the same position: the 3 x 3 faces around it.
    let found = s.check(usize::MAX);
    let expected: Vec<(usize, usize)> = (0..3).flat_map(|i| (4..7).map(move |j| (i, j))).collect();
    assert_eq!(found, expected);
    // Welded into one vertex id they meet exactly in the shared vertex.
    s.faces[4..].iter_mut().flatten().for_each(|k| {
        if *k == 4 {
            *k = 0;
        }
    });
    assert!(s.check(usize::MAX).is_empty());
}

#[test]
fn separated_but_close_tetrahedra_are_clean() {
    let (v, f) = tetrahedron(DVec3::ZERO, 1.0);
    let p = v[0];
    let mut s = Soup::new();
    s.append(&v, &f);
    let shifted: Vec<DVec3> = v
        .iter()
        .map(|&q| 2.0 * p - q + DVec3::splat(f64::EPSILON * 4.0))
        .collect();
    s.append(&shifted, &f);
    assert!(s.check(usize::MAX).is_empty());
}

#[test]
fn shared_edge_pairs() {
    let v = [
        d(0.0, 0.0, 0.0),
        d(1.0, 0.0, 0.0),
        d(0.0, 1.0, 0.0),
        d(1.0, 1.0, 0.0),  // 3: same side, coplanar
        d(0.5, -1.0, 0.0), // 4: other side, coplanar
        d(0.5, 1.0, 1.0),  // 5: off the plane
        d(0.0, 1.0, 0.0),  // 6: same position as 2, another id
        d(0.5, 0.1, 0.0),  // 7: inside the first face
    ];
    // Folded coplanar onto each other.
    assert!(pair_reported(&v, [0, 1, 2], [1, 0, 3]));
    assert!(pair_reported(&v, [0, 1, 2], [1, 0, 6]));
    assert!(pair_reported(&v, [0, 1, 2], [1, 0, 7]));
    // Flat continuation and a proper dihedral angle.
    assert!(!pair_reported(&v, [0, 1, 2], [1, 0, 4]));
    assert!(!pair_reported(&v, [0, 1, 2], [1, 0, 5]));
    // The same face twice.
    assert!(pair_reported(&v, [0, 1, 2], [2, 1, 0]));
}

#[test]
fn shared_vertex_pairs() {
    let v = [
        d(0.0, 0.0, 0.0), // 0: shared
        d(2.0, 0.0, 0.0),
        d(0.0, 2.0, 0.0),
        d(0.5, 0.5, -1.0), // 3, 4: edge through the first face's interior
        d(0.5, 0.5, 1.0),
        d(3.0, 3.0, -1.0), // 5, 6: the first face's far edge pierces this one
        d(3.0, 3.0, 1.0),
        d(-1.0, 0.0, 1.0), // 7, 8: above, meeting the plane z = 0 in 0 only
        d(0.0, -1.0, 1.0),
        d(-1.0, -1.0, -1.0), // 9, 10: crossing z = 0 outside the wedge
        d(-1.0, -1.0, 1.0),
        d(-2.0, 0.0, 0.0), // 11, 12: coplanar, the opposite wedge
        d(0.0, -2.0, 0.0),
        d(0.0, 1.0, 0.0),  // 13: on the edge 0-2
        d(1.0, 2.0, 0.0),  // 14, 15: coplanar wedge overlapping
        d(-1.0, 2.0, 0.0), //
        d(1.0, 1.0, -1.0), // 16, 17: crossing z = 0 on the far edge exactly
        d(1.0, 1.0, 1.0),
        d(-1.0, 0.0, 0.0), // 18: along the edge 0-1, backwards
        d(1.0, 0.0, 0.0),  // 19: along the edge 0-1, forwards
        d(0.0, 0.0, 1.0),  // 20
        d(0.0, -2.0, 1.0), // 21
    ];
    let t = [0, 1, 2];
    // Piercing.
    assert!(pair_reported(&v, t, [0, 3, 4]));
    assert!(pair_reported(&v, t, [0, 5, 6]));
    assert!(pair_reported(&v, t, [0, 16, 17]));
    // Coplanar overlaps.
    assert!(pair_reported(&v, t, [0, 14, 15]));
    assert!(pair_reported(&v, t, [0, 13, 11]));
    assert!(pair_reported(&v, t, [0, 19, 12]));
    // Non-coplanar faces overlapping along an edge direction.
    assert!(pair_reported(&v, t, [0, 19, 20]));
    // Meeting only in the shared vertex.
    assert!(!pair_reported(&v, t, [0, 7, 8]));
    assert!(!pair_reported(&v, t, [0, 9, 10]));
    assert!(!pair_reported(&v, t, [0, 11, 12]));
    assert!(!pair_reported(&v, t, [0, 18, 20]));
    assert!(!pair_reported(&v, t, [0, 18, 21]));
    // Coplanar, touching the wedge only along... nothing: opposite rays.
    assert!(!pair_reported(&v, t, [0, 18, 12]));
}

#[test]
fn disjoint_pairs_touching_and_not() {
    let v = [
        d(0.0, 0.0, 0.0),
        d(2.0, 0.0, 0.0),
        d(0.0, 2.0, 0.0),
        d(1.0, 1.0, 0.0), // 3: on the far edge
        d(1.0, 1.0, 5.0),
        d(1.0, 2.0, 5.0),
        d(1.0, 1.0, 1e-100), // 6: just above it
        d(3.0, 0.0, 0.0),    // 7, 8: coplanar, disjoint
        d(3.0, 3.0, 0.0),
        d(2.0, 0.0, 0.0),  // 9: same position as 1
        d(-1.0, 1.0, 0.0), // 10, 11: coplanar crossing over edge 0-2
        d(1.0, 1.5, 0.0),
    ];
    let t = [0, 1, 2];
    assert!(pair_reported(&v, t, [3, 4, 5]));
    assert!(!pair_reported(&v, t, [6, 4, 5]));
    assert!(!pair_reported(&v, t, [7, 8, 4]));
    assert!(!pair_reported(&v, t, [7, 8, 11]));
    assert!(pair_reported(&v, t, [9, 8, 4]));
    assert!(pair_reported(&v, t, [10, 11, 8]));
    assert!(pair_reported(&v, t, [3, 7, 8]));
}

#[test]
fn degenerate_faces_are_reported_as_themselves() {
    let v = [
        d(0.0, 0.0, 0.0),
        d(1.0, 0.0, 0.0),
        d(0.0, 1.0, 0.0),
        d(2.0, 0.0, 0.0),
    ];
    let faces = [[0, 1, 2], [0, 1, 3], [2, 2, 1]];
    assert!(is_degenerate_face(&v, faces[1]));
    assert!(is_degenerate_face(&v, faces[2]));
    assert!(!is_degenerate_face(&v, faces[0]));
    assert_eq!(find_self_intersections(&v, &faces, 10), [(1, 1), (2, 2)]);
}

// ---------------------------------------------------------------------------
// Random pairs against an independent oracle: separating axes in exact
// integer arithmetic on small integer coordinates (many degeneracies).

type I3 = [i128; 3];

fn sub(a: I3, b: I3) -> I3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: I3, b: I3) -> I3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: I3, b: I3) -> i128 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Whether two closed convex planar polygons (corners in order, not
/// degenerate) intersect: no separating axis among the plane normals, the
/// in-plane edge normals and the edge-edge cross products.
fn sat_intersect(p: &[I3], q: &[I3]) -> bool {
    let edges = |s: &[I3]| -> Vec<I3> {
        (0..s.len())
            .map(|k| sub(s[(k + 1) % s.len()], s[k]))
            .collect()
    };
    let (ep, eq) = (edges(p), edges(q));
    let (np, nq) = (cross(ep[0], ep[1]), cross(eq[0], eq[1]));
    let mut axes = vec![np, nq];
    axes.extend(ep.iter().map(|&e| cross(np, e)));
    axes.extend(eq.iter().map(|&e| cross(nq, e)));
    for &a in &ep {
        for &b in &eq {
            axes.push(cross(a, b));
        }
    }
    !axes.iter().any(|&axis| {
        let range = |s: &[I3]| {
            let d: Vec<i128> = s.iter().map(|&x| dot(x, axis)).collect();
            (*d.iter().min().unwrap(), *d.iter().max().unwrap())
        };
        let ((plo, phi), (qlo, qhi)) = (range(p), range(q));
        phi < qlo || qhi < plo
    })
}

fn scaled(p: I3, s: i128) -> I3 {
    p.map(|x| x * s)
}

/// The oracle. Coordinates in 0..=3: every vertex of the intersection of two
/// such triangles has barycentric coordinates with denominators below 3000,
/// so shaving 1/S (S = 2^20) off a triangle near its shared vertex (or edge)
/// keeps every intersection point that is not the shared vertex (or on the
/// shared edge)... as long as there is any.
fn oracle(pts: &[I3], f1: [u32; 3], f2: [u32; 3]) -> bool {
    const S: i128 = 1 << 20;
    let p = |k: u32| pts[k as usize];
    let shared: Vec<usize> = (0..3).filter(|&k| f2.contains(&f1[k])).collect();
    let t2: Vec<I3> = f2.iter().map(|&k| scaled(p(k), S)).collect();
    match shared.len() {
        0 => sat_intersect(&f1.map(p), &f2.map(p)),
        1 => {
            let k = shared[0];
            let (v, a, b) = (p(f1[k]), p(f1[(k + 1) % 3]), p(f1[(k + 2) % 3]));
            let near = |x: I3| {
                let e = sub(x, v);
                [0, 1, 2].map(|c| v[c] * S + e[c])
            };
            let trapezoid = [scaled(a, S), scaled(b, S), near(b), near(a)];
            sat_intersect(&trapezoid, &t2)
        }
        2 => {
            let k = (0..3).find(|k| !shared.contains(k)).unwrap();
            let (a, u, w) = (p(f1[k]), p(f1[(k + 1) % 3]), p(f1[(k + 2) % 3]));
            let toward = |x: I3| {
                let e = sub(x, a);
                [0, 1, 2].map(|c| a[c] * S + (S - 1) * e[c])
            };
            let tip = [scaled(a, S), toward(u), toward(w)];
            sat_intersect(&tip, &t2)
        }
        _ => true,
    }
}

fn int_degenerate(pts: &[I3], f: [u32; 3]) -> bool {
    let p = |k: usize| pts[f[k] as usize];
    cross(sub(p(1), p(0)), sub(p(2), p(0))) == [0, 0, 0]
}

#[test]
fn random_integer_pairs_match_the_oracle() {
    let mut rng = SplitMix64(0x5eed_0001);
    for (max_coord, shared_ids) in [(2u64, 0usize), (2, 1), (2, 2), (3, 0), (3, 1), (3, 2)] {
        let (mut tested, mut positive) = (0, 0);
        while tested < 20_000 {
            let pts: Vec<I3> = (0..6)
                .map(|_| [0; 3].map(|_| rng.below(max_coord + 1) as i128))
                .collect();
            let mut ids: Vec<u32> = (0..6).collect();
            for k in (1..6).rev() {
                ids.swap(k, rng.below(k as u64 + 1) as usize);
            }
            let f1 = [ids[0], ids[1], ids[2]];
            let mut f2 = [ids[3], ids[4], ids[5]];
            for (k, slot) in f2.iter_mut().take(shared_ids).enumerate() {
                *slot = f1[k];
            }
            f2.swap(0, rng.below(3) as usize);
            if int_degenerate(&pts, f1) || int_degenerate(&pts, f2) {
                continue;
            }
            let vertices: Vec<DVec3> = pts
                .iter()
                .map(|p| d(p[0] as f64, p[1] as f64, p[2] as f64))
                .collect();
            let expected = oracle(&pts, f1, f2);
            assert_eq!(
                pair_reported(&vertices, f1, f2),
                expected,
                "{pts:?} {f1:?} {f2:?}"
            );
            tested += 1;
            positive += expected as usize;
        }
        println!("coords 0..={max_coord}, {shared_ids} shared ids: {positive}/{tested} intersect");
        assert!(positive > 1000 && positive < tested - 1000);
    }
}

// ---------------------------------------------------------------------------
// The grid against brute force.

#[test]
fn grid_matches_brute_force() {
    let mut rng = SplitMix64(0x5eed_0002);
    let n = 14;
    let mut vertices = Vec::new();
    for x in 0..n {
        for y in 0..n {
            for z in 0..n {
                let jitter = d(
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3),
                );
                vertices.push(d(x as f64, y as f64, z as f64) + jitter);
            }
        }
    }
    let id = |x: i64, y: i64, z: i64| (x + n * (y + n * z)) as u32;
    let mut faces = Vec::new();
    let pick = |rng: &mut SplitMix64, c: i64| (c + rng.below(3) as i64 - 1).clamp(0, n - 1);
    while faces.len() < 3000 {
        let c = [0; 3].map(|_| rng.below(n as u64) as i64);
        let mut f = [0u32; 3];
        for slot in &mut f {
            *slot = id(
                pick(&mut rng, c[0]),
                pick(&mut rng, c[1]),
                pick(&mut rng, c[2]),
            );
        }
        if !is_degenerate_face(&vertices, f) {
            faces.push(f);
        }
    }
    // A few large faces, for the non-grid path.
    let m = n - 1;
    faces.extend([
        [id(0, 0, 0), id(m, m, 0), id(0, m, m)],
        [id(m, 0, 0), id(0, m, m), id(m, m, m)],
        [id(0, 0, m), id(m, 0, 0), id(m, m, m)],
    ]);
    for _ in 0..6 {
        let f = [0; 3].map(|_| rng.below(vertices.len() as u64) as u32);
        if !is_degenerate_face(&vertices, f) {
            faces.push(f);
        }
    }
    let found = find_self_intersections(&vertices, &faces, usize::MAX);
    let mut brute = Vec::new();
    for i in 0..faces.len() {
        for j in i + 1..faces.len() {
            if faces_intersect_improperly(&vertices, &faces, i, j) {
                brute.push((i, j));
            }
        }
    }
    println!("grid vs brute force: {} intersecting pairs", brute.len());
    assert!(brute.len() > 100);
    assert_eq!(found, brute);
    let few = find_self_intersections(&vertices, &faces, 7);
    assert_eq!(few.len(), 7);
    let all: BTreeSet<_> = brute.into_iter().collect();
    assert!(few.iter().all(|p| all.contains(p)));
}

// ---------------------------------------------------------------------------
// Large meshes, timed.

#[test]
fn large_jittered_sphere_is_clean() {
    let mut rng = SplitMix64(0x5eed_0003);
    // Radial jitter keeps the surface star-shaped: no self-intersections.
    let (v, f) = uv_sphere(500, 500, || 10.0 * (1.0 + rng.range(-0.02, 0.02)));
    assert_closed(&f);
    let start = Instant::now();
    let found = find_self_intersections(&v, &f, 10);
    println!(
        "jittered uv sphere, {} faces: {:?}",
        f.len(),
        start.elapsed()
    );
    assert!(found.is_empty(), "{found:?}");
}

#[test]
fn large_grid_of_octahedra() {
    let mut rng = SplitMix64(0x5eed_0004);
    let origin = d(1181234.567, 2861234.89, 312.25);
    let mut s = Soup::new();
    let n = 30;
    for x in 0..n {
        for y in 0..n {
            for z in 0..n {
                let c = origin
                    + d(x as f64, y as f64, z as f64) * 2.0
                    + d(
                        rng.range(-0.4, 0.4),
                        rng.range(-0.4, 0.4),
                        rng.range(-0.4, 0.4),
                    );
                let r = [0; 6].map(|_| rng.range(0.1, 0.59));
                let (v, f) = octahedron(c, r);
                s.append(&v, &f);
            }
        }
    }
    assert_closed(&s.faces);
    let start = Instant::now();
    let found = s.check(10);
    println!(
        "{} random octahedra, {} faces: {:?}",
        n * n * n,
        s.faces.len(),
        start.elapsed()
    );
    assert!(found.is_empty(), "{found:?}");

    // One more, poking into a neighbour, is found.
    let first = s.faces.len();
    let target = s.vertices[s.faces[1000][0] as usize];
    let (v, f) = octahedron(target + d(0.05, 0.0, 0.0), [0.3; 6]);
    s.append(&v, &f);
    let found = s.check(usize::MAX);
    assert!(!found.is_empty());
    assert!(found.iter().all(|&(_, j)| j >= first), "{found:?}");
    // And a second vertex id at an existing vertex position.
    s.faces.truncate(first);
    let tip = s.vertices[s.faces[2000][1] as usize];
    let k = s.vertex(tip);
    let (a, b) = (
        s.vertex(tip + d(0.0, 0.0, 0.01)),
        s.vertex(tip + d(0.0, 0.01, 0.0)),
    );
    s.faces.push([k, a, b]);
    let found = s.check(usize::MAX);
    assert!(!found.is_empty());
    assert!(found.iter().all(|&(_, j)| j == first), "{found:?}");
}
