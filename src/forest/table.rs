//! A forest run's outputs: one row per tree ([`Row`]), written as `crowns.csv`, `crowns.json`
//! and `crowns.geojson` (one crown projection per tree), atomically.
#![warn(missing_docs)]

use std::borrow::Cow;
use std::io::{self, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{Grown, TreeId};
use crate::metrics::{Metrics, COLUMNS as METRICS};
use crate::output::{write_atomically, WriteError};

/// Whether a tree has a crown.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// It has one.
    Ok,
    /// It has none (the library's error, or a write of its outputs that failed).
    Failed {
        /// Why, in the library's words.
        reason: String,
    },
}

/// One tree's row: its id, status, point counts, metrics and crown. Written (and read back by
/// `--resume`) as `{"tree_id", "status": "ok"|"failed", "reason", ...}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "Record", from = "Record")]
pub struct Row {
    /// The tree's id.
    pub tree_id: String,
    /// Whether it has a crown, and why not.
    pub status: Status,
    /// The tree's points.
    pub points: usize,
    /// The points its crown was made of.
    pub points_used: usize,
    /// The metrics (`None` for a failed tree).
    pub metrics: Option<Metrics>,
    /// The global alpha, or the local method's alpha0.
    pub alpha: Option<f64>,
    /// The mesh's faces.
    pub faces: Option<usize>,
    /// The surface's genus.
    pub genus: Option<i64>,
    /// Its connected components.
    pub components: Option<usize>,
    /// Seconds for this tree.
    pub seconds: f64,
    /// The crown projection's polygons, in the input's coordinates (for the map layer).
    pub projection: Vec<Vec<Vec<[f64; 2]>>>,
}

/// A row as it is written: the status as its word and the reason as its own field.
#[derive(Serialize, Deserialize)]
struct Record {
    tree_id: String,
    status: String,
    reason: String,
    points: usize,
    points_used: usize,
    metrics: Option<Metrics>,
    alpha: Option<f64>,
    faces: Option<usize>,
    genus: Option<i64>,
    components: Option<usize>,
    seconds: f64,
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    projection: Vec<Vec<Vec<[f64; 2]>>>,
}

impl From<Row> for Record {
    fn from(r: Row) -> Record {
        let (status, reason) = match r.status {
            Status::Ok => ("ok".to_string(), String::new()),
            Status::Failed { reason } => ("failed".to_string(), reason),
        };
        Record {
            tree_id: r.tree_id,
            status,
            reason,
            points: r.points,
            points_used: r.points_used,
            metrics: r.metrics,
            alpha: r.alpha,
            faces: r.faces,
            genus: r.genus,
            components: r.components,
            seconds: r.seconds,
            projection: r.projection,
        }
    }
}

impl From<Record> for Row {
    fn from(r: Record) -> Row {
        Row {
            tree_id: r.tree_id,
            status: if r.status == "ok" {
                Status::Ok
            } else {
                Status::Failed { reason: r.reason }
            },
            points: r.points,
            points_used: r.points_used,
            metrics: r.metrics,
            alpha: r.alpha,
            faces: r.faces,
            genus: r.genus,
            components: r.components,
            seconds: r.seconds,
            projection: r.projection,
        }
    }
}

/// One field of a row, as the tables write it.
#[derive(Debug, Clone, PartialEq)]
pub enum Field<'a> {
    /// Text (quoted in the CSV where it must be).
    Text(&'a str),
    /// A count.
    Count(u64),
    /// A signed integer.
    Signed(i64),
    /// A number, at full precision (the shortest text that reads back to the same `f64`).
    Number(f64),
    /// What a failed tree lacks: an empty CSV field, a JSON null.
    Empty,
}

/// A column of the forest's tables: its name and the field of a row it names.
pub type Column = (&'static str, fn(&Row) -> Field<'_>);

