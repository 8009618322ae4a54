#!/usr/bin/env bash
# Fresh machine to test results: installs dependencies, builds, runs the default test suite (ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
cd build
ctest --output-on-failure -j "$(nproc)" -LE validation "$@"
