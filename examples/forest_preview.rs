//! A top view of a forest run: the plot's points shaded by height, each crown's projection from
//! `crowns.geojson` outlined, the failed trees (rows of `crowns.csv`) marked by a red cross at
//! their points' centre. For the docs (docs/img); `crownshape forest --preview` is to come.
//!
//!     cargo run --release --example forest_preview -- PLOT.laz RUN_DIR OUT.png [WIDTH]

use std::io::BufWriter;
use std::path::PathBuf;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: forest_preview PLOT RUN_DIR OUT.png [WIDTH]");
        std::process::exit(2);
    }
    let (plot, run, out) = (PathBuf::from(&args[1]), PathBuf::from(&args[2]), &args[3]);
    let width: usize = args.get(4).and_then(|w| w.parse().ok()).unwrap_or(900);
    let cloud = crownshape::read_points(&plot).expect("the plot");
    let ids = crownshape::points::ids::read_tree_ids(&plot, None).expect("the ids");
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for p in &cloud.points {
        for (k, v) in p.to_array().into_iter().enumerate() {
            lo[k] = lo[k].min(v);
            hi[k] = hi[k].max(v);
        }
    }
    let scale = (width - 20) as f64 / (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let height = ((hi[1] - lo[1]) * scale) as usize + 20;
    let to_px = |x: f64, y: f64| {
        (
            10.0 + (x - lo[0]) * scale,
            height as f64 - 10.0 - (y - lo[1]) * scale,
        )
    };
    let mut image = vec![255u8; width * height * 3];
    let put = |image: &mut Vec<u8>, x: f64, y: f64, rgb: [u8; 3]| {
        let (x, y) = (x.round() as isize, y.round() as isize);
        if x >= 0 && y >= 0 && (x as usize) < width && (y as usize) < height {
            let i = (y as usize * width + x as usize) * 3;
            image[i..i + 3].copy_from_slice(&rgb);
        }
    };
    // Points, low first so the tops show: grey, darker with height.
    let mut order: Vec<usize> = (0..cloud.points.len()).collect();
    order.sort_by(|&a, &b| cloud.points[a].z.total_cmp(&cloud.points[b].z));
    for &i in &order {
        let p = cloud.points[i];
        let t = (p.z - lo[2]) / (hi[2] - lo[2]).max(1e-9);
        let g = (225.0 - 150.0 * t) as u8;
        let (x, y) = to_px(p.x, p.y);
        put(&mut image, x, y, [g, g, g]);
    }
    // Crown outlines.
    let text = std::fs::read_to_string(run.join("crowns.geojson")).expect("crowns.geojson");
    let collection: serde_json::Value = serde_json::from_str(&text).expect("GeoJSON");
    let palette = [
        [0, 114, 178],
        [0, 158, 115],
        [213, 94, 0],
        [204, 121, 167],
        [86, 180, 233],
    ];
    for (k, f) in collection["features"]
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
    {
        let colour = palette[k % palette.len()];
        for polygon in f["geometry"]["coordinates"]
            .as_array()
            .into_iter()
            .flatten()
        {
            for ring in polygon.as_array().into_iter().flatten() {
                let ring: Vec<(f64, f64)> = ring
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|c| Some(to_px(c[0].as_f64()?, c[1].as_f64()?)))
                    .collect();
                for w in ring.windows(2) {
                    let n = ((w[1].0 - w[0].0).abs().max((w[1].1 - w[0].1).abs()) as usize).max(1);
                    for s in 0..=n {
                        let t = s as f64 / n as f64;
                        put(
                            &mut image,
                            w[0].0 + t * (w[1].0 - w[0].0),
                            w[0].1 + t * (w[1].1 - w[0].1),
                            colour,
                        );
                    }
                }
            }
        }
    }
    // Failed trees: a red cross at the centre of their points.
    let csv = std::fs::read_to_string(run.join("crowns.csv")).expect("crowns.csv");
    for line in csv.lines().skip(1).filter(|l| l.contains(",failed,")) {
        let id: f64 = line
            .split(',')
            .next()
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN);
        let mine: Vec<_> = cloud
            .points
            .iter()
            .zip(&ids.values)
            .filter(|(_, &t)| t == id)
            .map(|(p, _)| *p)
            .collect();
        if mine.is_empty() {
            continue;
        }
        let c = mine.iter().copied().sum::<crownshape::DVec3>() / mine.len() as f64;
        let (x, y) = to_px(c.x, c.y);
        for d in -6..=6 {
            let d = d as f64;
            for w in [-1.0, 0.0, 1.0] {
                put(&mut image, x + d, y + d + w, [220, 0, 0]);
                put(&mut image, x + d, y - d + w, [220, 0, 0]);
            }
        }
    }
    let file = std::fs::File::create(out).expect("the picture");
    let mut encoder = png::Encoder::new(BufWriter::new(file), width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder
        .write_header()
        .and_then(|mut w| w.write_image_data(&image))
        .expect("PNG");
    eprintln!("{out}: {width} x {height}");
}
