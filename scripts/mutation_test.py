#!/usr/bin/env python3
"""Mutation testing: does the test suite notice small physics mistakes? (scripts/mutation_test.sh is the entry point.)

Each mutant is one exact text replacement in one file (the original text must occur exactly once, or the run
stops). The tree is copied to a scratch directory (the working tree, tracked and untracked-but-not-ignored files;
the real tree is never modified), built there once, then for each mutant: the previous mutant is reverted, this
one applied, the build is incremental (one build directory for all mutants), and tests are run. A mutant is
killed when a test fails (or times out); one that passes everything survived.

  --subset       run each mutant's own ctest -R regex (the tests that look at what it breaks) instead of the
                 whole default suite; a mutant surviving its subset is rerun against the whole default suite
                 before it is reported as a survivor
  --only REGEX   only the mutants whose name matches
  --list         print the mutants and their subsets, run nothing
  --work DIR     scratch directory (default /tmp/swirl_mutant): DIR/src the copy, DIR/build its build
  --jobs N       build and ctest parallelism (default 2)
  --report FILE  also write the report (Markdown table) there
  --exclude REGEX  leave these tests out everywhere (ctest -E), e.g. to see what the suite caught before they
                 were added
  --no-baseline  skip running the tests on the unmutated copy first (they must pass there; the default checks)
"""
import argparse
import filecmp
import os
import re
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The default suite, as scripts/test.sh runs it.
DEFAULT_SUITE = ["-LE", "validation|stress_long"]

STRESS_SHORT = r"Cases/StressShort\."


class Mutant:
    def __init__(self, name, path, original, replacement, subset, what):
        self.name, self.path, self.original, self.replacement = name, path, original, replacement
        self.subset = subset  # ctest -R regex
        self.what = what      # one line: the mistake it stands for


