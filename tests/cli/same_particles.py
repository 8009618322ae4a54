#!/usr/bin/env python3
"""Two particle frames (PLY, as swirl writes them) hold the same particles within a tolerance, whatever their order:
the same count and columns, and each column's sorted values within TOL times that column's largest magnitude of
the other's (a permutation-invariant comparison: a distributed run writes particles in the scene's order, one
process in its Morton order).
  same_particles.py A.ply B.ply [TOL]    exit 0 if they match, 1 with the largest relative difference if not."""
import sys

import numpy as np


def read(path):
    with open(path, "rb") as f:
        names, count = [], 0
        while True:
            line = f.readline().decode("ascii").strip()
            if line.startswith("element vertex"):
                count = int(line.split()[-1])
            elif line.startswith("property float"):
                names.append(line.split()[-1])
            elif line == "end_header":
                break
        data = np.frombuffer(f.read(count * 4 * len(names)), dtype="<f4").reshape(count, len(names))
    return names, data


a_names, a = read(sys.argv[1])
b_names, b = read(sys.argv[2])
tol = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-4
if a_names != b_names or a.shape != b.shape:
    print(f"different files: {a_names} {a.shape} against {b_names} {b.shape}")
    sys.exit(1)
def relative(k):
    scale = max(float(np.max(np.abs(b[:, k]))), 1e-30)
    return float(np.max(np.abs(np.sort(a[:, k]) - np.sort(b[:, k])))) / scale


worst = max(relative(k) for k in range(len(a_names)))
print(f"{a.shape[0]} particles, columns {' '.join(a_names)}: largest difference of sorted columns {worst:.3g} of the "
      f"column's largest value (tolerance {tol:g})")
sys.exit(0 if worst <= tol else 1)
