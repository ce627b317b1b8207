#!/bin/bash
# The forest at scale (docs/BENCHMARKS.md): a 10x10 tiling of the lidR plot as 100 LAZ tiles and
# as 20,500 per-tree files, against CGAL's sequential triangulation of all its points at once
# (both the backend's `triangulate_s`, with the export, and CGAL's bare insertion, `bare_delaunay_s`).
# Prints one line per run: case, threads, wall seconds, peak resident KB. RUNS (default 3) runs
# of each, alternated. With BASE=/path/to/an/older/crownshape, every forest case also runs that
# binary (its lines marked "base"), the two in turn and in swapped order every other round.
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
  builds=("$bin")
  if [ -n "${BASE:-}" ]; then
    if [ $((i % 2)) = 1 ]; then builds=("$BASE" "$bin"); else builds=("$bin" "$BASE"); fi
  fi
  for t in 1 2; do
    for b in "${builds[@]}"; do
      name=tiles; [ "$b" = "$bin" ] || name="tiles base"
      measure "$name" "$t" "$b" forest "$work"/tiles/*.laz -o "$work/out" -q --threads "$t" || true
    done
  done
  for t in 1 2; do
    for b in "${builds[@]}"; do
      name=files; [ "$b" = "$bin" ] || name="files base"
      measure "$name" "$t" "$b" forest "$work"/files/*.xyz -o "$work/out" -q --threads "$t" || true
    done
  done
  measure triangulate 1 "$bin" triangulate "$work/merged/merged.laz" -q --threads 1
  echo "triangulate_s $(grep triangulate_s "$work/stdout" | cut -d' ' -f2) read_s $(grep read_s "$work/stdout" | cut -d' ' -f2)"
  # The issue's denominator: CGAL's bare Delaunay_triangulation_3 insertion of every point on one
  # thread, no export (triangulate_s above also times the canonical export and the radii).
  measure "bare delaunay" 1 "$bin" bench "$work/merged/merged.laz" --only delaunay --threads 1 --runs 1
  echo "bare_delaunay_s $(grep -F 'CGAL Delaunay_triangulation_3' "$work/stdout" | cut -d'|' -f7 | tr -d ' ')"
done
