//! glTF 2.0 output: `.glb` (one binary file) or `.gltf` with its buffer beside it in `.bin`.
//!
//! glTF stores positions as `float`, which near georeferenced coordinates (1e6 m) keeps only
//! decimetres. So each mesh is written relative to a centre near its own, chosen to be exactly a
//! `float`, and that centre is its node's `translation`: positions plus translation give the input
//! coordinates back to micrometres on a tree-sized mesh, and viewers place it where it is.
//!
//! Each node carries normals (per vertex, area weighted), one material (colour and opacity), and
//! where faces are coloured by a value (the local method's alpha, or height) unshared vertices
//! with `COLOR_0` per face; the face alphas themselves ride along as the custom attribute
//! `_ALPHA`. A [`GltfScene`] holds several nodes (a forest, one per tree, named by its id) and
//! levels of detail (the `MSFT_lod` extension: the finest level is the node in the scene, the
//! coarser ones are listed in its extension).

use std::collections::BTreeMap;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;

use super::atomic::{check_target, write_atomically_with};
use super::error::WriteError;
use super::format::MeshFormat;
use crate::appearance::{finite_range, ramp, srgb_to_linear, Colouring, FaceValues, Look};
use crate::boundary::Mesh;

/// One mesh ready for the buffer: its bytes and what the accessors need.
struct Encoded {
    /// Positions, normals, then colours and alphas where present, then the indices.
    bytes: Vec<u8>,
    vertices: usize,
    indices: usize,
    colours: bool,
    alphas: bool,
    min: [f32; 3],
    max: [f32; 3],
}

/// A node of the scene, encoded: a name, the translation its positions are relative to, and its
/// levels from the finest (`None`: a mesh without faces).
pub struct GltfNode {
    name: String,
    translation: [f32; 3],
    levels: Vec<Option<Encoded>>,
}

impl GltfNode {
    /// Encodes `levels` of detail (the finest first, whose centre all share) looking like
    /// `look`, as node `name`.
    ///
    /// # Panics
    /// If `levels` is empty.
    pub fn new(look: Look, name: &str, levels: &[&Mesh]) -> GltfNode {
        assert!(!levels.is_empty(), "a glTF node needs at least one mesh");
        let centre = float_centre(levels[0]);
        // One ramp over every level of the node, so a face of a given alpha or height has the
        // same colour at every level.
        let mut values: Vec<Option<FaceValues>> = levels
            .iter()
            .map(|m| FaceValues::of(m, look.colour))
            .collect();
        let range = finite_range(values.iter().flatten().flat_map(|v| [v.range.0, v.range.1]));
        for v in values.iter_mut().flatten() {
            v.range = range.unwrap_or(v.range);
        }
        GltfNode {
            name: name.to_owned(),
            translation: centre.as_vec3().to_array(),
            levels: levels
                .iter()
                .zip(values)
                .map(|(m, v)| encode(m, centre, v))
                .collect(),
        }
    }
}

/// A glTF scene being assembled: nodes added in any order, written sorted by their key, so the
/// file does not depend on the order trees finish in.
pub struct GltfScene<K: Ord> {
    look: Look,
    nodes: Vec<(K, GltfNode)>,
}

impl<K: Ord> GltfScene<K> {
    /// An empty scene whose meshes all look like `look`.
    pub fn new(look: Look) -> Self {
        GltfScene {
            look,
            nodes: Vec::new(),
        }
    }

    /// Adds a node `name` (sorted by `key`) with `levels` of detail, the finest first; all levels
    /// share the finest one's translation. The meshes are encoded now and may be dropped.
    ///
    /// # Panics
    /// If `levels` is empty.
    pub fn add(&mut self, key: K, name: &str, levels: &[&Mesh]) {
        let node = GltfNode::new(self.look, name, levels);
        self.push(key, node);
    }

    /// Adds a node encoded elsewhere ([`GltfNode::new`], e.g. on the thread that made the mesh).
    pub fn push(&mut self, key: K, node: GltfNode) {
        self.nodes.push((key, node));
    }