MUTANTS = [
    Mutant("body_force_x1.02", "coupling/rigid_coupling.cpp",
           "    reactions->accumulate(force_, moment_);\n",
           "    reactions->accumulate(force_, moment_);\n    for (Vec3d& f : force_) f *= 1.02;\n",
           r"RigidCoupling\.|OutputContent\.", "the fluid force handed to the bodies is 2 % too large"),
    Mutant("boundary_psi_x1.02", "fluid/boundary.cpp",
           "return sum > Real(0) ? Real(1) / sum : Real(0);",
           "return sum > Real(0) ? Real(1.02) / sum : Real(0);",
           r"BoundaryVolume|LatticeDensity|HydrostaticColumn|RigidCoupling\.Sub",
           "the Akinci boundary volume ψ = 1/ΣW is 2 % too large"),
    Mutant("gravity_x1.01", "fluid/effects/gravity.cpp",
           "const Vec3 g = g_.cast<Real>();",
           "const Vec3 g = (1.01 * g_).cast<Real>();",
           r"OutputContent\.|HydrostaticColumn|RigidCoupling\.(Sub|Static|Floating|HalfDensity)",
           "the fluid falls with 1.01 g (the bodies with g)"),
    Mutant("xsph_sign", "fluid/effects/xsph.cpp",
           "dv[i] = eps * s;",
           "dv[i] = -eps * s;",
           r"Xsph|HydrostaticColumn|DamBreak|RigidCoupling\.Floating|" + STRESS_SHORT,
           "XSPH pushes each velocity away from its neighbours' mean instead of towards it"),
    Mutant("micropolar_transfer_sign", "fluid/effects/micropolar.cpp",
           "const Real linearFactor = s_.curl == MicropolarCurl::Symmetric ? -rho0 * transfer : transfer;",
           "const Real linearFactor = s_.curl == MicropolarCurl::Symmetric ? rho0 * transfer : -transfer;",
           r"^Micropolar\.|EnergyOutput|MicropolarBounded\.(Exchanges|LidDriven|Motor)",
           "the linear micropolar transfer (∇×ω on v) has the wrong sign"),
    Mutant("ghost_velocity_unmirrored", "fluid/wall_ghosts.cpp",
           "        im.velocitySign = k % 2 ? Real(-1) : Real(1);\n"
           "        im.velocityOffset = k % 2 ? Vec3((2.0 / k) * sumVelocity.cast<Real>()) : Vec3::Zero();\n",
           "        im.velocitySign = Real(1);\n        im.velocityOffset = Vec3::Zero();\n",
           r"WallGhosts|NoSlipWalls|LidDrivenCavity", "a no-slip ghost carries v instead of 2 v_wall − v"),
    Mutant("cg_warm_start_dropped", "fluid/dfsph.cpp",
           "    if (warmStart > 0) {\n",
           "    if (false && warmStart > 0) {\n",
           r"HydrostaticColumn|Checkpoint|DamBreak|Determinism|WarmStart|" + STRESS_SHORT,
           "the pressure solves start from zero instead of last step's pressure"),
    Mutant("neighbor_cell_run_skipped", "fluid/neighborhood.cpp",
           "            for (int run = 0; run < runs; ++run)\n",
           "            for (int run = 1; run < runs; ++run)\n",
           r"NeighborSearch|LatticeDensity", "the neighbour search skips one row of cells"),
    Mutant("checkpoint_drops_kappa", "app/run/checkpoint.cpp",
           "        w.bytes(f->rawData(), store.size() * f->elementBytes());\n",
           "        if (f->name() == \"dfsph.kappa\") w.out.append(store.size() * f->elementBytes(), '\\0');\n"
           "        else w.bytes(f->rawData(), store.size() * f->elementBytes());\n",
           r"Checkpoint|Interrupt", "a checkpoint writes the pressure warm-start field as zeros"),
    Mutant("body_force_average_skips_a_step", "coupling/rigid_coupling.cpp",
           "        forceImpulse_[k] += force_[k] * dt;\n",
           "        if (averagedTime_ > 0) forceImpulse_[k] += force_[k] * dt;\n",
           r"RigidCoupling\.|OutputContent\.|Checkpoint", "the frame-averaged body force leaves out the frame's first step"),
    Mutant("viscosity_x1.05", "fluid/effects/viscosity.cpp",
           "[&](std::size_t i) { a[i] += nu * laplacian(ops, i, v, vb); });",
           "[&](std::size_t i) { a[i] += Real(1.05) * nu * laplacian(ops, i, v, vb); });",
           r"Viscosity|Viscous|NoSlipWalls|LidDrivenCavity", "the viscous acceleration ν Δv is 5 % too strong"),
    Mutant("density_tolerance_x10", "fluid/dfsph.cpp",
           "    const double tolerance = ps.maxDensityErrorPercent * 0.01;\n",
           "    const double tolerance = ps.maxDensityErrorPercent * 0.1;\n",
           r"QuickStudy|HydrostaticColumn|DamBreak|OutputContent\.|" + STRESS_SHORT,
           "the constant-density solve stops at 10 × its tolerance"),
    Mutant("pressure_reaction_drops_divergence", "fluid/dfsph.cpp",
           "        const double k = double(kd[i]) + wv * double(kv[i]);\n",
           "        const double k = double(kd[i]);\n",
           r"RigidCoupling\.", "the bodies feel the density solve's pressure but not the divergence solve's"),
    Mutant("cfl_x1.5", "fluid/simulation.cpp",
           "return std::clamp(ts.cflFactor * 0.4 * settings_.spacing() / maxSpeed, ts.minStep, longest);",
           "return std::clamp(ts.cflFactor * 0.6 * settings_.spacing() / maxSpeed, ts.minStep, longest);",
           r"CflTimeStep|ViscousTimeStep|OutputContent\.|DamBreak", "the CFL step is 1.5 × too long"),
    Mutant("ply_vy_column_from_vz", "app/output/ply_writer.cpp",
           '{"vy", [=](std::size_t i) { return float(v[i][1]); }},',
           '{"vy", [=](std::size_t i) { return float(v[i][2]); }},',
           r"OutputContent\.|cli\.|LidDrivenCavity|CavityField", "the PLY writer puts v_z in the vy column"),
    Mutant("body_spin_torque_dropped", "fluid/effects/micropolar_body_spin.cpp",
           "        reactions->addTorque(std::int32_t(body), torque_[body]);\n",
           "",
           r"MicropolarBodySpin|MicropolarBounded\.Motor", "the spin exchange changes the fluid's ω but the body never feels the torque"),
    Mutant("omega_smoothing_weight_paper", "fluid/effects/micropolar.cpp",
           "s.smooth += ((ii + ij) * Wj[n]) * (wj - wi);",
           "s.smooth += ((ij + ij) * Wj[n]) * (wj - wi);",
           r"MicropolarBodySpin|^Micropolar\.", "the ω smoothing weighs pairs by m/ρ_j (not symmetric: makes or loses spin)"),
    # A header included almost everywhere: last, so that reverting it costs no second full rebuild.
    Mutant("kernel_sigma_2d_x1.01", "fluid/kernel.h",
           "sigma_ = Real(40.0 / (7.0 * pi * h * h));",
           "sigma_ = Real(1.01 * 40.0 / (7.0 * pi * h * h));",
           r"CubicSplineKernel|LatticeDensity|BoundaryVolume", "the 2D kernel's normalisation σ is 1 % too large"),
]


def log(msg):
    print(msg, flush=True)


