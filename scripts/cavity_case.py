#!/usr/bin/env python3
"""Writes one lid-driven cavity variant of assets/scenes/cavity_2d.json (used by validate_cavity.sh).

cavity_case.py BASE.json OUT.json RE RADIUS WALLS MODEL END_TIME FPS
  WALLS: akinci (the wall samples carry the lid velocity) | ghosts (effects.no_slip_walls)
  MODEL: viscous (nu Delta v only, nu_t = 0) | micropolar (nu inside the micropolar model, nu_t = 0.1, Theta = 2,
         eta = 0.125) | micropolar05 (the same with nu_t = 0.05) | csph (viscosity + XSPH 0.002) |
         vcsph (csph + vorticity confinement 0.1) | vcsph_walls (the same with walls_in_curl true: the wall samples
         enter omega) | mpsph (micropolar with nu_t = 0.05 + XSPH 0.002; the paper gives
         no nu_t for the cavity, 0.05 is the smallest value it uses, and 0.1 spins the cavity up, docs/cavity.md) | mpsph<nu_t>, e.g. mpsph0.01: the same with that nu_t
"""
import json
import sys

base, out, re, radius, walls, model, end_time, fps = sys.argv[1:9]
s = json.load(open(base))
nu = 1.0 / float(re)  # U = 1 m/s, L = 1 m
s["name"] = f"cavity_re{re}_{walls}_{model}_r{radius}"
s["description"] = f"validate_cavity.sh: Re = {re}, r = {radius} m, walls {walls}, model {model}"
s["simulation"]["particle_radius"] = float(radius)
s["simulation"]["end_time"] = float(end_time)
s["simulation"]["fps"] = float(fps)
# Explicit viscosity keeps the step below 0.25 (2r)^2/nu by itself (simulation.time_step.viscous; docs/cavity.md:
# at r = 5 mm and Re = 100 the CFL step alone reaches 0.5 (2r)^2/nu and particles leak through the lid's corners).
# "mpsph<nu_t>" (e.g. mpsph0.01): MPSPH with that transfer coefficient (the nu_t map of docs/cavity.md).
transfer = 0.05 if model in ("micropolar05", "mpsph") else 0.1
if model.startswith("mpsph") and model != "mpsph":
    transfer = float(model[len("mpsph"):])
    model = "mpsph"
micropolar = {"transfer": transfer, "inertia": 2.0, "omega_xsph": 0.125, "viscosity": nu}
effects = {}
if model == "viscous":
    effects["viscosity"] = {"nu": nu}
elif model in ("micropolar", "micropolar05"):
    effects["micropolar"] = micropolar
elif model in ("csph", "vcsph", "vcsph_walls"):
    effects["viscosity"] = {"nu": nu}
    effects["xsph"] = {"epsilon": 0.002}
    if model == "vcsph":
        effects["vorticity_confinement"] = {"epsilon": 0.1}
    if model == "vcsph_walls":
        effects["vorticity_confinement"] = {"epsilon": 0.1, "walls_in_curl": True}
elif model == "mpsph":
    effects["micropolar"] = micropolar
    effects["xsph"] = {"epsilon": 0.002}
else:
    sys.exit(f"unknown model {model}")
if walls == "ghosts":
    effects["no_slip_walls"] = {}
elif walls != "akinci":
    sys.exit(f"unknown walls {walls}")
s["effects"] = effects
with open(out + ".tmp", "w") as f:
    json.dump(s, f, indent=2)
    f.write("\n")
import os
os.replace(out + ".tmp", out)
