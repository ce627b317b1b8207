//! Reading a mesh back: PLY (ASCII, binary little and big endian), OBJ and OFF, the format named by
//! the extension as for the writers ([`MeshFormat::from_path`]).
//!
//! The writers' files read back bit for bit: a binary `double` is its own bits, and a text number
//! goes through Rust's correctly rounded parser, which inverts the writers' shortest round-trip
//! decimals. Files from other tools read too: any PLY scalar type for coordinates, indices and
//! `alpha`; other elements and properties are read past; polygons are fanned into triangles
//! (`(0, 1, 2), (0, 2, 3), ...`, keeping the polygon's orientation and, in PLY, its `alpha`).
//!
//! Hostile input is an error, never a panic: counts are checked against the bytes left before
//! anything is reserved, and every index is checked against the vertices read.

use std::io;
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::error::WriteError;
use super::format::MeshFormat;
use crate::boundary::Mesh;

/// Why a mesh file could not be read. Every variant names the file; those about one line or one
/// PLY element record name it too (lines 1-based, records and faces 0-based).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshReadError {
    /// The file could not be opened or read.
    #[error("{}: cannot read the file", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: io::Error,
    },
    /// The extension names no mesh format.
    #[error(
        "{}: unsupported mesh extension {}; supported: {supported}",
        path.display(),
        match extension { Some(e) => format!("`.{e}`"), None => "(none)".to_owned() }
    )]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
        /// The extension found, if any (lossily converted to UTF-8).
        extension: Option<String>,
        /// The supported extensions.
        supported: &'static str,
    },
    /// A line of an OBJ or OFF file, or of a PLY header, that cannot be read.
    #[error("{}: line {line}: {problem}", .path.display())]
    Line {
        /// The file.
        path: PathBuf,
        /// The line, 1-based.
        line: usize,
        /// What is wrong with it.
        problem: String,
    },
    /// A record of a PLY element that cannot be read.
    #[error("{}: element {element} record {index}: {problem}", .path.display())]
    Element {
        /// The file.
        path: PathBuf,
        /// The element's name (`vertex`, `face`, ...).
        element: String,
        /// The record, 0-based.
        index: u64,
        /// What is wrong with it.
        problem: String,
    },
    /// What the file as a whole lacks or holds too much of.
    #[error("{}: {problem}", .path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// A face refers to a vertex the file does not have.
    #[error(
        "{}: face {face} refers to vertex {vertex}, but the file has {num_vertices} vertices",
        path.display()
    )]
    FaceIndexOutOfRange {
        /// The file.
        path: PathBuf,
        /// The triangle (after fanning), 0-based.
        face: usize,
        /// The vertex index, 0-based.
        vertex: u32,
        /// How many vertices the file has.
        num_vertices: usize,
    },
}

impl MeshReadError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            MeshReadError::Io { path, .. }
            | MeshReadError::UnsupportedFormat { path, .. }
            | MeshReadError::Line { path, .. }
            | MeshReadError::Element { path, .. }
            | MeshReadError::File { path, .. }
            | MeshReadError::FaceIndexOutOfRange { path, .. } => path,
        }
    }
}

