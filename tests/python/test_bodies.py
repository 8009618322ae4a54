"""Rigid-body states read back from Python match bodies.csv of the CLI; frames are the CLI's PLY files."""

import csv
import math
import os
import unittest

import support
import swirl

SCENE = support.source("assets/scenes/floating_bodies_2d.json")
COARSE = ["simulation.particle_radius=0.01"]  # as the CLI test cli.run_floating_bodies_2d


class BodyStates(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out = support.scratch("bodies")
        code, err = support.run_cli("run", SCENE, "--end-time", "0.08", "--out", cls.out, "--quiet",
                                    "--set", COARSE[0])
        assert code == 0, err
        cls.sim = swirl.Scene.load(SCENE, COARSE)
        cls.sim.run_to(0.08)  # fps 25: frame 3

    def test_every_body_reads_back_with_its_motion(self):
        names = [b["name"] for b in self.sim.bodies]
        self.assertEqual(names, ["floater", "sinker", "ball", "paddle"])
        motions = {b["name"]: b["motion"] for b in self.sim.bodies}
        self.assertEqual(motions, {"floater": "dynamic", "sinker": "dynamic", "ball": "dynamic", "paddle": "motor"})
        for b in self.sim.bodies:
            self.assertGreater(b["mass"], 0)
            for key in ("position", "origin", "velocity", "angular_velocity", "fluid_force", "fluid_torque"):
                self.assertEqual(len(b[key]), 3)
                self.assertTrue(all(math.isfinite(c) for c in b[key]), key)
        self.assertEqual(self.sim.body("paddle")["name"], "paddle")
        with self.assertRaises(KeyError):
            self.sim.body("no_such_body")

    def test_states_match_the_clis_bodies_csv(self):
        with open(os.path.join(self.out, "bodies.csv")) as f:
            rows = {r["name"]: r for r in csv.DictReader(f) if r["frame"] == "3"}
        self.assertEqual(len(rows), 4)
        for b in self.sim.bodies:
            r = rows[b["name"]]
            with self.subTest(body=b["name"]):
                # bodies.csv prints 9 significant digits.
                for i, axis in enumerate("xyz"):
                    self.assertAlmostEqual(b["position"][i], float(r["com_" + axis]), delta=1e-8)
                    self.assertAlmostEqual(b["velocity"][i], float(r["v" + axis]), delta=1e-8)
                    self.assertAlmostEqual(b["angular_velocity"][i], float(r["w" + axis]), delta=1e-8)
        self.assertEqual(self.sim.checksum(), support.frame_checksum(os.path.join(self.out, "particles.0003.ply")))

    def test_the_paddle_turns_and_the_fluid_holds_the_floater_up(self):
        self.assertGreater(self.sim.body("paddle")["angular_velocity"][2], 0)  # 30 RPM, right-handed about z
        self.assertGreater(self.sim.body("floater")["fluid_force"][1], 0)   # buoyancy, N/m

    def test_a_scene_without_bodies_has_none(self):
        sim = swirl.Scene.load(support.source("assets/scenes/hydrostatic_2d.json"), COARSE)
        self.assertEqual(sim.bodies, [])


class Frames(unittest.TestCase):
    def test_write_frame_writes_the_clis_ply(self):
        out = os.path.join(support.scratch("frame"), "made", "here")  # write_frame makes the directory
        sim = swirl.Scene.load(support.source("assets/scenes/hydrostatic_2d.json"), COARSE)
        first = sim.write_frame(out)
        self.assertEqual(os.path.basename(first), "particles.0001.ply")
        sim.run_to(0.1)
        path = sim.write_frame(out)
        self.assertEqual(os.path.basename(path), "particles.0002.ply")  # fps 10: t = 0.1 s is frame 2
        columns = support.read_ply(path)
        for name in ("x", "y", "z", "vx", "vy", "vz", "density", "pressure"):
            self.assertEqual(len(columns[name]), len(sim), name)
        self.assertEqual(support.frame_checksum(path), sim.checksum())
        self.assertEqual(os.path.basename(sim.write_frame(out, frame=42)), "particles.0042.ply")


if __name__ == "__main__":
    unittest.main()
