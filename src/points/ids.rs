//! Per-point tree ids, for segmented plots: a LAS/LAZ extra-bytes dimension by name (any
//! numeric type), `point_source_id` or `user_data`, or a text column by header name or 1-based
//! index. A point with no tree has the id NaN.
#![warn(missing_docs)]

use std::path::Path;

use super::error::ReadError;
use super::Format;

/// The attribute names that hold tree ids in the usual segmentation tools' outputs, tried in
/// this order when no name is given: lidR (`treeID`), others (`tree_id`, `TreeID`), treeiso
/// (`final_segs`), TreeLearn (`instance`), ForAINet (`PredInstance`).
pub const USUAL_NAMES: [&str; 6] = [
    "treeID",
    "tree_id",
    "TreeID",
    "final_segs",
    "instance",
    "PredInstance",
];

/// Ids at or beyond this magnitude mean "no tree" (lidR writes NA as 1.8e308).
pub const NO_TREE_MAGNITUDE: f64 = 1e300;

/// A file's tree id per point.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeIds {
    /// The attribute the ids came from.
    pub attribute: String,
    /// One per point, in file order; NaN for a point with no tree.
    pub values: Vec<f64>,
}

/// Why a file's tree ids could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IdError {
    /// The file has no attribute of that name (or, with no name given, none of
    /// [`USUAL_NAMES`]).
    #[error("{}: {}; the file's attributes: {}",
        .path.display(),
        match .name { Some(n) => format!("no attribute '{n}'"), None => format!("no tree id attribute (looked for {})", USUAL_NAMES.join(", ")) },
        if .available.is_empty() { "none".to_string() } else { .available.join(", ") })]
    NoAttribute {
        /// The file.
        path: std::path::PathBuf,
        /// The name asked for, if any.
        name: Option<String>,
        /// The attributes the file has.
        available: Vec<String>,
    },
    /// A line's id field is missing or not a number.
    #[error("{}: line {line}: the tree id field {column} is {problem}", .path.display())]
    BadField {
        /// The file.
        path: std::path::PathBuf,
        /// The 1-based line.
        line: usize,
        /// The 1-based column.
        column: usize,
        /// What is wrong.
        problem: String,
    },
    /// Reading the file failed.
    #[error(transparent)]
    Read(#[from] ReadError),
}

/// Whether an id value means "no tree".
pub fn is_no_tree(v: f64) -> bool {
    !v.is_finite() || v.abs() >= NO_TREE_MAGNITUDE
}

/// Read the tree ids of `path` from the attribute `name`, or from the first of [`USUAL_NAMES`]
/// the file has: [`super::read_points_and_ids`]'s ids, so the points are read and checked too.
///
/// # Errors
/// [`IdError`], naming the file and listing its attributes when the one asked for is missing;
/// [`IdError::Read`] when the points cannot be read.
pub fn read_tree_ids(path: &Path, name: Option<&str>) -> Result<TreeIds, IdError> {
    super::read_points_and_ids(path, name)?.1
}

/// The tree ids of a text or PLY file's contents already read (the points' reader has them).
pub(crate) fn ids_from_bytes(
    path: &Path,
    bytes: &[u8],
    format: Format,
    name: Option<&str>,
) -> Result<TreeIds, IdError> {
    match format {
        Format::Ply => ply_ids(path, bytes, name),
        _ => text_ids(path, bytes, name),
    }
}