/// Reads the mesh at `path`, in the format its extension names ([`MeshFormat::from_path`]).
///
/// # Errors
/// [`MeshReadError::UnsupportedFormat`], [`MeshReadError::Io`], and the decoding errors of
/// its decoder (`decode_mesh`).
pub fn read_mesh(path: &Path) -> Result<Mesh, MeshReadError> {
    let format = MeshFormat::from_path(path).map_err(|err| match err {
        WriteError::UnsupportedFormat {
            extension,
            supported,
            ..
        } => MeshReadError::UnsupportedFormat {
            path: path.to_path_buf(),
            extension,
            supported,
        },
        other => MeshReadError::File {
            path: path.to_path_buf(),
            problem: other.to_string(),
        },
    })?;
    let bytes = std::fs::read(path).map_err(|source| MeshReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode_mesh(&bytes, format, path)
}

/// Decodes the bytes of a mesh file in `format`, without the file handling of [`read_mesh`] (for
/// tests and fuzzing). `name` is only used in errors.
///
/// # Errors
/// [`MeshReadError::Line`], [`MeshReadError::Element`] or [`MeshReadError::File`] for a file that
/// is not a well-formed mesh (cut short, a malformed number, a non-finite coordinate or `alpha`,
/// a face of fewer than three vertices, data beyond what the header declares), and
/// [`MeshReadError::FaceIndexOutOfRange`].
fn decode_mesh(bytes: &[u8], format: MeshFormat, name: &Path) -> Result<Mesh, MeshReadError> {
    let mesh = match format {
        MeshFormat::Ply => ply::decode(bytes),
        MeshFormat::Obj => decode_obj(bytes),
        MeshFormat::Off => decode_off(bytes),
        MeshFormat::Glb | MeshFormat::Gltf => Err(Fail::File(
            "glTF is written, not read: read the crown's .ply, .obj or .off".to_owned(),
        )),
    }
    .and_then(|mesh| check_indices(&mesh).map(|()| mesh));
    mesh.map_err(|fail| fail.at(name))
}

/// A decoding failure before the file's name is attached (once, in [`decode_mesh`]).
enum Fail {
    Line(usize, String),
    Element(String, u64, String),
    File(String),
    FaceIndex(usize, u32, usize),
}

impl Fail {
    fn at(self, path: &Path) -> MeshReadError {
        let path = path.to_path_buf();
        match self {
            Fail::Line(line, problem) => MeshReadError::Line {
                path,
                line,
                problem,
            },
            Fail::Element(element, index, problem) => MeshReadError::Element {
                path,
                element,
                index,
                problem,
            },
            Fail::File(problem) => MeshReadError::File { path, problem },
            Fail::FaceIndex(face, vertex, num_vertices) => MeshReadError::FaceIndexOutOfRange {
                path,
                face,
                vertex,
                num_vertices,
            },
        }
    }
}

/// At most this many vertices or faces are reserved for up front, whatever a header declares.
const MAX_RESERVE: usize = 1 << 20;

/// Every face index below the vertex count.
fn check_indices(mesh: &Mesh) -> Result<(), Fail> {
    let nv = mesh.vertices.len();
    for (f, face) in mesh.faces.iter().enumerate() {
        if let Some(&v) = face.iter().find(|&&v| v as usize >= nv) {
            return Err(Fail::FaceIndex(f, v, nv));
        }
    }
    Ok(())
}

/// Appends the fan of `polygon` (at least three vertices) to `faces`; returns the triangle count.
fn fan(polygon: &[u32], faces: &mut Vec<[u32; 3]>) -> usize {
    let Some((&first, rest)) = polygon.split_first() else {
        return 0;
    };
    for pair in rest.windows(2) {
        faces.push([first, pair[0], pair[1]]);
    }
    rest.len().saturating_sub(1)
}

/// A finite coordinate from a text field.
fn parse_coordinate(token: &str) -> Result<f64, String> {
    match token.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(format!("coordinate {token:?} is not finite")),
        Err(_) => Err(format!("{token:?} is not a number")),
    }
}

/// The lines of a text file, 1-based, as UTF-8.
fn text_lines(bytes: &[u8]) -> Result<impl Iterator<Item = (usize, &str)>, Fail> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes
            .get(..e.valid_up_to())
            .unwrap_or_default()
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        Fail::Line(line, "invalid UTF-8".to_owned())
    })?;
    Ok(text.lines().enumerate().map(|(i, l)| (i + 1, l)))
}

/// OBJ: `v x y z [w]` vertices and `f` faces of 1-based (or negative, relative) indices, each
/// optionally `i/t`, `i//n` or `i/t/n`; every other statement and `#` comments are ignored.
fn decode_obj(bytes: &[u8]) -> Result<Mesh, Fail> {
    let mut mesh = Mesh::default();
    let mut polygon = Vec::new();
    for (line_no, line) in text_lines(bytes)? {
        let bad = |problem: String| Fail::Line(line_no, problem);
        let mut words = line.split_ascii_whitespace();
        match words.next() {
            Some("v") => {
                let mut p = [0.0; 3];
                for c in &mut p {
                    let word = words
                        .next()
                        .ok_or_else(|| bad("a vertex needs three coordinates".to_owned()))?;
                    *c = parse_coordinate(word).map_err(bad)?;
                }
                mesh.vertices.push(DVec3::from_array(p));
            }
            Some("f") => {
                polygon.clear();
                for word in words {
                    let index = word.split('/').next().unwrap_or_default();
                    let i: i64 = index
                        .parse()
                        .map_err(|_| bad(format!("{word:?} is not a vertex reference")))?;
                    let n = mesh.vertices.len() as i64;
                    let zero_based = match i {
                        0 => return Err(bad("vertex index 0 (OBJ indices start at 1)".into())),
                        i if i > 0 => i - 1,
                        i => n + i,
                    };
                    let v = u32::try_from(zero_based)
                        .map_err(|_| bad(format!("vertex reference {i} is out of range")))?;
                    polygon.push(v);
                }
                if polygon.len() < 3 {
                    return Err(bad(format!(
                        "a face of {} vertices, fewer than three",
                        polygon.len()
                    )));
                }
                fan(&polygon, &mut mesh.faces);
            }
            _ => {}
        }
    }
    Ok(mesh)
}

