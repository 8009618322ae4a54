#!/usr/bin/env bash
# Fresh machine to demo output: installs dependencies, builds, runs the default demo scene into out/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
./build/swirl run assets/scenes/propeller.json --out out/propeller --summary out/propeller/summary.json "$@"
echo "demo: frames (particles, VDB surfaces, previews, bodies.csv) and summary in out/propeller/"
