#!/bin/bash
# The forest at scale (docs/BENCHMARKS.md): a 10x10 tiling of the lidR plot as 100 LAZ tiles and
# as 20,500 per-tree files, against CGAL's sequential triangulation of all its points at once.
# Prints one line per run: case, threads, wall seconds, peak resident KB. RUNS (default 3) runs
# of each, alternated.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
data="${CROWNSHAPE_DATA:-$root/../shared/data}"
work="${TMPDIR:-/tmp}/crownshape-tiling"
runs="${RUNS:-3}"
bin="$root/target/release/crownshape"
cd "$root"
cargo build --release --quiet --bin crownshape --example tile_plot
plot="$data/lidr_mixedconifer_als_plot.laz"
for mode in tiles files merged; do
  [ -d "$work/$mode" ] || target/release/examples/tile_plot "$plot" "$work/$mode" 10 "$mode"
done
measure() { # name threads command...
  local name=$1 threads=$2; shift 2
  rm -rf "$work/out"
  /usr/bin/time -f "%e %M" -o "$work/time" "$@" > "$work/stdout"
  echo "$name threads$threads $(cat "$work/time")"
}
for i in $(seq "$runs"); do
  for t in 1 2; do
    measure tiles "$t" "$bin" forest "$work"/tiles/*.laz -o "$work/out" -q --threads "$t" || true
  done
  for t in 1 2; do
    measure files "$t" "$bin" forest "$work"/files/*.xyz -o "$work/out" -q --threads "$t" || true
  done
  measure triangulate 1 "$bin" triangulate "$work/merged/merged.laz" -q --threads 1
  echo "triangulate_s $(grep triangulate_s "$work/stdout" | cut -d' ' -f2) read_s $(grep read_s "$work/stdout" | cut -d' ' -f2)"
done
