#!/usr/bin/env bash
# Scaling of the step with the particle count and the threads: the 1 m³ dam break of
# assets/scenes/bench/dam_break_118k.json at radii from ~10k to ~1M fluid particles, 1 and 2 threads, one
# process per run (so peak RSS is that run's). Skips the first steps (the resting lattice settles) and times
# the next ones. Prints a Markdown table for docs/performance.md.
#   scripts/bench_scaling.sh [BUILD_DIR] [RADII...]      (default radii: 0.02325 0.01577 0.01 0.00667 0.005)
# THREAD_COUNTS="1 2 4 8 16" (default "1 2"): the thread counts of each row; the speed-up is against the first.
# SCENE=FILE (default the bench): another scene; without RADII it runs at the scene's own radius. The issue's
# thread scaling on the paper-scale dragons, on a 16-core machine:
#   SCENE=assets/scenes/paper_scale/dragons_1m.json THREAD_COUNTS="1 2 4 8 16" scripts/bench_scaling.sh build
# ITERATIONS=K (default 6): every step does exactly K density and 1 divergence CG iterations (min = max), so
# that every size does the same work per particle; the converged solve needs more iterations the deeper the
# column is in particles, which is the solver's convergence, not the cost of a pass. ITERATIONS=adaptive keeps
# the scene's tolerances.
# Minutes on the 2-core machine; the machine is shared, so every row carries the load average it ran under.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
shift || true
radii=("$@")
scene="${SCENE:-assets/scenes/bench/dam_break_118k.json}"
if [ ${#radii[@]} -eq 0 ]; then
  if [ -n "${SCENE:-}" ]; then radii=(scene); else radii=(0.02325 0.01577 0.01 0.00667 0.005); fi
fi
read -r -a threadCounts <<<"${THREAD_COUNTS:-1 2}"
bin="$build/tests/bench_scene"
iterations="${ITERATIONS:-6}"
fixed=()
if [ "$iterations" != adaptive ]; then
  fixed=(--set simulation.pressure.min_iterations="$iterations" --set simulation.pressure.max_iterations="$iterations"
         --set simulation.pressure.min_divergence_iterations=1 --set simulation.pressure.max_divergence_iterations=1)
fi
[ -x "$bin" ] || { echo "bench_scaling.sh: $bin not built (cmake --build $build --target bench_scene)" >&2; exit 1; }

echo "| r (m) or scene | fluid | boundary | threads | steps | ms/step | µs per particle-step | CPU µs per particle-step | density iters | ns per particle and density iteration | speed-up | simulation B/particle | peak RSS B/particle | load avg |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for r in "${radii[@]}"; do
  # More steps for the small scenes (cheap), fewer for the large ones (the timed part stays ~10–40 s).
  radius=()
  label="$r"
  if [ "$r" = scene ]; then
    label="$(basename "$scene" .json)"
    steps=8
  else
    radius=(--set simulation.particle_radius="$r")
    steps=$(awk -v r="$r" 'BEGIN { n = 1 / (8 * r * r * r); s = int(4e6 / n); if (s < 8) s = 8; if (s > 40) s = 40; print s }')
  fi
  t1=""
  for threads in "${threadCounts[@]}"; do
    row=$("$bin" "$scene" --threads "$threads" --skip-steps 3 --steps "$steps" "${radius[@]}" "${fixed[@]}" \
          | awk -F'\t' '$1 == "row:"')
    IFS=$'\t' read -r _ fluid boundary th st ms us iters dms nsIter simB rssB load cpuUs <<<"$row"
    if [ -z "$t1" ]; then t1=$ms; speed="—"; else speed=$(awk -v a="$t1" -v b="$ms" 'BEGIN { printf "%.2f×", a / b }'); fi
    echo "| $label | $fluid | $boundary | $th | $st | $ms | $us | $cpuUs | $iters | $nsIter | $speed | $simB | $rssB | $load |"
  done
done