/// OFF: `OFF`, then `vertices faces [edges]` (on the same line or the next), the vertex lines
/// (the first three numbers of each are the position), then the face lines `n i1 ... in`
/// (anything after the indices, such as a colour, is ignored). `#` starts a comment. Nothing may
/// follow the last face.
fn decode_off(bytes: &[u8]) -> Result<Mesh, Fail> {
    let mut lines = text_lines(bytes)?
        .map(|(n, l)| (n, l.split('#').next().unwrap_or_default()))
        .filter(|(_, l)| !l.trim().is_empty());
    let (first_no, first) = lines
        .next()
        .ok_or_else(|| Fail::File("empty: no OFF header".to_owned()))?;
    let mut words = first.split_ascii_whitespace();
    if words.next() != Some("OFF") {
        return Err(Fail::Line(
            first_no,
            "not an OFF file (no `OFF` header)".to_owned(),
        ));
    }
    let mut counts: Vec<&str> = words.collect();
    let mut counts_no = first_no;
    if counts.is_empty() {
        let (n, l) = lines
            .next()
            .ok_or_else(|| Fail::File("the file ends before the counts line".to_owned()))?;
        counts = l.split_ascii_whitespace().collect();
        counts_no = n;
    }
    let count = |k: usize| -> Result<usize, Fail> {
        counts.get(k).and_then(|c| c.parse().ok()).ok_or_else(|| {
            Fail::Line(
                counts_no,
                "expected the counts `vertices faces edges`".into(),
            )
        })
    };
    let (nv, nf) = (count(0)?, count(1)?);
    if nv > u32::MAX as usize {
        return Err(Fail::Line(counts_no, format!("too many vertices ({nv})")));
    }
    let ends_early = |what: &str, k: usize, n: usize| {
        Fail::File(format!(
            "the file ends after {k} of the {n} {what} its counts declare"
        ))
    };
    let mut mesh = Mesh {
        vertices: Vec::with_capacity(nv.min(MAX_RESERVE)),
        faces: Vec::with_capacity(nf.min(MAX_RESERVE)),
        face_alpha: None,
    };
    for k in 0..nv {
        let (line_no, line) = lines.next().ok_or_else(|| ends_early("vertices", k, nv))?;
        let mut words = line.split_ascii_whitespace();
        let mut p = [0.0; 3];
        for c in &mut p {
            let word = words.next().ok_or_else(|| {
                Fail::Line(line_no, "a vertex needs three coordinates".to_owned())
            })?;
            *c = parse_coordinate(word).map_err(|e| Fail::Line(line_no, e))?;
        }
        mesh.vertices.push(DVec3::from_array(p));
    }
    let mut polygon = Vec::new();
    for k in 0..nf {
        let (line_no, line) = lines.next().ok_or_else(|| ends_early("faces", k, nf))?;
        let bad = |problem: String| Fail::Line(line_no, problem);
        let mut words = line.split_ascii_whitespace();
        let n: usize = words
            .next()
            .and_then(|w| w.parse().ok())
            .ok_or_else(|| bad("expected a face `n i1 ... in`".to_owned()))?;
        if n < 3 {
            return Err(bad(format!("a face of {n} vertices, fewer than three")));
        }
        polygon.clear();
        for _ in 0..n {
            let v = words
                .next()
                .and_then(|w| w.parse::<u32>().ok())
                .ok_or_else(|| bad(format!("expected {n} vertex indices")))?;
            polygon.push(v);
        }
        fan(&polygon, &mut mesh.faces);
    }
    if let Some((line_no, _)) = lines.next() {
        return Err(Fail::Line(
            line_no,
            format!("more than the {nv} vertices and {nf} faces the counts declare"),
        ));
    }
    Ok(mesh)
}

/// The PLY reader: a header parser and a value-by-value body reader for every encoding.
mod ply {
    use glam::DVec3;

    use super::{fan, Fail, Mesh, MAX_RESERVE};

    /// Longest header accepted (bytes), so that a file that is not PLY fails fast.
    const MAX_HEADER: usize = 1 << 20;

    #[derive(Clone, Copy, PartialEq, Eq, Debug)]
    enum Scalar {
        I8,
        U8,
        I16,
        U16,
        I32,
        U32,
        F32,
        F64,
    }

    impl Scalar {
        fn parse(name: &str) -> Option<Self> {
            Some(match name {
                "char" | "int8" => Scalar::I8,
                "uchar" | "uint8" => Scalar::U8,
                "short" | "int16" => Scalar::I16,
                "ushort" | "uint16" => Scalar::U16,
                "int" | "int32" => Scalar::I32,
                "uint" | "uint32" => Scalar::U32,
                "float" | "float32" => Scalar::F32,
                "double" | "float64" => Scalar::F64,
                _ => return None,
            })
        }

