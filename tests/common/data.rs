//! Where the real scans live, and what to do when they are missing.

use std::path::PathBuf;

/// The shared scans directory: `$CROWNSHAPE_DATA`, else `../shared/data` beside the crate.
/// `None` (after printing a notice) when it is missing, unless `CROWNSHAPE_REQUIRE_DATA=1`, in
/// which case a missing directory fails the test.
pub fn data_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("CROWNSHAPE_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("CROWNSHAPE_REQUIRE_DATA").as_deref() == Ok("1") {
        panic!(
            "CROWNSHAPE_REQUIRE_DATA=1 but the scans directory {} is missing",
            dir.display()
        );
    }
    eprintln!(
        "skipping: no real scans at {} (set CROWNSHAPE_DATA to their folder)",
        dir.display()
    );
    None
}

/// The path of one scan, or `None` as for [`data_dir`].
pub fn scan(name: &str) -> Option<PathBuf> {
    let path = data_dir()?.join(name);
    assert!(path.is_file(), "missing scan {}", path.display());
    Some(path)
}

/// The scans the foundation issue names, and the others in the shared folder.
pub const NAMED_SCANS: [&str; 4] = [
    "rtls_pc_tree_leafon.txt",
    "treegraph_wood38m_leafoff.txt",
    "adtree_lille_2.xyz",
    "archi_tree1_leafoff.las",
];

/// The other single-tree scans.
pub const OTHER_SCANS: [&str; 5] = [
    "pytlidar_palm1_leafon.las",
    "rtwig_coffeetree_leafoff.txt",
    "ams_ahn_121913_487434.las",
    "treels_spruce_clip.laz",
    "voxr_treecloud2013_sapling.xyz",
];

/// The four named scans, then the other single-tree scans.
pub fn single_tree_scans() -> impl Iterator<Item = &'static str> {
    NAMED_SCANS.into_iter().chain(OTHER_SCANS)
}
