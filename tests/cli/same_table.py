#!/usr/bin/env python3
"""Two CSV tables as swirl writes them (bodies.csv, energy.csv) hold the same values within a tolerance: the same
header, the same rows (frames, body names) in the same order, and every numeric column within TOL times the largest
magnitude of its quantity in either file (a vector's components share one scale: com_x, com_y and com_z that of
the centre of mass; fluid_fx … fluid_fz that of the force; a probe's wall_Fx_N … wall_Fz_N that of its force), so that a component that is round-off for one body
(a hinged propeller's vy, 1e-9 m/s) is judged against the quantity, not against itself; and at least 1e-6 in SI
units (m, m/s, N, N m): a quantity that stays below it throughout is round-off (the hinged body's linear velocity).
  same_table.py A.csv B.csv [TOL]    exit 0 if they match, 1 with the worst column if not."""
import csv
import re
import sys


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


a_head, a = read(sys.argv[1])
b_head, b = read(sys.argv[2])
tol = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-2
if a_head != b_head or len(a) != len(b) or not a:
    print(f"different files: {len(a)} rows of {a_head} against {len(b)} rows of {b_head}")
    sys.exit(1)
def quantity(name):  # com_x → com, vx → v, qw → q, fluid_fz → fluid_f, wall_My_Nm → wall_M_Nm; time, frame alone
    probe = re.match(r"^(.*_[FM])[xyz](_[A-Za-z_]+)$", name)  # a probe's force or moment component, then its unit
    if probe:
        return probe.group(1) + probe.group(2)
    return name[:-1].rstrip("_") if name[-1] in "wxyz" and len(name) > 1 else name


numeric = {}
for k, name in enumerate(a_head):
    try:
        numeric[k] = ([float(r[k]) for r in a], [float(r[k]) for r in b])
    except ValueError:  # a text column (the body's name, its motion): equal
        if [r[k] for r in a] != [r[k] for r in b]:
            print(f"column {name} differs")
            sys.exit(1)
scale = {}
for k, (va, vb) in numeric.items():
    q = quantity(a_head[k])
    scale[q] = max(scale.get(q, 0.0), max(abs(v) for v in va + vb))
worst, worst_column = 0.0, ""
for k, (va, vb) in numeric.items():
    s = max(scale[quantity(a_head[k])], 1e-6)
    difference = max(abs(x - y) for x, y in zip(va, vb))
    relative = difference / s
    if relative > worst:
        worst, worst_column = relative, a_head[k]
print(f"{len(a)} rows, {len(a_head)} columns: largest difference {worst:.3g} of the column's largest value "
      f"({worst_column or 'none'}; tolerance {tol:g})")
sys.exit(0 if worst <= tol else 1)
