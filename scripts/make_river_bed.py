#!/usr/bin/env python3
"""Writes assets/meshes/river_bed.obj: a 3 m x 1 m heightfield river bed for assets/scenes/river.json.

The bed falls 0.2 m over its length (slope 1:15), has banks rising 0.3 m on both sides of a 0.5 m wide
channel, and a few smooth bumps so the flow is not uniform. Triangles face up (+y). Deterministic: no
random numbers. Usage: python3 scripts/make_river_bed.py [OUT.obj]
"""
import math
import sys

LENGTH, WIDTH = 3.0, 1.0
NX, NZ = 90, 30


def smoothstep(t):
    t = min(max(t, 0.0), 1.0)
    return t * t * (3 - 2 * t)


def height(x, z):
    slope = 0.25 - 0.2 * x / LENGTH
    banks = 0.3 * (smoothstep((0.27 - z) / 0.15) + smoothstep((z - 0.73) / 0.15))
    bumps = 0.03 * math.sin(2.1 * x) * math.cos(5.0 * z) + 0.02 * math.sin(4.7 * x + 1.3) * math.sin(3.1 * z)
    return slope + banks + bumps


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "assets/meshes/river_bed.obj"
    with open(out, "w") as f:
        f.write("# river bed for assets/scenes/river.json, written by scripts/make_river_bed.py\n")
        for j in range(NZ + 1):
            for i in range(NX + 1):
                x, z = LENGTH * i / NX, WIDTH * j / NZ
                f.write("v %.6f %.6f %.6f\n" % (x, height(x, z), z))
        for j in range(NZ):
            for i in range(NX):
                a = j * (NX + 1) + i + 1
                b, c, d = a + 1, a + NX + 1, a + NX + 2
                # Counter-clockwise seen from above (+y).
                f.write("f %d %d %d\nf %d %d %d\n" % (a, c, b, b, c, d))


if __name__ == "__main__":
    main()
