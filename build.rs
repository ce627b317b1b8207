//! Builds the CGAL backend (feature `cgal`, on by default): the cxx bridge in
//! `src/triangulation/cgal.rs` and the one C++ file that includes CGAL, `cpp/crownshape.cpp`.
//!
//! CGAL is header-only and ships no pkg-config file, so its headers are found by looking for
//! `CGAL/Delaunay_triangulation_3.h` (in `CGAL_INCLUDE_DIR` if set, else the usual system prefixes);
//! GMP and MPFR, which its exact predicates use, and TBB (oneTBB), which its parallel triangulation
//! uses, are found through pkg-config. When something is missing the build stops with a message
//! saying what to install.

use std::env;
use std::path::{Path, PathBuf};
use std::process::exit;

const BRIDGE: &str = "src/triangulation/cgal.rs";
const PROBE_HEADER: &str = "CGAL/Delaunay_triangulation_3.h";
/// Prefixes the C++ compiler searches anyway: never passed as `-I`, which would reorder them.
const SYSTEM_PREFIXES: [&str; 2] = ["/usr/include", "/usr/local/include"];

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=cpp");
    println!("cargo:rerun-if-changed={BRIDGE}");
    println!("cargo:rerun-if-env-changed=CGAL_INCLUDE_DIR");

    if env::var_os("CARGO_FEATURE_CGAL").is_none() {
        return;
    }

    let cgal_include = find_cgal().unwrap_or_else(|message| fail(&message));
    let gmp = probe("gmp", "libgmp-dev");
    let mpfr = probe("mpfr", "libmpfr-dev");
    let tbb = probe("tbb", "libtbb-dev");
    // CGAL's concurrent containers allocate with TBB's scalable allocator, which tbb.pc omits.
    println!("cargo:rustc-link-lib=tbbmalloc");

    let mut build = cxx_build::bridge(BRIDGE);
    build
        .file("cpp/crownshape.cpp")
        .std("c++17")
        // CGAL's interval arithmetic (the filter of its exact predicates) switches the rounding mode.
        .flag_if_supported("-frounding-math")
        // Always optimise: CGAL at -O0 is many times slower, and debug builds run the tests.
        .opt_level(2)
        .define("NDEBUG", None)
        // Debug info for CGAL's templates doubles the compile time and is rarely useful.
        .debug(false)
        // CGAL and Boost headers are noisy under -Wall -Wextra.
        .warnings(false)
        .flag_if_supported("-Wno-deprecated-declarations")
        // TLS descriptors: CGAL's insertion uses a function-local thread_local (the small-hole
        // map) on every point. Inside a shared object (the Python extension), where its TLS
        // block is allocated dynamically, each use then costs a call of __tls_get_addr through
        // the PLT (about 3% of a reconstruction); a descriptor's resolver is cheaper. In an
        // executable the linker relaxes either form to a fixed offset.
        .flag_if_supported("-mtls-dialect=gnu2")
        // Compiles CGAL's Parallel_tag code paths (the parallel triangulation).
        .define("CGAL_LINKED_WITH_TBB", None);
    if let Some(dir) = cgal_include {
        build.include(dir);
    }
    for lib in [&gmp, &mpfr, &tbb] {
        for dir in &lib.include_paths {
            if !is_system_prefix(dir) {
                build.include(dir);
            }
        }
    }
    build.compile("crownshape_cgal");
}

/// `Ok(Some(dir))`: CGAL is in `dir`, which must be passed as `-I`; `Ok(None)`: in a system prefix.
fn find_cgal() -> Result<Option<PathBuf>, String> {
    if let Some(dir) = env::var_os("CGAL_INCLUDE_DIR") {
        let dir = PathBuf::from(dir);
        return if dir.join(PROBE_HEADER).is_file() {
            Ok((!is_system_prefix(&dir)).then_some(dir))
        } else {
            Err(format!(
                "CGAL_INCLUDE_DIR is set to {} but {} is not there.\n\
                 Point CGAL_INCLUDE_DIR at the directory that contains CGAL/, or unset it.",
                dir.display(),
                dir.join(PROBE_HEADER).display()
            ))
        };
    }
    if SYSTEM_PREFIXES
        .iter()
        .any(|prefix| Path::new(prefix).join(PROBE_HEADER).is_file())
    {
        return Ok(None);
    }
    Err(format!(
        "CGAL's headers were not found: no {PROBE_HEADER} under {}.\n\
         The `cgal` feature (on by default) needs CGAL, GMP and MPFR. Either\n  \
         - install them: `apt-get install libcgal-dev` on Debian/Ubuntu (brings libgmp-dev and \
         libmpfr-dev),\n  \
         - or set CGAL_INCLUDE_DIR to the directory that contains CGAL/,\n  \
         - or build without the CGAL backend: `cargo build --no-default-features`.",
        SYSTEM_PREFIXES.join(" or ")
    ))
}

fn probe(name: &str, debian_package: &str) -> pkg_config::Library {
    pkg_config::Config::new().probe(name).unwrap_or_else(|err| {
        fail(&format!(
            "{name} was not found through pkg-config ({err}).\n\
                 The `cgal` feature needs it: `apt-get install {debian_package}` on Debian/Ubuntu, \
                 or build without the CGAL backend: `cargo build --no-default-features`."
        ))
    })
}

fn is_system_prefix(dir: &Path) -> bool {
    SYSTEM_PREFIXES
        .iter()
        .any(|prefix| dir == Path::new(prefix))
}

fn fail(message: &str) -> ! {
    eprintln!("error: crownshape: {message}");
    println!(
        "cargo:warning=crownshape: {}",
        message.lines().next().unwrap_or(message)
    );
    exit(1);
}
