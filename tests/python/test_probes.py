"""Probes from Python (outputs.probes, docs/python.md): sampled while stepping as `swirl run` samples them, and
written as the CLI writes them."""

import os
import unittest

import support
import swirl

SCENE = support.source("assets/scenes/buchner_dam_break_2d.json")
COARSE = ["simulation.particle_radius=0.01", "outputs.probes.plot=false"]


class Probes(unittest.TestCase):
    def test_latest_samples_are_named_by_probe_with_their_units(self):
        sim = swirl.Scene.load(SCENE, COARSE)
        sim.run_to(0.05)
        p = sim.probes()
        self.assertEqual(sorted(p["pressure"]), ["P1", "P1_upper"])
        self.assertEqual(p["pressure"]["P1"], 0.0)  # the wave reaches the far wall at t = 0.65 s
        self.assertAlmostEqual(p["gauges"]["H_x0.3"], 0.6, delta=0.02)  # the column's height, metres
        self.assertEqual(len(p["forces"]["far_wall"]["force"]), 3)

    def test_written_csvs_equal_the_cli_run(self):
        out = support.scratch("probes_cli")
        sets = [a for o in COARSE for a in ("--set", o)]
        code, err = support.run_cli("run", SCENE, "--end-time", "0.1", "--threads", "1", "--out", out, "--quiet", *sets)
        self.assertEqual(code, 0, err)
        swirl.set_threads(1)  # the CLI's run: the same thread count, the same bits
        try:
            sim = swirl.Scene.load(SCENE, COARSE)
            sim.run_to(0.1)
        finally:
            swirl.set_threads(0)
        mine = support.scratch("probes_py")
        sim.write_probes(mine, plot=False)
        for name in ("probes_pressure.csv", "probes_gauges.csv", "probes_forces.csv"):
            with open(os.path.join(out, name)) as a, open(os.path.join(mine, name)) as b:
                self.assertEqual(b.read(), a.read(), name)

    def test_a_scene_without_probes_has_none_to_write(self):
        sim = swirl.Scene.load(support.source("assets/scenes/hydrostatic_2d.json"), ["simulation.particle_radius=0.01"])
        self.assertEqual(sim.probes(), {"pressure": {}, "gauges": {}, "forces": {}})
        with self.assertRaises(ValueError):
            sim.write_probes(support.scratch("none"))


if __name__ == "__main__":
    unittest.main()