/// The columns before the metrics.
const HEAD: [Column; 5] = [
    ("tree_id", |r| Field::Text(&r.tree_id)),
    ("status", |r| Field::Text(r.status_word())),
    ("reason", |r| Field::Text(r.reason())),
    ("points", |r| Field::Count(r.points as u64)),
    ("points_used", |r| Field::Count(r.points_used as u64)),
];

/// The columns after the metrics; the first is renamed `alpha0` for the local method.
const TAIL: [Column; 5] = [
    ("alpha", |r| r.alpha.map_or(Field::Empty, Field::Number)),
    ("faces", |r| {
        r.faces.map_or(Field::Empty, |f| Field::Count(f as u64))
    }),
    ("genus", |r| r.genus.map_or(Field::Empty, Field::Signed)),
    ("components", |r| {
        r.components
            .map_or(Field::Empty, |c| Field::Count(c as u64))
    }),
    ("seconds", |r| Field::Number(r.seconds)),
];

/// The tables' column names, in order, with the alpha column named `alpha_column`.
pub fn column_names(alpha_column: &str) -> Vec<&str> {
    let mut names: Vec<&str> = HEAD.iter().map(|(n, _)| *n).collect();
    names.extend(METRICS.iter().map(|(n, _)| *n));
    names.push(alpha_column);
    names.extend(TAIL[1..].iter().map(|(n, _)| *n));
    names
}

impl Row {
    /// The row of a grown tree.
    pub fn of(grown: &Grown) -> Row {
        let id = grown.id.label.clone();
        match &grown.crown {
            Ok(c) => Row {
                tree_id: id,
                status: Status::Ok,
                points: grown.points,
                points_used: c.selection().points_used,
                metrics: c.metrics().copied(),
                alpha: Some(c.alpha()),
                faces: Some(c.mesh().faces.len()),
                genus: c.genus(),
                components: Some(c.components()),
                seconds: grown.seconds,
                projection: c.projection().map(|p| p.polygons()).unwrap_or_default(),
            },
            Err(e) => Row::failed(id, e.to_string(), grown.points, grown.seconds),
        }
    }

    /// The row of a tree that has no crown, and why.
    fn failed(tree_id: String, reason: String, points: usize, seconds: f64) -> Row {
        Row {
            tree_id,
            status: Status::Failed { reason },
            points,
            points_used: 0,
            metrics: None,
            alpha: None,
            faces: None,
            genus: None,
            components: None,
            seconds,
            projection: Vec::new(),
        }
    }

    /// The tree had a crown but its outputs could not be written: a failed row (its crown's
    /// numbers stay, for the log; the totals and the map layer count only crowns).
    pub fn fail(&mut self, reason: String) {
        self.status = Status::Failed { reason };
    }

    /// Whether the tree has a crown.
    pub fn is_ok(&self) -> bool {
        self.status == Status::Ok
    }

