#!/usr/bin/env bash
# Lid-driven cavity validation (docs/cavity.md): runs the cavity to (near) steady state for each case and
# compares it with Ghia et al. (1982) with `swirl sample`. Long: 2–3 hours on 2 cores for the full set (the 12k-particle Re = 10000 cases are most of it).
#
#   scripts/validate_cavity.sh [OUT_DIR] [CASE_FILTER]
#     OUT_DIR      default out/validate_cavity (one folder per case, table.md at the end)
#     CASE_FILTER  a regular expression on the case name (default: all), e.g. 're100_' or 'r0.01'
#   Environment: SWIRL (default build/swirl), THREADS (default 2).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/validate_cavity}
FILTER=${2:-.}
SWIRL=${SWIRL:-build/swirl}
THREADS=${THREADS:-2}
mkdir -p "$OUT"

# RE RADIUS WALLS MODEL END_TIME; frames every 5 s, so that the last two show how steady the flow is. These
# are the runs of docs/cavity.md; the Re = 10000 runs at r = 4.5 mm have the paper's 12k particles.
CASES=(
  "100 0.01 akinci viscous 30"     "100 0.01 ghosts viscous 30"
  "100 0.01 akinci micropolar 30"  "100 0.01 ghosts micropolar 30"
  "100 0.01 ghosts micropolar05 30"
  "100 0.005 akinci viscous 20"    "100 0.005 ghosts viscous 20"
  "100 0.0045 akinci viscous 20"   "100 0.0045 ghosts viscous 20"
  "1000 0.01 akinci viscous 60"    "1000 0.01 ghosts viscous 60"
  "1000 0.01 ghosts micropolar05 60"
  "1000 0.0045 ghosts viscous 60"
  "10000 0.01 ghosts csph 60"      "10000 0.01 ghosts vcsph 60"     "10000 0.01 ghosts mpsph 60"
  "10000 0.01 ghosts vcsph_walls 60"  "10000 0.0045 ghosts vcsph_walls 60"
  "10000 0.0045 ghosts mpsph0.01 60"  "10000 0.0045 ghosts mpsph0.02 60"
  "10000 0.0045 ghosts csph 60"    "10000 0.0045 ghosts vcsph 60"   "10000 0.0045 ghosts mpsph 60"
)

for c in "${CASES[@]}"; do
  read -r re r walls model tend <<<"$c"
  name="re${re}_r${r}_${walls}_${model}"
  [[ "$name" =~ $FILTER ]] || continue
  dir="$OUT/$name"
  mkdir -p "$dir"
  python3 scripts/cavity_case.py assets/scenes/cavity_2d.json "$dir/scene.json" "$re" "$r" "$walls" "$model" "$tend" 0.2
  echo "== $name (t = $tend s)"
  start=$(date +%s)
  "$SWIRL" run "$dir/scene.json" --out "$dir/run" --threads "$THREADS" --quiet --summary "$dir/summary.json"
  echo "   $(( $(date +%s) - start )) s wall"
  last=$(ls "$dir"/run/particles.*.ply | sort | tail -1)
  ghia=()
  [[ "$re" == 100 || "$re" == 400 || "$re" == 1000 ]] && ghia=(--reynolds "$re")
  "$SWIRL" sample "$dir/scene.json" "$last" --out "$dir/sample" "${ghia[@]}"
  # The frame 5 s earlier: how steady the flow is.
  prev=$(ls "$dir"/run/particles.*.ply | sort | tail -2 | head -1)
  "$SWIRL" sample "$dir/scene.json" "$prev" --out "$dir/sample_prev" "${ghia[@]}" >/dev/null
done

python3 - "$OUT" <<'PY'
import json, os, sys
out = sys.argv[1]
rows = []
for name in sorted(os.listdir(out)):
    d = os.path.join(out, name)
    vf = os.path.join(d, "sample", "vortices.json")
    if not os.path.exists(vf):
        continue
    v = json.load(open(vf))["vortices"]
    def err(sub):
        f = os.path.join(d, sub, "ghia_errors.json")
        if not os.path.exists(f):
            return "–"
        e = json.load(open(f))
        u, w = e["u_vertical_centreline"], e["v_horizontal_centreline"]
        return f"{u['l2']:.3f} / {u['max']:.3f} | {w['l2']:.3f} / {w['max']:.3f}"
    prim = f"({v[0]['x']:.3f}, {v[0]['y']:.3f}) {v[0]['psi']:.4f}" if v else "–"
    # Counter-rotating (ψ > 0) extrema first: those are the corner vortices Ghia and the paper expect.
    ccw = [x for x in v[1:] if x["psi"] > 0][:5]
    more = len(v) - 1 - len(ccw)
    others = "; ".join(f"{x['where']} ({x['x']:.2f}, {x['y']:.2f}) {x['psi']:+.1e}" for x in ccw) or "none"
    if more > 0:
        others += f" (+{more} more, of either sense)"
    rows.append(f"| {name} | {err('sample')} | {err('sample_prev')} | {prim} | {others} |")
table = ("| case | u L2 / max | v L2 / max | 5 s earlier: u | v | primary (x, y) ψ | other vortices |\n"
         "|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n")
open(os.path.join(out, "table.md"), "w").write(table)
print(table)
PY
