#!/usr/bin/env bash
# The whole performance suite (or one part of it). Not part of ctest; no timing is ever asserted.
#   scripts/bench.sh [BUILD_DIR] [all|stages|scene|scaling|effects|vdb]
# also: cmake --build build --target bench   (= all)
#   stages   Google Benchmark per stage, 1 and 2 threads, per-particle times, and the memory triad
#   scene    the 118k dam break end to end: ms per step, stage split, iterations, memory per particle
#   scaling  ~10k to ~1M fluid particles, 1 vs 2 threads (scripts/bench_scaling.sh)
#   effects  the cost of each effect on dragons.json and propeller.json (coarse), and a scene without the
#            effects next to the same scene with them (stage list, fields, bytes per particle)
#   vdb      the VDB export harness (1M-particle synthetic cube)
# Together about 15–20 minutes on the project's 2-core machine. Run it on a machine nobody else is using, or
# alternate the variants you compare: see docs/performance.md.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
what="${2:-all}"
b="$build/tests"
load() { echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"; }

part() { [ "$what" = all ] || [ "$what" = "$1" ]; }

if part stages; then
  echo "== stages (bench_stages) =="; load
  if [ -x "$b/bench_stages" ]; then "$b/bench_stages" --benchmark_counters_tabular=true; else echo "bench_stages not built (libbenchmark-dev missing)"; fi
  load
fi
if part scene; then
  echo "== scene (bench_scene, 118k dam break, 2 threads) =="; load
  "$b/bench_scene" --threads 2
fi
if part scaling; then
  echo "== scaling =="
  scripts/bench_scaling.sh "$build"
fi
if part effects; then
  echo "== effects: dragons.json, r = 2 cm =="
  "$b/bench_scene" assets/scenes/dragons.json --threads 2 --skip-steps 5 --end-time 0.4 \
      --set simulation.particle_radius=0.02 --set outputs={}
  echo "== effects: propeller.json, r = 2 cm =="
  "$b/bench_scene" assets/scenes/propeller.json --threads 2 --skip-steps 5 --end-time 0.4 \
      --set simulation.particle_radius=0.02 --set outputs={}
  for variant in none xsph micropolar; do
    echo "== effects not named cost nothing: 118k dam break at r = 1.25 cm, effects: gravity + $variant =="
    sets=(--set simulation.particle_radius=0.0125)
    [ "$variant" = xsph ] && sets+=(--set effects.xsph.epsilon=0.002)
    [ "$variant" = micropolar ] && sets+=(--set effects.micropolar.transfer=0.1)
    "$b/bench_scene" --threads 2 --skip-steps 3 --steps 30 "${sets[@]}"
  done
fi
if part vdb; then
  echo "== vdb (bench_vdb_export, 1M-particle cube) =="; load
  "$b/bench_vdb_export" --repeats 1
fi
