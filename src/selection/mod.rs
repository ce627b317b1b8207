//! Which of a cloud's points make the crown: [`Selection`] drops points by LAS class, by height,
//! as statistical outliers ([`outliers`]) and below the crown base ([`crown_base`]), in that
//! order, and [`SelectionReport`] counts what each step left out.
#![warn(missing_docs)]

pub mod crown_base;
pub mod outliers;

use std::collections::BTreeMap;

use glam::DVec3;
use serde::Serialize;

pub use crown_base::{BadCrownBase, CrownBase, CrownBaseRule};
pub use outliers::Outliers;

/// The ASPRS classes dropped by default: ground (2), low noise (7) and high noise (18).
pub const DEFAULT_DROPPED_CLASSES: [u8; 3] = [2, 7, 18];

/// The ground class: points of it under the tree are the ground that heights are measured from.
pub const GROUND_CLASS: u8 = 2;

/// Which LAS classes the crown is made of (files without classes keep every point). Written as
/// `{"keep": [..]}` or `{"drop": [..]}`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Classes {
    /// Keep only points of these classes.
    Keep(Vec<u8>),
    /// Drop the points of these classes (an empty list keeps every point).
    Drop(Vec<u8>),
}

impl Default for Classes {
    fn default() -> Self {
        Classes::Drop(DEFAULT_DROPPED_CLASSES.to_vec())
    }
}

impl Classes {
    fn keeps(&self, class: u8) -> bool {
        match self {
            Classes::Keep(keep) => keep.contains(&class),
            Classes::Drop(drop) => !drop.contains(&class),
        }
    }
}

/// What part of the cloud becomes the crown. The default drops ground and noise classes and
/// nothing else (no height range, no outlier removal, no crown base): the whole tree.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Selection {
    /// Points by LAS class.
    pub classes: Classes,
    /// Drop the points below this z (the input's coordinates).
    pub z_min: Option<f64>,
    /// Drop the points above this z.
    pub z_max: Option<f64>,
    /// Statistical outlier removal, when set.
    pub outliers: Option<Outliers>,
    /// Where the crown starts; the points below it are the stem.
    pub crown_base: CrownBase,
}

/// A selection that cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SelectionParamsError {
    /// A height bound that is not finite, or a range that is empty.
    #[error("the height range [{z_min:?}, {z_max:?}] must have finite bounds, z_min <= z_max")]
    Range {
        /// The lower bound.
        z_min: Option<f64>,
        /// The upper bound.
        z_max: Option<f64>,
    },
    /// Outlier removal with no neighbours or a threshold that is not positive and finite.
    #[error("outlier removal needs k >= 1 neighbours and a positive finite number of standard deviations, not k = {k}, n = {sigmas}")]
    Outliers {
        /// The neighbours.
        k: usize,
        /// The standard deviations.
        sigmas: f64,
    },
    /// A crown base height that is not a finite, non-negative height.
    #[error("the crown base must be a finite height >= 0 above the tree's base, not {0}")]
    CrownBase(f64),
}

impl Selection {
    /// Check what can be checked before any work.
    ///
    /// # Errors
    /// A [`SelectionParamsError`] naming the value.
    pub fn validate(&self) -> Result<(), SelectionParamsError> {
        let finite = |z: Option<f64>| z.is_none_or(f64::is_finite);
        let ordered = match (self.z_min, self.z_max) {
            (Some(lo), Some(hi)) => lo <= hi,
            _ => true,
        };
        if !(finite(self.z_min) && finite(self.z_max) && ordered) {
            return Err(SelectionParamsError::Range {
                z_min: self.z_min,
                z_max: self.z_max,
            });
        }
        if let Some(o) = self.outliers {
            if o.k == 0 || !(o.sigmas.is_finite() && o.sigmas > 0.0) {
                return Err(SelectionParamsError::Outliers {
                    k: o.k,
                    sigmas: o.sigmas,
                });
            }
        }
        if let CrownBase::Height(h) = self.crown_base {
            if !(h.is_finite() && h >= 0.0) {
                return Err(SelectionParamsError::CrownBase(h));
            }
        }
        Ok(())
    }
}

