#!/usr/bin/env python3
"""The 2D dam break of assets/scenes/dam_break_2d.json against the surge-front measurements of

    S. Koshizuka and Y. Oka, "Moving-particle semi-implicit method for fragmentation of incompressible fluid",
    Nucl. Sci. Eng. 123 (1996) 421-434 (column L = 0.146 m wide, 2L high; Z = x_front/L over T = t sqrt(2g/L)),

as shipped in assets/reference/koshizuka_oka1996_surge_front.csv (digitised by the PySPH authors). Prints a table
of Z at the measured times and, with matplotlib installed (Debian: python3-matplotlib), plots Z(T) next to the
experiment and their MPS result.

    PYTHONPATH=build/python python3 examples/dam_break_surge.py [--radius 0.004] [--plot surge.png]

The front is measured as `swirl study accuracy` measures it (surge_front below); docs/validation.md has the
study's figures: the simulated front runs ahead of the experiment at every radius (0.30-0.33 L RMS), and at
the default r = 2 mm it reaches the far wall (Z = 4) at about the last measured time.
"""

import argparse
import csv
import math
import os
import sys

import numpy as np

import swirl

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
L = 0.146  # m: the column width of the scene and the experiment
G = 9.81   # m/s²


def read_reference(path):
    """{kind: (T array, Z array)} of the Koshizuka & Oka table (lines starting with # are its citation)."""
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    out = {}
    for kind in ("experiment", "mps"):
        sel = [r for r in rows if r["kind"] == kind]
        out[kind] = (np.array([float(r["T_sqrt2g_over_L"]) for r in sel]),
                     np.array([float(r["Z_front_over_L"]) for r in sel]))
    return out


def surge_front(sim, min_neighbors=7, candidates=200):
    """x of the surge front + r (the particle's extent), m: the rightmost particle that is part of the flow, not
    spray, as `swirl study accuracy` measures it (app/analysis/study_run.cpp): one with at least `min_neighbors`
    fluid and wall neighbors within the kernel support h = 4r, the count below which the solver treats a particle
    as spray (fluid/settings.h, 7 in 2D). Only the rightmost candidates are checked (all would be n² distances)."""
    x = sim.x[:, :2].astype(np.float64)  # views read again at every call: the store re-sorts as it steps
    walls = sim.boundary_x[:, :2].astype(np.float64)
    h2 = sim.support_radius ** 2
    order = np.argsort(x[:, 0])[::-1][:candidates]
    for i in order:
        fluid = np.count_nonzero(((x - x[i]) ** 2).sum(axis=1) < h2) - 1
        wall = np.count_nonzero(((walls - x[i]) ** 2).sum(axis=1) < h2)
        if fluid + wall >= min_neighbors:
            return x[i, 0] + sim.particle_radius
    return x[order[0], 0] + sim.particle_radius


def run(radius, t_end, samples):
    overrides = [] if radius is None else ["simulation.particle_radius=%g" % radius]
    sim = swirl.Scene.load(os.path.join(ROOT, "assets/scenes/dam_break_2d.json"), overrides)
    print("dam break: %d particles, r = %g m" % (len(sim), sim.particle_radius), file=sys.stderr)
    T, Z = [0.0], [surge_front(sim) / L]
    for t in np.linspace(0, t_end, samples + 1)[1:]:
        sim.run_to(t)
        T.append(sim.time * math.sqrt(2 * G / L))
        Z.append(surge_front(sim) / L)
    return np.array(T), np.array(Z)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--radius", type=float, help="particle radius, m (default: the scene's, 2 mm)")
    ap.add_argument("--plot", default="dam_break_surge.png", help="PNG to write when matplotlib is present")
    ap.add_argument("--reference", default=os.path.join(ROOT, "assets/reference/koshizuka_oka1996_surge_front.csv"))
    args = ap.parse_args()
    ref = read_reference(args.reference)
    T_exp, Z_exp = ref["experiment"]
    t_end = T_exp.max() / math.sqrt(2 * G / L)  # the last measurement, before the front reaches the far wall
    T, Z = run(args.radius, t_end, 40)

    print("%8s %10s %10s %10s" % ("T", "Z_exp", "Z_swirl", "diff"))
    Z_at = np.interp(T_exp, T, Z)
    for te, ze, zs in zip(T_exp, Z_exp, Z_at):
        print("%8.3f %10.3f %10.3f %+10.3f" % (te, ze, zs, zs - ze))
    print("RMS difference to the experiment: %.3f L" % math.sqrt(np.mean((Z_at - Z_exp) ** 2)))

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed (python3-matplotlib): table only", file=sys.stderr)
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(T, Z, "-", label="swirl (r = %g mm)" % (1000 * (args.radius or 0.002)))
    ax.plot(T_exp, Z_exp, "o", label="Koshizuka & Oka 1996, experiment")
    ax.plot(*ref["mps"], "--", label="Koshizuka & Oka 1996, MPS")
    ax.set_xlabel("T = t sqrt(2g/L)")
    ax.set_ylabel("Z = x_front / L")
    ax.legend()
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.plot, dpi=120)
    print("wrote " + args.plot, file=sys.stderr)


if __name__ == "__main__":
    main()
