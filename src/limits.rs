//! Resource limits: refuse a cloud that would not fit, before the triangulation allocates.
//!
//! The triangulation and everything built on it grow linearly with the number of points on a
//! scan (about 6.5 cells per point). Peak memory of a whole `reconstruct` run, measured with
//! `/usr/bin/time -v` (`docs/HOSTILE.md`), is 870 bytes per input point with the CGAL backend
//! (all cores) and 495 with the pure-Rust one on the 1,544,202-point forest plot (LAZ), and 883
//! and 503 beyond the 45 MB file on 2,000,000 uniform random points (text); the estimates here
//! round those up by 10 to 20% ([`BYTES_PER_POINT_CGAL`], [`BYTES_PER_POINT_RUST`]) and add the
//! input file, which the text and PLY readers hold in memory while parsing. A run whose estimate exceeds
//! `max_memory`, or whose point count exceeds `max_points`, is refused with a
//! [`ResourceError`] before the triangulation starts, instead of being killed by the system (or
//! aborting on a failed allocation) minutes later.
//!
//! Point sets far from a scan's shape can need more: points on two skew lines have a quadratic
//! number of cells. The estimate is for scans.

use std::path::Path;

use crate::triangulation::Backend;

/// Peak bytes per input point of a whole run with the CGAL backend (measured 870 and 883).
pub const BYTES_PER_POINT_CGAL: u64 = 1000;

/// Peak bytes per input point of a whole run with the pure-Rust backend (measured 495 and 503).
pub const BYTES_PER_POINT_RUST: u64 = 600;

/// The default `max_points`: cell ids are `u32`, and at about 6.5 cells per point 400 million
/// points stay well below `2^32` cells.
pub const DEFAULT_MAX_POINTS: u64 = 400_000_000;

/// Limits on one run. `None` is no limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Limits {
    /// The most input points accepted.
    pub max_points: Option<u64>,
    /// The most memory, in bytes, the run's estimate may reach.
    pub max_memory: Option<u64>,
    /// Where `max_memory` came from, for messages: `true` when it is the machine's default
    /// ([`available_memory`]), `false` when the user gave it.
    pub memory_is_default: bool,
}

/// A run that would exceed a limit.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ResourceError {
    /// More points than `max_points`.
    #[error("{points} points exceed the limit of {limit} points")]
    TooManyPoints {
        /// The cloud's points.
        points: u64,
        /// The limit.
        limit: u64,
    },
    /// The input file alone is larger than `max_memory`.
    #[error(
        "the file's {} exceed the memory limit of {} ({}) before any point is read",
        format_size(*.bytes),
        format_size(*.limit),
        if *.limit_is_default { "the memory available now" } else { "the limit given" }
    )]
    FileTooLarge {
        /// The file's size.
        bytes: u64,
        /// The limit, in bytes.
        limit: u64,
        /// Whether the limit is the machine's default rather than `--max-memory`.
        limit_is_default: bool,
    },
    /// The estimated peak memory exceeds `max_memory`.
    #[error(
        "{points} points need an estimated {} at peak ({per_point} bytes per point{}), above the \
         memory limit of {} ({})",
        format_size(*.estimate),
        if *.file_bytes > 0 { format!(" plus the {} file", format_size(*.file_bytes)) } else { String::new() },
        format_size(*.limit),
        if *.limit_is_default { "the memory available now" } else { "the limit given" }
    )]
    TooMuchMemory {
        /// The cloud's points.
        points: u64,
        /// The estimate, in bytes.
        estimate: u64,
        /// Bytes per point in the estimate.
        per_point: u64,
        /// The input file's bytes counted in the estimate.
        file_bytes: u64,
        /// The limit, in bytes.
        limit: u64,
        /// Whether the limit is the machine's default rather than `--max-memory`.
        limit_is_default: bool,
    },
}

/// Peak bytes per input point of a whole run with `backend` ([`Backend::Auto`]: the larger).
pub fn bytes_per_point(backend: Backend) -> u64 {
    match backend {
        Backend::Cgal | Backend::Auto => BYTES_PER_POINT_CGAL,
        Backend::Rust => BYTES_PER_POINT_RUST,
    }
}

/// The estimated peak memory of a run on `points` points read from a file of `file_bytes` bytes.
pub fn estimate_peak_bytes(points: u64, file_bytes: u64, backend: Backend) -> u64 {
    let backend = backend.for_points(usize::try_from(points).unwrap_or(usize::MAX));
    points
        .saturating_mul(bytes_per_point(backend))
        .saturating_add(file_bytes)
}

impl Limits {
    /// Checks a cloud of `points` points read from a file of `file_bytes` bytes.
    ///
    /// # Errors
    /// [`ResourceError::TooManyPoints`] or [`ResourceError::TooMuchMemory`].
    pub fn check(
        &self,
        points: u64,
        file_bytes: u64,
        backend: Backend,
    ) -> Result<(), ResourceError> {
        if let Some(limit) = self.max_points {
            if points > limit {
                return Err(ResourceError::TooManyPoints { points, limit });
            }
        }
        if let Some(limit) = self.max_memory {
            let backend = backend.for_points(usize::try_from(points).unwrap_or(usize::MAX));
            let estimate = estimate_peak_bytes(points, file_bytes, backend);
            if estimate > limit {
                return Err(ResourceError::TooMuchMemory {
                    points,
                    estimate,
                    per_point: bytes_per_point(backend),
                    file_bytes,
                    limit,
                    limit_is_default: self.memory_is_default,
                });
            }
        }
        Ok(())
    }

