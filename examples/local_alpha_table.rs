//! The local method measured per scan: `cargo run --release --example local_alpha_table -- FILES...`
//! prints, per scan, the global exact crown, the local crown at the default rule (or at the rules
//! given in `CROWNSHAPE_ALPHA0`, e.g. `spacing:4,quantile:0.5,given:0.1`), and CGAL's own
//! `find_optimal_alpha(1)` solid, as a markdown table.

use std::time::Instant;

use crownshape::alpha_search::{self, local, Alpha0, Criterion, LocalOptions};
use crownshape::pipeline::prepare;
use crownshape::points::read_points;
use crownshape::triangulation::{alpha_shape_optimal_solid, Backend};

fn rules() -> Vec<Alpha0> {
    let Ok(spec) = std::env::var("CROWNSHAPE_ALPHA0") else {
        return vec![Alpha0::DEFAULT];
    };
    spec.split(',')
        .map(|r| {
            let (kind, v) = r.split_once(':').expect("rule:value");
            let v: f64 = v.parse().expect("a number");
            match kind {
                "spacing" => Alpha0::SpacingMultiple(v),
                "quantile" => Alpha0::Quantile(v),
                "given" => Alpha0::Given(v),
                "coverage" => Alpha0::Coverage(v),
                "auto" => Alpha0::Auto {
                    spacing_multiple: v,
                    coverage: 0.9999,
                },
                _ => panic!("unknown rule {kind}"),
            }
        })
        .collect()
}

fn main() -> anyhow::Result<()> {
    let shrink = std::env::var("CROWNSHAPE_NO_SHRINK").is_err();
    println!("| scan | global alpha | global volume | global faces | CGAL optimal volume | rule | alpha0 | start | added | removed | cavity | local volume | faces | components | genus | valid | ratio to CGAL | repair s | triangulation s |");
    println!("|---|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|");
    for f in std::env::args().skip(1) {
        let cloud = read_points(std::path::Path::new(&f))?;
        let prepared = prepare(&cloud.points, Backend::Cgal)?;
        let (t, k, r) = (&prepared.triangulation, &prepared.complex, &prepared.radii);
        let global = alpha_search::exact(
            t,
            k,
            r,
            prepared.interval,
            Criterion::default(),
            &mut |_| {},
        )
        .ok();
        let (ga, gv, gf) = match global {
            Some(g) => {
                let c = prepared.extract(g);
                (c.found.alpha, c.volume, c.faces.len())
            }
            None => (f64::NAN, f64::NAN, 0),
        };
        let cgal = if std::env::var("CROWNSHAPE_NO_ORACLE").is_ok() {
            crownshape::triangulation::OptimalSolid {
                sq_alpha: f64::NAN,
                interior_cells: 0,
                volume: f64::NAN,
            }
        } else {
            alpha_shape_optimal_solid(&prepared.recentred.points)?
        };
        let name = std::path::Path::new(&f)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .to_string();
        for rule in rules() {
            // The fastest of three runs: the machine may be shared.
            let mut repair_s = f64::INFINITY;
            let mut found = None;
            for _ in 0..3 {
                let start = Instant::now();
                let f = local(
                    t,
                    k,
                    r,
                    &prepared.recentred.points,
                    LocalOptions {
                        alpha0: rule,
                        shrink,
                        lookahead: std::env::var("TRIES")
                            .ok()
                            .and_then(|s| s.parse().ok())
                            .unwrap_or(1),
                        ..LocalOptions::default()
                    },
                );
                let _ = start;
                if std::env::var("LOCAL_SPLIT").is_ok() {
                    eprintln!(
                        "start {:.4} repair {:.4} check {:.4}",
                        f.start_s, f.repair_s, f.check_s
                    );
                }
                repair_s = repair_s.min(f.repair_s);
                found = Some(f);
            }
            let found = found.unwrap();
            let volume =
                crownshape::boundary::volume(t, &prepared.recentred.points, &found.interior);
            let rep = &found.report;
            println!(
                "| {name} | {ga:.4} | {gv:.2} | {gf} | {:.2} ({:.4}) | {rule:?} | {:.4} | {} | {} | {} | {} | {volume:.2} | {} | {} | {} | {} | {:.3} | {repair_s:.3} | {:.3} |",
                cgal.volume, cgal.sq_alpha.sqrt(), found.alpha0, found.start_cells, found.added, found.removed, found.cavity_cells,
                rep.faces, rep.components, rep.genus.map_or("-".into(), |g| g.to_string()), found.valid(),
                volume / cgal.volume, prepared.triangulate_s
            );
        }
    }
    Ok(())
}
