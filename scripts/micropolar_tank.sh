#!/usr/bin/env bash
# The micropolar energy study of docs/micropolar.md: the closed tank (assets/scenes/closed_tank_2d.json) under
# CSPH, VCSPH, the printed model ("paper") and the bounded mode, plus the variants that find what makes the
# printed model gain energy (walls in the curls, symmetric vs difference curl, the ω smoothing rate).
# Writes docs/micropolar/<case>.csv (energy.csv of each run), docs/micropolar/table.md and, with gnuplot,
# the plots. About 6 minutes on 2 cores.
#   usage: scripts/micropolar_tank.sh [build/swirl] [end time, s (default 8)] [long end time, s (default 60)]
set -euo pipefail
cd "$(dirname "$0")/.."
SWIRL=${1:-build/swirl}
END=${2:-8}
LONG=${3:-60}
OUT=docs/micropolar
RUNS=$(mktemp -d)
trap 'rm -rf "$RUNS"' EXIT
SCENE=assets/scenes/closed_tank_2d.json
P='effects.micropolar.mode="paper"'

run() {  # name end overrides...
  local name=$1 end=$2; shift 2
  local sets=()
  for a in "$@"; do sets+=(--set "$a"); done
  if ! "$SWIRL" run "$SCENE" --out "$RUNS/$name" --quiet --threads 1 --end-time "$end" "${sets[@]}" 2>"$RUNS/$name.err"; then
    echo "$name: stopped: $(grep -o 'error: [^:]*: [^:]*' "$RUNS/$name.err" | head -1)" >&2
  fi
  cp "$RUNS/$name/energy.csv" "$OUT/$name.csv"
}

run csph "$END" effects.micropolar.transfer=0
run vcsph "$END" 'effects={"gravity":{"g":[0,-9.81]},"xsph":{"epsilon":0.002},"vorticity_confinement":{"epsilon":0.1}}'
for nu in 0.05 0.1 0.2 0.3; do
  run paper_nut$nu "$END" effects.micropolar.transfer=$nu "$P"
  run bounded_nut$nu "$END" effects.micropolar.transfer=$nu
  run bounded_beta1_nut$nu "$END" effects.micropolar.transfer=$nu effects.micropolar.restitution=1
done
for nu in 0.1 0.2 0.3; do
  run paper_nut${nu}_nowalls "$END" effects.micropolar.transfer=$nu "$P" effects.micropolar.walls_in_curl=false
  run paper_nut${nu}_difference "$END" effects.micropolar.transfer=$nu "$P" 'effects.micropolar.curl="difference"'
  run paper_nut${nu}_eta0.05 "$END" effects.micropolar.transfer=$nu "$P" effects.micropolar.omega_xsph=0.05
  run paper_nut${nu}_peerlike "$END" effects.micropolar.transfer=$nu "$P" effects.micropolar.walls_in_curl=false \
      'effects.micropolar.curl="difference"' effects.micropolar.omega_xsph=0.05
done
run long_csph "$LONG" effects.micropolar.transfer=0
for nu in 0.1 0.2 0.3; do
  run long_bounded_nut$nu "$LONG" effects.micropolar.transfer=$nu
  run long_bounded_beta1_nut$nu "$LONG" effects.micropolar.transfer=$nu effects.micropolar.restitution=1
done

python3 - "$OUT" <<'PY'
import csv, glob, os, sys
out = sys.argv[1]
def load(name):
    rows = list(csv.DictReader(open(os.path.join(out, name + '.csv'))))
    return [{k: float(v) for k, v in r.items()} for r in rows]
def mean(rows, key, lo, hi):
    xs = [r[key] for r in rows if lo - 1e-9 <= r['time_s'] <= hi + 1e-9]
    return sum(xs) / len(xs) if xs else float('nan')
lines = ['| case | ends at (s) | E(0) | max E | E at end | KE at end | mean KE, last 1 s | mean KE 2–8 s | mean enstrophy 2–8 s | max KE (t) | rotational at end |',
         '|---|---|---|---|---|---|---|---|---|---|---|']
names = sorted(os.path.basename(p)[:-4] for p in glob.glob(os.path.join(out, '*.csv')) if not os.path.basename(p).startswith('peer_'))
for n in names:
    r = load(n)
    t = r[-1]['time_s']; e0 = r[0]['total_J']; emax = max(x['total_J'] for x in r)
    k = max(r, key=lambda x: x['kinetic_J'])
    lines.append('| %s | %.2f | %.1f | %.1f | %.1f | %.2f | %.2f | %.2f | %.4g | %.1f (%.2f) | %.1f |' % (
        n, t, e0, emax, r[-1]['total_J'], r[-1]['kinetic_J'], mean(r, 'kinetic_J', t - 1, t), mean(r, 'kinetic_J', 2, 8),
        mean(r, 'enstrophy_kg_per_s2', 2, 8), k['kinetic_J'], k['time_s'], r[-1]['rotational_J']))
open(os.path.join(out, 'table.md'), 'w').write('\n'.join(lines) + '\n')
print('\n'.join(lines))
PY

if command -v gnuplot >/dev/null; then (cd "$OUT" && gnuplot micropolar.gp); else echo "gnuplot not found: plots not drawn (apt-get install gnuplot-nox)"; fi
