#!/usr/bin/env bash
# Fresh machine to demo output: installs dependencies, builds, runs the default demo scene into out/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
./build/swirl run assets/scenes/dam_break_3d.json --out out/dam_break_3d --summary out/dam_break_3d/summary.json "$@"
echo "demo: frames and summary in out/dam_break_3d/"
