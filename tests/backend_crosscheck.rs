//! The pure-Rust backend against CGAL: both must return the same canonical tetrahedra (an
//! equality, not a tolerance) on seeded random clouds, degenerate sets, duplicates, georeferenced
//! offsets and every real scan, with the same vertex mapping, and in fact the same exported
//! arrays with the same squared radii bit for bit (both backends compute them with
//! `radius::squared_circumradii` from their exported arrays); both results pass the invariant checker,
//! including the perturbed Delaunay property. On every shared scan both give the same crown. The comparisons need the `cgal` feature;
//! the tests at the end run without CGAL.
//!
//! `EXPECTED_FAILURES` names the cases known to differ; it is empty and must stay empty.

mod common;

use std::path::Path;
use std::process::Command;

use common::synthetic::SplitMix64;
use crownshape::triangulation::{check_invariants, RustTriangulator, Triangulator};
use glam::DVec3;

fn uniform(seed: u64, n: usize, scale: f64) -> Vec<DVec3> {
    let mut rng = SplitMix64(seed);
    (0..n).map(|_| rng.unit_point() * scale).collect()
}

/// Tight spherical clusters of very different sizes with empty space between them.
fn clustered(seed: u64, n: usize) -> Vec<DVec3> {
    let mut rng = SplitMix64(seed);
    let centres: Vec<(DVec3, f64)> = (0..12)
        .map(|k| {
            let c = rng.unit_point() * 100.0;
            (c, 0.05 * 4f64.powi(k % 4))
        })
        .collect();
    (0..n)
        .map(|_| {
            let (c, r) = centres[rng.below(centres.len() as u64) as usize];
            c + DVec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            ) * r
        })
        .collect()
}

fn lattice(nx: usize, ny: usize, nz: usize, step: f64) -> Vec<DVec3> {
    let mut points = Vec::new();
    for x in 0..nx {
        for y in 0..ny {
            for z in 0..nz {
                points.push(DVec3::new(x as f64, y as f64, z as f64) * step);
            }
        }
    }
    points
}

/// Integer points on the spheres x^2 + y^2 + z^2 = r2.
fn integer_sphere(r2: i64) -> Vec<DVec3> {
    let r = (r2 as f64).sqrt() as i64 + 1;
    let mut points = Vec::new();
    for x in -r..=r {
        for y in -r..=r {
            for z in -r..=r {
                if x * x + y * y + z * z == r2 {
                    points.push(DVec3::new(x as f64, y as f64, z as f64));
                }
            }
        }
    }
    points
}

/// A scanned stem: rings of points on exact circles (Pythagorean directions), stacked.
fn stem_rings(rings: usize) -> Vec<DVec3> {
    let dirs = [
        (1.0, 0.0),
        (0.6, 0.8),
        (0.0, 1.0),
        (-0.6, 0.8),
        (-1.0, 0.0),
        (-0.8, -0.6),
        (0.0, -1.0),
        (0.8, -0.6),
        (0.28, 0.96),
        (-0.96, 0.28),
        (-0.28, -0.96),
        (0.96, -0.28),
    ];
    (0..rings)
        .flat_map(|h| {
            dirs.iter()
                .map(move |&(x, y)| DVec3::new(x * 25.0, y * 25.0, 0.5 * h as f64))
        })
        .collect()
}

fn rust_valid(name: &str, points: &[DVec3]) -> crownshape::triangulation::Triangulation {
    let t = RustTriangulator
        .triangulate(points)
        .unwrap_or_else(|e| panic!("{name}: rust backend: {e}"));
    if let Err(e) = check_invariants(&t, points) {
        panic!("{name}: rust backend invariants: {e}");
    }
    t
}

/// Runs without CGAL: the Rust backend on every real scan passes the invariant checker.
#[test]
fn rust_backend_on_real_scans() {
    let Some(dir) = common::data::data_dir() else {
        return;
    };
    for name in common::data::single_tree_scans() {
        let cloud = crownshape::points::read_points(&dir.join(name)).unwrap();
        let t = rust_valid(name, &cloud.points);
        eprintln!(
            "{name}: {} points, {} cells",
            cloud.points.len(),
            t.num_cells()
        );
    }
}

