#!/usr/bin/env bash
# Install what crownshape needs to build, when it is missing (Debian/Ubuntu, as root or via sudo):
# CGAL's headers, GMP, MPFR, TBB, pkg-config and a C++ compiler. Sourced by scripts/crownshape and
# scripts/test.
set -euo pipefail
export PATH="$HOME/.cargo/bin:$PATH"
crownshape_packages=(libcgal-dev libgmp-dev libmpfr-dev libtbb-dev pkg-config g++)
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