    /// Checks a file before it is read: reading holds the whole file (text, PLY) or its points
    /// (LAS), so a file larger than the memory limit cannot be read at all.
    ///
    /// # Errors
    /// [`ResourceError::FileTooLarge`].
    pub fn check_file(&self, path: &Path) -> Result<(), ResourceError> {
        let Ok(meta) = std::fs::metadata(path) else {
            // The reader reports a missing file.
            return Ok(());
        };
        match self.max_memory {
            Some(limit) if meta.is_file() && meta.len() > limit => {
                Err(ResourceError::FileTooLarge {
                    bytes: meta.len(),
                    limit,
                    limit_is_default: self.memory_is_default,
                })
            }
            _ => Ok(()),
        }
    }
}

/// The memory the system can give this process without swapping, now: `MemAvailable` of
/// `/proc/meminfo` (Linux), else `None` (no default limit).
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    meminfo_available(&text)
}

fn meminfo_available(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let mut fields = line.split_whitespace().skip(1);
    let value: u64 = fields.next()?.parse().ok()?;
    match fields.next() {
        Some("kB") => value.checked_mul(1024),
        None => Some(value),
        Some(_) => None,
    }
}

/// Parses a size: a number (decimals allowed) with an optional binary unit `K`, `M`, `G`, `T`
/// (powers of 1024), optionally followed by `B` or `iB`, case-insensitive: `8G`, `512M`,
/// `1.5GiB`, `100000` (bytes).
///
/// # Errors
/// A message saying what is wrong.
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let unit = unit.trim().to_ascii_lowercase();
    let unit = unit
        .strip_suffix("ib")
        .or_else(|| unit.strip_suffix('b'))
        .unwrap_or(&unit);
    let scale: u64 = match unit {
        "" => 1,
        "k" => 1 << 10,
        "m" => 1 << 20,
        "g" => 1 << 30,
        "t" => 1 << 40,
        _ => {
            return Err(format!(
                "{text:?} is not a size: the unit must be K, M, G or T (e.g. 8G, 512M)"
            ))
        }
    };
    let value: f64 = number
        .parse()
        .map_err(|_| format!("{text:?} is not a size: expected a number and a unit, e.g. 8G"))?;
    let bytes = value * scale as f64;
    if !(bytes.is_finite() && bytes >= 0.0 && bytes < u64::MAX as f64) {
        return Err(format!("{text:?} is not a size this machine can have"));
    }
    Ok(bytes.round() as u64)
}

/// A byte count for people: `1.3 GiB`, `512.0 MiB`, `900 B`.
pub fn format_size(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut value = bytes as f64 / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_units() {
        assert_eq!(parse_size("8G"), Ok(8 << 30));
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("512mb"), Ok(512 << 20));
        assert_eq!(parse_size("1.5GiB"), Ok(3 << 29));
        assert_eq!(parse_size("100000"), Ok(100_000));
        assert_eq!(parse_size(" 2 T "), Ok(2 << 40));
        assert_eq!(parse_size("0"), Ok(0));
        for bad in ["", "G", "8X", "-1G", "1e3", "8 GB extra", "99999999999T"] {
            assert!(parse_size(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn sizes_print_for_people() {
        assert_eq!(format_size(900), "900 B");
        assert_eq!(format_size(1536), "1.5 KiB");
        assert_eq!(format_size(3 << 29), "1.5 GiB");
    }

    #[test]
    fn meminfo_is_read_in_kilobytes() {
        let text = "MemTotal:       24000000 kB\nMemFree:  1 kB\nMemAvailable:   22000000 kB\n";
        assert_eq!(meminfo_available(text), Some(22_000_000 * 1024));
        assert_eq!(meminfo_available("MemTotal: 5 kB\n"), None);
        // On this machine (Linux) there is a value, and it is not absurd.
        if let Some(m) = available_memory() {
            assert!(m > 1 << 20, "{m}");
        }
    }

    #[test]
    fn limits_refuse_with_the_estimate_and_the_limit() {
        let limits = Limits {
            max_points: Some(1000),
            max_memory: Some(1 << 20),
            memory_is_default: false,
        };
        assert!(limits.check(1000, 0, Backend::Rust).is_ok());
        let err = limits.check(1001, 0, Backend::Rust).unwrap_err();
        assert_eq!(
            err,
            ResourceError::TooManyPoints {
                points: 1001,
                limit: 1000
            }
        );
        // The library names no command-line option: each front end names its own.
        assert!(!err.to_string().contains("--"), "{err}");
        let limits = Limits {
            max_points: None,
            max_memory: Some(1 << 20),
            memory_is_default: true,
        };
        // 1 MiB / 1000 bytes: 1048 points fit with the CGAL backend, 1049 do not.
        assert!(limits.check(1048, 0, Backend::Cgal).is_ok());
        let err = limits.check(1049, 0, Backend::Cgal).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("1.0 MiB") && !msg.contains("--") && msg.contains("available"),
            "{msg}"
        );
        // The file's bytes count too.
        assert!(limits.check(1000, 200_000, Backend::Cgal).is_err());
        assert!(Limits::default()
            .check(u64::MAX, u64::MAX, Backend::Cgal)
            .is_ok());
    }
}