/// Runs without CGAL: seeded random and degenerate sets, checked by the perturbed invariant
/// checker (which fixes the triangulation uniquely, so passing it is agreeing with CGAL).
#[test]
fn rust_backend_on_synthetic_sets() {
    for (name, points) in [
        ("uniform", uniform(1, 20_000, 10.0)),
        ("clustered", clustered(2, 20_000)),
        ("lattice 10^3", lattice(10, 10, 10, 1.0)),
        ("lattice 0.1 steps", lattice(7, 5, 9, 0.1)),
        ("sphere 2525", integer_sphere(2525)),
        ("stem rings", stem_rings(30)),
    ] {
        rust_valid(name, &points);
    }
}

/// `crownshape triangulate --backend rust --tets F` writes the canonical tetrahedra; with CGAL
/// the file is byte for byte the one `--backend cgal` writes.
#[cfg(feature = "cli")]
#[test]
fn cli_writes_the_same_tets() {
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sample_tree.xyz");
    let dir = tempfile::tempdir().unwrap();
    let run = |backend: &str| {
        let tets = dir.path().join(format!("{backend}.tets"));
        let out = Command::new(env!("CARGO_BIN_EXE_crownshape"))
            .args([
                "triangulate",
                input.to_str().unwrap(),
                "--backend",
                backend,
                "--tets",
            ])
            .arg(&tets)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{backend}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8(out.stdout).unwrap();
        assert!(stdout.contains(&format!("backend {backend}")), "{stdout}");
        std::fs::read_to_string(tets).unwrap()
    };
    let rust = run("rust");
    let lines: Vec<&str> = rust.lines().collect();
    assert!(lines.len() > 20_000, "{} tets", lines.len());
    let tets: Vec<Vec<u32>> = lines
        .iter()
        .map(|line| line.split(' ').map(|s| s.parse().unwrap()).collect())
        .collect();
    for tet in &tets {
        assert_eq!(tet.len(), 4);
        assert!(tet.windows(2).all(|w| w[0] < w[1]), "{tet:?}");
    }
    assert!(tets.windows(2).all(|w| w[0] < w[1]), "tets are sorted");
    if cfg!(feature = "cgal") {
        assert!(run("cgal") == rust, "the --tets files differ");
    }
}

#[cfg(feature = "cgal")]
mod with_cgal {
    use super::*;

    /// Cases where the backends are known to disagree: none.
    const EXPECTED_FAILURES: &[&str] = &[];
    use crownshape::alpha_search::Criterion;
    use crownshape::pipeline::{prepare, Search};
    use crownshape::triangulation::radius::{is_nearly_flat, kernel_squared_radius};
    use crownshape::triangulation::{canonical_tets, Backend, CgalTriangulator, Triangulation};

    /// What differs between the two backends' triangulations of `points`, if anything. Both are
    /// checked by the invariant checker; then the tetrahedra, and the whole exported arrays,
    /// radii included, must be equal.
    /// `Ok((tets, cells on the exact radius path))`.
    fn compare(name: &str, points: &[DVec3]) -> Result<(usize, usize), String> {
        let cgal = CgalTriangulator
            .triangulate(points)
            .map_err(|e| format!("{name}: cgal: {e}"))?;
        let rust = RustTriangulator
            .triangulate(points)
            .map_err(|e| format!("{name}: rust: {e}"))?;
        let big = points.len() > 300_000;
        if !big {
            check_invariants(&cgal, points).map_err(|e| format!("{name}: cgal invariants: {e}"))?;
        }
        check_invariants(&rust, points).map_err(|e| format!("{name}: rust invariants: {e}"))?;
        same_vertices(&cgal, &rust).map_err(|e| format!("{name}: {e}"))?;
        let (tc, tr) = (canonical_tets(&cgal), canonical_tets(&rust));
        if tc != tr {
            let only_cgal = tc.iter().filter(|t| tr.binary_search(t).is_err()).count();
            let only_rust = tr.iter().filter(|t| tc.binary_search(t).is_err()).count();
            return Err(format!(
                "{name}: {} vs {} tets; {only_cgal} only in CGAL's, {only_rust} only in ours",
                tc.len(),
                tr.len()
            ));
        }
        same_arrays(&cgal, &rust).map_err(|e| format!("{name}: {e}"))?;
        Ok((tc.len(), exact_path_cells(&rust, points)))
    }

