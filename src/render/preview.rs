//! A forest run at a glance: the plot's points from above, shaded by height, every crown's
//! projection outlined, every failed tree crossed out in red.

use glam::DVec3;

use super::canvas::{Anchor, Font, Image, INK};

/// One tree of the preview.
#[derive(Debug, Clone, PartialEq)]
pub enum PreviewTree {
    /// A crown: its projection's polygons in the input's coordinates (rings of x, y).
    Crown(Vec<Vec<Vec<[f64; 2]>>>),
    /// A tree that failed, marked at this place (x, y): the centre of its points.
    Failed([f64; 2]),
}

/// Outline colours, told apart by most colour-blind viewers (Okabe and Ito's palette).
const PALETTE: [[u8; 3]; 5] = [
    [0, 114, 178],
    [0, 158, 115],
    [213, 94, 0],
    [204, 121, 167],
    [86, 180, 233],
];
const FAILED_RGB: [u8; 3] = [220, 0, 0];
const MARGIN: u32 = 12;
const LEGEND: u32 = 26;

/// The top view of `points` with `trees` over them, `width` pixels wide (at least 64); the height
/// follows the plot's shape.
pub fn forest_preview(points: &[DVec3], trees: &[PreviewTree], width: u32) -> Image {
    let width = width.max(64);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut widen = |p: [f64; 3]| {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    };
    points.iter().for_each(|p| widen(p.to_array()));
    for t in trees {
        match t {
            PreviewTree::Crown(polygons) => polygons
                .iter()
                .flatten()
                .flatten()
                .for_each(|c| widen([c[0], c[1], f64::NAN])),
            PreviewTree::Failed(c) => widen([c[0], c[1], f64::NAN]),
        }
    }
    if !(lo[0].is_finite() && lo[1].is_finite()) {
        return Image::new(width, 64);
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
    let scale = f64::from(width - 2 * MARGIN) / span;
    let plot_h = ((hi[1] - lo[1]) * scale).ceil() as u32 + 2 * MARGIN;
    let mut image = Image::new(width, plot_h + LEGEND);
    let to_px = |x: f64, y: f64| {
        [
            f64::from(MARGIN) + (x - lo[0]) * scale,
            f64::from(plot_h - MARGIN) - (y - lo[1]) * scale,
        ]
    };
    // Points low first, so the tops show: light grey at the ground, darker with height.
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].z.total_cmp(&points[b].z).then(a.cmp(&b)));
    let dz = (hi[2] - lo[2]).max(1e-9);
    for &i in &order {
        let p = points[i];
        let g = (225.0 - 150.0 * ((p.z - lo[2]) / dz).clamp(0.0, 1.0)) as u8;
        let [x, y] = to_px(p.x, p.y);
        image.put(x.floor() as i64, y.floor() as i64, [g, g, g]);
    }
    let (mut crowns, mut failed) = (0usize, 0usize);
    for tree in trees {
        match tree {
            PreviewTree::Crown(polygons) => {
                let colour = PALETTE[crowns % PALETTE.len()];
                crowns += 1;
                for ring in polygons.iter().flatten() {
                    for w in ring.windows(2) {
                        image.line(to_px(w[0][0], w[0][1]), to_px(w[1][0], w[1][1]), colour, 2);
                    }
                }
            }
            PreviewTree::Failed(_) => failed += 1,
        }
    }
    // Crosses last, so no outline hides them.
    for tree in trees {
        if let PreviewTree::Failed(c) = tree {
            let [x, y] = to_px(c[0], c[1]);
            image.line([x - 6.0, y - 6.0], [x + 6.0, y + 6.0], FAILED_RGB, 3);
            image.line([x - 6.0, y + 6.0], [x + 6.0, y - 6.0], FAILED_RGB, 3);
        }
    }
    // Legend: a scale bar and the counts.
    let y = i64::from(plot_h) + LEGEND as i64 / 2;
    image.scale_bar([10, y], 0.25 * f64::from(width), 1.0 / scale);
    let counts = format!("{crowns} crowns, {failed} failed (red crosses)");
    image.text(
        &counts,
        [i64::from(width) - 10, y],
        Anchor::RightMiddle,
        Font::Small,
        INK,
    );
    image
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outlines_and_crosses_land_where_the_trees_are() {
        let points: Vec<DVec3> = (0..100)
            .map(|i| DVec3::new(f64::from(i % 10), f64::from(i / 10), f64::from(i) * 0.1))
            .collect();
        let square = vec![vec![vec![
            [1.0, 1.0],
            [4.0, 1.0],
            [4.0, 4.0],
            [1.0, 4.0],
            [1.0, 1.0],
        ]]];
        let trees = [PreviewTree::Crown(square), PreviewTree::Failed([7.0, 7.0])];
        let image = forest_preview(&points, &trees, 200);
        assert_eq!(image.width, 200);
        let red = image.rgb.chunks(3).filter(|p| *p == FAILED_RGB).count();
        let blue = image.rgb.chunks(3).filter(|p| *p == PALETTE[0]).count();
        assert!(red > 20 && blue > 100, "red {red}, blue {blue}");
        // The cross sits in the upper right (y grows downward), the square lower left.
        let scale = f64::from(200 - 2 * MARGIN) / 9.0;
        let at = |x: f64, y: f64| {
            let px = (f64::from(MARGIN) + x * scale) as u32;
            let py = (f64::from(image.height - LEGEND - MARGIN) - y * scale) as u32;
            image.pixel(px, py)
        };
        assert_eq!(at(7.0, 7.0), FAILED_RGB);
        assert_eq!(at(2.5, 1.0), PALETTE[0]);
    }
}
