//! R values to the library's types and back: points from three columns, classes and ids, a
//! crown as a list, a forest's rows as columns with their crown projections as WKB, and a failure
//! as `list(error_class, message)`.

use crownshape::forest::table::{Field, Row};
use crownshape::forest::ForestError;
use crownshape::{Crown, DVec3, Error, Mesh};
use extendr_api::prelude::*;

/// A failure for R: the condition class the R half raises and the library's message.
#[derive(Debug, Clone)]
pub struct Failure {
    pub class: &'static str,
    pub message: String,
}

impl Failure {
    pub fn new(class: &'static str, message: String) -> Failure {
        Failure { class, message }
    }

    /// Bad input: the points, an option, a file.
    pub fn input(message: String) -> Failure {
        Failure::new("crownshape_input_error", message)
    }

    /// The library's error, classed by what it is about.
    pub fn of_error(e: &Error) -> Failure {
        let class = match e {
            Error::NoValidAlpha(_) => "crownshape_no_valid_alpha",
            Error::Limit(_) => "crownshape_limit_error",
            Error::Write(_) => "crownshape_write_error",
            Error::Cancelled => "crownshape_interrupt",
            e if e.is_bad_input() => "crownshape_input_error",
            _ => "crownshape_error",
        };
        Failure::new(class, e.to_string())
    }

    /// The forest's error: over the memory budget is a limit, the rest is input.
    pub fn of_forest(e: &ForestError) -> Failure {
        let class = match e {
            ForestError::TreeOverBudget { .. } | ForestError::HeldOverBudget { .. } => {
                "crownshape_limit_error"
            }
            _ => "crownshape_input_error",
        };
        Failure::new(class, e.to_string())
    }
}

/// The failure as R gets it.
pub fn failure(f: &Failure) -> Robj {
    list!(error_class = f.class, message = f.message.as_str()).into()
}

/// A numeric column's values as doubles, by reference where it is one (R's integer NA becomes
/// NaN); `None` for anything else.
fn doubles<'a>(values: &'a Robj) -> Option<std::borrow::Cow<'a, [f64]>> {
    if let Some(v) = values.as_real_slice() {
        return Some(std::borrow::Cow::Borrowed(v));
    }
    values.as_integer_slice().map(|v| {
        std::borrow::Cow::Owned(
            v.iter()
                .map(|&i| {
                    if i == i32::MIN {
                        f64::NAN
                    } else {
                        f64::from(i)
                    }
                })
                .collect(),
        )
    })
}

/// Three columns as points, or with `y` and `z` NULL an (N, 3) matrix `x`: the one copy R's
/// column-major layout needs (x, y, z interleaved).
pub fn interleave(x: &Robj, y: &Robj, z: &Robj) -> Result<Vec<DVec3>, Failure> {
    fn column<'a>(name: &str, v: &'a Robj) -> Result<std::borrow::Cow<'a, [f64]>, Failure> {
        doubles(v).ok_or_else(|| Failure::input(format!("{name} must be numeric")))
    }
    if y.is_null() && z.is_null() {
        let all = column("the matrix", x)?;
        let n = all.len() / 3;
        if all.len() != 3 * n {
            return Err(Failure::input(
                "a matrix of points needs 3 columns".to_string(),
            ));
        }
        let (x, rest) = all.split_at(n);
        let (y, z) = rest.split_at(n);
        return Ok(x
            .iter()
            .zip(y)
            .zip(z)
            .map(|((&x, &y), &z)| DVec3::new(x, y, z))
            .collect());
    }
    let (x, y, z) = (column("X", x)?, column("Y", y)?, column("Z", z)?);
    if x.len() != y.len() || x.len() != z.len() {
        return Err(Failure::input(format!(
            "X, Y and Z must be as long as each other, not {}, {} and {}",
            x.len(),
            y.len(),
            z.len()
        )));
    }
    Ok(x.iter()
        .zip(y.iter())
        .zip(z.iter())
        .map(|((&x, &y), &z)| DVec3::new(x, y, z))
        .collect())
}

/// Each point's LAS class (0 to 255), or `None` for NULL.
pub fn classes(values: &Robj, n: usize) -> Result<Option<Vec<u8>>, Failure> {
    if values.is_null() {
        return Ok(None);
    }
    let v = doubles(values)
        .ok_or_else(|| Failure::input("Classification must be numeric".to_string()))?;
    if v.len() != n {
        return Err(Failure::input(format!(
            "{n} points but {} classes: give one class per point",
            v.len()
        )));
    }
    v.iter()
        .enumerate()
        .map(|(i, &c)| {
            if (0.0..=255.0).contains(&c) && c.fract() == 0.0 {
                Ok(c as u8)
            } else {
                Err(Failure::input(format!(
                    "Classification of point {}: {c} is not a LAS class (0 to 255)",
                    i + 1
                )))
            }
        })
        .collect::<Result<Vec<u8>, Failure>>()
        .map(Some)
}