    /// The cells whose radius takes the exact path (nearly flat, or a non-finite double formula).
    fn exact_path_cells(t: &Triangulation, points: &[DVec3]) -> usize {
        t.cells
            .iter()
            .filter(|c| {
                let cell = c.map(|v| t.position(points, v));
                is_nearly_flat(cell) || !kernel_squared_radius(cell).is_finite()
            })
            .count()
    }

    fn same_vertices(a: &Triangulation, b: &Triangulation) -> Result<(), String> {
        if a.num_vertices() != b.num_vertices() {
            return Err(format!(
                "{} vs {} vertices",
                a.num_vertices(),
                b.num_vertices()
            ));
        }
        for i in 0..a.vertex_of_point.len() {
            let pa = a.point_of_vertex[a.vertex_of_point[i] as usize];
            let pb = b.point_of_vertex[b.vertex_of_point[i] as usize];
            if pa != pb {
                return Err(format!(
                    "point {i} is on vertex {pa} in CGAL's, {pb} in ours"
                ));
            }
        }
        Ok(())
    }

    /// Both exports are canonical, so the arrays themselves must be equal, the squared radii bit
    /// for bit (the same formula from the same vertex order, or the exact value rounded to nearest
    /// for a nearly flat cell).
    fn same_arrays(a: &Triangulation, b: &Triangulation) -> Result<(), String> {
        if a.vertex_of_point != b.vertex_of_point || a.point_of_vertex != b.point_of_vertex {
            return Err("the vertex numberings differ".to_owned());
        }
        if let Some(c) = (0..a.num_cells()).find(|&c| a.cells[c] != b.cells[c]) {
            return Err(format!(
                "cell {c} is {:?} in CGAL's, {:?} in ours",
                a.cells[c], b.cells[c]
            ));
        }
        if a.neighbors != b.neighbors {
            return Err("the neighbour arrays differ".to_owned());
        }
        let off: Vec<usize> = (0..a.num_cells())
            .filter(|&c| a.sq_circumradius[c].to_bits() != b.sq_circumradius[c].to_bits())
            .collect();
        if let Some(&c) = off.first() {
            return Err(format!(
                "{} of {} squared radii differ; first: cell {c} {:?}, {:e} vs {:e}",
                off.len(),
                a.num_cells(),
                a.cells[c],
                a.sq_circumradius[c],
                b.sq_circumradius[c]
            ));
        }
        Ok(())
    }

    /// Runs every case; the failures must be exactly `EXPECTED_FAILURES`.
    fn run_cases(cases: Vec<(String, Vec<DVec3>)>) {
        let mut failures = Vec::new();
        for (name, points) in &cases {
            match compare(name, points) {
                Ok((n, exact)) => eprintln!(
                    "{name}: {} points, {n} identical tets and squared radii ({exact} exact)",
                    points.len()
                ),
                Err(e) => {
                    eprintln!("MISMATCH {e}");
                    failures.push(name.clone());
                }
            }
        }
        let unexpected: Vec<&String> = failures
            .iter()
            .filter(|f| !EXPECTED_FAILURES.contains(&f.as_str()))
            .collect();
        assert!(unexpected.is_empty(), "mismatches: {unexpected:?}");
    }

    #[test]
    fn random_clouds() {
        let mut cases = Vec::new();
        for (seed, n) in [(1, 10), (2, 100), (3, 1_000), (4, 20_000), (5, 100_000)] {
            cases.push((format!("uniform seed {seed}"), uniform(seed, n, 10.0)));
        }
        for seed in [11, 12] {
            cases.push((format!("clustered seed {seed}"), clustered(seed, 30_000)));
        }
        run_cases(cases);
    }