    /// The number of nodes added.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether no node was added.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Writes the scene to `path` (`.glb` or `.gltf`, whose buffer goes to the `.bin` beside it),
    /// atomically (the `.bin` first), flushed to disk when `sync` is set.
    ///
    /// # Errors
    /// [`WriteError::UnsupportedFormat`] for another extension; the target checks and I/O errors
    /// of [`write_atomically_with`].
    pub fn write(mut self, path: &Path, sync: bool) -> Result<(), WriteError> {
        let binary = match MeshFormat::from_path(path)? {
            MeshFormat::Glb => true,
            MeshFormat::Gltf => false,
            MeshFormat::Ply | MeshFormat::Obj | MeshFormat::Off => {
                return Err(WriteError::UnsupportedFormat {
                    path: path.to_path_buf(),
                    extension: path.extension().map(|e| e.to_string_lossy().into_owned()),
                    supported: ".glb, .gltf",
                })
            }
        };
        check_target(path)?;
        self.nodes.sort_by(|a, b| a.0.cmp(&b.0));
        let bin_path = (!binary).then(|| gltf_buffer_path(path));
        if let Some(bin) = &bin_path {
            check_target(bin)?;
        }
        let uri = bin_path.as_deref().map(file_name);
        let (root, buffer) = document(&self, uri);
        let json = root.to_vec().map_err(|e| WriteError::Write {
            path: path.to_path_buf(),
            temp: path.to_path_buf(),
            source: io::Error::other(e),
        })?;
        match bin_path {
            None => write_atomically_with(path, sync, |w| write_glb(w, &json, &buffer)),
            Some(bin) => {
                write_atomically_with(&bin, sync, |w| w.write_all(&buffer))?;
                write_atomically_with(path, sync, |w| w.write_all(&json))
            }
        }
    }
}

/// Writes one mesh as a glTF scene of one node named by the file's stem.
///
/// # Errors
/// As [`GltfScene::write`].
pub fn write_gltf(path: &Path, mesh: &Mesh, look: Look, sync: bool) -> Result<(), WriteError> {
    let mut scene = GltfScene::new(look);
    scene.add((), &stem(path), &[mesh]);
    scene.write(path, sync)
}

/// One mesh as GLB into any writer: a scene of one node named by `name`'s stem.
pub(crate) fn encode_glb(
    w: &mut dyn Write,
    mesh: &Mesh,
    look: Look,
    name: &Path,
) -> io::Result<()> {
    let mut scene = GltfScene::new(look);
    scene.add((), &stem(name), &[mesh]);
    let (root, buffer) = document(&scene, None);
    let json = root.to_vec().map_err(io::Error::other)?;
    write_glb(w, &json, &buffer)
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "crown".to_owned(), |s| s.to_string_lossy().into_owned())
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The centre of the vertices' bounding box, rounded to the nearest `float`s.
fn float_centre(mesh: &Mesh) -> DVec3 {
    let used = mesh
        .faces
        .iter()
        .flatten()
        .map(|&v| mesh.vertices[v as usize]);
    let (lo, hi) = used.fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(p), hi.max(p)),
    );
    if lo.is_finite() && hi.is_finite() {
        (0.5 * (lo + hi)).as_vec3().as_dvec3()
    } else {
        DVec3::ZERO
    }
}