/// Each point's tree id (NaN, R's NA: no tree).
pub fn ids(values: &Robj, n: usize) -> Result<Vec<f64>, Failure> {
    let v =
        doubles(values).ok_or_else(|| Failure::input("tree ids must be numeric".to_string()))?;
    if v.len() != n {
        return Err(Failure::input(format!(
            "{n} points but {} tree ids: give one per point",
            v.len()
        )));
    }
    Ok(v.into_owned())
}

/// An (n, 3) matrix of points.
fn matrix_of(points: &[DVec3]) -> Robj {
    RMatrix::new_matrix(points.len(), 3, |r, c| points[r][c]).into()
}

/// A crown as R gets it: the mesh (faces 1-based), its numbers, the metrics and the report.
pub fn crown_list(crown: &Crown) -> Robj {
    let mesh = crown.mesh();
    let faces: Robj = RMatrix::new_matrix(mesh.faces.len(), 3, |r, c| {
        i32::try_from(mesh.faces[r][c])
            .unwrap_or(i32::MAX)
            .saturating_add(1)
    })
    .into();
    let vertex_points: Vec<f64> = crown
        .vertex_points()
        .iter()
        .map(|&i| f64::from(i) + 1.0)
        .collect();
    let face_alpha: Robj = crown
        .face_alpha()
        .map_or_else(|| ().into(), |a| a.to_vec().into());
    let genus: Robj = crown
        .genus()
        .map_or_else(|| ().into(), |g| (g as f64).into());
    let metrics: Robj = match crown.metrics().map(serde_json::to_value) {
        Some(Ok(v)) => json(&v),
        _ => ().into(),
    };
    let report = serde_json::to_value(crown.report()).map_or_else(|_| ().into(), |v| json(&v));
    list!(
        vertices = matrix_of(&mesh.vertices),
        faces = faces,
        vertex_points = vertex_points,
        face_alpha = face_alpha,
        alpha = crown.alpha(),
        volume = crown.volume(),
        area = crown.area(),
        valid = crown.is_valid(),
        genus = genus,
        components = crown.components() as f64,
        method = crown.method(),
        metrics = metrics,
        report = report
    )
    .into()
}

/// A JSON value as R's: objects as named lists, arrays of numbers as numeric vectors (of strings
/// as character vectors), other arrays as lists, null as NULL.
pub fn json(value: &serde_json::Value) -> Robj {
    use serde_json::Value;
    match value {
        Value::Null => ().into(),
        Value::Bool(b) => (*b).into(),
        Value::Number(n) => n.as_f64().unwrap_or(f64::NAN).into(),
        Value::String(s) => s.as_str().into(),
        Value::Array(items) => {
            if !items.is_empty() && items.iter().all(Value::is_number) {
                items
                    .iter()
                    .filter_map(Value::as_f64)
                    .collect::<Vec<f64>>()
                    .into()
            } else if !items.is_empty() && items.iter().all(Value::is_string) {
                items
                    .iter()
                    .filter_map(Value::as_str)
                    .collect::<Vec<&str>>()
                    .into()
            } else {
                List::from_values(items.iter().map(json)).into()
            }
        }
        Value::Object(map) => {
            let names: Vec<&str> = map.keys().map(String::as_str).collect();
            let values: Vec<Robj> = map.values().map(json).collect();
            List::from_names_and_values(names, values).map_or_else(|_| ().into(), Into::into)
        }
    }
}

