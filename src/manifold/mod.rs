//! The manifold test: a typed report of everything that keeps the boundary from being a closed,
//! outward-oriented 2-manifold that encloses every input point.
//!
//! [`check`] inspects a classification from scratch. The alpha sweep and the local method test
//! one vertex at a time ([`local`]) as cells change, and confirm their answer with [`check`].

pub mod local;

use rayon::prelude::*;
use serde::Serialize;

use crate::boundary::boundary_faces;
use crate::triangulation::complex::{edge_ends, edge_key};
use crate::triangulation::{Complex, Triangulation};

/// At most this many defects of each kind are named in a report.
pub const MAX_EXAMPLES: usize = 5;

/// One named defect, in input indices (0-based, first occurrence of duplicate points).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Defect {
    /// An edge on exactly one boundary face (cannot happen for a boundary of cells; kept as a check).
    OpenEdge { points: [u32; 2] },
    /// An edge shared by more than two boundary faces.
    NonManifoldEdge { points: [u32; 2], faces: u32 },
    /// A vertex whose boundary faces form more than one fan.
    NonManifoldVertex { point: u32, fans: u32 },
    /// An edge whose two faces traverse it in the same direction.
    OrientationConflict { points: [u32; 2] },
    /// An input point on no interior cell: outside the solid.
    UncoveredPoint { point: u32 },
}

/// The counts of a manifold test: everything it measured but the named defects. Steps of a
/// search and rows of the spectrum carry these; a [`ManifoldReport`] adds the examples.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ManifoldCounts {
    /// Boundary faces.
    pub faces: usize,
    /// Edges of boundary faces.
    pub edges: usize,
    /// Vertices of boundary faces (boundary points).
    pub vertices: usize,
    /// Edges on an odd number of boundary faces (one, for a surface with holes).
    pub open_edges: usize,
    /// Edges on more than two boundary faces.
    pub nonmanifold_edges: usize,
    /// Vertices whose boundary faces form more than one fan.
    pub nonmanifold_vertices: usize,
    /// Edges on two faces that traverse it in the same direction.
    pub orientation_conflicts: usize,
    /// Input points on no interior cell (duplicates each counted).
    pub uncovered_points: usize,
    /// Connected components of the boundary (faces joined through shared edges).
    pub components: usize,
    /// `V - E + F` of the boundary.
    pub euler_characteristic: i64,
    /// Total genus `components - chi / 2`, when the boundary is a closed manifold.
    pub genus: Option<i64>,
}

impl ManifoldCounts {
    /// A closed, consistently oriented 2-manifold (edges and vertices), possibly empty.
    pub fn is_closed_manifold(&self) -> bool {
        self.open_edges == 0
            && self.nonmanifold_edges == 0
            && self.nonmanifold_vertices == 0
            && self.orientation_conflicts == 0
    }

    /// A non-empty closed manifold enclosing every input point.
    pub fn is_valid_crown(&self) -> bool {
        self.faces > 0 && self.is_closed_manifold() && self.uncovered_points == 0
    }
}

/// Everything the manifold test measured: the counts (read through `Deref`, e.g.
/// `report.genus`) and the first few defects of each kind. Serialised flat: the counts' keys,
/// then `defects`.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ManifoldReport {
    /// The counts.
    #[serde(flatten)]
    pub counts: ManifoldCounts,
    /// The first few defects of each kind.
    #[serde(rename = "defects")]
    pub examples: Vec<Defect>,
}

impl std::ops::Deref for ManifoldReport {
    type Target = ManifoldCounts;
    fn deref(&self) -> &ManifoldCounts {
        &self.counts
    }
}

impl std::ops::DerefMut for ManifoldReport {
    fn deref_mut(&mut self) -> &mut ManifoldCounts {
        &mut self.counts
    }
}

/// Count the fans of boundary faces around vertex `v`: the connected components of its link in
/// the boundary surface. A manifold vertex has at most one; `0` means `v` is on no boundary face.
pub fn vertex_fans(
    t: &Triangulation,
    complex: &Complex,
    interior: &[bool],
    v: u32,
    scratch: &mut FanScratch,
) -> u32 {
    boundary_links(t, complex, interior, v, &mut scratch.links);
    scratch.count_components()
}

