#!/usr/bin/env python3
"""Compares assets/scenes/spheric2_dam_break_3d.json (SPHERIC benchmark 2) with Kleefsman et al. (2005).

    python3 scripts/compare_spheric2.py OUT [--window 0.02] [--check]

OUT is the run's output folder (probes_pressure.csv and probes_gauges.csv; a run of the scene's full 6 s).
The experiment is assets/reference/kleefsman2005_spheric2.csv: pressures P1-P8 (Pa) on the box, P1-P4 on its
face towards the water and P5-P8 on its top, and water heights H1-H4 (m), H4 in the reservoir.

Pressures are compared raw (swirl's 1 kHz samples, which carry the particles' discrete hits) and smoothed with a
centred moving average of `window` seconds (20 ms: a transducer and its amplifier low-pass the impact; the
experiment is used as recorded). For each sensor:
  arrival      first t with p >= 1000 Pa (about rho g x 0.1 m: 10 % of the front's impact peak on P1, 15 x the
               +-70 Pa the transducers read before the water comes, and half the ~2 kPa of the top sensors'
               one event)
  peak, t_peak the largest p in the sensor's event window and when: [0.3, 1.5] s for P1-P4 (the front's impact
               on the box face), [1.2, 2.5] s for P5-P8 (the wave that comes back from the wall behind the box
               and covers its top; the splashes over the top before it do not load the experiment's sensors)
  impulse      the integral of p dt over that window (trapezoids), Pa s
  mean |dp|    mean over [0, 6] s of |p - p_exp| (p_exp interpolated linearly between the data's rows)
For each gauge (not smoothed: swirl samples them at 100 Hz and they are smooth already):
  arrival      first t with |h - h(0)| > 0.01 m (H1-H3: the front reaches the gauge; H4: the reservoir starts
               to drain)
  peak, t_peak the largest h in [0, 6] s for H1-H3, in [2, 6] s for H4 (the wave reflected back into the
               reservoir; its largest h is at t = 0)
  mean |dh|    mean over [0, 6] s of |h - h_exp|
With --check it exits 1 unless every measure in TOLERANCES is within its interval (the measures of the smoothed
pressures are the ones checked); TOLERANCES gives the reported run's values and why the bounds are what they are.
"""
import argparse
import os
import sys

from probe_series import Interpolator, read_columns, smooth

EXPERIMENT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "assets", "reference",
                          "kleefsman2005_spheric2.csv")
PRESSURES = ["P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8"]
GAUGES = ["H1", "H2", "H3", "H4"]
END = 6.0
ARRIVAL_PA, ARRIVAL_M = 1000.0, 0.01
WINDOWS = {p: (0.3, 1.5) for p in PRESSURES[:4]}
WINDOWS.update({p: (1.2, 2.5) for p in PRESSURES[4:]})
WINDOWS.update({"H1": (0.0, END), "H2": (0.0, END), "H3": (0.0, END), "H4": (2.0, END)})

# (sensor, measure): (kind, lo, hi, measured). kind "diff": swirl - experiment must lie in [lo, hi] (the measure's
# units); "ratio": swirl / experiment must lie in [lo, hi]. Checked on the smoothed pressures and the gauges.
# `measured` is what the reported run gave: the scene at its default r = 10 mm (82 350 particles, 6072 steps,
# 582 s on 2 threads); the run at r = 11 mm (61 875 particles) gave the values in the trailing comments, and passes
# too. Each interval holds perfect agreement (0 or 1), so a better solver never fails, and reaches past the
# measured values by a margin for run-to-run and resolution scatter (thread scheduling changes the order of the
# sums, and the impact is chaotic) that is smaller than a 0.1 s shift of an arrival or a 30 % change of P1's and
# P3's peak and impulse away from the experiment: a probe on the wrong face or side, a box in the wrong place, a
# front that is too slow or a pressure solve that under- or over-shoots the impact fails (scaling every pressure
# of the r = 11 mm run by 0.7 fails six measures).
# The top sensors P5-P7 are checked on their impulse and mean |dp| only: their ~2 kPa event is within the raw
# samples' noise, so their arrival and peak move with it. H3 (behind the box) is checked on its mean only: the
# splashes over the box fall on it, so its arrival is that of droplets.
TOLERANCES = {
    ("P1", "arrival"): ("diff", -0.05, 0.09, 0.033),  # r = 11 mm: 0.034
    ("P1", "peak"): ("ratio", 0.8, 1.4, 1.088),  # 1.273
    ("P1", "t_peak"): ("diff", -0.05, 0.10, 0.045),  # 0.039
    ("P1", "impulse"): ("ratio", 0.7, 1.15, 0.910),  # 0.970
    ("P1", "mean |dp|"): ("diff", 0.0, 750.0, 438.0),  # 484
    ("P3", "arrival"): ("diff", -0.05, 0.10, 0.038),  # 0.039
    ("P3", "peak"): ("ratio", 0.58, 1.2, 0.785),  # 0.723
    ("P3", "t_peak"): ("diff", -0.05, 0.13, 0.023),  # 0.069
    ("P3", "impulse"): ("ratio", 0.55, 1.2, 0.723),  # 0.703
    ("P3", "mean |dp|"): ("diff", 0.0, 650.0, 391.0),  # 407
    ("P5", "impulse"): ("ratio", 0.4, 1.2, 0.566),  # 0.570
    ("P5", "mean |dp|"): ("diff", 0.0, 500.0, 302.0),  # 315
    ("P7", "impulse"): ("ratio", 0.6, 1.2, 0.878),  # 0.822
    ("P7", "mean |dp|"): ("diff", 0.0, 400.0, 192.0),  # 210
    # Gauges as the default "contiguous" reading gives them (the values after the comment sign: the "highest"
    # reading of the first runs, spray included, at r = 10 mm).
    ("H1", "arrival"): ("diff", -0.05, 0.10, 0.064),  # 0.054
    ("H1", "mean |dh|"): ("diff", 0.0, 0.05, 0.030),  # 0.030
    ("H2", "arrival"): ("diff", -0.05, 0.10, 0.030),  # 0.030
    ("H2", "mean |dh|"): ("diff", 0.0, 0.05, 0.025),  # 0.036
    ("H3", "mean |dh|"): ("diff", 0.0, 0.08, 0.036),  # 0.045
    ("H4", "arrival"): ("diff", -0.06, 0.05, 0.014),  # -0.016
    ("H4", "peak"): ("diff", -0.12, 0.05, -0.037),  # -0.048
    ("H4", "t_peak"): ("diff", -0.10, 0.60, 0.330),  # 0.380
    ("H4", "mean |dh|"): ("diff", 0.0, 0.045, 0.024),  # 0.027
}


