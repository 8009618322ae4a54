#!/usr/bin/env bash
# How much livelier the bounded micropolar mode keeps the closed tank (assets/scenes/closed_tank_2d.json) than
# classical SPH, over many starts: the flow after the collapse is chaotic, so one run's ratio says little. Each
# start differs by a uniform initial velocity u0 of the block (0–9 cm/s, under 1e-4 of the collapse's kinetic
# energy). Runs CSPH (transfer 0), the bounded mode at ν_t = 0.2 and the same with one_pass false, to END s, and
# prints per start and in all the ratios of the mean kinetic energy and enstrophy over 2 s … END (energy.csv),
# and the paired difference between the two micropolar orders. Runs that a guard stops are reported and left out.
# About 4 minutes on 2 cores for the default 24 starts (docs/micropolar.md section 6).
#   usage: scripts/micropolar_liveliness.sh [build/swirl] [end time, s (default 8)]
set -euo pipefail
cd "$(dirname "$0")/.."
SWIRL=${1:-build/swirl}
END=${2:-8}
RUNS=$(mktemp -d)
trap 'rm -rf "$RUNS"' EXIT
SCENE=assets/scenes/closed_tank_2d.json
STARTS="0 0.0025 0.005 0.0075 0.01 0.0125 0.015 0.0175 0.02 0.0225 0.025 0.0275 0.03 0.035 0.04 0.045 0.05 0.055
0.06 0.065 0.07 0.075 0.08 0.09"

run() {  # name u0 overrides...
  local name=$1 u=$2; shift 2
  local sets=(--set "fluid.blocks[0].velocity=[$u,0]")
  for a in "$@"; do sets+=(--set "$a"); done
  if ! "$SWIRL" run "$SCENE" --out "$RUNS/$name" --quiet --threads 1 --end-time "$END" "${sets[@]}" 2>"$RUNS/$name.err"; then
    echo "$name: stopped: $(grep -o 'error: [^:]*: [^:]*' "$RUNS/$name.err" | head -1)" >&2
  fi
}

for u in $STARTS; do
  run "csph_$u" "$u" effects.micropolar.transfer=0 &
  run "one_$u" "$u" effects.micropolar.transfer=0.2
  wait
  run "old_$u" "$u" effects.micropolar.transfer=0.2 effects.micropolar.one_pass=false
done

/usr/bin/python3 - "$RUNS" "$END" $STARTS <<'EOF'
import csv, sys, numpy as np
runs, end, starts = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
def means(name):
    try:
        rows = list(csv.DictReader(open(f"{runs}/{name}/energy.csv")))
    except OSError:
        return None
    if float(rows[-1]["time_s"]) < end - 1e-6:
        return None  # stopped by a guard
    window = [r for r in rows if 2 - 1e-9 <= float(r["time_s"]) <= end + 1e-9]
    return np.array([np.mean([float(r[k]) for r in window]) for k in ("kinetic_J", "enstrophy_kg_per_s2")])
print(f"| u0 m/s | kinetic: one pass / one_pass false (over CSPH) | enstrophy: one pass / one_pass false |")
print("|---|---|---|")
one, old = [], []
for u in starts:
    c, a, b = means(f"csph_{u}"), means(f"one_{u}"), means(f"old_{u}")
    if c is None or a is None or b is None:
        print(f"| {u} | (a run stopped) | |")
        continue
    one.append(a / c), old.append(b / c)
    print(f"| {u} | {a[0] / c[0]:.2f} / {b[0] / c[0]:.2f} | {a[1] / c[1]:.2f} / {b[1] / c[1]:.2f} |")
one, old = np.array(one), np.array(old)
n = len(one)
for name, r in (("one pass", one), ("one_pass false", old)):
    print(f"{name}, {n} starts: kinetic mean {r[:, 0].mean():.3f} (sd {r[:, 0].std(ddof=1):.3f}, {r[:, 0].min():.2f}–{r[:, 0].max():.2f}),"
          f" enstrophy mean {r[:, 1].mean():.3f} (sd {r[:, 1].std(ddof=1):.3f}, {r[:, 1].min():.2f}–{r[:, 1].max():.2f})")
d = old - one
print(f"one_pass false − one pass: kinetic {d[:, 0].mean():+.3f} ± {d[:, 0].std(ddof=1) / np.sqrt(n):.3f},"
      f" enstrophy {d[:, 1].mean():+.3f} ± {d[:, 1].std(ddof=1) / np.sqrt(n):.3f} (standard errors)")
EOF
