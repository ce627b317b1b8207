#!/usr/bin/env bash
# forest() in R against `crownshape forest` on a tiling (docs/BENCHMARKS.md, "The R package"):
# whole processes, alternated, ROUNDS rounds (default 3), 2 threads. Each round runs the command
# line (meshes, journal and tables into a folder), forest() writing every mesh into a folder as
# well, and forest() keeping the table only. Peak RSS by /usr/bin/time.
#
#   r/benches/forest_tiling.sh TILES_DIR [ROUNDS]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
tiles="$1"
rounds="${2:-3}"
bin="${CROWNSHAPE_BIN:-$root/target/release/crownshape}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
for k in $(seq "$rounds"); do
  rm -rf "$out"/*
  /usr/bin/time -f "cli %e s %M KB" "$bin" forest "$tiles"/*.laz -o "$out/cli" -q --threads 2 || [ $? -eq 4 ]
  /usr/bin/time -f "r_meshes %e s %M KB" Rscript -e "invisible(crownshape::forest(Sys.glob('$tiles/*.laz'), threads = 2L, meshes = '$out/r'))"
  /usr/bin/time -f "r_table %e s %M KB" Rscript -e "invisible(crownshape::forest(Sys.glob('$tiles/*.laz'), threads = 2L))"
done