/// A PLY file's ids: a scalar property of its `vertex` element.
fn ply_ids(path: &Path, bytes: &[u8], name: Option<&str>) -> Result<TreeIds, IdError> {
    use ply_rs::ply::Property;
    let ply = super::guard(path, "ply-rs", || {
        ply_rs::parser::Parser::<ply_rs::ply::DefaultElement>::new()
            .read_ply(&mut &bytes[..])
            .map_err(|e| ReadError::PlyHeader {
                path: path.to_path_buf(),
                message: super::error::tidy(&e.to_string()),
            })
    })?;
    let available: Vec<String> = ply
        .header
        .elements
        .get("vertex")
        .map(|v| {
            v.properties
                .keys()
                .filter(|k| !["x", "y", "z"].contains(&k.as_str()))
                .cloned()
                .collect()
        })
        .unwrap_or_default();
    let chosen = choose(path, name, &available)?;
    let values = ply
        .payload
        .get("vertex")
        .map(|vertices| {
            vertices
                .iter()
                .map(|e| {
                    let v = match e.get(&chosen) {
                        Some(Property::Char(v)) => f64::from(*v),
                        Some(Property::UChar(v)) => f64::from(*v),
                        Some(Property::Short(v)) => f64::from(*v),
                        Some(Property::UShort(v)) => f64::from(*v),
                        Some(Property::Int(v)) => f64::from(*v),
                        Some(Property::UInt(v)) => f64::from(*v),
                        Some(Property::Float(v)) => f64::from(*v),
                        Some(Property::Double(v)) => *v,
                        _ => f64::NAN,
                    };
                    if is_no_tree(v) {
                        f64::NAN
                    } else {
                        v
                    }
                })
                .collect()
        })
        .unwrap_or_default();
    Ok(TreeIds {
        attribute: chosen,
        values,
    })
}

/// The attribute `name` among `available`, or the first of [`USUAL_NAMES`] there.
fn choose(path: &Path, name: Option<&str>, available: &[String]) -> Result<String, IdError> {
    let found = match name {
        Some(n) => available.iter().find(|a| a.as_str() == n),
        None => USUAL_NAMES
            .iter()
            .find_map(|u| available.iter().find(|a| a.as_str() == *u)),
    };
    found.cloned().ok_or_else(|| IdError::NoAttribute {
        path: path.to_path_buf(),
        name: name.map(str::to_string),
        available: available.to_vec(),
    })
}

/// An extra-bytes dimension: its name, offset in the record, type and no-data value.
struct ExtraDim {
    name: String,
    offset: usize,
    kind: u8,
    no_data: Option<[u8; 8]>,
    scale: f64,
    offset_value: f64,
}

/// The extra-bytes dimensions of a LAS header (the LASF_Spec record 4 VLR), at their offsets
/// from the start of the extra bytes.
fn extra_dims(header: &las::Header) -> Vec<ExtraDim> {
    const SIZES: [usize; 11] = [0, 1, 1, 2, 2, 4, 4, 8, 8, 4, 8];
    let Some(vlr) = header
        .all_vlrs()
        .find(|v| v.user_id.trim_end_matches('\0') == "LASF_Spec" && v.record_id == 4)
    else {
        return Vec::new();
    };
    let mut dims = Vec::new();
    let mut offset = 0;
    for d in vlr.data.chunks_exact(192) {
        let kind = d[2];
        let options = d[3];
        let name = String::from_utf8_lossy(&d[4..36])
            .trim_end_matches('\0')
            .to_string();
        let size = match kind {
            0 => usize::from(options),
            1..=10 => SIZES[usize::from(kind)],
            // Deprecated array types (11-30): three of a base type; not ids.
            11..=30 => 3 * SIZES[usize::from((kind - 11) % 10 + 1)],
            _ => 0,
        };
        let f = |at: usize| f64::from_le_bytes(d[at..at + 8].try_into().unwrap_or([0; 8]));
        dims.push(ExtraDim {
            name,
            offset,
            kind,
            no_data: (options & 1 != 0).then(|| d[40..48].try_into().unwrap_or([0; 8])),
            scale: if options & 8 != 0 { f(112) } else { 1.0 },
            offset_value: if options & 16 != 0 { f(136) } else { 0.0 },
        });
        offset += size;
    }
    dims
}