        fn size(self) -> usize {
            match self {
                Scalar::I8 | Scalar::U8 => 1,
                Scalar::I16 | Scalar::U16 => 2,
                Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
                Scalar::F64 => 8,
            }
        }

        /// The range of an integer type; `None` for floating point.
        fn integer_range(self) -> Option<(f64, f64)> {
            Some(match self {
                Scalar::I8 => (i8::MIN.into(), i8::MAX.into()),
                Scalar::U8 => (0.0, u8::MAX.into()),
                Scalar::I16 => (i16::MIN.into(), i16::MAX.into()),
                Scalar::U16 => (0.0, u16::MAX.into()),
                Scalar::I32 => (i32::MIN.into(), i32::MAX.into()),
                Scalar::U32 => (0.0, u32::MAX.into()),
                Scalar::F32 | Scalar::F64 => return None,
            })
        }
    }

    #[derive(Clone, Copy)]
    enum Type {
        Scalar(Scalar),
        List { count: Scalar, item: Scalar },
    }

    struct Property {
        name: String,
        ty: Type,
    }

    struct Element {
        name: String,
        count: u64,
        properties: Vec<Property>,
    }

    impl Element {
        /// The scalar property `name`'s position and type, if there is one.
        fn scalar(&self, name: &str) -> Result<Option<(usize, Scalar)>, Fail> {
            match self.properties.iter().position(|p| p.name == name) {
                None => Ok(None),
                Some(i) => match self.properties[i].ty {
                    Type::Scalar(s) => Ok(Some((i, s))),
                    Type::List { .. } => Err(Fail::File(format!(
                        "property {name} of element {} is a list",
                        self.name
                    ))),
                },
            }
        }

        /// The smallest size of one binary record, to refuse impossible counts early.
        fn min_binary_record(&self) -> usize {
            self.properties
                .iter()
                .map(|p| match p.ty {
                    Type::Scalar(s) => s.size(),
                    Type::List { count, .. } => count.size(),
                })
                .sum()
        }
    }

    #[derive(Clone, Copy, PartialEq, Eq)]
    enum Encoding {
        Ascii,
        BinaryLittleEndian,
        BinaryBigEndian,
    }

    struct Header {
        encoding: Encoding,
        elements: Vec<Element>,
    }

    /// Parses the header; returns it and the offset of the body.
    fn parse_header(data: &[u8]) -> Result<(Header, usize), Fail> {
        if !data.starts_with(b"ply") {
            return Err(Fail::File(
                "not a PLY file (no \"ply\" magic number)".to_owned(),
            ));
        }
        let mut pos = 0;
        let mut encoding = None;
        let mut elements: Vec<Element> = Vec::new();
        let mut line_no = 0;
        loop {
            let rest = data.get(pos..).unwrap_or_default();
            if rest.is_empty() {
                return Err(Fail::File("the header has no end_header line".to_owned()));
            }
            let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            if pos + end > MAX_HEADER {
                return Err(Fail::File(format!(
                    "the header is longer than {MAX_HEADER} bytes"
                )));
            }
            line_no += 1;
            let bad = |problem: String| Fail::Line(line_no, problem);
            let line = std::str::from_utf8(rest.get(..end).unwrap_or_default())
                .map_err(|_| bad("a header line that is not text".to_owned()))?;
            pos += end + 1;
            let words: Vec<&str> = line.split_ascii_whitespace().collect();
            let malformed = || bad(format!("malformed header line {line:?}"));
            match words.as_slice() {
                ["ply"] if line_no == 1 => {}
                ["end_header"] => break,
                [] | ["comment", ..] | ["obj_info", ..] => {}
                ["format", enc, version] => {
                    if !version.starts_with('1') {
                        return Err(bad(format!("unsupported PLY version {version}")));
                    }
                    encoding = Some(match *enc {
                        "ascii" => Encoding::Ascii,
                        "binary_little_endian" => Encoding::BinaryLittleEndian,
                        "binary_big_endian" => Encoding::BinaryBigEndian,
                        _ => return Err(bad(format!("unknown PLY format {enc:?}"))),
                    });
                }
                ["element", name, count] => elements.push(Element {
                    name: (*name).to_owned(),
                    count: count.parse().map_err(|_| malformed())?,
                    properties: Vec::new(),
                }),
                ["property", "list", count, item, name] => {
                    let element = elements.last_mut().ok_or_else(malformed)?;
                    let count = Scalar::parse(count)
                        .filter(|c| c.integer_range().is_some())
                        .ok_or_else(malformed)?;
                    let item = Scalar::parse(item).ok_or_else(malformed)?;
                    element.properties.push(Property {
                        name: (*name).to_owned(),
                        ty: Type::List { count, item },
                    });
                }
                ["property", ty, name] => {
                    let element = elements.last_mut().ok_or_else(malformed)?;
                    let ty = Scalar::parse(ty).ok_or_else(malformed)?;
                    element.properties.push(Property {
                        name: (*name).to_owned(),
                        ty: Type::Scalar(ty),
                    });
                }
                _ => return Err(malformed()),
            }
        }
        let encoding =
            encoding.ok_or_else(|| Fail::File("the header has no format line".to_owned()))?;
        Ok((Header { encoding, elements }, pos.min(data.len())))
    }