/// What the selection left out, and the heights it found. Under the report's `selection`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelectionReport {
    /// The input's points.
    pub points_in: usize,
    /// The points the crown was made of.
    pub points_used: usize,
    /// Points dropped per LAS class (class number -> count).
    pub dropped_classes: BTreeMap<u8, usize>,
    /// Points outside `[z_min, z_max]`.
    pub outside_z_range: usize,
    /// Points removed as statistical outliers.
    pub outliers: usize,
    /// Points below the crown base (the stem).
    pub stem_points: usize,
    /// The height that tree height and crown base are measured from (the input's z).
    pub ground_z: f64,
    /// Where `ground_z` comes from: `ground points` (the median z of class-2 points under the
    /// tree) or `lowest point` (of the tree's points).
    pub ground: &'static str,
    /// The crown base: its z, and how it was found.
    pub crown_base: CrownBaseRule,
}

impl SelectionReport {
    /// What was left out, in words (`5820 of class 2`, `126 outliers`, ...); empty when nothing
    /// was.
    pub fn left_out(&self) -> Vec<String> {
        let mut parts: Vec<String> = self
            .dropped_classes
            .iter()
            .map(|(class, n)| format!("{n} of class {class}"))
            .collect();
        for (n, what) in [
            (self.outside_z_range, "outside the height range"),
            (self.outliers, "outliers"),
            (self.stem_points, "stem, below the crown base"),
        ] {
            if n > 0 {
                parts.push(format!("{n} {what}"));
            }
        }
        parts
    }
}

/// The points a selection kept, with what it found on the way.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Selected {
    /// The input indices of the crown's points, ascending.
    pub kept: Vec<u32>,
    /// The input indices of the outliers removed, ascending.
    pub outliers: Vec<u32>,
    /// The z of the highest point of the tree (stem included).
    pub top_z: f64,
    pub report: SelectionReport,
}

/// Apply `selection` to `points` (with their LAS classes where the file has them).
pub(crate) fn select(points: &[DVec3], classes: Option<&[u8]>, selection: &Selection) -> Selected {
    let mut dropped_classes = BTreeMap::new();
    let mut outside_z_range = 0;
    let mut ground = Vec::new();
    let in_range = |z: f64| {
        selection.z_min.is_none_or(|lo| z >= lo) && selection.z_max.is_none_or(|hi| z <= hi)
    };
    let mut kept: Vec<u32> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let class = classes.map(|c| c[i]);
        if class == Some(GROUND_CLASS) {
            ground.push(*p);
        }
        match class {
            Some(c) if !selection.classes.keeps(c) => *dropped_classes.entry(c).or_insert(0) += 1,
            _ if !in_range(p.z) => outside_z_range += 1,
            _ => kept.push(i as u32),
        }
    }
    let removed = match selection.outliers {
        Some(o) if kept.len() > o.k => o.find(points, &kept),
        _ => Vec::new(),
    };
    if !removed.is_empty() {
        let mut is_outlier = removed.iter().copied().peekable();
        kept.retain(|&i| {
            if is_outlier.peek() == Some(&i) {
                is_outlier.next();
                false
            } else {
                true
            }
        });
    }
    let tree = || kept.iter().map(|&i| points[i as usize]);
    let (lo, hi) = tree().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(p), hi.max(p)),
    );
    let (ground_z, ground_source) = match ground_under(lo, hi, &ground) {
        Some(z) => (z, "ground points"),
        None => (lo.z, "lowest point"),
    };
    let rule = match selection.crown_base {
        // Only the profile needs the tree's points by themselves.
        CrownBase::Auto => CrownBase::Auto.find(&tree().collect::<Vec<_>>(), ground_z),
        other => other.find(&[], ground_z),
    };
    let before = kept.len();
    if let Some(base) = rule.z {
        kept.retain(|&i| points[i as usize].z >= base);
    }
    let report = SelectionReport {
        points_in: points.len(),
        points_used: kept.len(),
        dropped_classes,
        outside_z_range,
        outliers: removed.len(),
        stem_points: before - kept.len(),
        ground_z,
        ground: ground_source,
        crown_base: rule,
    };
    Selected {
        kept,
        outliers: removed,
        top_z: hi.z,
        report,
    }
}

/// The lowest z of `points` (infinite for none).
pub(crate) fn lowest(points: &[DVec3]) -> f64 {
    points.iter().map(|p| p.z).fold(f64::INFINITY, f64::min)
}

