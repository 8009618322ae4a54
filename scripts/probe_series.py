"""What the probe comparisons share (scripts/compare_buchner.py, scripts/compare_spheric2.py): reading probe and
experiment CSVs, the centred running mean that stands for a transducer's low-pass, and linear interpolation."""
import csv
import os
import sys


def read_columns(path, names):
    """{"time_s": [...], name: [...]} from a CSV with `#` comment lines first; a probe column may carry its unit
    (NAME_Pa, NAME_m). Exits naming the calling script and the file when a column is missing."""
    who = os.path.splitext(os.path.basename(sys.argv[0]))[0]
    with open(path, newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    if not rows:
        sys.exit(f"{who}: {path} has no rows")
    out = {"time_s": [float(r["time_s"]) for r in rows]}
    for n in names:
        col = next((c for c in (n, n + "_Pa", n + "_m") if c in rows[0]), None)
        if col is None:
            sys.exit(f"{who}: {path} has no column {n}")
        out[n] = [float(r[col]) for r in rows]
    return out


def smooth(t, p, window):
    """The centred running mean of p over [t - window/2, t + window/2] at every t (window <= 0: p itself)."""
    if window <= 0:
        return p
    out, lo, hi, total = [], 0, 0, 0.0
    for ti in t:
        while hi < len(t) and t[hi] <= ti + window / 2 + 1e-12:
            total += p[hi]
            hi += 1
        while t[lo] < ti - window / 2 - 1e-12:
            total -= p[lo]
            lo += 1
        out.append(total / (hi - lo))
    return out


class Interpolator:
    """Linear interpolation in a time series, for increasing query times; None outside it."""

    def __init__(self, t, v):
        self.t, self.v, self.i = t, v, 0

    def __call__(self, x):
        t, v = self.t, self.v
        if x < t[0] or x > t[-1]:
            return None
        while self.i + 1 < len(t) - 1 and t[self.i + 1] < x:
            self.i += 1
        a, b = t[self.i], t[self.i + 1]
        return v[self.i] if b == a else v[self.i] + (v[self.i + 1] - v[self.i]) * (x - a) / (b - a)