/// The mesh's buffer data relative to `centre`, its faces coloured by `values` where given;
/// `None` without faces (glTF has no empty accessors).
fn encode(mesh: &Mesh, centre: DVec3, values: Option<FaceValues>) -> Option<Encoded> {
    if mesh.faces.is_empty() {
        return None;
    }
    let local = |v: u32| (mesh.vertices[v as usize] - centre).as_vec3();
    // Coloured per face: three vertices of its own per face, with the face's normal.
    let split = values.is_some();
    let mut positions: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    let mut indices: Vec<u32> = Vec::new();
    if split {
        for face in &mesh.faces {
            let p = face.map(local);
            let n = unit_or_up((p[1] - p[0]).cross(p[2] - p[0]));
            for q in p {
                indices.push(positions.len() as u32);
                positions.push(q);
                normals.push(n);
            }
        }
    } else {
        // Only the vertices faces use, renumbered in order of first use.
        let mut index = vec![u32::MAX; mesh.vertices.len()];
        let mut sums: Vec<DVec3> = Vec::new();
        for face in &mesh.faces {
            let [a, b, c] = face.map(|v| mesh.vertices[v as usize] - centre);
            // Twice the area times the unit normal: area weighting for free.
            let weighted = (b - a).cross(c - a);
            for &v in face {
                let i = &mut index[v as usize];
                if *i == u32::MAX {
                    *i = positions.len() as u32;
                    positions.push(local(v));
                    sums.push(DVec3::ZERO);
                }
                sums[*i as usize] += weighted;
                indices.push(*i);
            }
        }
        normals = sums.iter().map(|s| unit_or_up(s.as_vec3())).collect();
    }
    let mut bytes = Vec::with_capacity(positions.len() * 28 + indices.len() * 4);
    let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in &positions {
        min = min.min(*p);
        max = max.max(*p);
        push_vec3(&mut bytes, *p);
    }
    for n in &normals {
        push_vec3(&mut bytes, *n);
    }
    let mut alphas = false;
    if let Some(values) = &values {
        for &v in &values.values {
            let rgb = ramp(if v.is_finite() {
                FaceValues::position(v, values.range)
            } else {
                f64::NAN
            });
            let linear = Vec3::from_array(rgb.map(srgb_to_linear));
            for _ in 0..3 {
                push_vec3(&mut bytes, linear);
            }
        }
        if let (Some(face_alpha), true) = (&mesh.face_alpha, values.log) {
            alphas = true;
            for &a in face_alpha {
                for _ in 0..3 {
                    bytes.extend_from_slice(&(a as f32).to_le_bytes());
                }
            }
        }
    }
    for i in &indices {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    Some(Encoded {
        bytes,
        vertices: positions.len(),
        indices: indices.len(),
        colours: split,
        alphas,
        min: min.to_array(),
        max: max.to_array(),
    })
}

/// `v` made unit length; straight up where it has no direction (a degenerate face).
fn unit_or_up(v: Vec3) -> Vec3 {
    let n = v.normalize_or_zero();
    if n == Vec3::ZERO {
        Vec3::Z
    } else {
        n
    }
}

fn push_vec3(bytes: &mut Vec<u8>, v: Vec3) {
    for c in v.to_array() {
        bytes.extend_from_slice(&c.to_le_bytes());
    }
}

/// The glTF document of `scene` and its one buffer (`uri`: the `.bin`'s name; `None` for GLB).
fn document<K: Ord>(scene: &GltfScene<K>, uri: Option<String>) -> (json::Root, Vec<u8>) {
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("crownshape {}", env!("CARGO_PKG_VERSION"))),
            ..json::Asset::default()
        },
        ..json::Root::default()
    };
    let buffer_index = json::Index::new(0);
    let material = root.push(material(scene.look));
    let mut data: Vec<u8> = Vec::new();
    let mut scene_nodes = Vec::new();
    let mut any_lod = false;
    for (_, node) in &scene.nodes {
        let meshes: Vec<Option<json::Index<json::Mesh>>> = node
            .levels
            .iter()
            .map(|level| {
                level
                    .as_ref()
                    .map(|e| push_mesh(&mut root, &mut data, buffer_index, material, e))
            })
            .collect();
        let make = |mesh, name: String| json::Node {
            mesh,
            name: Some(name),
            translation: Some(node.translation),
            ..json::Node::default()
        };
        let coarser: Vec<json::Index<json::Node>> = meshes[1..]
            .iter()
            .enumerate()
            .map(|(k, &m)| root.push(make(m, format!("{} LOD{}", node.name, k + 1))))
            .collect();
        let mut finest = make(meshes[0], node.name.clone());
        if !coarser.is_empty() {
            any_lod = true;
            let ids: Vec<u32> = coarser.iter().map(|i| i.value() as u32).collect();
            let mut others = json::extensions::scene::Node::default();
            others
                .others
                .insert("MSFT_lod".to_owned(), serde_json::json!({ "ids": ids }));
            finest.extensions = Some(others);
        }
        scene_nodes.push(root.push(finest));
    }
    if any_lod {
        root.extensions_used.push("MSFT_lod".to_owned());
    }
    let scene_index = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: scene_nodes,
    });
    root.scene = Some(scene_index);
    if !data.is_empty() {
        root.push(json::Buffer {
            byte_length: USize64::from(data.len()),
            name: None,
            uri,
            extensions: None,
            extras: Default::default(),
        });
    }
    (root, data)
}

fn material(look: Look) -> json::Material {
    let rgb = match look.colour {
        // The vertex colours carry the colour; the factor multiplies them.
        Colouring::Alpha | Colouring::Height => [1.0; 3],
        Colouring::Uniform(rgb) => rgb.map(srgb_to_linear),
    };
    let opacity = look.opacity.clamp(0.0, 1.0);
    json::Material {
        alpha_mode: Valid(if opacity < 1.0 {
            json::material::AlphaMode::Blend
        } else {
            json::material::AlphaMode::Opaque
        }),
        name: Some("crown".to_owned()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([
                rgb[0], rgb[1], rgb[2], opacity,
            ]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.9),
            ..Default::default()
        },
        ..Default::default()
    }
}

