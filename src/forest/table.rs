//! A forest run's outputs: one row per tree ([`Row`]), written as `crowns.csv`, `crowns.json`
//! and `crowns.geojson` (one crown projection per tree), atomically.
#![warn(missing_docs)]

use std::borrow::Cow;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{Grown, TreeId};
use crate::metrics::Metrics;
use crate::output::{write_atomically, WriteError};

/// One tree's row: its id, status, point counts, metrics and crown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The tree's id.
    pub tree_id: String,
    /// `ok` or `failed`.
    pub status: String,
    /// Why the tree failed (empty when it did not).
    pub reason: String,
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
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub projection: Vec<Vec<Vec<[f64; 2]>>>,
}

/// The CSV's metric columns, in order (the report's `metrics` names; the centroid as three).
pub const METRIC_COLUMNS: [&str; 14] = [
    "tree_height",
    "crown_base_height",
    "crown_length",
    "crown_ratio",
    "crown_volume",
    "crown_area",
    "projected_area",
    "diameter_max",
    "diameter_mean",
    "hull_volume",
    "hull_projected_area",
    "centroid_x",
    "centroid_y",
    "centroid_z",
];

impl Row {
    /// The row of a grown tree.
    pub fn of(grown: &Grown) -> Row {
        let id = grown.id.label.clone();
        match &grown.crown {
            Ok(c) => Row {
                tree_id: id,
                status: "ok".to_string(),
                reason: String::new(),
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
            status: "failed".to_string(),
            reason,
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

    /// The row as the CSV's columns, for the map layer's properties (numbers as numbers, empty
    /// fields as null).
    pub fn properties(&self) -> geojson::JsonObject {
        let mut header = vec!["tree_id", "status", "reason", "points", "points_used"];
        header.extend(METRIC_COLUMNS);
        header.extend(["alpha", "faces", "genus", "components", "seconds"]);
        let num =
            |v: f64| serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, Into::into);
        let mut values: Vec<serde_json::Value> = vec![
            self.tree_id.clone().into(),
            self.status.clone().into(),
            self.reason.clone().into(),
            self.points.into(),
            self.points_used.into(),
        ];
        match &self.metrics {
            Some(m) => values.extend(m.columns().map(num)),
            None => values.extend(METRIC_COLUMNS.map(|_| serde_json::Value::Null)),
        }
        values.extend([
            self.alpha.map_or(serde_json::Value::Null, num),
            self.faces.map_or(serde_json::Value::Null, Into::into),
            self.genus.map_or(serde_json::Value::Null, Into::into),
            self.components.map_or(serde_json::Value::Null, Into::into),
            num(self.seconds),
        ]);
        header.into_iter().map(String::from).zip(values).collect()
    }

    /// Whether the tree has a crown.
    pub fn is_ok(&self) -> bool {
        self.status == "ok"
    }

    /// The row as one CSV line (no line end) appended to `line`, in the header's order: numbers
    /// at full precision (the shortest text that reads back to the same `f64`), empty fields
    /// for what a failed tree lacks.
    fn push_csv(&self, line: &mut String) {
        use std::fmt::Write as _;
        // Writing into a String cannot fail.
        let field = |line: &mut String, v: &dyn std::fmt::Display| {
            let _ = write!(line, ",{v}");
        };
        line.push_str(&csv_quote(&self.tree_id));
        field(line, &self.status);
        field(line, &csv_quote(&self.reason));
        field(line, &self.points);
        field(line, &self.points_used);
        match &self.metrics {
            Some(m) => m.columns().iter().for_each(|v| field(line, v)),
            None => METRIC_COLUMNS.iter().for_each(|_| line.push(',')),
        }
        field(line, or_empty(&self.alpha));
        field(line, or_empty(&self.faces));
        field(line, or_empty(&self.genus));
        field(line, or_empty(&self.components));
        field(line, &self.seconds);
    }
}

/// An optional value as a CSV field: empty when there is none.
fn or_empty<T: std::fmt::Display>(v: &Option<T>) -> &dyn std::fmt::Display {
    match v {
        Some(v) => v,
        None => &"",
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
    let mut h = vec!["tree_id", "status", "reason", "points", "points_used"];
    h.extend(METRIC_COLUMNS);
    h.extend([alpha_column, "faces", "genus", "components", "seconds"]);
    h.join(",")
}

/// Write `rows` (sorted by tree id) as CSV to `path`; the alpha column is named `alpha_column`
/// (`alpha`, or `alpha0` for the local method).
///
/// # Errors
/// Those of [`write_atomically`].
pub fn write_csv(path: &Path, rows: &[Row], alpha_column: &str) -> Result<(), WriteError> {
    let mut text = csv_header(alpha_column);
    text.push('\n');
    for row in rows {
        row.push_csv(&mut text);
        text.push('\n');
    }
    write_atomically(path, |w| w.write_all(text.as_bytes()))
}

/// Write the map layer: a GeoJSON FeatureCollection, one Feature per tree with a crown (its
/// projection as a MultiPolygon, the row's values as properties), and the CRS named (as the
/// 2008 GeoJSON `crs` member GIS software reads) where the input has one.
///
/// # Errors
/// Those of [`write_atomically`].
pub fn write_geojson(path: &Path, rows: &[Row], crs: Option<&str>) -> Result<(), WriteError> {
    let features = rows
        .iter()
        .filter(|r| r.is_ok() && !r.projection.is_empty())
        .map(|r| {
            let properties = r.properties();
            geojson::Feature {
                bbox: None,
                geometry: Some(geojson::Geometry::new_multi_polygon(r.projection.clone())),
                id: Some(geojson::feature::Id::String(r.tree_id.clone())),
                properties: Some(properties),
                foreign_members: None,
            }
        })
        .collect();
    let foreign_members = crs.map(|c| {
        let mut m = geojson::JsonObject::new();
        m.insert(
            "crs".into(),
            serde_json::json!({ "type": "name", "properties": { "name": format!("urn:ogc:def:crs:{}", c.replace(':', "::")) } }),
        );
        m
    });
    let collection = geojson::FeatureCollection {
        bbox: None,
        features,
        foreign_members,
    };
    let text = collection.to_string();
    write_atomically(path, |w| {
        w.write_all(text.as_bytes())?;
        w.write_all(b"\n")
    })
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
            status: "ok".to_string(),
            reason: String::new(),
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
