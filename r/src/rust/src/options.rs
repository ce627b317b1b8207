//! The R functions' options (one list, made by `R/options.R`'s `crown_options()`) as the
//! library's `Params`, with the command line's rules: an option of the other method is refused,
//! `max_memory` is the memory available now unless given (0: no limit).

use std::collections::HashMap;

use crownshape::limits::{available_memory, parse_size};
use crownshape::{Backend, CrownBase, MeshFormat, MethodOptions, Outliers, Params, Selection};
use extendr_api::prelude::*;

use crate::convert::Failure;

type Options<'a> = HashMap<&'a str, Robj>;

fn get<'a>(options: &'a Options, name: &str) -> Option<&'a Robj> {
    options.get(name).filter(|v| !v.is_null())
}

/// One number, or NULL.
fn number(options: &Options, name: &str) -> Result<Option<f64>, Failure> {
    let Some(v) = get(options, name) else {
        return Ok(None);
    };
    match (
        v.len(),
        v.as_real().or_else(|| v.as_integer().map(f64::from)),
    ) {
        (1, Some(x)) if !x.is_nan() => Ok(Some(x)),
        _ => Err(Failure::input(format!("{name} must be one number or NULL"))),
    }
}

/// One string, or NULL.
fn string<'a>(options: &'a Options, name: &str) -> Result<Option<&'a str>, Failure> {
    let Some(v) = get(options, name) else {
        return Ok(None);
    };
    match (v.len(), v.as_str()) {
        (1, Some(s)) => Ok(Some(s)),
        _ => Err(Failure::input(format!("{name} must be one string or NULL"))),
    }
}

/// Whether `value` is the second of the two `names` (false for the first).
fn one_of(what: &str, value: Option<&str>, names: [&str; 2]) -> Result<bool, Failure> {
    let value = value.unwrap_or(names[0]);
    match names.iter().position(|&n| n == value) {
        Some(k) => Ok(k == 1),
        None => Err(Failure::input(format!(
            "{what} must be \"{}\" or \"{}\", not \"{value}\"",
            names[0], names[1]
        ))),
    }
}

fn backend(name: Option<&str>, forest: bool) -> Result<Backend, Failure> {
    let Some(name) = name else {
        return Ok(if forest {
            Backend::Auto
        } else {
            Backend::default()
        });
    };
    let backend = name
        .parse::<Backend>()
        .map_err(|e| Failure::input(e.to_string()))?;
    if Backend::available().contains(&backend) {
        Ok(backend)
    } else {
        Err(Failure::input(format!(
            "backend = \"{backend}\" is not in this build of crownshape; use \"rust\", which \
             returns the same tetrahedra, or \"auto\""
        )))
    }
}

fn crown_base(options: &Options) -> Result<CrownBase, Failure> {
    let Some(v) = get(options, "crown_base") else {
        return Ok(CrownBase::None);
    };
    if let Some(s) = v.as_str() {
        return s
            .parse::<CrownBase>()
            .map_err(|e| Failure::input(format!("crown_base: {e}")));
    }
    match number(options, "crown_base") {
        Ok(Some(h)) => Ok(CrownBase::Height(h)),
        _ => Err(Failure::input(
            "crown_base must be \"auto\", \"none\", a height in metres or NULL".to_string(),
        )),
    }
}

/// A count or size option: a non-negative whole number, or for `max_memory` also a size such
/// as "16G".
fn size(options: &Options, name: &str) -> Result<Option<u64>, Failure> {
    if let Some(v) = get(options, name) {
        if let Some(s) = v.as_str() {
            return parse_size(s)
                .map(Some)
                .map_err(|e| Failure::input(format!("{name}: {e}")));
        }
    }
    match number(options, name)? {
        None => Ok(None),
        Some(x) if x >= 0.0 && x.fract() == 0.0 && x < 1.8e19 => Ok(Some(x as u64)),
        Some(x) => Err(Failure::input(format!(
            "{name} must be a non-negative whole number, not {x}"
        ))),
    }
}

/// The options as the library's parameters; `forest`: the forest's defaults (the `auto`
/// backend).
pub fn params(options: &List, forest: bool) -> Result<Params, Failure> {
    let options =
        Options::try_from(options).map_err(|e| Failure::input(format!("the options: {e}")))?;
    let local = one_of("method", string(&options, "method")?, ["global", "local"])?;
    let bisect = one_of("search", string(&options, "search")?, ["exact", "bisect"])?;
    let method = MethodOptions {
        local,
        alpha: number(&options, "alpha")?,
        bisect,
        alpha0: number(&options, "alpha0")?,
        compare_global: true,
        ..MethodOptions::default()
    }
    .method()
    .map_err(|e| Failure::input(format!("{} applies to method = \"{}\"", e.option, e.method)))?;
    let threads = size(&options, "threads")?.unwrap_or(0);
    let mut params = Params {
        backend: backend(string(&options, "backend")?, forest)?,
        method,
        threads: usize::try_from(threads).unwrap_or(usize::MAX),
        report: true,
        metrics: true,
        selection: Selection {
            outliers: get(&options, "outliers")
                .and_then(Robj::as_bool)
                .unwrap_or(false)
                .then(Outliers::default),
            crown_base: crown_base(&options)?,
            ..Selection::default()
        },
        ..Params::default()
    };
    if let Some(n) = size(&options, "max_points")? {
        params.limits.max_points = (n > 0).then_some(n);
    }
    (params.limits.max_memory, params.limits.memory_is_default) =
        match size(&options, "max_memory")? {
            Some(0) => (None, false),
            Some(m) => (Some(m), false),
            None => (available_memory(), true),
        };
    params
        .validate()
        .map_err(|e| Failure::input(e.to_string()))?;
    Ok(params)
}

/// The forest's `mesh_format`: "ply" (the default), "obj" or "off".
pub fn mesh_format(options: &List) -> Result<MeshFormat, Failure> {
    let options =
        Options::try_from(options).map_err(|e| Failure::input(format!("the options: {e}")))?;
    match string(&options, "mesh_format")?.unwrap_or("ply") {
        "ply" => Ok(MeshFormat::Ply),
        "obj" => Ok(MeshFormat::Obj),
        "off" => Ok(MeshFormat::Off),
        other => Err(Failure::input(format!(
            "mesh_format must be \"ply\", \"obj\" or \"off\", not \"{other}\""
        ))),
    }
}
