#!/usr/bin/env bash
# Lid-driven cavity validation (docs/cavity.md): runs the cavity to (near) steady state for each case and
# compares it with Ghia et al. (1982) with `swirl sample`. Long: 2–3 hours on 2 cores for the full set (the 12k-particle Re = 10000 cases are most of it).
#
#   scripts/validate_cavity.sh [OUT_DIR] [CASE_FILTER]
#     OUT_DIR      default out/validate_cavity (one folder per case, table.md at the end)
#     CASE_FILTER  a regular expression on the case name (default: all), e.g. 're100_' or 'r0.01'
#   Environment: SWIRL (default build/swirl), THREADS (default 2).
# Exits 1 when a case fails its limit (after running every case and writing the table): the centre-line
# errors against Ghia for Re = 100 and 1000 (`swirl sample --max-*`, exit 6), the primary vortex's sense for
# Re = 10000 (no Ghia table is shipped for it). The limits and why each is what it is: docs/cavity.md,
# "Validation limits".
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/validate_cavity}
FILTER=${2:-.}
SWIRL=${SWIRL:-build/swirl}
THREADS=${THREADS:-2}
mkdir -p "$OUT"

# RE RADIUS WALLS MODEL END_TIME LIMITS; frames every 5 s, so that the last two show how steady the flow is.
# These are the runs of docs/cavity.md; the Re = 10000 runs at r = 4.5 mm have the paper's 12k particles.
# LIMITS (Re = 100, 1000): u L2, u max, v L2, v max of the last frame against Ghia, in lid speeds. Accuracy
# limits: the larger of the two frames docs/cavity.md measured (last, 5 s earlier) + 0.02 on L2 and + 0.04 on
# max (twice the ±0.01 frame-to-frame scatter measured at Re = 100, twice again for a single point), also for the
# micropolar cases since the bounded mode stopped giving back the viscosity's dissipation (2026-12-24; before, nu_t
# = 0.1 at Re = 100 and 0.05 at Re = 1000 spun the cavity up and were pinned at 1.25 x their errors, docs/cavity.md).
# LIMITS (Re = 10000): cw = the primary vortex turns clockwise
# (with the lid; docs/cavity.md measured it for CSPH, VCSPH and MPSPH), - = none (VCSPH with the wall samples
# in omega is documented to turn against the lid).
CASES=(
  "100 0.01 akinci viscous 30 0.109 0.211 0.074 0.154"
  "100 0.01 ghosts viscous 30 0.065 0.114 0.063 0.110"
  "100 0.01 akinci micropolar 30 0.102 0.193 0.075 0.158"
  "100 0.01 ghosts micropolar 30 0.080 0.146 0.061 0.151"
  "100 0.01 ghosts micropolar05 30 0.080 0.146 0.061 0.151"
  "100 0.005 akinci viscous 20 0.084 0.157 0.056 0.123"
  "100 0.005 ghosts viscous 20 0.066 0.112 0.058 0.124"
  "100 0.0045 akinci viscous 20 0.073 0.138 0.047 0.087"
  "100 0.0045 ghosts viscous 20 0.042 0.086 0.042 0.097"
  "1000 0.01 akinci viscous 60 0.188 0.304 0.213 0.347"
  "1000 0.01 ghosts viscous 60 0.158 0.307 0.206 0.323"
  "1000 0.01 ghosts micropolar05 60 0.152 0.291 0.191 0.301"
  "1000 0.0045 ghosts viscous 60 0.073 0.142 0.087 0.143"
  "10000 0.01 ghosts csph 60 cw"      "10000 0.01 ghosts vcsph 60 cw"     "10000 0.01 ghosts mpsph 60 cw"
  "10000 0.01 ghosts vcsph_walls 60 -"  "10000 0.0045 ghosts vcsph_walls 60 -"
  "10000 0.0045 ghosts mpsph0.01 60 cw"  "10000 0.0045 ghosts mpsph0.02 60 cw"
  "10000 0.0045 ghosts csph 60 cw"    "10000 0.0045 ghosts vcsph 60 cw"   "10000 0.0045 ghosts mpsph 60 cw"
  "10000 0.0045 ghosts mpsph0.2 60 cw"
)
failed=()

for c in "${CASES[@]}"; do
  read -r re r walls model tend lu lum lv lvm <<<"$c"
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
  ghia=() limits=()
  if [[ "$re" == 100 || "$re" == 400 || "$re" == 1000 ]]; then
    ghia=(--reynolds "$re")
    limits=(--max-u-l2 "$lu" --max-u-error "$lum" --max-v-l2 "$lv" --max-v-error "$lvm")
  fi
  rc=0
  "$SWIRL" sample "$dir/scene.json" "$last" --out "$dir/sample" "${ghia[@]}" "${limits[@]}" || rc=$?
  if (( rc == 6 )); then
    failed+=("$name: an error against Ghia exceeds its limit (above)")
  elif (( rc != 0 )); then
    echo "validate_cavity.sh: swirl sample failed on $last (exit $rc)" >&2
    exit "$rc"
  fi
  if [[ "$lu" == cw ]] &&
     ! python3 -c 'import json,sys; v=json.load(open(sys.argv[1]))["vortices"]; sys.exit(0 if v and v[0]["psi"] < 0 else 1)' \
       "$dir/sample/vortices.json"; then
    echo "validate_cavity.sh: $name: the primary vortex does not turn clockwise (with the lid)" >&2
    failed+=("$name: the primary vortex does not turn clockwise")
  fi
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

if (( ${#failed[@]} )); then
  printf 'validate_cavity.sh: %d case(s) failed:\n' "${#failed[@]}" >&2
  printf '  %s\n' "${failed[@]}" >&2
  exit 1
fi
echo "validate_cavity.sh: every case within its limits"
