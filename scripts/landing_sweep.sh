#!/usr/bin/env bash
# The stress suite's heavy landing from many starting points: tests/stress/heavy_body_drop_2d.json (a 10 ρ0 disc
# into a 0.4 m pool, r = 5 mm) dropped from a grid of points, each run through the landing (to 0.6 s) by the
# stress harness with its energy, leak, inside-body and guard checks. Whether a particle is caught in the film
# under the disc hangs on round-off, so one landing says little; this counts how many of many land well
# (docs/status.md, "Known limits": 310 of 310 on 2026-12-24, one failed before the compression limit).
#   scripts/landing_sweep.sh [BUILD_DIR] [EXTRA_SETS]   (EXTRA_SETS: ';'-separated path=value, as SWIRL_STRESS_SET)
# XS / YS (default 31 points 0.500–0.530 m, 10 points 0.62–0.80 m): the disc's starting x and y.
# Prints one line per landing (x, y, pass, the largest compression and energy gain, or the failure), then the count.
# Takes ~1.5 s per landing on the 2-core machine (~8 min for the default 310).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
extra=${2:-}
xs=${XS:-$(seq 0.500 0.001 0.530)}
ys=${YS:-$(seq 0.62 0.02 0.80)}
bin="$build/tests/swirl_stress_tests"
[ -x "$bin" ] || { echo "no $bin: build first (scripts/build.sh)" >&2; exit 2; }
log=$(mktemp)
trap 'rm -f "$log"' EXIT
total=0 passed=0
for x in $xs; do
    for y in $ys; do
        sets="rigid_bodies[0].position=[$x,$y]${extra:+;$extra}"
        SWIRL_STRESS_END=0.6 SWIRL_STRESS_SET="$sets" "$bin" \
            --gtest_filter='Cases/StressFull.StaysStable/heavy_body_drop_2d' >"$log" 2>&1 || true
        total=$((total + 1))
        if grep -q '^\[       OK \]' "$log"; then
            passed=$((passed + 1))
            echo "$x $y pass $(grep -o 'max particle compression [0-9.]* %' "$log" | head -1)" \
                 "$(grep -o 'max energy gain [-+0-9.]* %' "$log" | head -1)"
        else
            echo "$x $y FAIL $(grep -A2 'Failure' "$log" | grep -v 'Failure' | tr '\n' ' ' | cut -c1-160)"
        fi
    done
done
echo "landings: $passed of $total pass"
