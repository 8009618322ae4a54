#!/usr/bin/env python3
"""Writes assets/scenes/paper_scale/: the shipped dragons, propeller and river scenes at the paper's particle
counts (about 1M, 1M and 12M; Bender et al., Section 7).

Each file is the shipped scene with a smaller particle radius and the Δt_max that radius needs (0.2 sqrt(r/g),
app/run/run_limits.h); everything else (bodies, effects, outputs) is read from the shipped file, so the two
cannot drift apart: rerun this script after changing a shipped scene. The river gets a 12M-particle initial
flow: the shipped scene starts with a small pool at the outlet and fills from its emitter, which at 12M would
take minutes of simulated time, so here the channel starts full, 0.1 m deep over the bed of
scripts/make_river_bed.py, in blocks of 0.1 x 0.1 m whose floors follow the bed (each block starts at the
highest point of the bed under it, so no particle starts inside the bed; the water settles the few mm).

Deterministic. Usage: python3 scripts/make_paper_scale.py [OUT_DIR]
"""
import importlib.util
import json
import math
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = os.path.join(ROOT, "assets", "scenes")

# Radii that give the paper's counts with the shipped geometry (fluid particles after the bodies' volume is
# carved out, measured with `swirl run ... --end-time 1e-4`): dragons 84,000 at r = 1 cm, propeller 51,089 at
# r = 1.15 cm.
DRAGONS_RADIUS = 0.00434
PROPELLER_RADIUS = 0.00428
RIVER_PARTICLES = 12.0e6
# Fluid particles kept per (2r)^3 of block volume: the bed, the rocks and the lattice's rounding at the block
# edges remove 8.7 % (measured: 10,957,733 kept at r = 1.028 mm from blocks sized for 12M).
RIVER_FILL = 0.913
RIVER_DEPTH = 0.1  # m of water over the channel's bed at the start
RIVER_X = (0.05, 2.75)  # m: from behind the emitter to the sink's edge (x = 2.8)
RIVER_Z = (0.2, 0.8)  # m: the channel and the foot of its banks
BLOCK = 0.1  # m: block edge along x and z


def load(name):
    with open(os.path.join(SCENES, name + ".json")) as f:
        return json.load(f)


def bed_height():
    spec = importlib.util.spec_from_file_location("make_river_bed", os.path.join(ROOT, "scripts", "make_river_bed.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.height


def stable_step(r, g=9.81):
    """app/run/run_limits.h longestStableStep, rounded down to 0.1 ms."""
    return math.floor(0.2 * math.sqrt(r / g) * 1e4) / 1e4


def at_scale(scene, name, radius, what):
    scene["name"] = name
    scene["description"] = what + " Shipped scene: " + scene["description"]
    scene["simulation"]["particle_radius"] = radius
    ts = scene["simulation"].setdefault("time_step", {})
    ts["max"] = min(ts.get("max", 0.005), stable_step(radius))
    # Meshes are referenced relative to the scene file, one folder up from here.
    for body in scene.get("rigid_bodies", []):
        if "mesh" in body and not os.path.isabs(body["mesh"]):
            body["mesh"] = "../" + body["mesh"]
    return scene


def river_blocks():
    height = bed_height()
    blocks = []
    nx = round((RIVER_X[1] - RIVER_X[0]) / BLOCK)
    nz = round((RIVER_Z[1] - RIVER_Z[0]) / BLOCK)
    volume = 0.0
    for i in range(nx):
        x0, x1 = RIVER_X[0] + i * BLOCK, RIVER_X[0] + (i + 1) * BLOCK
        surface = height(x0, 0.5) + RIVER_DEPTH  # the channel's centre line sets the water level
        for k in range(nz):
            z0, z1 = RIVER_Z[0] + k * BLOCK, RIVER_Z[0] + (k + 1) * BLOCK
            floor = max(height(x0 + (x1 - x0) * a / 10, z0 + (z1 - z0) * b / 10) for a in range(11) for b in range(11))
            if floor >= surface - 0.01:
                continue  # the bank is above the water here
            blocks.append({"min": [round(x0, 4), round(floor, 4), round(z0, 4)],
                           "max": [round(x1, 4), round(surface, 4), round(z1, 4)]})
            volume += (surface - floor) * BLOCK * BLOCK
    return blocks, volume


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(SCENES, "paper_scale")
    os.makedirs(out, exist_ok=True)
    scenes = {}
    scenes["dragons_1m"] = at_scale(load("dragons"), "dragons_1m", DRAGONS_RADIUS,
                                    "Paper scale (Fig. 1 right, about 1M particles), written by scripts/make_paper_scale.py.")
    scenes["propeller_1m"] = at_scale(load("propeller"), "propeller_1m", PROPELLER_RADIUS,
                                      "Paper scale (Fig. 5, about 1M particles), written by scripts/make_paper_scale.py.")
    blocks, volume = river_blocks()
    radius = round(0.5 * (volume * RIVER_FILL / RIVER_PARTICLES) ** (1 / 3), 6)
    river = at_scale(load("river"), "river_12m", radius,
                     "Paper scale (Fig. 1 left, about 12M particles), written by scripts/make_paper_scale.py: the "
                     "channel starts full, %.3f m^3 of water 0.1 m deep." % volume)
    river["fluid"]["blocks"] = blocks
    scenes["river_12m"] = river
    for name, scene in scenes.items():
        path = os.path.join(out, name + ".json")
        with open(path + ".tmp", "w") as f:
            json.dump(scene, f, indent=1, ensure_ascii=False)
            f.write("\n")
        os.replace(path + ".tmp", path)
        print("%s: r = %g m" % (path, scene["simulation"]["particle_radius"]))


if __name__ == "__main__":
    main()
