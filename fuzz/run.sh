#!/usr/bin/env bash
# Builds the fuzz targets once and runs the given ones (default: the four reader/pipeline
# targets) one after another for SECONDS each (default 600), niced, from the built binaries, so
# that editing the sources meanwhile does not change what runs. Logs go to $LOGS (default
# fuzz/logs/), one per target; libFuzzer's last lines there hold the executions and duration.
# Usage: fuzz/run.sh [target...]     env: SECONDS_PER_TARGET, LOGS, CARGO_TARGET_DIR
set -euo pipefail
cd "$(dirname "$0")"
seconds="${SECONDS_PER_TARGET:-600}"
logs="${LOGS:-logs}"
target_dir="${CARGO_TARGET_DIR:-target}"
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(read_text read_ply read_las pipeline)
RUSTC_BOOTSTRAP=1 cargo fuzz build -O --target-dir "$target_dir"
bin="$target_dir/$(rustc -vV | sed -n 's/^host: //p')/release"
mkdir -p "$logs"
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "artifacts/$t"
  echo "$t: $(date -u +%FT%TZ) start" >&2
  status=0
  nice -n 10 "$bin/$t" "corpus/$t" "seeds/$t" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -artifact_prefix="artifacts/$t/" -print_final_stats=1 \
    > "$logs/$t.log" 2>&1 || status=$?
  echo "$t: $(date -u +%FT%TZ) exit $status; $(grep -E '^Done' "$logs/$t.log" || echo 'stopped: see the log')" >&2
done
