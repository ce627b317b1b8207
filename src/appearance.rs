//! How a mesh looks, below both of its users, the glTF writer ([`crate::output`]) and the
//! pictures ([`crate::render`]): its [`Colouring`] (one colour, or a colour ramp over each
//! face's alpha, the local method's, or its height), the one rule for the colouring nobody
//! asked for ([`Colouring::default_for`]), and a glTF mesh's [`Look`] (colouring and opacity).

use std::fmt;
use std::str::FromStr;

use crate::boundary::Mesh;

/// The colour of a mesh's faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colouring {
    /// Every face in one colour (sRGB).
    Uniform([u8; 3]),
    /// A ramp over ln(alpha) of each face: the local method's per-face alpha. A mesh without
    /// per-face alphas is drawn in [`Colouring::DEFAULT_RGB`].
    Alpha,
    /// A ramp over the height (z) of each face's centre.
    Height,
}

impl Colouring {
    /// The uniform colour unless one is asked for: a foliage green.
    pub const DEFAULT_RGB: [u8; 3] = [96, 168, 72];

    /// The colouring when none is asked for (`--colour` without the flag), the one rule of every
    /// front end: the ramp over alpha where the meshes carry per-face alphas (the local method's
    /// crowns), one green otherwise.
    pub fn default_for(face_alphas: bool) -> Colouring {
        if face_alphas {
            Colouring::Alpha
        } else {
            Colouring::Uniform(Colouring::DEFAULT_RGB)
        }
    }
}

/// How a glTF mesh looks: the colour of its faces and its opacity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    /// One colour, or a ramp over the faces' alpha or height (as vertex colours).
    pub colour: Colouring,
    /// 1 opaque, down to 0 invisible; below 1 the material blends.
    pub opacity: f32,
}

impl Default for Look {
    fn default() -> Self {
        Look {
            colour: Colouring::default(),
            opacity: 1.0,
        }
    }
}

impl Default for Colouring {
    fn default() -> Self {
        Colouring::Uniform(Colouring::DEFAULT_RGB)
    }
}

/// A colouring that cannot be parsed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown colouring `{0}`: expected alpha, height, uniform or a colour as #RRGGBB")]
pub struct ColouringParseError(pub String);

impl FromStr for Colouring {
    type Err = ColouringParseError;

    /// `alpha`, `height`, `uniform` (the default green) or a colour `#RRGGBB` (`#` optional).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "alpha" => Ok(Colouring::Alpha),
            "height" => Ok(Colouring::Height),
            "uniform" => Ok(Colouring::default()),
            other => {
                let hex = other.strip_prefix('#').unwrap_or(other);
                let channel = |i: usize| u8::from_str_radix(hex.get(i..i + 2)?, 16).ok();
                match (hex.len(), channel(0), channel(2), channel(4)) {
                    (6, Some(r), Some(g), Some(b)) => Ok(Colouring::Uniform([r, g, b])),
                    _ => Err(ColouringParseError(s.to_owned())),
                }
            }
        }
    }
}

impl fmt::Display for Colouring {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Colouring::Uniform([r, g, b]) => write!(f, "#{r:02x}{g:02x}{b:02x}"),
            Colouring::Alpha => f.write_str("alpha"),
            Colouring::Height => f.write_str("height"),
        }
    }
}

/// The value each face is coloured by, and its range: `None` for a uniform colour (or the
/// alpha ramp on a mesh without alphas).
pub(crate) struct FaceValues {
    /// Per face: ln(alpha) or the height of its centre; `NaN` where it has none.
    pub values: Vec<f64>,
    /// The range of the finite values, mapped onto the ramp's ends.
    pub range: (f64, f64),
    /// Whether `values` are ln(alpha) (shown on a colour bar as alpha) or heights.
    pub log: bool,
}

