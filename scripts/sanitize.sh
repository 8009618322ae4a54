#!/usr/bin/env bash
# Sanitizer builds of the test suite:
#   scripts/sanitize.sh asan   ASan + UBSan (GCC) build in build-asan/, the default test suite under it
#   scripts/sanitize.sh tsan   TSan (GCC) build in build-tsan/, the tests that run the parallel stages
# Extra arguments go to ctest (e.g. -R Micropolar).
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:-asan}"; shift || true
scripts/setup.sh
case "$kind" in
  asan)
    dir=build-asan sanitize=address,undefined
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    filter=(-LE "validation|stress_long") ;;
  tsan)
    dir=build-tsan sanitize=thread
    # TBB's scheduler synchronises inside libtbb, which is not instrumented: its hand-offs are suppressed so
    # that what is reported is a race in our parallel loops.
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tests/tsan.supp"
    # The fluid layer's loops run on std::threads in this build (fluid/parallel.h, SWIRL_THREADS_BACKEND), so
    # TSan sees every hand-off. One test per parallel stage and effect: under TSan a step is ~100× slower, and
    # the long settling tests (hydrostatic columns: > 5 min each) add no stage the others lack.
    filter=(-L unit -R "NeighborSearch|BoundaryVolume|DamBreak.StaysInTankWithoutNaNOrEnergyGainIn2D|Determinism.SameScene|EffectComposition|Micropolar|VorticityConfinement|WallGhosts|Emitter|RigidCoupling.SubmergedFixedBoxFeelsArchimedesForce2d|RigidCoupling.MotorPaddle|Checkpoint.ResumeIsBitIdenticalWithMicropolarXsphViscosity|StepGuard|LidDrivenCavity.CoarseFullBox") ;;
  *) echo "usage: scripts/sanitize.sh asan|tsan [ctest args]" >&2; exit 2 ;;
esac
cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSWIRL_SANITIZE="$sanitize" >/dev/null
cmake --build "$dir" -j "$(nproc)"
cd "$dir"
ctest --output-on-failure -j "$(nproc)" "${filter[@]}" "$@"
