//! LAS and LAZ files written by the `las` crate, for the reader tests (`hostile.rs`,
//! `robustness.rs`).

/// A LAS file of `points`, or a LAZ file when `compressed`: LAS `version`, point format 1, a
/// millimetre scale over `offset`, and a GPS time of 1 s on every point.
pub fn las_bytes(
    points: &[[f64; 3]],
    version: (u8, u8),
    offset: [f64; 3],
    compressed: bool,
) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(if compressed { "a.laz" } else { "a.las" });
    let mut builder = las::Builder::from(version);
    builder.point_format = las::point::Format::new(1).unwrap();
    builder.point_format.is_compressed = compressed;
    let t = |offset| las::Transform {
        scale: 0.001,
        offset,
    };
    builder.transforms = las::Vector {
        x: t(offset[0]),
        y: t(offset[1]),
        z: t(offset[2]),
    };
    let mut writer = las::Writer::from_path(&path, builder.into_header().unwrap()).unwrap();
    for p in points {
        writer
            .write_point(las::Point {
                x: p[0],
                y: p[1],
                z: p[2],
                gps_time: Some(1.0),
                ..Default::default()
            })
            .unwrap();
    }
    writer.close().unwrap();
    drop(writer);
    std::fs::read(&path).unwrap()
}

/// How a plot's tree ids are stored in a LAS file written by [`write_plot`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IdField {
    /// An extra-bytes dimension named `name` of LAS data type `kind` (1 u8 ... 10 f64), with an
    /// optional no-data value.
    Extra {
        name: &'static str,
        kind: u8,
        no_data: Option<f64>,
    },
    /// `point_source_id` (NaN ids written as 0).
    PointSourceId,
}

/// The bytes of `v` as LAS data type `kind` (1..=10), little-endian.
fn typed_bytes(v: f64, kind: u8) -> Vec<u8> {
    match kind {
        1 => vec![v as u8],
        2 => vec![(v as i8) as u8],
        3 => (v as u16).to_le_bytes().to_vec(),
        4 => (v as i16).to_le_bytes().to_vec(),
        5 => (v as u32).to_le_bytes().to_vec(),
        6 => (v as i32).to_le_bytes().to_vec(),
        7 => (v as u64).to_le_bytes().to_vec(),
        8 => (v as i64).to_le_bytes().to_vec(),
        9 => (v as f32).to_le_bytes().to_vec(),
        10 => v.to_le_bytes().to_vec(),
        _ => panic!("no LAS data type {kind}"),
    }
}

/// Write a LAS 1.4 plot (point format 6, millimetre scale over an offset of whole kilometres,
/// so that the same point reads back the same from any file; LAZ when the name ends in
/// `.laz`): `points` with `classes` and tree `ids` stored as `field`.
pub fn write_plot(
    path: &std::path::Path,
    points: &[glam::DVec3],
    classes: &[u8],
    ids: &[f64],
    field: IdField,
) {
    let mut builder = las::Builder::from((1, 4));
    builder.point_format = las::point::Format::new(6).unwrap();
    builder.point_format.is_compressed = path.extension().is_some_and(|e| e == "laz");
    let t = |offset| las::Transform {
        scale: 0.001,
        offset,
    };
    let o = points.first().copied().unwrap_or_default();
    let km = |v: f64| (v / 1000.0).round() * 1000.0;
    builder.transforms = las::Vector {
        x: t(km(o.x)),
        y: t(km(o.y)),
        z: t(km(o.z)),
    };
    if let IdField::Extra {
        name,
        kind,
        no_data,
    } = field
    {
        let mut d = vec![0u8; 192];
        d[2] = kind;
        d[3] = u8::from(no_data.is_some());
        d[4..4 + name.len()].copy_from_slice(name.as_bytes());
        if let Some(nd) = no_data {
            let bytes = match kind {
                9 | 10 => nd.to_le_bytes(),
                2 | 4 | 6 | 8 => (nd as i64).to_le_bytes(),
                _ => (nd as u64).to_le_bytes(),
            };
            d[40..48].copy_from_slice(&bytes);
        }
        builder.point_format.extra_bytes = typed_bytes(0.0, kind).len() as u16;
        builder.vlrs.push(las::Vlr {
            user_id: "LASF_Spec".into(),
            record_id: 4,
            description: "extra bytes".into(),
            data: d,
        });
    }
    let mut writer = las::Writer::from_path(path, builder.into_header().unwrap()).unwrap();
    for ((p, &c), &id) in points.iter().zip(classes).zip(ids) {
        let mut point = las::Point {
            x: p.x,
            y: p.y,
            z: p.z,
            classification: las::point::Classification::new(c).unwrap(),
            gps_time: Some(0.0),
            ..Default::default()
        };
        match field {
            IdField::Extra { kind, .. } => point.extra_bytes = typed_bytes(id, kind),
            IdField::PointSourceId => {
                point.point_source_id = if id.is_nan() { 0 } else { id as u16 }
            }
        }
        writer.write_point(point).unwrap();
    }
    writer.close().unwrap();
}
