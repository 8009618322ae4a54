#!/usr/bin/env bash
# Runs every shipped scene (assets/scenes/*.json) at its default size and end time, with all its outputs, and
# writes the per-scene table (particles, steps, wall time, ms per step, peak memory) to docs/scenes.md.
#   scripts/scene_table.sh [BUILD_DIR] [OUT_DIR] [SCENE.json ...]   (defaults: build, out/scene_table, every scene)
# About an hour on 2 cores. The runs' summaries stay in OUT_DIR/<scene>.json. The page's "Paper scale" section
# (scripts/paper_scale.sh) is kept as it is.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-out/scene_table}"
shift 2 || shift $#
mkdir -p "$out"
threads="${THREADS:-$(nproc)}"
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(assets/scenes/*.json)
for scene in "${scenes[@]}"; do
  name="$(basename "$scene" .json)"
  echo "== $name ($(date -u +%H:%M:%S))"
  rm -rf "${out:?}/$name"
  /usr/bin/time -f "%e s wall, %M KB max RSS" "$build/swirl" run "$scene" --out "$out/$name" --threads "$threads" \
    --summary "$out/$name.json" --quiet || echo "!! $name failed (exit $?)"
done
kept="$(sed -n '/^## Paper scale/,$p' docs/scenes.md 2>/dev/null || true)"
python3 - "$out" "$threads" > docs/scenes.md <<'PY'
import glob, json, os, platform, sys, datetime
out, threads = sys.argv[1], sys.argv[2]
rows = []
for f in sorted(glob.glob(os.path.join(out, "*.json"))):
    s = json.load(open(f))
    name = os.path.basename(f)[:-5]
    phases = s.get("phase_seconds", {})
    writes = sum(v for k, v in phases.items() if k.startswith("write") or "vdb" in k or "preview" in k)
    n = s["fluid_particles"]
    emitted = s.get("emitted_particles", 0)
    if s.get("guard_stop"):
        name += "` (stopped: " + s["guard_stop"]["kind"] + f" at t = {s['guard_stop']['time']:.2f} s)"
    else:
        name += "`"
    rows.append((name, s["dimension"], s["particle_radius"], n, emitted, s.get("sunk_particles", 0), s["steps"],
                 s["simulated_seconds"], s["wall_seconds"], s["ms_per_step"], s["us_per_particle_step"],
                 s["pressure_iterations"]["avg"], writes, s["peak_memory_bytes"] / 2**20, s["frames_written"]))
print("# Shipped scenes: size and cost\n")
print(f"Every scene in `assets/scenes/` at its default size and end time with all its outputs, "
      f"`scripts/scene_table.sh` ({datetime.date.today()}, {os.cpu_count()} cores, {threads} threads). "
      "Particles are the fluid particles at the end (emitted / removed by a sink in brackets); "
      "*outputs* is the time spent writing frames (PLY, VDB, previews, bodies), included in the wall time.\n")
print("| scene | dim | r (m) | particles | steps | simulated s | wall s | ms/step | µs per particle-step | pressure iterations | outputs s | peak memory MB | frames |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    parts = f"{r[3]:,}" + (f" (+{r[4]:,} / −{r[5]:,})" if r[4] or r[5] else "")
    print(f"| `{r[0]} | {r[1]}D | {r[2]:g} | {parts} | {r[6]:,} | {r[7]:g} | {r[8]:.0f} | {r[9]:.1f} | {r[10]:.2f} | {r[11]:.1f} | {r[12]:.0f} | {r[13]:.0f} | {r[14]} |")
PY
[ -z "$kept" ] || printf '\n%s\n' "$kept" >> docs/scenes.md
cat docs/scenes.md