/// The link edges of the boundary faces through `v` (for each face, its two vertices other than
/// `v`), into `links`, which is cleared first.
pub(crate) fn boundary_links(
    t: &Triangulation,
    complex: &Complex,
    interior: &[bool],
    v: u32,
    links: &mut Vec<[u32; 2]>,
) {
    links.clear();
    for &c in complex.star(v) {
        let c = c as usize;
        if !interior[c] {
            continue;
        }
        let cell = &t.cells[c];
        for i in 0..4 {
            if cell[i] == v || crate::classification::neighbour_interior(t, interior, c, i) {
                continue;
            }
            // Facet i of c is a boundary face through v: its link edge joins the other two.
            let mut ends = [0u32; 2];
            let mut k = 0;
            for (j, &w) in cell.iter().enumerate() {
                if j != i && w != v {
                    ends[k] = w;
                    k += 1;
                }
            }
            links.push(ends);
        }
    }
}

/// Reusable buffers for [`vertex_fans`].
#[derive(Debug, Default)]
pub struct FanScratch {
    links: Vec<[u32; 2]>,
    nodes: Vec<u32>,
    parent: Vec<u32>,
}

impl FanScratch {
    fn count_components(&mut self) -> u32 {
        if self.links.is_empty() {
            return 0;
        }
        self.nodes.clear();
        for l in &self.links {
            self.nodes.extend_from_slice(l);
        }
        self.nodes.sort_unstable();
        self.nodes.dedup();
        self.parent.clear();
        self.parent.extend(0..self.nodes.len() as u32);
        let mut components = self.nodes.len() as u32;
        for k in 0..self.links.len() {
            let [a, b] = self.links[k];
            let ia = self.nodes.binary_search(&a).unwrap_or(0) as u32;
            let ib = self.nodes.binary_search(&b).unwrap_or(0) as u32;
            let (ra, rb) = (find(&mut self.parent, ia), find(&mut self.parent, ib));
            if ra != rb {
                self.parent[ra as usize] = rb;
                components -= 1;
            }
        }
        components
    }
}

/// Union-find root with path halving.
fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[parent[x as usize] as usize];
        parent[x as usize] = p;
        x = p;
    }
    x
}

/// The full manifold test of the boundary of `interior`.
pub fn check(t: &Triangulation, complex: &Complex, interior: &[bool]) -> ManifoldReport {
    check_with_faces(t, complex, interior).0
}

