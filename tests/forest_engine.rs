//! The forest engine ([`crownshape::forest::Run`]): a catalogue read a group of tiles at a time
//! under a small budget gives the same tables, byte for byte (seconds aside), as every point
//! pooled at once (the way every forest was read before the engine streamed), with trees cut by
//! tile borders and an id that comes back in a tile far away; the engine says it released trees
//! before the last tile; a tile that cannot be read stops the run before any tree is written;
//! a budget below the largest tree is refused naming both.
#![cfg(all(feature = "cgal", feature = "cli"))]

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crownshape::appearance::Look;
use crownshape::forest::table::{write_csv, write_geojson, Row};
use crownshape::forest::{gather, grow, Collect, Folder, ForestError, Reuse, Run, Summary, TreeId};
use crownshape::{Backend, DVec3, Limits, MeshFormat, Params};

use common::las::{write_plot, IdField};

/// Tiles of `TILE` metres on a side.
const TILE: f64 = 10.0;

/// A 4 x 4 catalogue of tiles: 36 trees (blobs of 80 to 200 points) on a 6 x 6 grid whose
/// spacing puts most of them across a tile border, 300 ground points under each, and a few points of
/// tree 1 again in the last tile (an id that comes back far away). Each point goes to the tile
/// its x and y fall in; tiles are written in a shuffled order of names.
fn catalogue(dir: &Path) -> Vec<PathBuf> {
    catalogue_with(
        dir,
        IdField::Extra {
            name: "treeID",
            kind: 10,
            no_data: None,
        },
    )
}

/// [`catalogue`] with the ids stored as `field`.
fn catalogue_with(dir: &Path, field: IdField) -> Vec<PathBuf> {
    fs::create_dir_all(dir).unwrap();
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut points = Vec::new();
    let mut ids = Vec::new();
    let mut classes = Vec::new();
    for i in 0..6 {
        for j in 0..6 {
            let centre = DVec3::new(3.0 + 6.5 * i as f64, 3.0 + 6.5 * j as f64, 10.0);
            let n = 80 + ((i * 7 + j * 13) % 121);
            for _ in 0..n {
                let d = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 4.0;
                points.push(centre + d);
                ids.push((1 + i * 6 + j) as f64);
                classes.push(5);
            }
            for _ in 0..300 {
                points.push(DVec3::new(centre.x + next(), centre.y + next(), 0.0));
                ids.push(f64::NAN);
                classes.push(2);
            }
        }
    }
    // Tree 1 (near the origin) again in the far corner's tile.
    for k in 0..6 {
        points.push(DVec3::new(
            36.0 + 0.3 * k as f64,
            37.0,
            12.0 + 0.2 * k as f64,
        ));
        ids.push(1.0);
        classes.push(5);
    }
    let mut paths = Vec::new();
    let names = [3, 0, 2, 1];
    for (ti, &a) in names.iter().enumerate() {
        for tj in 0..4 {
            let inside: Vec<usize> = (0..points.len())
                .filter(|&k| {
                    (points[k].x / TILE).floor() as usize == ti
                        && (points[k].y / TILE).floor() as usize == tj
                })
                .collect();
            let path = dir.join(format!("tile_{a}_{tj}.laz"));
            let p: Vec<DVec3> = inside.iter().map(|&k| points[k]).collect();
            let c: Vec<u8> = inside.iter().map(|&k| classes[k]).collect();
            let t: Vec<f64> = inside.iter().map(|&k| ids[k]).collect();
            write_plot(&path, &p, &c, &t, field);
            paths.push(path);
        }
    }
    paths
}

fn params(budget: Option<u64>) -> Params {
    Params {
        backend: Backend::Rust,
        limits: Limits {
            max_memory: budget,
            ..Limits::default()
        },
        ..Params::default()
    }
}