impl FaceValues {
    /// The values `colouring` maps through the ramp on `mesh`.
    pub fn of(mesh: &Mesh, colouring: Colouring) -> Option<FaceValues> {
        let (values, log): (Vec<f64>, bool) = match colouring {
            Colouring::Uniform(_) => return None,
            Colouring::Alpha => (
                mesh.face_alpha
                    .as_ref()?
                    .iter()
                    .map(|&a| if a > 0.0 { a.ln() } else { f64::NAN })
                    .collect(),
                true,
            ),
            Colouring::Height => (
                mesh.faces
                    .iter()
                    .map(|f| f.iter().map(|&v| mesh.vertices[v as usize].z).sum::<f64>() / 3.0)
                    .collect(),
                false,
            ),
        };
        let range = finite_range(values.iter().copied())?;
        Some(FaceValues { values, range, log })
    }

    /// The ramp's position of a value in `range`: 0 to 1 (the middle for an empty range).
    pub fn position(value: f64, range: (f64, f64)) -> f64 {
        if range.1 > range.0 {
            ((value - range.0) / (range.1 - range.0)).clamp(0.0, 1.0)
        } else {
            0.5
        }
    }
}

/// The smallest and largest finite value, if any.
pub(crate) fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |r: Option<(f64, f64)>, v| {
            Some(r.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))))
        })
}

/// Colour of faces that have no value on the ramp (an alpha without a logarithm).
pub(crate) const NO_VALUE_RGB: [u8; 3] = [150, 150, 150];

/// A viridis-like colour ramp (sRGB) for t in [0, 1]: roughly even in lightness, readable in grey
/// and by most colour-blind viewers. `NaN` gives [`NO_VALUE_RGB`].
pub(crate) fn ramp(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    if t.is_nan() {
        return NO_VALUE_RGB;
    }
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    std::array::from_fn(|k| (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8)
}

/// An sRGB channel in linear light.
pub(crate) fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A linear-light channel in sRGB.
pub(crate) fn linear_to_srgb(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn the_default_colouring_follows_the_face_alphas() {
        assert_eq!(Colouring::default_for(true), Colouring::Alpha);
        assert_eq!(Colouring::default_for(false), Colouring::default());
        assert_eq!(Look::default().colour, Colouring::default_for(false));
    }

    #[test]
    fn parses_names_and_hex_colours() {
        assert_eq!("alpha".parse(), Ok(Colouring::Alpha));
        assert_eq!("Height".parse(), Ok(Colouring::Height));
        assert_eq!("uniform".parse(), Ok(Colouring::default()));
        assert_eq!("#ff8000".parse(), Ok(Colouring::Uniform([255, 128, 0])));
        assert_eq!("00FF10".parse(), Ok(Colouring::Uniform([0, 255, 16])));
        for bad in ["", "#fff", "#gg0000", "red", "#ff00001", "#ff00é"] {
            let err = bad.parse::<Colouring>().expect_err(bad);
            assert!(err.to_string().contains("#RRGGBB"), "{err}");
        }
        for c in [
            Colouring::Alpha,
            Colouring::Height,
            Colouring::Uniform([1, 2, 3]),
        ] {
            assert_eq!(c.to_string().parse(), Ok(c));
        }
    }

    #[test]
    fn ramp_ends_and_srgb_round_trip() {
        assert_eq!(ramp(0.0), [68, 1, 84]);
        assert_eq!(ramp(1.0), [253, 231, 37]);
        assert_eq!(ramp(f64::NAN), NO_VALUE_RGB);
        for c in 0..=255u8 {
            assert_eq!(linear_to_srgb(srgb_to_linear(c)), c);
        }
    }

    #[test]
    fn face_values_skip_what_has_no_value() {
        let mut mesh = Mesh {
            vertices: vec![
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
                DVec3::new(0.0, 0.0, 1.0),
            ],
            faces: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            face_alpha: None,
        };
        mesh.face_alpha = None;
        assert!(FaceValues::of(&mesh, Colouring::Alpha).is_none());
        let heights = FaceValues::of(&mesh, Colouring::Height).expect("heights");
        assert_eq!(heights.values.len(), mesh.faces.len());
        assert!(heights.range.0 < heights.range.1 && !heights.log);
        mesh.face_alpha = Some((0..mesh.faces.len()).map(|f| f as f64).collect());
        let alpha = FaceValues::of(&mesh, Colouring::Alpha).expect("alphas");
        assert!(alpha.values[0].is_nan() && alpha.log);
        assert_eq!(
            alpha.range,
            (1f64.ln(), ((mesh.faces.len() - 1) as f64).ln())
        );
    }
}
