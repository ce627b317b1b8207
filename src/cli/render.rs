//! `crownshape render`: meshes (and a cloud's points) into a PNG.

use std::process::ExitCode;

use anyhow::{bail, Result};

use crownshape::appearance::Colouring;
use crownshape::output::{check_target, read_mesh};
use crownshape::render::{render, Picture, RenderOptions};

use super::args::RenderArgs;
use super::{exit, refuse_input, UsageError};

/// Pixels a view is wide and tall by default (the legend strip comes under them).
const VIEW_SIDE: u32 = 640;

pub fn run(a: RenderArgs) -> Result<ExitCode> {
    if !a
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        bail!(UsageError(format!(
            "{}: the picture is written as .png",
            a.output.display()
        )));
    }
    for input in a.meshes.iter().chain(&a.points) {
        refuse_input(input, &a.output, "picture")?;
    }
    check_target(&a.output)?;
    let meshes = a
        .meshes
        .iter()
        .map(|p| read_mesh(p))
        .collect::<Result<Vec<_>, _>>()?;
    let cloud = a.points.as_ref().map(crownshape::read_points).transpose()?;
    let any_alpha = meshes.iter().any(|m| m.face_alpha.is_some());
    let colour = a.colour.unwrap_or(Colouring::default_for(any_alpha));
    if colour == Colouring::Alpha && !any_alpha && !a.quiet {
        eprintln!(
            "crownshape: no mesh carries per-face alphas (the local method's): drawn in one colour"
        );
    }
    let views = a.view.0.len() as u32 * if a.apart { a.meshes.len() as u32 } else { 1 };
    let (width, height) = a.size.unwrap_or((
        views * VIEW_SIDE + 2 * (views - 1),
        VIEW_SIDE + crownshape::render::LEGEND,
    ));
    let opts = RenderOptions {
        views: a.view.0.clone(),
        width,
        height,
        colour,
        supersample: a.supersample,
        apart: a.apart,
        names: a
            .meshes
            .iter()
            .map(|p| {
                p.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            })
            .collect(),
    };
    let refs: Vec<_> = meshes.iter().collect();
    let picture = render(&refs, cloud.as_ref().map(|c| &c.points[..]), &opts)
        .map_err(|e| UsageError(e.to_string()))?;
    picture.image.write_png(&a.output)?;
    if !a.quiet {
        summary(&a, &picture);
    }
    Ok(exit::code(exit::SUCCESS))
}

fn summary(a: &RenderArgs, picture: &Picture) {
    if picture.back_share > Picture::BACK_FACE_WARNING {
        eprintln!(
            "crownshape: warning: back faces show on {:.2}% of the covered pixels: is a mesh \
             open or inside out?",
            100.0 * picture.back_share
        );
    }
    let colours = picture
        .colour_range
        .map(|(lo, hi)| format!("; colours from {lo:.4} to {hi:.4} m"))
        .unwrap_or_default();
    eprintln!(
        "crownshape: wrote {} ({} x {} px, {} view(s), {:.4} m a pixel{colours})",
        a.output.display(),
        picture.image.width,
        picture.image.height,
        picture.panels.len(),
        picture.panels[0].metres_per_pixel,
    );
}