/// [`check`], with the boundary faces it tested (as [`boundary_faces`] gives them), for callers
/// that go on to build the mesh.
pub fn check_with_faces(
    t: &Triangulation,
    complex: &Complex,
    interior: &[bool],
) -> (ManifoldReport, Vec<[u32; 3]>) {
    let mut report = ManifoldReport::default();
    let name = |v: u32| t.point_of_vertex[v as usize];
    let name_edge = |a: u32, b: u32| {
        let (p, q) = (name(a), name(b));
        [p.min(q), p.max(q)]
    };

    // Boundary faces; then one record per (face, edge), grouped by edge id.
    let faces = boundary_faces(t, interior);
    report.faces = faces.len();
    // (edge key, face index, +1 if the face runs from the smaller vertex id to the larger)
    let mut sides: Vec<(u64, u32, i32)> = faces
        .par_iter()
        .enumerate()
        .flat_map_iter(|(fi, tri)| {
            (0..3).map(move |k| {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                (edge_key(a, b), fi as u32, if a < b { 1 } else { -1 })
            })
        })
        .collect();
    sides.par_sort_unstable();

    let mut examples = [0usize; 5];
    let mut push = |report: &mut ManifoldReport, kind: usize, d: Defect| {
        if examples[kind] < MAX_EXAMPLES {
            examples[kind] += 1;
            report.examples.push(d);
        }
    };
    // Faces joined through shared edges.
    let mut parent: Vec<u32> = (0..faces.len() as u32).collect();
    let mut components = faces.len();
    let (mut edges, mut open, mut nonmanifold, mut conflicts) = (0, 0, 0, 0);
    for group in sides.chunk_by(|x, y| x.0 == y.0) {
        edges += 1;
        let first = group[0].1;
        for &(_, fi, _) in &group[1..] {
            let (ra, rb) = (find(&mut parent, fi), find(&mut parent, first));
            if ra != rb {
                parent[ra as usize] = rb;
                components -= 1;
            }
        }
        let n = group.len() as u32;
        let direction: i32 = group.iter().map(|x| x.2).sum();
        let [a, b] = edge_ends(group[0].0);
        let points = name_edge(a, b);
        if n % 2 == 1 {
            open += 1;
            push(&mut report, 0, Defect::OpenEdge { points });
        } else if n > 2 {
            nonmanifold += 1;
            push(&mut report, 1, Defect::NonManifoldEdge { points, faces: n });
        } else if direction != 0 {
            conflicts += 1;
            push(&mut report, 3, Defect::OrientationConflict { points });
        }
    }
    report.edges = edges;
    report.open_edges = open;
    report.nonmanifold_edges = nonmanifold;
    report.orientation_conflicts = conflicts;
    report.components = components;

    // Vertices: fans of boundary faces, and coverage.
    let nv = t.num_vertices();
    let mut on_boundary = vec![false; nv];
    for tri in &faces {
        for &v in tri {
            on_boundary[v as usize] = true;
        }
    }
    report.vertices = on_boundary.iter().filter(|&&b| b).count();
    let pinched: Vec<(u32, u32)> = (0..nv as u32)
        .into_par_iter()
        .filter(|&v| on_boundary[v as usize])
        .map_init(FanScratch::default, |scratch, v| {
            (v, vertex_fans(t, complex, interior, v, scratch))
        })
        .filter(|&(_, fans)| fans > 1)
        .collect();
    report.nonmanifold_vertices = pinched.len();
    for &(v, fans) in &pinched {
        push(
            &mut report,
            2,
            Defect::NonManifoldVertex {
                point: name(v),
                fans,
            },
        );
    }
    let covered: Vec<bool> = (0..nv as u32)
        .into_par_iter()
        .map(|v| complex.star(v).iter().any(|&c| interior[c as usize]))
        .collect();
    for (p, &v) in t.vertex_of_point.iter().enumerate() {
        if !covered[v as usize] {
            report.uncovered_points += 1;
            push(&mut report, 4, Defect::UncoveredPoint { point: p as u32 });
        }
    }

    report.euler_characteristic =
        report.vertices as i64 - report.edges as i64 + report.faces as i64;
    if report.is_closed_manifold() && report.euler_characteristic % 2 == 0 {
        report.genus = Some(report.components as i64 - report.euler_characteristic / 2);
    }
    (report, faces)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::triangulation::fixtures::bowtie;

    #[test]
    fn single_tet_is_a_genus_zero_sphere() {
        let t = crate::triangulation::fixtures::one_tet(1.0);
        let k = Complex::new(&t);
        let r = check(&t, &k, &[true]);
        assert!(r.is_valid_crown(), "{r:?}");
        assert_eq!((r.faces, r.edges, r.vertices), (4, 6, 4));
        assert_eq!(r.euler_characteristic, 2);
        assert_eq!(r.genus, Some(0));
        assert_eq!(r.components, 1);

        let empty = check(&t, &k, &[false]);
        assert_eq!(empty.uncovered_points, 4);
        assert!(!empty.is_valid_crown());
    }

    #[test]
    fn pinched_vertex_is_reported_with_its_fans() {
        let t = bowtie();
        let k = Complex::new(&t);
        let r = check(&t, &k, &[true, true]);
        assert_eq!(r.nonmanifold_vertices, 1);
        assert_eq!(r.nonmanifold_edges, 0);
        assert_eq!(r.components, 2);
        assert!(r
            .examples
            .contains(&Defect::NonManifoldVertex { point: 0, fans: 2 }));
        assert!(!r.is_valid_crown());
        let one = check(&t, &k, &[true, false]);
        assert_eq!(one.uncovered_points, 3);
        assert_eq!(one.nonmanifold_vertices, 0);
    }
}
