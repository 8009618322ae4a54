#!/usr/bin/env bash
# Scaling over MPI ranks and threads (issue 19, docs/scale-out.md): runs build/tests/bench_distributed under
# mpirun for each "RANKSxTHREADS" configuration and prints a Markdown table (ms per step, speed-up against the
# first configuration, the largest rank's share of the step spent in MPI, its halo MB per step).
#   scripts/bench_ranks.sh [BUILD_DIR]
# CONFIGS="1x2 2x1 1x1" (default, this 2-core machine); on a 16-core machine:
#   CONFIGS="1x16 2x8 4x4 8x2 16x1 1x1" scripts/bench_ranks.sh build
# SCENE=FILE (default the 118k bench; only gravity, XSPH, viscosity, micropolar and static walls run distributed),
# END_TIME=T (default 0.15 s), EXTRA="--set path=value ..." (passed to every run).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
bin="$build/tests/bench_distributed"
[ -x "$bin" ] || { echo "bench_ranks.sh: $bin not built (needs MPI: scripts/setup.sh, then cmake --build $build --target bench_distributed)" >&2; exit 1; }
read -r -a configs <<<"${CONFIGS:-1x2 2x1 1x1}"
scene="${SCENE:-assets/scenes/bench/dam_break_118k.json}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1  # containers run as root
echo "| ranks × threads | fluid | ms/step | µs per particle-step | speed-up | largest rank's MPI share | largest halo MB/step | load avg |"
echo "|---|---|---|---|---|---|---|---|"
first=""
for c in "${configs[@]}"; do
  ranks="${c%x*}"; threads="${c#*x}"
  # shellcheck disable=SC2086
  row=$(mpirun -np "$ranks" --oversubscribe --bind-to none "$bin" "$scene" --threads "$threads" --end-time "${END_TIME:-0.15}" ${EXTRA:-} \
        | awk -F'\t' '$1 == "row:"')
  IFS=$'\t' read -r _ r t n ms us mpi halo <<<"$row"
  if [ -z "$first" ]; then first=$ms; speed="—"; else speed=$(awk -v a="$first" -v b="$ms" 'BEGIN { printf "%.2f×", a / b }'); fi
  echo "| $r × $t | $n | $ms | $us | $speed | $mpi % | $halo | $(cut -d' ' -f1 /proc/loadavg) |"
done