    /// The body of a PLY file, read value by value.
    enum Body<'a> {
        Binary {
            data: &'a [u8],
            pos: usize,
            big_endian: bool,
        },
        Ascii(std::str::SplitAsciiWhitespace<'a>),
    }

    const ENDS_EARLY: &str = "the file ends before the data its header declares";

    impl Body<'_> {
        /// Reads one value of type `ty` as `f64` (exact for every PLY type).
        fn read(&mut self, ty: Scalar) -> Result<f64, String> {
            match self {
                Body::Binary {
                    data,
                    pos,
                    big_endian,
                } => {
                    let size = ty.size();
                    let bytes = data
                        .get(*pos..*pos + size)
                        .ok_or_else(|| ENDS_EARLY.to_owned())?;
                    *pos += size;
                    let mut b = [0u8; 8];
                    b[..size].copy_from_slice(bytes);
                    if *big_endian {
                        b[..size].reverse();
                    }
                    // `b` holds the value little-endian in its first `size` bytes.
                    Ok(match ty {
                        Scalar::I8 => f64::from(b[0] as i8),
                        Scalar::U8 => f64::from(b[0]),
                        Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
                        Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
                        Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                        Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                        Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                        Scalar::F64 => f64::from_le_bytes(b),
                    })
                }
                Body::Ascii(tokens) => {
                    let token = tokens.next().ok_or_else(|| ENDS_EARLY.to_owned())?;
                    let value: f64 = token
                        .parse()
                        .map_err(|_| format!("{token:?} is not a number"))?;
                    if let Some((lo, hi)) = ty.integer_range() {
                        if value.fract() != 0.0 || !(lo..=hi).contains(&value) {
                            return Err(format!("{token:?} is not a valid {ty:?} integer"));
                        }
                    }
                    Ok(value)
                }
            }
        }

        /// Reads a list length.
        fn read_count(&mut self, ty: Scalar) -> Result<usize, String> {
            // Integer types only (checked in the header), so the value is an exact integer.
            let n = self.read(ty)?;
            if n < 0.0 {
                return Err(format!("negative list length {n}"));
            }
            Ok(n as usize)
        }

        /// Skips one value of property type `ty`.
        fn skip(&mut self, ty: Type) -> Result<(), String> {
            let (item, n) = match ty {
                Type::Scalar(s) => (s, 1),
                Type::List { count, item } => (item, self.read_count(count)?),
            };
            match self {
                Body::Binary { data, pos, .. } => {
                    *pos = n
                        .checked_mul(item.size())
                        .and_then(|len| pos.checked_add(len))
                        .filter(|&end| end <= data.len())
                        .ok_or_else(|| ENDS_EARLY.to_owned())?;
                    Ok(())
                }
                Body::Ascii(_) => (0..n).try_for_each(|_| self.read(item).map(drop)),
            }
        }

        /// Bytes left (binary only), for plausibility checks of counts.
        fn binary_remaining(&self) -> Option<usize> {
            match self {
                Body::Binary { data, pos, .. } => Some(data.len().saturating_sub(*pos)),
                Body::Ascii(_) => None,
            }
        }