/// A table's text with every `seconds` value removed.
fn without_seconds(path: &Path) -> String {
    let text = fs::read_to_string(path).unwrap();
    if path.extension().is_some_and(|e| e == "csv") {
        return text
            .lines()
            .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string())
            .collect::<Vec<_>>()
            .join("\n");
    }
    let mut out = String::new();
    let mut rest = text.as_str();
    while let Some(at) = rest.find("\"seconds\":") {
        let (head, tail) = rest.split_at(at + 10);
        out.push_str(head);
        let end = tail.find([',', '}', '\n']).unwrap_or(tail.len());
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}

/// The engine into a folder: the run's tables, and what it did.
fn engine(
    inputs: &[PathBuf],
    out: &Path,
    budget: Option<u64>,
) -> Result<crownshape::forest::Grew, ForestError> {
    let run = Run::new(&params(budget));
    let catalogue = run.open(inputs, None)?;
    let summary = Summary::new(&run, &catalogue, inputs);
    let folder = Folder::prepare(out, MeshFormat::Ply, Look::default(), Reuse::Refuse).unwrap();
    let grew = run.grow(catalogue, &folder)?;
    folder.finish(&summary, run.alpha_column()).unwrap();
    Ok(grew)
}

#[test]
fn a_catalogue_read_a_group_at_a_time_gives_the_pooled_tables() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = catalogue(&dir.path().join("tiles"));
    let points: usize = inputs
        .iter()
        .map(|p| crownshape::read_points(p).map_or(0, |c| c.points.len()))
        .sum();

    // Before the engine: every point read and pooled at once, every tree grown, the rows sorted.
    let params = Run::new(&params(None)).params().clone();
    let forest = gather(&inputs, None).unwrap();
    assert_eq!(forest.trees.len(), 36);
    assert_eq!(
        forest.trees[0].points.len(),
        80 + 6,
        "tree 1 has its far points"
    );
    let rows: Vec<Row> = grow(forest, &params, |g| Row::of(&g));
    let before = dir.path().join("before");
    fs::create_dir_all(&before).unwrap();
    write_csv(&before.join("crowns.csv"), &rows, "alpha").unwrap();
    write_geojson(&before.join("crowns.geojson"), &rows, None).unwrap();
    assert!(
        rows.iter().filter(|r| r.is_ok()).count() >= 30,
        "most trees have a crown"
    );

    // Unlimited: one read.
    let whole = engine(&inputs, &dir.path().join("whole"), None).unwrap();
    assert_eq!(whole.streamed.batches, 1);
    assert_eq!(whole.streamed.released_early, 0);
    assert_eq!(whole.grown, 36);

    // A budget of about a third of the catalogue's points being read: several groups, trees
    // released before the last tile, and the trees across borders held until their last one.
    let budget = (points as u64 * 64) / 3;
    let streamed = engine(&inputs, &dir.path().join("streamed"), Some(budget)).unwrap();
    assert!(streamed.streamed.batches >= 3, "{streamed:?}");
    assert!(streamed.streamed.released_early > 0, "{streamed:?}");
    assert!(streamed.streamed.peak_held_points > 0, "{streamed:?}");
    assert_eq!(streamed.grown, 36);

    for table in ["crowns.csv", "crowns.geojson"] {
        let b = without_seconds(&before.join(table));
        assert_eq!(
            b,
            without_seconds(&dir.path().join("whole").join(table)),
            "{table}"
        );
        assert_eq!(
            b,
            without_seconds(&dir.path().join("streamed").join(table)),
            "{table}"
        );
    }
    let json = |d: &str| without_seconds(&dir.path().join(d).join("crowns.json"));
    assert_eq!(json("whole"), json("streamed"));
    for row in &rows {
        let id = TreeId {
            label: row.tree_id.clone(),
            number: None,
        };
        let file = format!("{}.ply", crownshape::forest::table::file_stem(&id));
        let a = fs::read(dir.path().join("whole/trees").join(&file)).ok();
        let b = fs::read(dir.path().join("streamed/trees").join(&file)).ok();
        assert_eq!(a.is_some(), row.is_ok(), "{file}");
        assert_eq!(a, b, "{file}");
    }

    // The tiles in another order (the engine reads them by name): the same tables.
    let mut reversed = inputs.clone();
    reversed.reverse();
    let other = dir.path().join("reversed");
    engine(&reversed, &other, Some(budget)).unwrap();
    assert_eq!(
        without_seconds(&other.join("crowns.csv")),
        without_seconds(&before.join("crowns.csv"))
    );

    // Rows collected in memory (the Python front end's sink): the same rows.
    let run = Run::new(&self::params(Some(budget)));
    let sink = Collect::new(None, "ply", false).unwrap();
    run.grow(run.open(&inputs, None).unwrap(), &sink).unwrap();
    let (collected, _) = sink.finish();
    let strip = |r: &Row| Row {
        seconds: 0.0,
        ..r.clone()
    };
    assert_eq!(
        collected.iter().map(strip).collect::<Vec<_>>(),
        rows.iter().map(strip).collect::<Vec<_>>()
    );
}