impl ExtraDim {
    /// The value of this dimension in `bytes` (the record's extra bytes); NaN for no tree.
    fn value(&self, bytes: &[u8]) -> f64 {
        let at = |n: usize| bytes.get(self.offset..self.offset + n);
        let raw = match self.kind {
            1 => at(1).map(|b| f64::from(b[0])),
            2 => at(1).map(|b| f64::from(b[0] as i8)),
            3 => at(2).map(|b| f64::from(u16::from_le_bytes([b[0], b[1]]))),
            4 => at(2).map(|b| f64::from(i16::from_le_bytes([b[0], b[1]]))),
            5 => at(4).map(|b| f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
            6 => at(4).map(|b| f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
            7 => at(8).map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as f64),
            8 => at(8).map(|b| i64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as f64),
            9 => at(4).map(|b| f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
            10 => at(8).map(|b| f64::from_le_bytes(b.try_into().unwrap_or([0; 8]))),
            _ => None,
        };
        let Some(raw) = raw else {
            return f64::NAN;
        };
        if let Some(nd) = self.no_data {
            let no_data = match self.kind {
                9 | 10 => f64::from_le_bytes(nd),
                2 | 4 | 6 | 8 => i64::from_le_bytes(nd) as f64,
                _ => u64::from_le_bytes(nd) as f64,
            };
            if raw == no_data {
                return f64::NAN;
            }
        }
        let v = raw * self.scale + self.offset_value;
        if is_no_tree(v) {
            f64::NAN
        } else {
            v
        }
    }
}

/// Where a LAS file's tree ids are, chosen from its header: an extra-bytes dimension, or
/// `point_source_id` or `user_data` (0 is no tree). The points' reader reads them from the
/// batches it decodes anyway, so a plot is decoded once for its points and ids.
pub(crate) struct LasIdColumn {
    attribute: String,
    source: IdSource,
}

enum IdSource {
    /// An extra-bytes dimension, after the record's `standard` bytes.
    Extra {
        dim: ExtraDim,
        standard: usize,
    },
    PointSourceId,
    UserData,
}

impl LasIdColumn {
    /// The attribute `name` of the file's header, or the first of [`USUAL_NAMES`] it has.
    pub(crate) fn choose(
        path: &Path,
        header: &las::Header,
        name: Option<&str>,
    ) -> Result<Self, IdError> {
        let dims = extra_dims(header);
        let standard = usize::from(header.point_format().len() - header.point_format().extra_bytes);
        let mut available: Vec<String> = dims.iter().map(|d| d.name.clone()).collect();
        available.extend(["point_source_id".to_string(), "user_data".to_string()]);
        let attribute = choose(path, name, &available)?;
        let source = match dims.into_iter().find(|d| d.name == attribute) {
            Some(dim) => IdSource::Extra { dim, standard },
            None if attribute == "point_source_id" => IdSource::PointSourceId,
            None => IdSource::UserData,
        };
        Ok(LasIdColumn { attribute, source })
    }

    /// Append the ids of a batch of decoded points to `values` (NaN for no tree).
    pub(crate) fn extend(&self, batch: &las::PointData, values: &mut Vec<f64>) {
        let nonzero = |v: f64| if v == 0.0 { f64::NAN } else { v };
        match &self.source {
            IdSource::Extra { dim, standard } => {
                let len = batch.record_len();
                values.extend(
                    batch
                        .raw_bytes()
                        .chunks_exact(len)
                        .map(|r| dim.value(&r[*standard..])),
                );
            }
            IdSource::PointSourceId => {
                values.extend(batch.point_source_id().map(|v| nonzero(f64::from(v))))
            }
            IdSource::UserData => values.extend(batch.user_data().map(|v| nonzero(f64::from(v)))),
        }
    }

    /// The LAZ layers the ids are in (with the x, y layer, which is always decoded).
    pub(crate) fn layers(&self) -> laz::DecompressionSelection {
        let base = laz::DecompressionSelection::base();
        match self.source {
            IdSource::Extra { .. } => base.decompress_extra_bytes(),
            IdSource::PointSourceId => base.decompress_point_source_id(),
            IdSource::UserData => base.decompress_user_data(),
        }
    }

    /// Append the ids of raw records of LAS 1.4's point formats 6 to 10 (`record_len` bytes
    /// each: the user data at byte 17, the point source id at bytes 20 and 21) to `values`.
    pub(crate) fn extend_raw(&self, records: &[u8], record_len: usize, values: &mut Vec<f64>) {
        let nonzero = |v: f64| if v == 0.0 { f64::NAN } else { v };
        let records = records.chunks_exact(record_len.max(1));
        match &self.source {
            IdSource::Extra { dim, standard } => {
                values.extend(records.map(|r| dim.value(r.get(*standard..).unwrap_or(&[]))))
            }
            IdSource::PointSourceId => values
                .extend(records.map(|r| nonzero(f64::from(u16::from_le_bytes([r[20], r[21]]))))),
            IdSource::UserData => values.extend(records.map(|r| nonzero(f64::from(r[17])))),
        }
    }

    /// The ids read, under the attribute's name.
    pub(crate) fn finish(self, values: Vec<f64>) -> TreeIds {
        TreeIds {
            attribute: self.attribute,
            values,
        }
    }
}

/// A text file's ids: the column named in its header, or the 1-based column `#N` / `N`.
fn text_ids(path: &Path, bytes: &[u8], name: Option<&str>) -> Result<TreeIds, IdError> {
    let text = String::from_utf8_lossy(bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes));
    let fields = |line: &str| -> Vec<String> {
        line.split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .map(str::to_string)
            .collect()
    };
    let is_data = |line: &str| {
        let t = line.trim();
        !(t.is_empty() || t.starts_with('#') || t.starts_with("//"))
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| is_data(l))
        .peekable();
    let header: Option<Vec<String>> = match lines.peek() {
        Some((_, first))
            if fields(first)
                .iter()
                .take(3)
                .all(|f| f.parse::<f64>().is_err()) =>
        {
            let h = fields(first);
            lines.next();
            Some(h)
        }
        _ => None,
    };
    let available = header.clone().unwrap_or_default();
    let number = name
        .and_then(|n| n.trim_start_matches('#').parse::<usize>().ok())
        .filter(|&k| k >= 1);
    let index = match number {
        Some(k) => k - 1,
        None => {
            let chosen = choose(path, name, &available)?;
            available.iter().position(|f| *f == chosen).unwrap_or(0)
        }
    };
    let attribute = header
        .as_ref()
        .and_then(|h| h.get(index).cloned())
        .unwrap_or_else(|| format!("column {}", index + 1));
    let mut values = Vec::new();
    for (i, line) in lines {
        let f = fields(line);
        let field = f.get(index).ok_or_else(|| IdError::BadField {
            path: path.to_path_buf(),
            line: i + 1,
            column: index + 1,
            problem: format!("missing (the line has {} fields)", f.len()),
        })?;
        let v = match field.to_ascii_lowercase().as_str() {
            "nan" | "na" => f64::NAN,
            other => other.parse::<f64>().map_err(|_| IdError::BadField {
                path: path.to_path_buf(),
                line: i + 1,
                column: index + 1,
                problem: format!("not a number: {field:?}"),
            })?,
        };
        values.push(if is_no_tree(v) { f64::NAN } else { v });
    }
    Ok(TreeIds { attribute, values })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_ids_by_header_name_index_and_usual_name() {
        let text = b"x y z intensity treeID\n0 0 0 5 1\n1 0 0 5 2\n# a comment\n0 1 0 5 NaN\n";
        let p = Path::new("t.txt");
        let auto = text_ids(p, text, None).unwrap();
        assert_eq!(auto.attribute, "treeID");
        assert_eq!(auto.values[..2], [1.0, 2.0]);
        assert!(auto.values[2].is_nan());
        let by_index = text_ids(p, text, Some("4")).unwrap();
        assert_eq!(by_index.values, vec![5.0; 3]);
        let err = text_ids(p, text, Some("species")).unwrap_err().to_string();
        assert!(
            err.contains("no attribute 'species'") && err.contains("intensity"),
            "{err}"
        );
        let headless = b"0 0 0 7\n1 1 1 1.8e308\n";
        let ids = text_ids(p, headless, Some("#4")).unwrap();
        assert_eq!(ids.values[0], 7.0);
        assert!(ids.values[1].is_nan());
        let err = text_ids(p, headless, None).unwrap_err().to_string();
        assert!(
            err.contains("no tree id attribute") && !err.contains("--"),
            "{err}"
        );
        let bad = text_ids(p, b"0 0 0\n", Some("4")).unwrap_err().to_string();
        assert!(bad.contains("line 1") && bad.contains("missing"), "{bad}");
    }

    #[test]
    fn ply_ids_from_a_vertex_property() {
        let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty int instance\nend_header\n0 0 0 4\n1 0 0 5\n0 1 0 -7\n";
        let p = Path::new("t.ply");
        let ids = ply_ids(p, ply, None).unwrap();
        assert_eq!(ids.attribute, "instance");
        assert_eq!(ids.values, vec![4.0, 5.0, -7.0]);
        let err = ply_ids(p, ply, Some("treeID")).unwrap_err().to_string();
        assert!(err.contains("instance"), "{err}");
    }
}