    #[test]
    fn degenerate_sets() {
        let mut cases = vec![
            ("cube".to_owned(), lattice(2, 2, 2, 1.0)),
            ("lattice 12^3".to_owned(), lattice(12, 12, 12, 1.0)),
            (
                "lattice 20x7x3, step 0.1".to_owned(),
                lattice(20, 7, 3, 0.1),
            ),
            ("lattice 30x30x2".to_owned(), lattice(30, 30, 2, 1.0)),
            ("stem rings".to_owned(), stem_rings(40)),
        ];
        for r2 in [3, 50, 425, 2525] {
            cases.push((format!("integer sphere r2 = {r2}"), integer_sphere(r2)));
        }
        // Several concentric integer spheres together.
        let nested: Vec<DVec3> = [50, 425, 2525]
            .iter()
            .flat_map(|&r2| integer_sphere(r2))
            .collect();
        cases.push(("nested integer spheres".to_owned(), nested));
        // A lattice with random points mixed in.
        let mut mixed = lattice(8, 8, 8, 1.0);
        mixed.extend(uniform(9, 300, 7.0));
        cases.push(("lattice plus random".to_owned(), mixed));
        // A decimal grid on a tilted plane (on it only up to rounding) and a few points off it:
        // many nearly flat cells, whose radii take the exact path in both backends.
        let mut rng = SplitMix64(13);
        let mut plane: Vec<DVec3> = (0..3_000)
            .map(|_| {
                let (x, y) = (rng.below(500) as f64 * 0.002, rng.below(500) as f64 * 0.002);
                DVec3::new(x, y, 0.3 * x + 0.7 * y + 0.1)
            })
            .collect();
        plane.extend(uniform(14, 50, 1.0));
        cases.push(("decimal plane".to_owned(), plane));
        run_cases(cases);
    }

    #[test]
    fn duplicates_and_georeferenced_offsets() {
        let mut rng = SplitMix64(77);
        let base = uniform(21, 3_000, 10.0);
        // Every point 1 to 4 times, shuffled.
        let mut dup: Vec<DVec3> = base
            .iter()
            .flat_map(|&p| std::iter::repeat_n(p, 1 + rng.below(4) as usize))
            .collect();
        for i in (1..dup.len()).rev() {
            dup.swap(i, rng.below(i as u64 + 1) as usize);
        }
        let mut lattice_dup = lattice(6, 6, 6, 0.5);
        lattice_dup.extend(lattice(6, 6, 6, 0.5).iter().rev());
        let offset = DVec3::new(5e5, 5e6, 0.0);
        let geo: Vec<DVec3> = uniform(31, 20_000, 30.0)
            .iter()
            .map(|&p| p + offset)
            .collect();
        let geo_lattice: Vec<DVec3> = lattice(10, 10, 10, 0.25)
            .iter()
            .map(|&p| p + offset)
            .collect();
        let geo_rings: Vec<DVec3> = stem_rings(20).iter().map(|&p| p * 0.01 + offset).collect();
        run_cases(vec![
            ("duplicates".to_owned(), dup),
            ("lattice twice".to_owned(), lattice_dup),
            ("georeferenced uniform".to_owned(), geo),
            ("georeferenced lattice".to_owned(), geo_lattice),
            ("georeferenced rings".to_owned(), geo_rings),
        ]);
    }

