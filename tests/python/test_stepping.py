"""Stepping from Python is the CLI's run: the same times, the same bits (stateChecksum of fluid/checksum.h)."""

import os
import unittest

import numpy as np

import support
import swirl

SCENE = support.source("assets/scenes/hydrostatic_2d.json")
# A coarse column (750 particles): milliseconds per step. sort_every 8 puts sorts inside the short run.
OVERRIDES = ["simulation.particle_radius=0.01", "simulation.sort_every=8"]


class SteppingMatchesTheCli(unittest.TestCase):
    def test_run_to_gives_the_checksum_of_the_cli_frame(self):
        out = support.scratch("stepping")
        sets = [a for o in OVERRIDES for a in ("--set", o)]
        code, err = support.run_cli("run", SCENE, "--end-time", "0.25", "--out", out, "--quiet", *sets)
        self.assertEqual(code, 0, err)
        sim = swirl.Scene.load(SCENE, OVERRIDES)
        if sim.x.dtype != np.float32:
            self.skipTest("a SWIRL_DOUBLE build: the PLY frames hold rounded states")
        # fps 10: particles.0003.ply is t = 0.2 s; the CLI lands every step on the frame times, as run_to does.
        sim.run_to(0.2)
        self.assertAlmostEqual(sim.time, 0.2, delta=1e-9)
        self.assertEqual(sim.frame, 3)
        self.assertEqual(sim.checksum(), support.frame_checksum(os.path.join(out, "particles.0003.ply")))
        sim.run_to(0.25)  # the run's end, between frames
        self.assertAlmostEqual(sim.time, 0.25, delta=1e-9)

    def test_single_steps_land_on_the_frame_times_like_run_to(self):
        a = swirl.Scene.load(SCENE, OVERRIDES)
        b = swirl.Scene.load(SCENE, OVERRIDES)
        while a.time < 0.15 - 1e-9:
            dt = a.step()
            self.assertGreater(dt, 0)
            self.assertEqual(dt, a.dt)
        b.run_to(0.15)
        self.assertEqual(a.steps, b.steps)
        self.assertEqual(a.checksum(), b.checksum())
        self.assertEqual(a.last_step["dt"], a.dt)

    def test_a_target_behind_the_clock_is_refused(self):
        sim = swirl.Scene.load(SCENE, OVERRIDES)
        sim.run_to(0.01)
        with self.assertRaises(ValueError):
            sim.step(until=0.005)
        self.assertEqual(sim.run_to(0.005), 0)  # already there: nothing to do
        sim.step(until=0.0105)
        self.assertAlmostEqual(sim.time, 0.0105, delta=1e-9)

    def test_a_checkpoint_written_by_the_cli_resumes_bit_identically_in_python(self):
        out = support.scratch("cli_checkpoint")
        sets = [a for o in OVERRIDES for a in ("--set", o)]
        code, err = support.run_cli("run", SCENE, "--end-time", "0.2", "--checkpoint-every", "30", "--out", out,
                                    "--quiet", *sets)
        self.assertEqual(code, 0, err)
        resumed = swirl.Scene.resume(out)  # the newest checkpoint of the directory
        fresh = swirl.Scene.load(SCENE, OVERRIDES)
        while fresh.steps < resumed.steps:
            fresh.step()
        self.assertEqual(fresh.time, resumed.time)
        self.assertEqual(fresh.checksum(), resumed.checksum())
        resumed.run_to(0.2)
        fresh.run_to(0.2)
        self.assertEqual(fresh.checksum(), resumed.checksum())

    def test_a_python_checkpoint_resumes_in_the_cli_and_in_python(self):
        out = support.scratch("py_checkpoint")
        sim = swirl.Scene.load(SCENE, OVERRIDES)
        sim.run_to(0.05)
        path = sim.write_checkpoint(out, end_time=0.1)
        self.assertTrue(os.path.basename(path).startswith("checkpoint."))
        again = swirl.Scene.resume(path)
        self.assertEqual((again.steps, again.time, again.checksum()), (sim.steps, sim.time, sim.checksum()))
        code, err = support.run_cli("resume", out, "--quiet")
        self.assertEqual(code, 0, err)
        sim.run_to(0.1)  # frame 2 of the run: t = 0.1 s, its end
        if sim.x.dtype == np.float32:
            self.assertEqual(sim.checksum(), support.frame_checksum(os.path.join(out, "particles.0002.ply")))


class Threads(unittest.TestCase):
    def test_set_threads_limits_and_restores(self):
        default = swirl.threads()
        swirl.set_threads(1)
        self.assertEqual(swirl.threads(), 1)
        swirl.set_threads(0)
        self.assertEqual(swirl.threads(), default)


if __name__ == "__main__":
    unittest.main()