#[test]
fn a_budget_below_the_largest_tree_is_refused_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = catalogue(&dir.path().join("tiles"));
    let largest = gather(&inputs, None)
        .unwrap()
        .trees
        .iter()
        .map(|t| t.points.len())
        .max()
        .unwrap();
    // The largest tree's points at 32 + 600 bytes (pooled, growing with the Rust backend): a
    // budget one byte short of them is refused before any tree grows; one that holds them is
    // not.
    let needs = largest as u64 * 632;
    let e = engine(&inputs, &dir.path().join("out"), Some(needs - 1)).unwrap_err();
    let message = e.to_string();
    assert!(
        matches!(&e, ForestError::TreeOverBudget { points, .. } if *points == largest),
        "{message}"
    );
    assert!(
        message.starts_with("tree ")
            && message.contains(&format!("{largest} points"))
            && message.contains("above the memory budget of"),
        "{message}"
    );
    assert!(!dir.path().join("out/crowns.csv").exists());
    assert!(engine(&inputs, &dir.path().join("fits"), Some(needs * 8)).is_ok());
}

fn crownshape_forest(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_crownshape"))
        .arg("forest")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_tile_that_cannot_be_read_stops_the_run_before_any_tree_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let mut inputs = catalogue(&dir.path().join("tiles"));
    // A tile in the middle of the read order cut short.
    inputs.sort();
    let bad = inputs[7].clone();
    let bytes = fs::read(&bad).unwrap();
    fs::write(&bad, &bytes[..bytes.len() / 2]).unwrap();
    let out = dir.path().join("out");
    let mut args: Vec<&str> = inputs.iter().map(|p| p.to_str().unwrap()).collect();
    args.extend(["-o", out.to_str().unwrap(), "-q", "--max-memory", "300K"]);
    let o = crownshape_forest(&args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(bad.to_str().unwrap()), "{stderr}");
    let written: Vec<_> = fs::read_dir(out.join("trees"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "ply"))
        .collect();
    assert!(written.is_empty(), "{} trees written", written.len());
    assert!(!out.join("crowns.csv").exists());

    // And through the command line, the budget's refusal names the option.
    let small = dir.path().join("small");
    let o = crownshape_forest(&{
        let mut a: Vec<&str> = inputs[..7].iter().map(|p| p.to_str().unwrap()).collect();
        a.extend(["-o", small.to_str().unwrap(), "-q"]);
        a.extend(["--max-memory", "50K"]);
        a
    });
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("above the memory budget of 50.0 KiB") && stderr.contains("--max-memory"),
        "{stderr}"
    );
}

