#!/usr/bin/env bash
# The paper's Fig. 5 (assets/scenes/propeller.json, 150 RPM) under CSPH and the bounded micropolar mode at
# ν_t = 0.2 and 0.3, each for END simulated seconds at particle radius R, the three runs side by side on one
# thread each. Writes docs/micropolar/propeller_<tag>_<model>.csv (energy.csv of each run: kinetic energy and
# mean |∇×v| of the far third x ∈ [1.6, 2.4] m, the motor's work), the runs' wall and CPU time and peak memory
# to docs/micropolar/propeller_<tag>_runs.txt and, with gnuplot, docs/micropolar/propeller_<tag>.png; with
# Python's PIL (scripts/setup.sh --with-plots), the previews at 2, 6 and 10 s side by side in
# docs/gallery/propeller_<tag>_fig5.png (a row per time, a column per model). docs/micropolar.md section 4 quotes the figures.
# At R = 7.5 mm (191k particles) each run takes 40–55 minutes of one core.
#   usage: scripts/propeller_fig5.sh [build/swirl] [R, m (default 0.0075)] [END, s (default 10)]
set -euo pipefail
cd "$(dirname "$0")/.."
SWIRL=${1:-build/swirl}
R=${2:-0.0075}
END=${3:-10}
TAG="r$(/usr/bin/python3 -c "print(f'{1000*$R:g}mm')")"
OUT=docs/micropolar
RUNS=$(mktemp -d)
trap 'rm -rf "$RUNS"' EXIT
OUTPUTS='outputs={"energy":{"region":{"min":[1.6,0,0],"max":[2.4,0.8,0.6]}},"bodies":{},"preview":{"frames":true,"camera":{"position":[1.2,2.3,1.9],"look_at":[1.2,0.25,0.3],"fov":40}}}'

run() {  # model transfer
  local name=$1 transfer=$2
  /usr/bin/time -f "$name: wall %e s, CPU %U s user + %S s system, peak %M kB" -o "$RUNS/$name.time" \
    "$SWIRL" run assets/scenes/propeller.json --out "$RUNS/$name" --quiet --threads 1 --end-time "$END" \
    --set "simulation.particle_radius=$R" --set simulation.fps=5 --set "$OUTPUTS" \
    --set "effects.micropolar.transfer=$transfer" 2>"$RUNS/$name.err" ||
    echo "$name: stopped: $(grep -o 'error: .*' "$RUNS/$name.err" | head -1)" >&2
}

run csph 0 &
run bounded_nut0.2 0.2 &
run bounded_nut0.3 0.3 &
wait

: > "$OUT/propeller_${TAG}_runs.txt"
for m in csph bounded_nut0.2 bounded_nut0.3; do
  cp "$RUNS/$m/energy.csv" "$OUT/propeller_${TAG}_$m.csv"
  cat "$RUNS/$m.time" >> "$OUT/propeller_${TAG}_runs.txt"
done
cat "$OUT/propeller_${TAG}_runs.txt"

/usr/bin/python3 - "$RUNS" "docs/gallery/propeller_${TAG}_fig5.png" <<'EOF' || true  # it says why when it draws no picture
import os, sys
try:
    from PIL import Image
except ImportError:
    sys.exit("no gallery picture: Python's PIL is missing (scripts/setup.sh --with-plots)")
runs, out = sys.argv[1], sys.argv[2]
models, times = ["csph", "bounded_nut0.2", "bounded_nut0.3"], [2, 6, 10]
paths = [[os.path.join(runs, m, "preview.%04d.png" % (5 * t + 1)) for m in models] for t in times]
if not all(os.path.exists(f) for row in paths for f in row):
    sys.exit("no gallery picture: it needs the previews at 2, 6 and 10 s (END >= 10)")
tiles = [[Image.open(f) for f in row] for row in paths]
w, h = tiles[0][0].width // 2, tiles[0][0].height // 2
sheet = Image.new("RGB", (3 * w, 3 * h))
for row, line in enumerate(tiles):
    for col, tile in enumerate(line):
        sheet.paste(tile.resize((w, h), Image.LANCZOS), (col * w, row * h))
sheet.save(out, optimize=True)
EOF

if command -v gnuplot >/dev/null; then
  (cd "$OUT" && gnuplot -e "tag='$TAG'" propeller.gp)
else
  echo "gnuplot not found: plots not drawn (apt-get install gnuplot-nox)"
fi