def source_files():
    out = subprocess.run(["git", "-C", ROOT, "ls-files", "-z", "-co", "--exclude-standard"], check=True,
                         capture_output=True).stdout
    return [f for f in out.decode().split("\0") if f and os.path.isfile(os.path.join(ROOT, f))]


def sync_tree(dest):
    """Copies the working tree into dest, touching only files whose content differs (keeps the build incremental)."""
    files = source_files()
    keep = set(files)
    changed = 0
    for f in files:
        src, dst = os.path.join(ROOT, f), os.path.join(dest, f)
        if os.path.exists(dst) and filecmp.cmp(src, dst, shallow=False):
            continue
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        shutil.copy2(src, dst)
        os.utime(dst)  # newer than any object built from an older copy
        changed += 1
    for dirpath, _, names in os.walk(dest):
        for n in names:
            rel = os.path.relpath(os.path.join(dirpath, n), dest)
            if rel not in keep:
                os.remove(os.path.join(dest, rel))
    return changed


def replace_once(path, old, new, name):
    """Applies one mutant; returns the file's text before it (to revert to)."""
    text = open(path, encoding="utf-8").read()
    count = text.count(old)
    if count != 1:
        raise SystemExit(f"mutant {name}: the original text occurs {count} times in {path} (must be exactly once):\n{old}")
    write(path, text.replace(old, new))
    return text


def write(path, text):
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)
    os.utime(path)


def wait_for_other_builds():
    """On a shared machine one build runs at a time: wait while someone else's make or ninja runs."""
    waited = 0
    while subprocess.run(["pgrep", "-x", "make|gmake|ninja"], capture_output=True).returncode == 0:
        if waited == 0:
            log("mutation_test: another build is running on this machine; waiting for it")
        time.sleep(15)
        waited += 15
    return waited


def build(build_dir, jobs, targets):
    cmd = ["nice", "cmake", "--build", build_dir, "-j", str(jobs), "--target", *targets]
    for attempt in range(60):
        wait_for_other_builds()
        r = subprocess.run(cmd, capture_output=True, text=True)
        out = r.stdout[-4000:] + r.stderr[-4000:]
        # A build stopped from outside (on a shared machine a build may be stopped while another job runs) is
        # not the mutant's fault: wait a minute and go on where it stopped.
        if r.returncode == 0 or not re.search(r"\] (Terminated|Killed)|Error 143|Error 137", out):
            break
        log(f"mutation_test: the build was stopped from outside; again in a minute ({attempt + 1})")
        time.sleep(60)
    return r.returncode == 0, out


EXCLUDE = []


def run_ctest(build_dir, jobs, selection, timeout):
    for attempt in range(10):
        result = run_ctest_once(build_dir, jobs, selection, timeout)
        # A test ended by a signal from outside (not a crash of its own, not a timeout) is run again.
        outside = [f for f in result[1] if re.search(r"\((Subprocess killed|Child killed|Interrupt|\*\*\*Exception: Other)", f)]
        if not outside:
            return result
        log(f"mutation_test: {', '.join(outside)} stopped from outside; running the tests again in a minute")
        time.sleep(60)
    return result