def measures(name, t, v, experiment=None):
    lo, hi = WINDOWS[name]
    inside = [(x, y) for x, y in zip(t, v) if lo <= x <= hi]
    peak_t, peak = max(inside, key=lambda s: s[1])
    if name.startswith("P"):
        arrival = next((x for x, y in zip(t, v) if y >= ARRIVAL_PA and x <= END), float("nan"))
        impulse = sum(0.5 * (ya + yb) * (xb - xa) for (xa, ya), (xb, yb) in zip(inside, inside[1:]))
        m = {"arrival": arrival, "peak": peak, "t_peak": peak_t, "impulse": impulse}
    else:
        arrival = next((x for x, y in zip(t, v) if abs(y - v[0]) > ARRIVAL_M and x <= END), float("nan"))
        m = {"arrival": arrival, "peak": peak, "t_peak": peak_t}
    if experiment is not None:
        f = Interpolator(*experiment)
        d = [abs(y - f(x)) for x, y in zip(t, v) if x <= END and f(x) is not None]
        m["mean |dp|" if name.startswith("P") else "mean |dh|"] = sum(d) / len(d)
    return m


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="the run's output folder (probes_pressure.csv, probes_gauges.csv)")
    ap.add_argument("--window", type=float, default=0.02, help="moving-average window for the pressures, s")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    sim_p = read_columns(os.path.join(a.out, "probes_pressure.csv"), PRESSURES)
    sim_h = read_columns(os.path.join(a.out, "probes_gauges.csv"), GAUGES)
    exp = read_columns(EXPERIMENT, PRESSURES + GAUGES)
    for sim in (sim_p, sim_h):
        if sim["time_s"][-1] < END - 0.02:
            sys.exit(f"compare_spheric2: the run ends at t = {sim['time_s'][-1]:.2f} s; the measures need {END} s")
    te = exp["time_s"]
    ms = int(round(a.window * 1000))
    print("SPHERIC benchmark 2 (Kleefsman et al. 2005) against assets/scenes/spheric2_dam_break_3d.json")
    print(f"{'sensor':<7}{'measure':<11}{'experiment':>11}{'swirl raw':>11}{'smoothed ' + str(ms) + ' ms':>15}")
    failed = []
    for name in PRESSURES + GAUGES:
        sim = sim_p if name.startswith("P") else sim_h
        t, v = sim["time_s"], sim[name]
        e = measures(name, te, exp[name])
        raw = measures(name, t, v, (te, exp[name]))
        sm = measures(name, t, smooth(t, v, a.window), (te, exp[name])) if name.startswith("P") else raw
        for k, x in raw.items():
            ev = e.get(k, 0.0)
            fmt = "{:>11.3f}" if k in ("arrival", "t_peak") or name.startswith("H") else "{:>11.0f}"
            if k == "impulse":
                fmt = "{:>11.1f}"
            smooth_col = (fmt.format(sm[k]) + "    ") if name.startswith("P") else f"{'(raw)':>15}"
            print(f"{name:<7}{k:<11}" + fmt.format(ev) + fmt.format(x) + smooth_col)
            tol = TOLERANCES.get((name, k))
            if tol is None:
                continue
            kind, lo, hi, _ = tol
            x = sm[k] - ev if kind == "diff" else (sm[k] / ev if ev else float("nan"))
            if not lo <= x <= hi:  # NaN (no arrival, no data) fails too
                what = "swirl - experiment" if kind == "diff" else "swirl / experiment"
                failed.append(f"{name} {k}: {what} = {x:.4g}, allowed [{lo}, {hi}]")
    if a.check and failed:
        print("compare_spheric2: outside the tolerances: " + "; ".join(failed))
        return 1
    if a.check:
        print("compare_spheric2: within the tolerances")
    return 0


if __name__ == "__main__":
    sys.exit(main())
