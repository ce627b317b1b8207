//! An independent check of an output mesh, written against the mesh alone (no crownshape code):
//! closed, consistently oriented, edge- and vertex-manifold, outward (positive enclosed volume).

use std::collections::HashMap;

use glam::DVec3;

/// What the independent check found.
#[derive(Debug, Default)]
pub struct MeshCheck {
    pub edges_not_in_two_faces: usize,
    pub edges_same_direction: usize,
    pub vertices_not_one_fan: usize,
    pub unused_vertices: usize,
    pub signed_volume: f64,
}

impl MeshCheck {
    pub fn is_closed_oriented_manifold(&self) -> bool {
        self.edges_not_in_two_faces == 0
            && self.edges_same_direction == 0
            && self.vertices_not_one_fan == 0
            && self.unused_vertices == 0
            && self.signed_volume > 0.0
    }
}

/// Check `faces` over `vertices`.
pub fn check_mesh(vertices: &[DVec3], faces: &[[u32; 3]]) -> MeshCheck {
    let mut out = MeshCheck::default();
    // directed edge -> count
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for f in faces {
        for k in 0..3 {
            *directed.entry((f[k], f[(k + 1) % 3])).or_default() += 1;
        }
    }
    let mut seen = HashMap::new();
    for (&(a, b), &n) in &directed {
        let key = (a.min(b), a.max(b));
        if seen.insert(key, ()).is_some() {
            continue;
        }
        let forward = n;
        let backward = directed.get(&(b, a)).copied().unwrap_or(0);
        if forward + backward != 2 {
            out.edges_not_in_two_faces += 1;
        } else if forward != 1 {
            out.edges_same_direction += 1;
        }
    }
    // vertex fans: around v, each face (v, a, b) maps a -> b; one fan = one cycle covering all.
    let mut around: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    for f in faces {
        for k in 0..3 {
            around
                .entry(f[k])
                .or_default()
                .push((f[(k + 1) % 3], f[(k + 2) % 3]));
        }
    }
    for links in around.values() {
        let next: HashMap<u32, u32> = links.iter().copied().collect();
        if next.len() != links.len() {
            out.vertices_not_one_fan += 1;
            continue;
        }
        let start = links[0].0;
        let mut at = start;
        let mut steps = 0;
        while let Some(&n) = next.get(&at) {
            at = n;
            steps += 1;
            if at == start || steps > links.len() {
                break;
            }
        }
        if at != start || steps != links.len() {
            out.vertices_not_one_fan += 1;
        }
    }
    out.unused_vertices = vertices.len() - around.len();
    // Relative to one vertex: the same for a closed mesh, without georeferenced cancellation.
    let o = vertices.first().copied().unwrap_or(DVec3::ZERO);
    out.signed_volume = faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| vertices[v as usize] - o);
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    out
}