        /// Whether anything is left after the last element.
        fn has_more(&mut self) -> bool {
            match self {
                Body::Binary { data, pos, .. } => *pos < data.len(),
                Body::Ascii(tokens) => tokens.next().is_some(),
            }
        }
    }

    /// The triangles and, when the faces carry it, the alpha of each.
    type Faces = (Vec<[u32; 3]>, Option<Vec<f64>>);

    pub(super) fn decode(data: &[u8]) -> Result<Mesh, Fail> {
        let (header, body_start) = parse_header(data)?;
        let rest = data.get(body_start..).unwrap_or_default();
        let mut body = match header.encoding {
            Encoding::Ascii => Body::Ascii(
                std::str::from_utf8(rest)
                    .map_err(|_| Fail::File("the ASCII body is not UTF-8 text".to_owned()))?
                    .split_ascii_whitespace(),
            ),
            encoding => Body::Binary {
                data: rest,
                pos: 0,
                big_endian: encoding == Encoding::BinaryBigEndian,
            },
        };
        let mut vertices: Option<Vec<DVec3>> = None;
        let mut faces: Option<Faces> = None;
        for element in &header.elements {
            if let Some(left) = body.binary_remaining() {
                let need = u128::from(element.count) * element.min_binary_record() as u128;
                if need > left as u128 {
                    return Err(Fail::File(format!(
                        "element {} declares {} records, more than the file holds",
                        element.name, element.count
                    )));
                }
            }
            let at =
                |i: u64| move |problem: String| Fail::Element(element.name.clone(), i, problem);
            match element.name.as_str() {
                "vertex" if vertices.is_none() => {
                    vertices = Some(read_vertices(&mut body, element)?);
                }
                "face" if faces.is_none() => {
                    faces = Some(read_faces(&mut body, element)?);
                }
                "vertex" | "face" => {
                    return Err(Fail::File(format!("two {} elements", element.name)));
                }
                // An element without properties holds no data, however many records it declares
                // (and looping over up to 2^64 of them would hang).
                _ if element.properties.is_empty() => {}
                _ => {
                    for i in 0..element.count {
                        for p in &element.properties {
                            body.skip(p.ty).map_err(at(i))?;
                        }
                    }
                }
            }
        }
        if body.has_more() {
            return Err(Fail::File(
                "data after the last element its header declares".to_owned(),
            ));
        }
        let vertices =
            vertices.ok_or_else(|| Fail::File("the header has no vertex element".to_owned()))?;
        let (faces, face_alpha) = faces.unwrap_or_default();
        Ok(Mesh {
            vertices,
            faces,
            face_alpha,
        })
    }

    fn read_vertices(body: &mut Body, element: &Element) -> Result<Vec<DVec3>, Fail> {
        if element.count > u64::from(u32::MAX) {
            return Err(Fail::File(format!("too many vertices ({})", element.count)));
        }
        let mut axes = [0; 3];
        for (axis, name) in axes.iter_mut().zip(["x", "y", "z"]) {
            *axis = element.scalar(name)?.map(|(k, _)| k).ok_or_else(|| {
                Fail::File("element vertex lacks one of the properties x, y, z".to_owned())
            })?;
        }
        let mut out = Vec::with_capacity((element.count as usize).min(MAX_RESERVE));
        for i in 0..element.count {
            let at = |problem: String| Fail::Element("vertex".to_owned(), i, problem);
            let mut p = [0.0; 3];
            for (k, prop) in element.properties.iter().enumerate() {
                match (axes.iter().position(|&a| a == k), prop.ty) {
                    (Some(axis), Type::Scalar(s)) => p[axis] = body.read(s).map_err(at)?,
                    _ => body.skip(prop.ty).map_err(at)?,
                }
            }
            if !p.iter().all(|c| c.is_finite()) {
                return Err(at(format!("the position {p:?} is not finite")));
            }
            out.push(DVec3::from_array(p));
        }
        Ok(out)
    }

    fn read_faces(body: &mut Body, element: &Element) -> Result<Faces, Fail> {
        let list = element
            .properties
            .iter()
            .position(|p| p.name == "vertex_indices" || p.name == "vertex_index")
            .ok_or_else(|| Fail::File("element face has no vertex_indices property".to_owned()))?;
        let Type::List { item, .. } = element.properties[list].ty else {
            return Err(Fail::File(
                "face property vertex_indices is not a list".to_owned(),
            ));
        };
        if item.integer_range().is_none() {
            return Err(Fail::File(
                "the face vertex indices are not integers".to_owned(),
            ));
        }
        let alpha_at = element.scalar("alpha")?.map(|(k, _)| k);
        let reserve = (element.count as usize).min(MAX_RESERVE);
        let mut faces = Vec::with_capacity(reserve);
        let mut alphas = alpha_at.map(|_| Vec::with_capacity(reserve));
        let mut polygon: Vec<u32> = Vec::new();
        for i in 0..element.count {
            let at = |problem: String| Fail::Element("face".to_owned(), i, problem);
            polygon.clear();
            let mut alpha = 0.0;
            for (k, prop) in element.properties.iter().enumerate() {
                match prop.ty {
                    Type::List { count, item } if k == list => {
                        let n = body.read_count(count).map_err(at)?;
                        if body
                            .binary_remaining()
                            .is_some_and(|left| n > left / item.size())
                        {
                            return Err(at(format!("the file ends within a face of {n} vertices")));
                        }
                        for _ in 0..n {
                            let v = body.read(item).map_err(at)?;
                            // An integer type (checked above): exact, and in u32 if in range.
                            if !(0.0..=f64::from(u32::MAX)).contains(&v) {
                                return Err(at(format!("vertex index {v} is out of range")));
                            }
                            polygon.push(v as u32);
                        }
                    }
                    Type::Scalar(s) if Some(k) == alpha_at => {
                        alpha = body.read(s).map_err(at)?;
                        if !alpha.is_finite() {
                            return Err(at(format!("alpha {alpha} is not finite")));
                        }
                    }
                    ty => body.skip(ty).map_err(at)?,
                }
            }
            if polygon.len() < 3 {
                return Err(at(format!(
                    "a face of {} vertices, fewer than three",
                    polygon.len()
                )));
            }
            let triangles = fan(&polygon, &mut faces);
            if let Some(alphas) = &mut alphas {
                alphas.resize(alphas.len() + triangles, alpha);
            }
        }
        Ok((faces, alphas))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::mesh::tests::octahedron;
    use crate::output::{encode_mesh, write_mesh, WriteOptions};

    /// A mesh as bits: coordinates, faces, alphas.
    type Bits = (Vec<[u64; 3]>, Vec<[u32; 3]>, Option<Vec<u64>>);

    fn bits(m: &Mesh) -> Bits {
        (
            m.vertices
                .iter()
                .map(|p| p.to_array().map(f64::to_bits))
                .collect(),
            m.faces.clone(),
            m.face_alpha
                .as_ref()
                .map(|a| a.iter().map(|x| x.to_bits()).collect()),
        )
    }

    fn encode(mesh: &Mesh, format: MeshFormat, ascii: bool) -> Vec<u8> {
        let mut out = Vec::new();
        encode_mesh(
            &mut out,
            mesh,
            format,
            &WriteOptions::ascii(ascii),
            Path::new("m"),
        )
        .expect("encode");
        out
    }

    #[test]
    fn every_format_round_trips_bit_for_bit() {
        let dir = tempfile::tempdir().expect("tempdir");
        for (name, ascii) in [
            ("m.ply", false),
            ("a.PLY", true),
            ("m.obj", false),
            ("m.off", true),
        ] {
            for alpha in [true, false] {
                let mut mesh = octahedron();
                if !alpha {
                    mesh.face_alpha = None;
                }
                let path = dir.path().join(format!("{alpha}-{name}"));
                write_mesh(&path, &mesh, &WriteOptions::ascii(ascii)).expect("write");
                let back = read_mesh(&path).expect("read");
                if !name.to_lowercase().ends_with(".ply") {
                    // OBJ and OFF cannot carry alpha.
                    mesh.face_alpha = None;
                }
                assert_eq!(bits(&back), bits(&mesh), "{name} alpha {alpha}");
            }
        }
    }

    #[test]
    fn empty_mesh_round_trips() {
        for (format, ascii) in [
            (MeshFormat::Ply, false),
            (MeshFormat::Ply, true),
            (MeshFormat::Obj, false),
            (MeshFormat::Off, false),
        ] {
            let bytes = encode(&Mesh::default(), format, ascii);
            let back = decode_mesh(&bytes, format, Path::new("e")).expect("decode");
            assert_eq!(back, Mesh::default(), "{format:?}");
        }
    }

    #[test]
    fn big_endian_polygons_and_other_elements() {
        let mut bytes = b"ply\nformat binary_big_endian 1.0\nelement vertex 4\n\
            property float x\nproperty float y\nproperty float z\nproperty uchar red\n\
            element face 1\nproperty list uchar uint vertex_indices\nproperty float alpha\n\
            element edge 1\nproperty int a\nproperty list uchar short b\nend_header\n"
            .to_vec();
        for (i, p) in [
            [0.0f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.5],
        ]
        .iter()
        .enumerate()
        {
            for c in p {
                bytes.extend(c.to_be_bytes());
            }
            bytes.push(i as u8);
        }
        bytes.push(4);
        for v in [0u32, 1, 2, 3] {
            bytes.extend(v.to_be_bytes());
        }
        bytes.extend(0.25f32.to_be_bytes());
        bytes.extend(7i32.to_be_bytes());
        bytes.push(2);
        bytes.extend([0, 1, 0, 2]);
        let mesh = decode_mesh(&bytes, MeshFormat::Ply, Path::new("q.ply")).expect("decode");
        assert_eq!(mesh.vertices[3], DVec3::new(0.0, 1.0, 0.5));
        assert_eq!(mesh.faces, [[0, 1, 2], [0, 2, 3]]);
        assert_eq!(mesh.face_alpha, Some(vec![0.25, 0.25]));
    }

    #[test]
    fn obj_and_off_from_other_tools() {
        let obj = b"# x\nmtllib a.mtl\no crown\nv 0 0 0\nv 1 0 0 1\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n\
            f 1//1 2//1 3//1\nf -4/1/1 -2/1/1 -1/1/1\n";
        let mesh = decode_mesh(obj, MeshFormat::Obj, Path::new("a.obj")).expect("obj");
        assert_eq!(mesh.faces, [[0, 1, 2], [0, 2, 3]]);
        let off = b"OFF 4 1 0\n# comment\n0 0 0\n1 0 0\n1 1 0 # a\n0 1 0\n4 0 1 2 3 255 0 0\n";
        let mesh = decode_mesh(off, MeshFormat::Off, Path::new("a.off")).expect("off");
        assert_eq!(mesh.faces, [[0, 1, 2], [0, 2, 3]]);
    }

    /// Every prefix and a spread of single-byte corruptions of every format: errors that name the
    /// file, never a panic.
    #[test]
    fn truncated_and_damaged_files_are_errors_not_panics() {
        let name = Path::new("bad.mesh");
        let mesh = octahedron();
        for (format, ascii) in [
            (MeshFormat::Ply, false),
            (MeshFormat::Ply, true),
            (MeshFormat::Obj, false),
            (MeshFormat::Off, false),
        ] {
            let good = encode(&mesh, format, ascii);
            // A text file cut within its last line may still end in whole numbers; OBJ declares
            // no counts, so any cut at a line end is a smaller valid mesh. Every other cut fails.
            let last_line = good[..good.len() - 1]
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |i| i + 1);
            let binary = format == MeshFormat::Ply && !ascii;
            for cut in 0..good.len() {
                match decode_mesh(&good[..cut], format, name) {
                    Err(e) => assert_eq!(e.path(), name),
                    Ok(m) => assert!(
                        format == MeshFormat::Obj || (!binary && cut > last_line),
                        "{format:?} ascii {ascii}: a cut at {cut} of {} read as {m:?}",
                        good.len()
                    ),
                }
            }
            for pos in 0..good.len() {
                for byte in [0u8, b'9', b'-', b'\n', 0xff] {
                    let mut bad = good.clone();
                    bad[pos] = byte;
                    if let Err(e) = decode_mesh(&bad, format, name) {
                        assert!(e.to_string().starts_with("bad.mesh: "), "{e}");
                    }
                }
            }
        }
    }

    #[test]
    fn errors_name_the_line_or_the_record() {
        let n = Path::new("m");
        let err = decode_mesh(b"v 1 2\n", MeshFormat::Obj, n).unwrap_err();
        assert!(matches!(err, MeshReadError::Line { line: 1, .. }), "{err}");
        let err =
            decode_mesh(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", MeshFormat::Obj, n).unwrap_err();
        assert!(
            matches!(
                err,
                MeshReadError::FaceIndexOutOfRange {
                    face: 0,
                    vertex: 3,
                    num_vertices: 3,
                    ..
                }
            ),
            "{err}"
        );
        let err = decode_mesh(b"OFF\n1 0 0\n0 nan 0\n", MeshFormat::Off, n).unwrap_err();
        assert!(matches!(err, MeshReadError::Line { line: 3, .. }), "{err}");
        let ply = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\n\
            property double y\nproperty double z\nend_header\n0 0 0\n1 x 0\n";
        let err = decode_mesh(ply, MeshFormat::Ply, n).unwrap_err();
        assert!(
            matches!(&err, MeshReadError::Element { element, index: 1, .. } if element == "vertex"),
            "{err}"
        );
        let empty = b"ply\nformat ascii 1.0\nelement vertex 0\nproperty double x\n\
            property double y\nproperty double z\nelement nothing 18446744073709551615\nend_header\n";
        let mesh = decode_mesh(empty, MeshFormat::Ply, n).expect("no records to read");
        assert_eq!(mesh, Mesh::default());
        let huge = b"ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\n\
            property double x\nproperty double y\nproperty double z\nend_header\n";
        let err = decode_mesh(huge, MeshFormat::Ply, n).unwrap_err();
        assert!(matches!(err, MeshReadError::File { .. }), "{err}");
        let err = read_mesh(Path::new("/nonexistent/m.ply")).unwrap_err();
        assert!(matches!(err, MeshReadError::Io { .. }), "{err}");
        let err = read_mesh(Path::new("m.stl")).unwrap_err();
        assert!(
            matches!(err, MeshReadError::UnsupportedFormat { .. }),
            "{err}"
        );
    }
}
