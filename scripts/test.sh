#!/usr/bin/env bash
# Fresh machine to test results: installs dependencies, builds, runs the default test suite (ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
cd build
# The long runs are left out: labels validation (the cavity against Ghia) and stress_long (docs/testing.md).
ctest --output-on-failure -j "$(nproc)" -LE "validation|stress_long" "$@"
