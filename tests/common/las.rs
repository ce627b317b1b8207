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
