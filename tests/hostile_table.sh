#!/usr/bin/env bash
# Regenerates the table of hostile cases in docs/HOSTILE.md: runs tests/hostile.rs with
# CROWNSHAPE_HOSTILE_TABLE set and puts the markdown it writes between the table markers.
# Usage: tests/hostile_table.sh   (uses $CARGO_TARGET_DIR like any cargo command)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
doc="$root/docs/HOSTILE.md"
table="$(mktemp)"
trap 'rm -f "$table" "$table.doc"' EXIT
cd "$root"
CROWNSHAPE_HOSTILE_TABLE="$table" cargo test --release --quiet --test hostile >&2
awk -v table="$table" '
  /<!-- hostile-table:begin -->/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
  /<!-- hostile-table:end -->/ { skip = 0 }
  !skip { print }
' "$doc" > "$table.doc"
mv "$table.doc" "$doc"
echo "updated $doc ($(grep -c '^| [0-9]' "$table") cases)" >&2
