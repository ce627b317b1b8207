//! A forest run's outputs: one row per tree ([`Row`]), written as `crowns.csv`, `crowns.json`
//! and `crowns.geojson` (one crown projection per tree), atomically.
#![warn(missing_docs)]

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
            Err(e) => Row {
                tree_id: id,
                status: "failed".to_string(),
                reason: e.to_string(),
                points: grown.points,
                points_used: 0,
                metrics: None,
                alpha: None,
                faces: None,
                genus: None,
                components: None,
                seconds: grown.seconds,
                projection: Vec::new(),
            },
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

    /// The row's values for the CSV, in the header's order (numbers at full precision: the
    /// shortest text that reads back to the same `f64`).
    fn csv_fields(&self) -> Vec<String> {
        let num = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v}"));
        let int = |v: Option<i64>| v.map_or_else(String::new, |v| v.to_string());
        let mut f = vec![
            csv_quote(&self.tree_id),
            self.status.clone(),
            csv_quote(&self.reason),
            self.points.to_string(),
            self.points_used.to_string(),
        ];
        match &self.metrics {
            Some(m) => f.extend(m.columns().map(|v| format!("{v}"))),
            None => f.extend(METRIC_COLUMNS.map(|_| String::new())),
        }
        f.extend([
            num(self.alpha),
            int(self.faces.map(|n| n as i64)),
            int(self.genus),
            int(self.components.map(|n| n as i64)),
            format!("{}", self.seconds),
        ]);
        f
    }
}

fn csv_quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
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
        text.push_str(&row.csv_fields().join(","));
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