    /// `ok` or `failed`.
    pub fn status_word(&self) -> &'static str {
        match self.status {
            Status::Ok => "ok",
            Status::Failed { .. } => "failed",
        }
    }

    /// Why the tree failed; empty when it did not.
    pub fn reason(&self) -> &str {
        match &self.status {
            Status::Ok => "",
            Status::Failed { reason } => reason,
        }
    }

    /// The row's fields in the order of [`column_names`].
    pub fn fields(&self) -> impl Iterator<Item = Field<'_>> {
        let metrics = METRICS.iter().map(move |(_, value)| match &self.metrics {
            Some(m) => Field::Number(value(m)),
            None => Field::Empty,
        });
        HEAD.iter()
            .map(move |(_, f)| f(self))
            .chain(metrics)
            .chain(TAIL.iter().map(move |(_, f)| f(self)))
    }

    /// The row as the CSV's columns, for the map layer's properties (numbers as numbers, empty
    /// fields as null).
    pub fn properties(&self) -> geojson::JsonObject {
        let value = |f: Field<'_>| -> serde_json::Value {
            match f {
                Field::Text(t) => t.into(),
                Field::Count(c) => c.into(),
                Field::Signed(s) => s.into(),
                Field::Number(v) => {
                    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, Into::into)
                }
                Field::Empty => serde_json::Value::Null,
            }
        };
        column_names("alpha")
            .into_iter()
            .map(String::from)
            .zip(self.fields().map(value))
            .collect()
    }

    /// The row as one CSV line (no line end) appended to `line`, in the header's order: numbers
    /// at full precision, empty fields for what a failed tree lacks.
    fn push_csv(&self, line: &mut String) {
        use std::fmt::Write as _;
        for (k, field) in self.fields().enumerate() {
            if k > 0 {
                line.push(',');
            }
            // Writing into a String cannot fail.
            let _ = match field {
                Field::Text(t) => write!(line, "{}", csv_quote(t)),
                Field::Count(c) => write!(line, "{c}"),
                Field::Signed(s) => write!(line, "{s}"),
                Field::Number(v) => write!(line, "{v}"),
                Field::Empty => Ok(()),
            };
        }
    }
}

/// `s` as one CSV field: quoted (its quotes doubled) when it holds a separator, a quote or a
/// line end, else as it is.
fn csv_quote(s: &str) -> Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        Cow::Owned(format!("\"{}\"", s.replace('"', "\"\"")))
    } else {
        Cow::Borrowed(s)
    }
}

/// The CSV's header line.
pub fn csv_header(alpha_column: &str) -> String {
    column_names(alpha_column).join(",")
}

/// Write `rows` (sorted by tree id) as CSV to `path`; the alpha column is named `alpha_column`
/// (`alpha`, or `alpha0` for the local method).
///
/// # Errors
/// Those of [`write_atomically`].
pub fn write_csv(path: &Path, rows: &[Row], alpha_column: &str) -> Result<(), WriteError> {
    write_atomically(path, |w| {
        let mut csv = CsvWriter::new(w, alpha_column)?;
        rows.iter().try_for_each(|r| csv.row(r))
    })
}

/// Writes the CSV a row at a time.
pub(crate) struct CsvWriter<'w> {
    out: &'w mut dyn Write,
    line: String,
}

impl<'w> CsvWriter<'w> {
    /// Writes the header.
    pub(crate) fn new(out: &'w mut dyn Write, alpha_column: &str) -> io::Result<CsvWriter<'w>> {
        let mut line = csv_header(alpha_column);
        line.push('\n');
        out.write_all(line.as_bytes())?;
        Ok(CsvWriter { out, line })
    }

    /// Writes one row's line.
    pub(crate) fn row(&mut self, row: &Row) -> io::Result<()> {
        self.line.clear();
        row.push_csv(&mut self.line);
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }
}

/// Write the map layer: a GeoJSON FeatureCollection, one Feature per tree with a crown (its
/// projection as a MultiPolygon, the row's values as properties), and the CRS named (as the
/// 2008 GeoJSON `crs` member GIS software reads) where the input has one.
///
/// # Errors
/// Those of [`write_atomically`].
pub fn write_geojson(path: &Path, rows: &[Row], crs: Option<&str>) -> Result<(), WriteError> {
    write_atomically(path, |w| {
        let mut layer = GeojsonWriter::new(w, crs)?;
        rows.iter().try_for_each(|r| layer.row(r))?;
        layer.finish()
    })
}

/// Writes the map layer a feature at a time: the collection's text with no features, cut where
/// its features go, around the features' texts.
pub(crate) struct GeojsonWriter<'w> {
    out: &'w mut dyn Write,
    after: String,
    first: bool,
}