    /// Seeded loop: 4 to 30 points on small integer grids, full of coplanar and cospherical
    /// subsets; both backends must agree, including on which inputs are degenerate.
    #[test]
    fn small_degenerate_sets() {
        let mut rng = SplitMix64(4242);
        let mut compared = 0;
        let mut failures = Vec::new();
        for case in 0..3_000 {
            let side = 2 + rng.below(4);
            let n = 4 + rng.below(27) as usize;
            let points: Vec<DVec3> = (0..n)
                .map(|_| {
                    DVec3::new(
                        rng.below(side) as f64,
                        rng.below(side) as f64,
                        rng.below(side + 1) as f64,
                    )
                })
                .collect();
            let (c, r) = (
                CgalTriangulator.triangulate(&points),
                RustTriangulator.triangulate(&points),
            );
            match (&c, &r) {
                (Ok(_), Ok(_)) => {
                    if let Err(e) = compare(&format!("case {case}"), &points) {
                        failures.push(format!("{e}: {points:?}"));
                    }
                    compared += 1;
                }
                (Err(a), Err(b)) if a.to_string() == b.to_string() => {}
                _ => failures.push(format!("case {case}: {c:?} vs {r:?}")),
            }
        }
        assert!(failures.is_empty(), "{failures:#?}");
        assert!(compared > 2_000, "{compared}");
    }

    fn real_scan(name: &str) {
        let Some(path) = common::data::scan(name) else {
            return;
        };
        let cloud = crownshape::points::read_points(&path).unwrap();
        run_cases(vec![(name.to_owned(), cloud.points)]);
    }

    #[test]
    fn real_scans() {
        for name in common::data::single_tree_scans() {
            real_scan(name);
        }
    }

    /// The real goal: the same crown from both backends on every shared scan (exact search,
    /// default criterion): equal alpha, interior flags and faces. Also prints how many cells take
    /// the exact radius path. The 1.5M-point forest plot is left out (its tetrahedra and radii
    /// are checked by `forest_plot`; two prepares and searches of it cost more than a minute).
    #[test]
    fn real_scans_give_the_same_crown() {
        let Some(dir) = common::data::data_dir() else {
            return;
        };
        for name in common::data::single_tree_scans() {
            let cloud = crownshape::points::read_points(&dir.join(name)).unwrap();
            same_crown(name, &cloud.points);
        }
    }

    fn same_crown(name: &str, points: &[DVec3]) {
        let crown = |backend| {
            let prepared =
                prepare(points, backend).unwrap_or_else(|e| panic!("{name}: {backend}: {e}"));
            let crown = prepared
                .crown(Search::Exact, Criterion::default(), &mut |_| {})
                .unwrap_or_else(|e| panic!("{name}: {backend}: {e}"));
            (prepared, crown)
        };
        let (pc, cc) = crown(Backend::Cgal);
        let (pr, cr) = crown(Backend::Rust);
        assert_eq!(
            cc.found.alpha.to_bits(),
            cr.found.alpha.to_bits(),
            "{name}: alpha {} (cgal) vs {} (rust)",
            cc.found.alpha,
            cr.found.alpha
        );
        assert!(
            cc.found.interior == cr.found.interior,
            "{name}: the interior flags differ"
        );
        assert_eq!(
            cc.vertex_points, cr.vertex_points,
            "{name}: boundary points"
        );
        assert!(cc.faces == cr.faces, "{name}: the faces differ");
        let t = &pr.triangulation;
        let p = &pr.recentred.points;
        let cell = |c: &[u32; 4]| c.map(|v| t.position(p, v));
        let flat = t.cells.iter().filter(|c| is_nearly_flat(cell(c))).count();
        let non_finite = t
            .cells
            .iter()
            .filter(|c| !is_nearly_flat(cell(c)) && !kernel_squared_radius(cell(c)).is_finite())
            .count();
        let differ = t
            .cells
            .iter()
            .zip(&t.sq_circumradius)
            .filter(|(c, &r)| kernel_squared_radius(cell(c)).to_bits() != r.to_bits())
            .count();
        assert!(
            differ <= flat + non_finite,
            "{name}: {differ} radii off the rule"
        );
        assert_eq!(
            pc.triangulation.sq_circumradius.len(),
            t.sq_circumradius.len()
        );
        eprintln!(
            "{name}: alpha {} with {} faces from both backends; {} cells, {flat} nearly flat \
             and {non_finite} more with a non-finite double radius take the exact path; {differ} \
             radii differ from the double formula",
            cc.found.alpha,
            cc.faces.len(),
            t.num_cells()
        );
    }

    #[test]
    fn forest_plot() {
        real_scan("treeiso_lpine_plot.laz");
    }
}