def run_ctest_once(build_dir, jobs, selection, timeout):
    cmd = ["nice", "ctest", "-j", str(jobs), "--timeout", str(timeout), *selection, *EXCLUDE]
    r = subprocess.run(cmd, cwd=build_dir, capture_output=True, text=True)
    out = r.stdout + r.stderr
    failed = []
    tail = out.split("The following tests FAILED:", 1)
    for line in (tail[1] if len(tail) == 2 else "").splitlines():
        # "  12 - NAME (Failed)", or for a parametrised test "  12 - NAME  # GetParam() = 2 (Failed)"
        m = re.match(r"\s*\d+ - (\S+).*\(([^()]*)\)\s*$", line)
        if m:
            failed.append(m.group(1) + ("" if m.group(2) == "Failed" else f" ({m.group(2)})"))
    ran = re.search(r"tests passed, (\d+) tests failed out of (\d+)", out)
    total = int(ran.group(2)) if ran else 0
    if total == 0 and "No tests were found" in out:
        raise SystemExit(f"ctest {' '.join(selection)}: no tests match")
    if r.returncode != 0 and not failed:
        # ctest failed without naming a test (an error of ctest itself): say so rather than report a kill.
        lines = [l for l in out.splitlines() if l.strip()]
        failed.append(f"(ctest exit {r.returncode}: {lines[-1] if lines else 'no output'})")
    return r.returncode == 0, failed, total


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--subset", action="store_true")
    ap.add_argument("--only", default="")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--work", default="/tmp/swirl_mutant")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=int, default=600, help="per-test timeout, s (a timeout kills the mutant)")
    ap.add_argument("--report", default="")
    ap.add_argument("--exclude", default="")
    ap.add_argument("--no-baseline", action="store_true")
    a = ap.parse_args()
    mutants = [m for m in MUTANTS if re.search(a.only, m.name)]
    if a.exclude:
        EXCLUDE.extend(["-E", a.exclude])
    if a.list:
        for m in mutants:
            log(f"{m.name}: {m.path}: {m.what}\n    subset: ctest -R '{m.subset}'")
        return 0
    # Every original text must be in the tree exactly once before anything is built.
    for m in mutants:
        count = open(os.path.join(ROOT, m.path), encoding="utf-8").read().count(m.original)
        if count != 1:
            raise SystemExit(f"mutant {m.name}: the original text occurs {count} times in {m.path}")

    src, bld = os.path.join(a.work, "src"), os.path.join(a.work, "build")
    os.makedirs(src, exist_ok=True)
    t0 = time.time()
    log(f"mutation_test: copying the working tree to {src} ({sync_tree(src)} files changed)")
    subprocess.run(["nice", "cmake", "-S", src, "-B", bld, "-DCMAKE_BUILD_TYPE=Release"], check=True,
                   stdout=subprocess.DEVNULL)
    targets = ["swirl", "swirl_tests", "swirl_stress_tests"]
    ok, out = build(bld, a.jobs, targets)
    if not ok:
        raise SystemExit("mutation_test: the unmutated tree does not build:\n" + out)
    log(f"mutation_test: unmutated build done ({time.time() - t0:.0f} s)")
    # The unmutated tree must pass what the mutants are judged by.
    if not a.no_baseline:
        # Top-level alternatives joined as they are: ctest's regular expressions allow 10 groups at most.
        baseline = DEFAULT_SUITE if not a.subset else ["-R", "|".join(m.subset for m in mutants)]
        passed, failed, total = run_ctest(bld, a.jobs, baseline, a.timeout)
        if not passed:
            raise SystemExit(f"mutation_test: the unmutated tree fails {failed}: fix that first")
        log(f"mutation_test: unmutated tree passes its {total} tests ({time.time() - t0:.0f} s)")

    rows = []
    previous = None  # (path, text before the mutant)
    for m in mutants:
        t1 = time.time()
        if previous:  # revert the previous mutant; this build then covers both changes
            write(*previous)
        path = os.path.join(src, m.path)
        previous = (path, replace_once(path, m.original, m.replacement, m.name))
        ok, out = build(bld, a.jobs, targets)
        if not ok:
            log(f"mutant {m.name}: does not build (not counted)\n{out}")
            rows.append((m, "does not build", [], time.time() - t1))
            continue
        how = "subset" if a.subset else "default suite"
        passed, failed, total = run_ctest(bld, a.jobs, ["-R", m.subset] if a.subset else DEFAULT_SUITE, a.timeout)
        if passed and a.subset:  # confirm against everything the default suite runs
            how = "default suite"
            passed, failed, total = run_ctest(bld, a.jobs, DEFAULT_SUITE, a.timeout)
        status = "survived" if passed else "killed"
        dt = time.time() - t1
        if passed:
            log(f"mutant {m.name}: survived ({how}, {total} tests, {dt:.0f} s)")
        else:
            log(f"mutant {m.name}: killed by {', '.join(failed)} ({how}: {len(failed)} of {total} failed, {dt:.0f} s)")
        rows.append((m, status + f" ({how})", failed, dt))
    if previous:  # the copy is left unmutated (its build is then one mutant behind until the next run)
        write(*previous)

    counted = [r for r in rows if not r[1].startswith("does not build")]
    killed = [r for r in counted if r[1].startswith("killed")]
    wall = time.time() - t0
    rate = 100.0 * len(killed) / max(1, len(counted))
    log(f"mutation_test: {len(killed)} of {len(counted)} mutants killed ({rate:.0f} %), {wall / 60:.1f} min wall")
    if a.report:
        with open(a.report, "w") as f:
            f.write("| mutant | what it breaks | result | killed by |\n|---|---|---|---|\n")
            for m, status, failed, dt in rows:
                f.write(f"| `{m.name}` ({m.path}) | {m.what} | {status}, {dt:.0f} s | {', '.join(failed) or '—'} |\n")
            f.write(f"\n{len(killed)} of {len(counted)} killed ({rate:.0f} %); {wall / 60:.1f} min wall "
                    f"({'--subset' if a.subset else 'default suite'}, -j {a.jobs}).\n")
    return 0 if len(killed) == len(counted) else 1


if __name__ == "__main__":
    sys.exit(main())