impl<'w> GeojsonWriter<'w> {
    /// Writes the collection's text up to its first feature.
    pub(crate) fn new(out: &'w mut dyn Write, crs: Option<&str>) -> io::Result<GeojsonWriter<'w>> {
        let foreign_members = crs.map(|c| {
            let mut m = geojson::JsonObject::new();
            m.insert(
                "crs".into(),
                serde_json::json!({ "type": "name", "properties": { "name": format!("urn:ogc:def:crs:{}", c.replace(':', "::")) } }),
            );
            m
        });
        let empty = geojson::FeatureCollection {
            bbox: None,
            features: Vec::new(),
            foreign_members,
        }
        .to_string();
        const FEATURES: &str = "\"features\":[";
        let at = empty
            .find(FEATURES)
            .map(|k| k + FEATURES.len())
            .ok_or_else(|| io::Error::other("a feature collection's text without features"))?;
        out.write_all(&empty.as_bytes()[..at])?;
        Ok(GeojsonWriter {
            out,
            after: empty[at..].to_string(),
            first: true,
        })
    }

    /// Writes the row's feature, when the tree has a crown.
    pub(crate) fn row(&mut self, r: &Row) -> io::Result<()> {
        if !r.is_ok() || r.projection.is_empty() {
            return Ok(());
        }
        let feature = geojson::Feature {
            bbox: None,
            geometry: Some(geojson::Geometry::new_multi_polygon(r.projection.clone())),
            id: Some(geojson::feature::Id::String(r.tree_id.clone())),
            properties: Some(r.properties()),
            foreign_members: None,
        };
        if !self.first {
            self.out.write_all(b",")?;
        }
        self.first = false;
        serde_json::to_writer(&mut *self.out, &feature).map_err(io::Error::other)
    }

    /// Writes the rest of the collection.
    pub(crate) fn finish(self) -> io::Result<()> {
        self.out.write_all(self.after.as_bytes())?;
        self.out.write_all(b"\n")
    }
}

/// A file name for a tree's outputs: its id with path separators and other awkward characters
/// replaced.
pub fn file_stem(id: &TreeId) -> String {
    id.label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn failed(reason: &str) -> Row {
        Row::failed("a,\"b\"".to_string(), reason.to_string(), 3, 0.25)
    }

    fn line(row: &Row) -> String {
        let mut line = String::new();
        row.push_csv(&mut line);
        line
    }

    #[test]
    fn a_csv_line_has_a_field_per_column_quoted_where_needed() {
        let columns = csv_header("alpha").split(',').count();
        let row = failed("too few points, 3 \"distinct\"");
        // The id and the reason quoted, their quotes doubled; every column a failed tree lacks
        // empty.
        let empty = ",".repeat(columns - 6);
        assert_eq!(
            line(&row),
            format!(
                "\"a,\"\"b\"\"\",failed,\"too few points, 3 \"\"distinct\"\"\",3,0{empty},0.25"
            )
        );

        let metrics = Metrics {
            tree_height: 0.1 + 0.2,
            crown_base_height: 1e-300,
            crown_length: 12.5,
            crown_ratio: 1.0 / 3.0,
            crown_volume: 1e21,
            crown_area: 2.0,
            projected_area: 3.0,
            diameter_max: 4.0,
            diameter_mean: 5.0,
            hull_volume: 6.0,
            hull_projected_area: 7.0,
            centroid: [481295.1410229716, -3.5, 7.0],
        };
        let ok = Row {
            tree_id: "7".to_string(),
            status: Status::Ok,
            metrics: Some(metrics),
            alpha: Some(4.428271425779276),
            faces: Some(88),
            genus: Some(-1),
            components: Some(2),
            ..failed("")
        };
        let text = line(&ok);
        let f: Vec<&str> = text.split(',').collect();
        assert_eq!(f.len(), columns, "{text}");
        let back: Vec<f64> = f[5..19].iter().map(|v| v.parse().unwrap()).collect();
        assert_eq!(back, metrics.columns(), "numbers read back exactly");
        assert_eq!(&f[19..], ["4.428271425779276", "88", "-1", "2", "0.25"]);
    }
}