/// Appends `e`'s bytes to the buffer, with a view and an accessor per attribute, and its mesh.
fn push_mesh(
    root: &mut json::Root,
    data: &mut Vec<u8>,
    buffer: json::Index<json::Buffer>,
    material: json::Index<json::Material>,
    e: &Encoded,
) -> json::Index<json::Mesh> {
    // Every part is a multiple of 4 bytes long, so every view starts aligned.
    let start = data.len();
    data.extend_from_slice(&e.bytes);
    let mut offset = start;
    let mut part = |root: &mut json::Root,
                    len: usize,
                    target: json::buffer::Target,
                    count: usize,
                    component: json::accessor::ComponentType,
                    type_: json::accessor::Type,
                    bounds: Option<([f32; 3], [f32; 3])>| {
        let view = root.push(json::buffer::View {
            buffer,
            byte_length: USize64::from(len),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: Some(Valid(target)),
            extensions: None,
            extras: Default::default(),
        });
        offset += len;
        root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(type_),
            min: bounds.map(|(lo, _)| serde_json::json!(lo)),
            max: bounds.map(|(_, hi)| serde_json::json!(hi)),
            name: None,
            normalized: false,
            sparse: None,
        })
    };
    use json::accessor::{ComponentType as C, Type as T};
    use json::buffer::Target::{ArrayBuffer, ElementArrayBuffer};
    use json::mesh::Semantic;
    let n = e.vertices;
    let mut attributes = BTreeMap::new();
    let position = part(
        root,
        12 * n,
        ArrayBuffer,
        n,
        C::F32,
        T::Vec3,
        Some((e.min, e.max)),
    );
    attributes.insert(Valid(Semantic::Positions), position);
    let normal = part(root, 12 * n, ArrayBuffer, n, C::F32, T::Vec3, None);
    attributes.insert(Valid(Semantic::Normals), normal);
    if e.colours {
        let colour = part(root, 12 * n, ArrayBuffer, n, C::F32, T::Vec3, None);
        attributes.insert(Valid(Semantic::Colors(0)), colour);
    }
    if e.alphas {
        let alpha = part(root, 4 * n, ArrayBuffer, n, C::F32, T::Scalar, None);
        attributes.insert(Valid(Semantic::Extras("ALPHA".to_owned())), alpha);
    }
    let indices = part(
        root,
        4 * e.indices,
        ElementArrayBuffer,
        e.indices,
        C::U32,
        T::Scalar,
        None,
    );
    debug_assert_eq!(offset, data.len());
    root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: None,
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(indices),
            material: Some(material),
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
        }],
        weights: None,
    })
}

/// GLB: a 12-byte header, the JSON chunk padded with spaces, the BIN chunk padded with zeros.
fn write_glb(w: &mut dyn Write, json: &[u8], bin: &[u8]) -> io::Result<()> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let json_len = json.len() + pad(json.len());
    let bin_len = bin.len() + pad(bin.len());
    let mut total = 12 + 8 + json_len;
    if !bin.is_empty() {
        total += 8 + bin_len;
    }
    let too_big = || io::Error::other("a GLB file is limited to 4 GiB");
    let u32_of = |n: usize| u32::try_from(n).map_err(|_| too_big());
    w.write_all(b"glTF")?;
    w.write_all(&2u32.to_le_bytes())?;
    w.write_all(&u32_of(total)?.to_le_bytes())?;
    w.write_all(&u32_of(json_len)?.to_le_bytes())?;
    w.write_all(b"JSON")?;
    w.write_all(json)?;
    w.write_all(&b"   "[..pad(json.len())])?;
    if !bin.is_empty() {
        w.write_all(&u32_of(bin_len)?.to_le_bytes())?;
        w.write_all(b"BIN\0")?;
        w.write_all(bin)?;
        w.write_all(&[0u8; 3][..pad(bin.len())])?;
    }
    Ok(())
}

/// The buffer file of a `.gltf` (`.bin` beside it), for callers that clean up.
fn gltf_buffer_path(path: &Path) -> PathBuf {
    path.with_extension("bin")
}
