#!/usr/bin/env bash
# Install what crownshape needs to build, when it is missing (Debian/Ubuntu, as root or via sudo):
# CGAL's headers, GMP, MPFR, TBB, pkg-config and a C++ compiler; with CROWNSHAPE_DEPS_R=1 also what
# the R package (r/) builds and tests with: R, sf, data.table, testthat, rgl, jsonlite. Sourced by
# scripts/crownshape, scripts/test and scripts/test_r; run it to install them
# (`CROWNSHAPE_DEPS_R=1 bash scripts/deps.sh` before `R CMD INSTALL r`).
set -euo pipefail
export PATH="$HOME/.cargo/bin:$PATH"
crownshape_packages=(libcgal-dev libgmp-dev libmpfr-dev libtbb-dev pkg-config g++)
if [ "${CROWNSHAPE_DEPS_R:-}" = 1 ]; then
  crownshape_packages+=(r-base-dev r-cran-sf r-cran-data.table r-cran-testthat r-cran-rgl r-cran-jsonlite)
fi
crownshape_missing=()
for p in "${crownshape_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || crownshape_missing+=("$p")
done
if [ "${#crownshape_missing[@]}" -gt 0 ]; then
  echo "crownshape: installing ${crownshape_missing[*]}" >&2
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${crownshape_missing[@]}" >&2
fi
command -v cargo >/dev/null || { echo "crownshape: cargo not found; install Rust (https://rustup.rs)" >&2; exit 3; }
