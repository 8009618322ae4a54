#!/usr/bin/env python3
"""Compares the far-wall pressure of assets/scenes/buchner_dam_break_2d.json with Buchner (2002).

    python3 scripts/compare_buchner.py OUT/probes_pressure.csv [--probe P1] [--window 0.02] [--check]

Reads the probe's column (Pa over s), makes it non-dimensional (p/(rho g H) over T = t sqrt(g/H), H = 0.6 m),
smooths it with a centred moving average of `window` seconds (a transducer and its amplifier low-pass the
impact; SPH's raw 1 kHz samples carry the particles' discrete hits, docs/validation.md) and prints, for the
raw and the smoothed curve beside the experiment (assets/reference/buchner2002_P1_pressure.csv):
  arrival     first T with p/(rho g H) >= 0.3
  first peak  max over T in [2.4, 3.5] (the impact)
  second peak max over T in [5, 6.5] (the plunging wave's return)
  mean        mean over T in [2.4, 6.5]
  mean |dp|   mean over T in [2.4, 6.5] of |p - p_exp| (p_exp interpolated linearly between the data points)
With --check it exits 1 unless the smoothed curve is within the tolerances of TOLERANCES (docs/validation.md
gives the measured figures and why the bounds are what they are).
"""
import argparse
import math
import os
import sys

from probe_series import Interpolator, read_columns, smooth

H, G, RHO = 0.6, 9.81, 1000.0
EXPERIMENT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "assets", "reference",
                          "buchner2002_P1_pressure.csv")
# measure: (largest allowed |ours - experiment|, absolute in the measure's own units)
TOLERANCES = {"arrival": 0.25, "first peak": 0.2, "second peak": 0.2, "mean": 0.08, "mean |dp|": 0.15}


def measures(T, p, experiment):
    def window(a, b):
        return [v for x, v in zip(T, p) if a <= x <= b]
    arrival = next((x for x, v in zip(T, p) if v >= 0.3), float("nan"))
    m = {"arrival": arrival, "first peak": max(window(2.4, 3.5)), "second peak": max(window(5.0, 6.5)),
         "mean": sum(window(2.4, 6.5)) / len(window(2.4, 6.5))}
    if experiment:
        f = Interpolator([x for x, _ in experiment], [v for _, v in experiment])
        d = [abs(v - f(x)) for x, v in zip(T, p) if 2.4 <= x <= 6.5 and f(x) is not None]
        m["mean |dp|"] = sum(d) / len(d)
    return m


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv", help="probes_pressure.csv of the run")
    ap.add_argument("--probe", default="P1")
    ap.add_argument("--window", type=float, default=0.02, help="moving-average window, s")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    run, data = read_columns(a.csv, [a.probe]), read_columns(EXPERIMENT, ["P1"])
    t, p, te, pe = run["time_s"], run[a.probe], data["time_s"], data["P1"]
    scale_t, scale_p = math.sqrt(G / H), RHO * G * H
    T = [x * scale_t for x in t]
    experiment = sorted((x * scale_t, v / scale_p) for x, v in zip(te, pe))
    if T[-1] < 6.5:
        sys.exit(f"compare_buchner: the run ends at T = {T[-1]:.2f}; the measures need T = 6.5")
    exp = measures([x for x, _ in experiment], [v for _, v in experiment], None)
    raw = measures(T, [v / scale_p for v in p], experiment)
    smoothed = measures(T, [v / scale_p for v in smooth(t, p, a.window)], experiment)
    print(f"Buchner (2002) sensor P1 against probe {a.probe}: p/(rho g H) over T = t sqrt(g/H)")
    print(f"{'measure':<12} {'experiment':>10} {'raw':>8} {'smoothed ' + str(int(a.window * 1000)) + ' ms':>15}")
    failed = []
    for k, v in smoothed.items():
        e = exp.get(k, 0.0 if k == "mean |dp|" else float("nan"))
        print(f"{k:<12} {e:>10.3f} {raw[k]:>8.3f} {v:>15.3f}")
        if not abs(v - e) <= TOLERANCES[k]:
            failed.append(f"{k}: {v:.3f} against {e:.3f} (allowed ±{TOLERANCES[k]})")
    if a.check and failed:
        print("compare_buchner: outside the tolerances: " + "; ".join(failed))
        return 1
    if a.check:
        print("compare_buchner: within the tolerances")
    return 0


if __name__ == "__main__":
    sys.exit(main())
