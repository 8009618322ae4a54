#!/usr/bin/env bash
# Regenerates the parameter table in docs/scene_format.md from the registry (swirl params --markdown), between
# its marker lines. The unit test SceneFormatDoc.ParameterTableMatchesTheRegistry fails while the file is stale.
set -euo pipefail
cd "$(dirname "$0")/.."
swirl=${SWIRL:-build/swirl}
doc=docs/scene_format.md
table=$(mktemp)
trap 'rm -f "$table" "$doc.tmp"' EXIT
"$swirl" params --markdown >"$table"
awk -v table="$table" '
  /^<!-- params:begin/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
  /^<!-- params:end/   { skip = 0 }
  !skip { print }' "$doc" >"$doc.tmp"
mv "$doc.tmp" "$doc"
echo "updated $doc"