#[test]
fn the_lidr_plot_cut_into_tiles_streams_to_the_pooled_tables() {
    let Some(plot) = common::data::scan("lidr_mixedconifer_als_plot.laz") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let cloud = crownshape::read_points(&plot).unwrap();
    let ids = crownshape::points::ids::read_tree_ids(&plot, None).unwrap();
    let classes = cloud.classes.clone().unwrap();
    let lo = cloud.points.iter().fold(DVec3::MAX, |a, p| a.min(*p));
    let hi = cloud.points.iter().fold(DVec3::MIN, |a, p| a.max(*p));
    // 3 x 3 tiles over the plot: its trees cut by the tiles' borders.
    let mut inputs = Vec::new();
    for ti in 0..3 {
        for tj in 0..3 {
            let cell = |v: f64, lo: f64, hi: f64| (((v - lo) / (hi - lo) * 3.0) as usize).min(2);
            let inside: Vec<usize> = (0..cloud.points.len())
                .filter(|&k| {
                    let p = cloud.points[k];
                    cell(p.x, lo.x, hi.x) == ti && cell(p.y, lo.y, hi.y) == tj
                })
                .collect();
            let path = dir.path().join(format!("tile_{ti}_{tj}.laz"));
            let p: Vec<DVec3> = inside.iter().map(|&k| cloud.points[k]).collect();
            let c: Vec<u8> = inside.iter().map(|&k| classes[k]).collect();
            let t: Vec<f64> = inside.iter().map(|&k| ids.values[k]).collect();
            let field = IdField::Extra {
                name: "treeID",
                kind: 10,
                no_data: None,
            };
            write_plot(&path, &p, &c, &t, field);
            inputs.push(path);
        }
    }
    let params = Run::new(&params(None)).params().clone();
    let rows: Vec<Row> = grow(gather(&inputs, None).unwrap(), &params, |g| Row::of(&g));
    assert_eq!(rows.len(), 205);
    let before = dir.path().join("before");
    fs::create_dir_all(&before).unwrap();
    write_csv(&before.join("crowns.csv"), &rows, "alpha").unwrap();
    write_geojson(&before.join("crowns.geojson"), &rows, None).unwrap();
    let budget = cloud.points.len() as u64 * 64 / 4;
    let out = dir.path().join("streamed");
    let grew = engine(&inputs, &out, Some(budget)).unwrap();
    assert!(grew.streamed.batches >= 4, "{grew:?}");
    assert!(grew.streamed.released_early > 0, "{grew:?}");
    for table in ["crowns.csv", "crowns.geojson"] {
        assert_eq!(
            without_seconds(&before.join(table)),
            without_seconds(&out.join(table)),
            "{table}"
        );
    }
}

#[test]
fn ids_in_point_source_id_stream_as_they_pool() {
    // The index pass reads a LAZ tile's ids alone (the layer they are in); here the ids are in
    // point_source_id, not in extra bytes.
    let dir = tempfile::tempdir().unwrap();
    let inputs = catalogue_with(&dir.path().join("tiles"), IdField::PointSourceId);
    let run = Run::new(&params(None));
    let tree_id = Some("point_source_id");
    let forest = gather(&inputs, tree_id).unwrap();
    assert_eq!(forest.trees.len(), 36);
    let rows: Vec<Row> = grow(forest, run.params(), |g| Row::of(&g));
    let points: usize = inputs
        .iter()
        .map(|p| crownshape::read_points(p).map_or(0, |c| c.points.len()))
        .sum();
    let run = Run::new(&params(Some(points as u64 * 64 / 3)));
    let catalogue = run.open(&inputs, tree_id).unwrap();
    assert!(catalogue.batches >= 3);
    assert_eq!(catalogue.trees, 36);
    assert_eq!(catalogue.attribute, "point_source_id");
    let sink = Collect::new(None, "ply", false).unwrap();
    run.grow(catalogue, &sink).unwrap();
    let strip = |r: &Row| Row {
        seconds: 0.0,
        ..r.clone()
    };
    let (streamed, _) = sink.finish();
    assert_eq!(
        streamed.iter().map(strip).collect::<Vec<_>>(),
        rows.iter().map(strip).collect::<Vec<_>>()
    );
}