/// One column of the forest's table, typed by its fields: text, integer (counts that fit R's
/// integers, and the genus), or double; an empty field is NA.
fn column(table: &[Vec<Field<'_>>], k: usize) -> Robj {
    let fields: Vec<&Field<'_>> = table
        .iter()
        .map(|r| r.get(k).unwrap_or(&Field::Empty))
        .collect();
    let kind = fields.iter().find(|f| !matches!(f, Field::Empty));
    match kind {
        Some(Field::Text(_)) => fields
            .iter()
            .map(|f| match f {
                Field::Text(t) => Some(t.to_string()),
                _ => None,
            })
            .collect::<Vec<Option<String>>>()
            .into(),
        Some(Field::Count(_) | Field::Signed(_))
            if fields.iter().all(|f| match f {
                Field::Count(c) => i32::try_from(*c).is_ok(),
                Field::Signed(s) => i32::try_from(*s).is_ok(),
                _ => true,
            }) =>
        {
            fields
                .iter()
                .map(|f| match f {
                    Field::Count(c) => i32::try_from(*c).ok(),
                    Field::Signed(s) => i32::try_from(*s).ok(),
                    _ => None,
                })
                .collect::<Vec<Option<i32>>>()
                .into()
        }
        _ => fields
            .iter()
            .map(|f| match f {
                Field::Count(c) => Some(*c as f64),
                Field::Signed(s) => Some(*s as f64),
                Field::Number(v) => Some(*v),
                _ => None,
            })
            .collect::<Vec<Option<f64>>>()
            .into(),
    }
}

/// A crown projection's polygons as WKB (ISO, little-endian): a MultiPolygon, empty for a tree
/// with none. sf reads a list of these in one call (`st_as_sfc` of class `WKB`).
fn wkb(polygons: &[Vec<Vec<[f64; 2]>>]) -> Vec<u8> {
    let count = |n: usize| u32::try_from(n).unwrap_or(u32::MAX).to_le_bytes();
    let mut out = vec![1u8];
    out.extend_from_slice(&6u32.to_le_bytes());
    out.extend_from_slice(&count(polygons.len()));
    for polygon in polygons {
        out.push(1);
        out.extend_from_slice(&3u32.to_le_bytes());
        out.extend_from_slice(&count(polygon.len()));
        for ring in polygon {
            out.extend_from_slice(&count(ring.len()));
            for [x, y] in ring {
                out.extend_from_slice(&x.to_le_bytes());
                out.extend_from_slice(&y.to_le_bytes());
            }
        }
    }
    out
}

/// The forest's rows as R gets them: `list(columns, wkb, crs)`, the columns named as the
/// command line's `crowns.csv`, a WKB geometry per row (empty for a failed tree), and the CRS
/// the inputs name (NULL for none, or for points).
pub fn forest_columns(rows: &[Row], names: &[&str], crs: Option<String>) -> Robj {
    let table: Vec<Vec<Field<'_>>> = rows.iter().map(|r| r.fields().collect()).collect();
    let columns: Vec<Robj> = (0..names.len()).map(|k| column(&table, k)).collect();
    let columns = List::from_names_and_values(names.to_vec(), columns)
        .map_or_else(|_| Robj::from(()), Into::into);
    let wkb = List::from_values(rows.iter().map(|r| {
        let polygons: &[Vec<Vec<[f64; 2]>>] = if r.is_ok() { &r.projection } else { &[] };
        Robj::from(wkb(polygons))
    }));
    let crs: Robj = crs.map_or_else(|| ().into(), Robj::from);
    list!(columns = columns, wkb = wkb, crs = crs).into()
}

/// A mesh from R: an (M, 3) numeric matrix, an (F, 3) 1-based index matrix, and NULL or one
/// alpha per face.
pub fn mesh(vertices: &Robj, faces: &Robj, face_alpha: &Robj) -> Result<Mesh, Failure> {
    let shape = |v: &Robj| {
        v.get_attrib("dim")
            .and_then(|d| d.as_integer_vector())
            .map(|d| {
                d.into_iter()
                    .map(|x| usize::try_from(x).unwrap_or(0))
                    .collect::<Vec<_>>()
            })
    };
    let v = doubles(vertices)
        .ok_or_else(|| Failure::input("vertices must be a numeric matrix".into()))?;
    let f =
        doubles(faces).ok_or_else(|| Failure::input("faces must be an integer matrix".into()))?;
    let (m, n) = match (shape(vertices).as_deref(), shape(faces).as_deref()) {
        (Some([m, 3]), Some([n, 3])) => (*m, *n),
        _ => {
            return Err(Failure::input(
                "vertices and faces must be matrices of 3 columns".into(),
            ))
        }
    };
    let vertices = (0..m)
        .map(|r| DVec3::new(v[r], v[m + r], v[2 * m + r]))
        .collect();
    let corner = |r: usize, c: usize| -> Result<u32, Failure> {
        let i = f[c * n + r];
        if i >= 1.0 && i <= m as f64 && i.fract() == 0.0 {
            Ok(i as u32 - 1)
        } else {
            Err(Failure::input(format!(
                "face {} names vertex {i}, not one of 1 to {m}",
                r + 1
            )))
        }
    };
    let faces = (0..n)
        .map(|r| Ok([corner(r, 0)?, corner(r, 1)?, corner(r, 2)?]))
        .collect::<Result<Vec<[u32; 3]>, Failure>>()?;
    let face_alpha = if face_alpha.is_null() {
        None
    } else {
        Some(
            doubles(face_alpha)
                .ok_or_else(|| Failure::input("face_alpha must be numeric".into()))?
                .into_owned(),
        )
    };
    Ok(Mesh {
        vertices,
        faces,
        face_alpha,
    })
}
