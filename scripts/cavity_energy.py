#!/usr/bin/env python3
"""Energy partition of lid-driven cavity frames (docs/cavity.md, "MPSPH before the spin-up").

cavity_energy.py RADIUS THETA FRAME.ply SAMPLE_DIR [FRAME.ply SAMPLE_DIR ...]
  RADIUS      particle radius r, m (the particle mass is rho0 (2r)^2 with rho0 = 1000, per metre of depth)
  THETA       the micropolar microinertia (m^2), for the rotational energy 1/2 m Theta |omega|^2
  FRAME.ply   a particle frame written by `swirl run` (needs the wz column, i.e. the micropolar effect)
  SAMPLE_DIR  the output of `swirl sample SCENE FRAME.ply --out SAMPLE_DIR` for the same frame (field.csv)

Prints per frame: kinetic and rotational energy, the regression of omega on half the curl of the sampled
velocity field (1 = omega at eq. (9)'s fixed point; the growing mode has about 2/(k sqrt(Theta))), and the
integral of |curl v|^2 over the cavity. Pure Python (no numpy): a few seconds per 12k-particle frame.
"""
import math
import struct
import sys


def read_ply(path):
    with open(path, "rb") as f:
        props, count = [], 0
        while True:
            line = f.readline().decode().strip()
            if line.startswith("element vertex"):
                count = int(line.split()[2])
            elif line.startswith("property"):
                _, kind, name = line.split()
                props.append((kind, name))
            elif line == "end_header":
                break
        codes = {"float": "f", "double": "d", "int": "i", "uint": "I", "uchar": "B", "char": "b"}
        fmt = "<" + "".join(codes[k] for k, _ in props)
        size = struct.calcsize(fmt)
        data = f.read(count * size)
    names = [n for _, n in props]
    return {n: k for k, n in enumerate(names)}, [struct.unpack_from(fmt, data, k * size) for k in range(count)]


def read_field(path):
    pts = []
    with open(path) as f:
        next(f)
        for line in f:
            x, y, u, v, _ = (float(c) for c in line.split(","))
            pts.append((x, y, u, v))
    n = int(round(math.sqrt(len(pts))))
    h = 1.0 / n
    U = [[0.0] * n for _ in range(n)]
    V = [[0.0] * n for _ in range(n)]
    for x, y, u, v in pts:
        i, j = min(n - 1, int(x / h)), min(n - 1, int(y / h))
        U[j][i], V[j][i] = u, v
    return n, h, U, V


def main(argv):
    if len(argv) < 4 or len(argv) % 2:
        sys.exit(__doc__)
    radius, theta = float(argv[0]), float(argv[1])
    mass = 1000.0 * (2 * radius) ** 2
    print("frame | kinetic J | rotational J | <omega, c/2>/<c/2, c/2> | int |curl v|^2 dA (1/s^2)")
    for ply, sample in zip(argv[2::2], argv[3::2]):
        col, particles = read_ply(ply)
        if "wz" not in col:
            sys.exit(f"{ply}: no wz column (the frame was written without the micropolar effect)")
        n, h, U, V = read_field(sample + "/field.csv")
        curl = [[0.0] * n for _ in range(n)]
        c2 = 0.0
        for j in range(1, n - 1):
            for i in range(1, n - 1):
                c = (V[j][i + 1] - V[j][i - 1]) / (2 * h) - (U[j + 1][i] - U[j - 1][i]) / (2 * h)
                curl[j][i] = c
                c2 += c * c * h * h
        kinetic = sum(0.5 * mass * (p[col["vx"]] ** 2 + p[col["vy"]] ** 2) for p in particles)
        rotational = sum(0.5 * mass * theta * p[col["wz"]] ** 2 for p in particles)
        num = den = 0.0
        for p in particles:
            i = min(n - 2, max(1, int(p[col["x"]] / h)))
            j = min(n - 2, max(1, int(p[col["y"]] / h)))
            half = 0.5 * curl[j][i]
            num += p[col["wz"]] * half
            den += half * half
        print(f"{ply} | {kinetic:.2f} | {rotational:.2f} | {num / den if den else 0:.3f} | {c2:.1f}")


if __name__ == "__main__":
    main(sys.argv[1:])
