//! `crownshape reconstruct --lod N`: levels of detail from one triangulation, into one glTF
//! (`MSFT_lod`) or one mesh file per level, the report listing every level.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;

use crownshape::output::{write_json, write_mesh, GltfScene, MeshFormat};
use crownshape::{reconstruct_lod, Cloud, Mesh, Params};

use super::super::progress::note;
use super::super::{exit, in_context};
use super::{check_validity, left_out, write_selection_outputs, Outputs};
use crate::cli::args::ReconstructArgs;

/// The files the levels go to: `mesh` itself for glTF, else one per level (`tree.lod0.ply`...).
pub(super) fn files(mesh: &Path, levels: usize) -> Vec<PathBuf> {
    match MeshFormat::from_path(mesh) {
        Ok(MeshFormat::Glb | MeshFormat::Gltf) => vec![mesh.to_path_buf()],
        _ => {
            let stem = mesh.file_stem().map(|s| s.to_string_lossy().into_owned());
            let ext = mesh.extension().map(|s| s.to_string_lossy().into_owned());
            (0..levels)
                .map(|k| {
                    mesh.with_file_name(format!(
                        "{}.lod{k}.{}",
                        stem.as_deref().unwrap_or("crown"),
                        ext.as_deref().unwrap_or("ply")
                    ))
                })
                .collect()
        }
    }
}

/// One level as the report lists it.
#[derive(Serialize)]
struct Level {
    level: usize,
    method: &'static str,
    alpha: f64,
    alpha0: Option<f64>,
    faces: usize,
    vertices: usize,
    volume: f64,
    area: f64,
    genus: Option<i64>,
    valid: bool,
    file: String,
}

pub(super) fn run(
    a: &ReconstructArgs,
    cloud: Cloud,
    params: &Params,
    levels: usize,
    outputs: &Outputs,
    total: Instant,
    read_s: f64,
) -> Result<ExitCode> {
    let input = &a.common.input;
    let crowns = reconstruct_lod(cloud, params, levels).map_err(|e| in_context(e, input))?;
    for crown in &crowns {
        check_validity(crown, input)?;
    }
    // Every face of the global crown is at its one alpha: said so, the levels colour alike.
    let meshes: Vec<Mesh> = crowns
        .iter()
        .map(|c| {
            let mut mesh = c.mesh().clone();
            if mesh.face_alpha.is_none() {
                mesh.face_alpha = Some(vec![c.alpha(); mesh.faces.len()]);
            }
            mesh
        })
        .collect();
    let start = Instant::now();
    let paths = files(&outputs.mesh, levels);
    if paths.len() == 1 {
        note(
            a.common.quiet,
            &format!("writing {levels} levels to {}", paths[0].display()),
        );
        let mut scene = GltfScene::new(outputs.options.look);
        let stem = outputs
            .mesh
            .file_stem()
            .map_or_else(|| "crown".to_owned(), |s| s.to_string_lossy().into_owned());
        let refs: Vec<&Mesh> = meshes.iter().collect();
        scene.add((), &stem, &refs);
        scene.write(&paths[0], !outputs.options.no_sync)?;
    } else {
        for (mesh, path) in meshes.iter().zip(&paths) {
            note(a.common.quiet, &format!("writing {}", path.display()));
            write_mesh(path, mesh, &outputs.options)?;
        }
    }
    let finest = &crowns[0];
    if let Some(p) = &outputs.boundary_points {
        finest.write_boundary_points(p, &outputs.options)?;
    }
    write_selection_outputs(finest, outputs, a.common.quiet)?;
    let table: Vec<Level> = crowns
        .iter()
        .enumerate()
        .map(|(k, c)| Level {
            level: k,
            method: c.method(),
            alpha: c.alpha(),
            alpha0: c.alpha0(),
            faces: c.mesh().faces.len(),
            vertices: c.mesh().vertices.len(),
            volume: c.volume(),
            area: c.area(),
            genus: c.genus(),
            valid: c.is_valid(),
            file: paths[k.min(paths.len() - 1)].display().to_string(),
        })
        .collect();
    let write_s = start.elapsed().as_secs_f64();
    let total_s = total.elapsed().as_secs_f64();
    if let Some(p) = &outputs.report {
        // The finest level's report, with every level listed.
        let mut report = finest.report();
        report.timings.read_s = read_s;
        report.timings.write_s = write_s;
        report.timings.total_s = total_s;
        let mut value = serde_json::to_value(&report)?;
        value["lod"] = serde_json::to_value(&table)?;
        write_json(p, &value, true)?;
    }
    if !a.common.quiet {
        eprintln!(
            "crownshape: {}: {} points{}, {levels} levels of detail, {total_s:.2} s -> {}",
            input.display(),
            finest.points(),
            left_out(finest),
            paths[0].display()
        );
        for l in &table {
            eprintln!(
                "crownshape: level {}: {} alpha{} {:.4}, {} faces, volume {:.4}",
                l.level,
                l.method,
                if l.alpha0.is_some() { "0" } else { "" },
                l.alpha0.unwrap_or(l.alpha),
                l.faces,
                l.volume
            );
        }
    }
    Ok(exit::code(exit::SUCCESS))
}
