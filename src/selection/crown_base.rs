//! The crown base: the height below which a tree's points are its stem. [`CrownBase::Auto`] finds
//! it from the vertical profile of the points (the rule is in `docs/METRICS.md`); a height can
//! also be given.
#![warn(missing_docs)]

use glam::DVec3;
use serde::Serialize;

/// The thinnest slice of the profile (metres): slices are `max(MIN_SLICE, height / 100)` thick.
pub const MIN_SLICE: f64 = 0.1;
/// The stem's width is measured in the slices of the lowest `STEM_ZONE` of the tree's height.
pub const STEM_ZONE: f64 = 0.1;
/// The crown is wider than the stem by this factor...
pub const WIDTH_FACTOR: f64 = 2.0;
/// ...and by at least this much (metres).
pub const WIDTH_MARGIN: f64 = 0.5;
/// For this many consecutive slices.
pub const RUN: usize = 5;
/// The share of a slice's points within the radius that measures its width.
pub const WIDTH_QUANTILE: f64 = 0.9;

/// Where the crown starts. Written as `"none"`, `"auto"` or `{"height": metres}`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CrownBase {
    /// Nowhere below the tree's lowest point: every point is crown.
    #[default]
    None,
    /// Found from the vertical profile of the points ([`CrownBase::find`]).
    Auto,
    /// This height (metres) above the ground: the median of class-2 points under the tree, or
    /// else the tree's lowest point.
    Height(f64),
}

/// A crown base that is neither `auto`, `none` nor a height in metres of at least 0.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is neither auto, none nor a height in metres >= 0")]
pub struct BadCrownBase(pub String);

/// The command line's and the Python package's spelling: `auto`, `none`, or a height in metres
/// (finite, at least 0), so both accept and refuse the same words.
impl std::str::FromStr for CrownBase {
    type Err = BadCrownBase;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "auto" => Ok(CrownBase::Auto),
            "none" => Ok(CrownBase::None),
            h => match h.parse::<f64>() {
                Ok(h) if h.is_finite() && h >= 0.0 => Ok(CrownBase::Height(h)),
                _ => Err(BadCrownBase(s.to_owned())),
            },
        }
    }
}

/// The crown base found, as the report's `selection.crown_base` gives it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CrownBaseRule {
    /// `none`, `auto` or `height`.
    pub rule: &'static str,
    /// The crown base's z (the input's coordinates); the points below it are the stem. `None`
    /// for `none`, and for `auto` when the profile shows no stem.
    pub z: Option<f64>,
    /// `auto`: the thickness of the profile's slices.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slice: Option<f64>,
    /// `auto`: the stem's width, the median width of the slices in the lowest tenth.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stem_width: Option<f64>,
    /// `auto`: the width the crown's slices exceed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
}

impl CrownBase {
    /// The crown base of a tree of `points` whose ground is at `ground_z`.
    pub fn find(&self, points: &[DVec3], ground_z: f64) -> CrownBaseRule {
        let plain = |rule, z| CrownBaseRule {
            rule,
            z,
            slice: None,
            stem_width: None,
            threshold: None,
        };
        match *self {
            CrownBase::None => plain("none", None),
            CrownBase::Height(h) => plain("height", Some(ground_z + h)),
            CrownBase::Auto => auto(points),
        }
    }
}

/// The rule of [`CrownBase::Auto`]: cut the tree's height into slices, measure each slice's
/// horizontal width, take the stem's width from the lowest tenth, and put the crown base at the
/// lowest slice from which [`RUN`] consecutive slices are wider than
/// `max(WIDTH_FACTOR * stem, stem + WIDTH_MARGIN)`. No such slice, or the first: no stem.
fn auto(points: &[DVec3]) -> CrownBaseRule {
    let none = CrownBaseRule {
        rule: "auto",
        z: None,
        slice: None,
        stem_width: None,
        threshold: None,
    };
    let z0 = super::lowest(points);
    let top = points.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    let height = top - z0;
    if points.len() < 4 || height.is_nan() || height <= 0.0 {
        return none;
    }
    let slice = (height / 100.0).max(MIN_SLICE);
    let widths = profile(points, z0, slice);
    let zone = ((STEM_ZONE * height / slice).ceil() as usize).clamp(3, widths.len());
    let mut stem: Vec<f64> = widths[..zone].to_vec();
    stem.sort_by(f64::total_cmp);
    let stem_width = stem[stem.len() / 2];
    let threshold = (WIDTH_FACTOR * stem_width).max(stem_width + WIDTH_MARGIN);
    let base = (0..widths.len()).find(|&i| {
        let run = &widths[i..(i + RUN).min(widths.len())];
        run.len() == RUN && run.iter().all(|&w| w > threshold)
    });
    CrownBaseRule {
        rule: "auto",
        z: base.filter(|&i| i > 0).map(|i| z0 + i as f64 * slice),
        slice: Some(slice),
        stem_width: Some(stem_width),
        threshold: Some(threshold),
    }
}

