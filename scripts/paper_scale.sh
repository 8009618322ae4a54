#!/usr/bin/env bash
# Runs the paper-scale scenes of assets/scenes/paper_scale/ (scripts/make_paper_scale.py: dragons and propeller
# at ~1M particles for 0.5 s simulated, the river at ~12M for a few steps) and prints the table of
# docs/scenes.md#paper-scale: particles, ms per step, µs per particle-step, peak memory, and the pre-run
# estimate against what the run measured.
#   scripts/paper_scale.sh [BUILD_DIR] [OUT_DIR] [NAME ...]   (defaults: build, out/paper_scale, all three)
# About 20 minutes on 2 cores, ~8 GB of memory for the river. Outputs are off (--set outputs={}) so the
# figures are the simulation's; the summaries stay in OUT_DIR/<name>.json.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-out/paper_scale}"
shift 2 || shift $#
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(dragons_1m propeller_1m river_12m)
mkdir -p "$out"
threads="${THREADS:-$(nproc)}"
for name in "${names[@]}"; do
  case "$name" in
    river_12m) end=0.002 ;;
    *) end=0.5 ;;
  esac
  echo "== $name to t = $end s ($(date -u +%H:%M:%S))" >&2
  /usr/bin/time -f "%e" -o "$out/$name.elapsed" "$build/swirl" run "assets/scenes/paper_scale/$name.json" \
    --end-time "$end" --set 'outputs={}' --threads "$threads" --out "$out/$name" --summary "$out/$name.json" --quiet \
    || echo "!! $name failed (exit $?)" >&2
done
python3 - "$out" "$threads" "${names[@]}" <<'PY'
import json, os, sys
out, threads, names = sys.argv[1], sys.argv[2], sys.argv[3:]
print(f"{threads} threads, outputs off.\n")
print("| scene | fluid / boundary particles | steps | simulated s | set-up s | ms/step | µs per particle-step | "
      "pressure iterations | peak memory MB | B per fluid particle | estimated MB (ratio) | estimated run s (ratio) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for name in names:
    try:
        s = json.load(open(os.path.join(out, name + ".json")))
        elapsed = float(open(os.path.join(out, name + ".elapsed")).read().split()[-1])
    except (OSError, ValueError):
        print(f"| `{name}` | (no summary) |")
        continue
    e = s["estimate"]
    peak = s["peak_memory_bytes"]
    print(f"| `{name}` | {s['fluid_particles']:,} / {s['boundary_particles']:,} | {s['steps']:,} | "
          f"{s['simulated_seconds']:.3f} | {elapsed - s['wall_seconds']:.0f} | {s['ms_per_step']:.0f} | "
          f"{s['us_per_particle_step']:.2f} | {s['pressure_iterations']['avg']:.1f} | {peak / 1e6:,.0f} | "
          f"{peak / s['fluid_particles']:.0f} | {e['memory_bytes'] / 1e6:,.0f} ({e['memory_bytes'] / peak:.2f}) | "
          f"{e['wall_seconds_2_cores']:.0f} ({e['wall_seconds_2_cores'] / s['wall_seconds']:.2f}) |")
PY