/// The median z of the ground points under the tree, whose points span the box `[lo, hi]`: those
/// inside its horizontal extent and not above its lowest point. `None` when there are none.
fn ground_under(lo: DVec3, hi: DVec3, ground: &[DVec3]) -> Option<f64> {
    let mut z: Vec<f64> = ground
        .iter()
        .filter(|g| g.x >= lo.x && g.x <= hi.x && g.y >= lo.y && g.y <= hi.y && g.z <= lo.z)
        .map(|g| g.z)
        .collect();
    if z.is_empty() {
        return None;
    }
    z.sort_by(f64::total_cmp);
    let m = z.len() / 2;
    Some(if z.len() % 2 == 1 {
        z[m]
    } else {
        0.5 * (z[m - 1] + z[m])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn column(n: usize) -> Vec<DVec3> {
        (0..n)
            .map(|i| DVec3::new((i % 3) as f64 * 0.1, (i % 5) as f64 * 0.1, i as f64 * 0.01))
            .collect()
    }

    #[test]
    fn default_drops_ground_and_noise_classes_and_counts_them() {
        let points = column(100);
        let classes: Vec<u8> = (0..100)
            .map(|i| match i % 10 {
                0 => 2,
                1 => 7,
                2 => 18,
                _ => 1,
            })
            .collect();
        let s = select(&points, Some(&classes), &Selection::default());
        assert_eq!(s.report.points_used, 70);
        assert_eq!(
            s.report.dropped_classes,
            BTreeMap::from([(2, 10), (7, 10), (18, 10)])
        );
        assert!(s.kept.iter().all(|&i| classes[i as usize] == 1));
        let all = Selection {
            classes: Classes::Drop(vec![]),
            ..Selection::default()
        };
        assert_eq!(
            select(&points, Some(&classes), &all).report.points_used,
            100
        );
        let keep = Selection {
            classes: Classes::Keep(vec![7]),
            ..Selection::default()
        };
        assert_eq!(select(&points, Some(&classes), &keep).kept.len(), 10);
        // Without classes every point is kept.
        assert_eq!(
            select(&points, None, &Selection::default())
                .report
                .points_used,
            100
        );
    }

    #[test]
    fn height_range_and_crown_base_height() {
        let points = column(100);
        let s = select(
            &points,
            None,
            &Selection {
                z_min: Some(0.1),
                z_max: Some(0.895),
                ..Selection::default()
            },
        );
        assert_eq!(s.report.outside_z_range, 20);
        assert_eq!(s.kept.first(), Some(&10));
        assert_eq!(s.kept.last(), Some(&89));
        let s = select(
            &points,
            None,
            &Selection {
                crown_base: CrownBase::Height(0.5),
                ..Selection::default()
            },
        );
        assert_eq!(s.report.stem_points, 50);
        assert_eq!(s.report.crown_base.z, Some(0.5));
        assert_eq!(s.report.ground, "lowest point");
    }

    #[test]
    fn ground_points_under_the_tree_set_the_ground() {
        let mut points = column(100);
        for p in &mut points {
            p.z += 10.0;
        }
        let mut classes = vec![1u8; 100];
        // Ground under the tree at z 9.0, 9.5 and 9.2, one more far away.
        for (x, z) in [(0.1, 9.0), (0.1, 9.5), (0.2, 9.2), (50.0, 0.0)] {
            points.push(DVec3::new(x, 0.1, z));
            classes.push(2);
        }
        let s = select(&points, Some(&classes), &Selection::default());
        assert_eq!(s.report.ground_z, 9.2);
        assert_eq!(s.report.ground, "ground points");
        assert_eq!(s.report.dropped_classes, BTreeMap::from([(2, 4)]));
    }

    #[test]
    fn validate_names_bad_values() {
        let bad = [
            Selection {
                z_min: Some(2.0),
                z_max: Some(1.0),
                ..Selection::default()
            },
            Selection {
                z_min: Some(f64::NAN),
                ..Selection::default()
            },
            Selection {
                outliers: Some(Outliers { k: 0, sigmas: 2.0 }),
                ..Selection::default()
            },
            Selection {
                crown_base: CrownBase::Height(-1.0),
                ..Selection::default()
            },
        ];
        for s in bad {
            assert!(s.validate().is_err(), "{s:?}");
        }
        assert!(Selection::default().validate().is_ok());
    }
}