/// The horizontal width of each slice `[z0 + i slice, z0 + (i + 1) slice)`: twice the radius
/// around the slice's mean x and y that holds [`WIDTH_QUANTILE`] of its points (0 for a slice of
/// fewer than three points). It does not change when the tree is turned about the vertical.
pub fn profile(points: &[DVec3], z0: f64, slice: f64) -> Vec<f64> {
    let top = points.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    let n = (((top - z0) / slice).floor() as usize + 1).max(1);
    let mut slices: Vec<Vec<(f64, f64)>> = vec![Vec::new(); n];
    for p in points {
        let i = (((p.z - z0) / slice).floor().max(0.0) as usize).min(n - 1);
        slices[i].push((p.x, p.y));
    }
    slices.iter().map(|s| width(s)).collect()
}

fn width(xy: &[(f64, f64)]) -> f64 {
    if xy.len() < 3 {
        return 0.0;
    }
    let n = xy.len() as f64;
    let cx = xy.iter().map(|p| p.0).sum::<f64>() / n;
    let cy = xy.iter().map(|p| p.1).sum::<f64>() / n;
    let mut d: Vec<f64> = xy.iter().map(|p| (p.0 - cx).hypot(p.1 - cy)).collect();
    d.sort_by(f64::total_cmp);
    let k = ((WIDTH_QUANTILE * d.len() as f64).ceil() as usize).clamp(1, d.len()) - 1;
    2.0 * d[k]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_words_and_heights_and_names_what_it_refuses() {
        assert_eq!("auto".parse(), Ok(CrownBase::Auto));
        assert_eq!("none".parse(), Ok(CrownBase::None));
        assert_eq!("2.5".parse(), Ok(CrownBase::Height(2.5)));
        assert_eq!("0".parse(), Ok(CrownBase::Height(0.0)));
        for bad in ["-1", "NaN", "inf", "Auto", "", "2m"] {
            let err = bad.parse::<CrownBase>().unwrap_err();
            assert_eq!(err, BadCrownBase(bad.to_owned()));
            assert!(err.to_string().contains(&format!("`{bad}`")), "{err}");
        }
    }

    /// A stem (radius 0.1) up to `junction`, a wide crown (radius 2) above it up to 10.
    fn stem_and_crown(junction: f64) -> Vec<DVec3> {
        let mut points = Vec::new();
        for k in 0..4000 {
            let z = k as f64 * 0.0025;
            let r = if z < junction { 0.1 } else { 2.0 };
            let a = k as f64 * 2.399_963;
            points.push(DVec3::new(r * a.cos(), r * a.sin(), z));
        }
        points
    }

    #[test]
    fn auto_finds_the_junction_of_stem_and_crown() {
        let points = stem_and_crown(3.0);
        let rule = CrownBase::Auto.find(&points, 0.0);
        let z = rule.z.expect("a crown base");
        assert!((z - 3.0).abs() <= rule.slice.unwrap(), "{rule:?}");
        // The stem is 0.2 wide; its slices' centre is a little off the axis.
        assert!((rule.stem_width.unwrap() - 0.2).abs() < 0.02, "{rule:?}");
    }

    #[test]
    fn a_crown_down_to_the_ground_has_no_stem() {
        let points = stem_and_crown(0.0);
        assert_eq!(CrownBase::Auto.find(&points, 0.0).z, None);
        assert_eq!(CrownBase::None.find(&points, 0.0).z, None);
        assert_eq!(CrownBase::Height(1.5).find(&points, -1.0).z, Some(0.5));
    }
}
