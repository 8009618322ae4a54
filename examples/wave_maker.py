#!/usr/bin/env python3
"""A piston wave-maker driven from Python: a kinematic paddle at the left of a 2D flume follows a stroke that this
script computes, x(t) = x0 + A (1 - cos(2 pi f t)) / 2, and the script reads back, frame by frame, the fluid's
force on the paddle (N per metre of depth; at rest the still water's ρ g d²/2 = 441 N/m pushes on its wet face), the
power it puts into the water, and the water height at a gauge.

The motion is handed over as the body's keyframed `path` (rigid_bodies[].path, linearly interpolated), built
here before the run: the Python API sets a body's motion through the scene, not while it runs (there is no
call that changes a body's velocity between steps; docs/python.md).

    PYTHONPATH=build/python python3 examples/wave_maker.py [--radius 0.01] [--end-time 2] [--frames-out DIR]
"""

import argparse
import math
import sys

import numpy as np

import swirl

DEPTH = 0.3    # m, still water
LENGTH = 2.0   # m, flume
HEIGHT = 0.6   # m, flume walls
STROKE = 0.08  # m, A
FREQ = 1.0     # Hz, f
X0 = 0.1       # m, paddle centre at rest


def paddle_path(end_time, keyframes_per_second=50):
    times = np.arange(0, end_time + 1e-9, 1.0 / keyframes_per_second)
    x = X0 + STROKE * (1 - np.cos(2 * math.pi * FREQ * times)) / 2
    return [{"time": float(t), "position": [float(p), DEPTH / 2 + 0.11]} for t, p in zip(times, x)]


def flume(radius, end_time):
    """The scene as a dict: the same document a scene file holds (docs/scene_format.md)."""
    return {
        "name": "wave_maker",
        "simulation": {"dimension": 2, "particle_radius": radius, "end_time": end_time, "fps": 20,
                       "time_step": {"max": 0.002}},
        "fluid": {"blocks": [{"min": [X0 + 0.05, 0], "max": [LENGTH, DEPTH]}]},
        "boundaries": [{"shape": "box", "min": [0, 0], "max": [LENGTH, HEIGHT], "inside": True}],
        "rigid_bodies": [{"name": "paddle", "shape": "box", "size": [0.04, DEPTH + 0.2], "type": "kinematic",
                          "position": [X0, DEPTH / 2 + 0.11], "path": paddle_path(end_time)}],
        "effects": {"gravity": {"g": [0, -9.81]}, "xsph": {"epsilon": 0.05}},
    }


def gauge_height(sim, x_gauge, width):
    """Free-surface height at x_gauge: the highest particle within `width` of it (+ r), m."""
    x = sim.x  # read again every time: the view is only valid until the next step
    near = np.abs(x[:, 0] - x_gauge) < width
    return float(x[near, 1].max()) + sim.particle_radius if near.any() else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--radius", type=float, default=0.01, help="particle radius, m")
    ap.add_argument("--end-time", type=float, default=2.0, help="s")
    ap.add_argument("--frames-out", help="write particles.NNNN.ply here each frame")
    args = ap.parse_args()
    sim = swirl.Scene.from_dict(flume(args.radius, args.end_time))
    print("wave maker: %d particles" % len(sim), file=sys.stderr)
    gauge = 1.0  # m from the left wall
    print("%6s %9s %10s %10s %9s %9s" % ("t_s", "paddle_x", "Fx_N/m", "power_W/m", "eta_m", "gauge_m"))
    for k in range(1, int(round(args.end_time * sim.fps)) + 1):
        sim.run_to(k / sim.fps)
        p = sim.body("paddle")
        # The fluid pushes back on the paddle with fluid_force; the paddle's power into the water is -F·V.
        power = -sum(f * v for f, v in zip(p["fluid_force"], p["velocity"]))
        h = gauge_height(sim, gauge, 2 * sim.particle_radius)
        print("%6.2f %9.4f %10.2f %10.3f %+9.4f %9.4f" % (sim.time, p["origin"][0], p["fluid_force"][0], power,
                                                       h - DEPTH, h))
        if args.frames_out:
            sim.write_frame(args.frames_out)


if __name__ == "__main__":
    main()
