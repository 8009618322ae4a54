"""Errors are Python exceptions carrying the message the CLI prints after "error: "."""

import os
import unittest

import support
import swirl

BAD = [
    "tests/data/bad_unknown_key.json",
    "tests/data/bad/malformed_json.json",
    "tests/data/bad/block_min_above_max.json",
    "tests/data/bad/duplicate_body_names.json",
    "tests/data/bad/missing_mesh.json",
    "tests/data/bad/top_level_array.json",
    "tests/data/bad/gravity_z_in_2d.json",
]


class SceneErrors(unittest.TestCase):
    def test_bad_scene_files_raise_the_clis_message(self):
        for relative in BAD:
            path = support.source(relative)
            with self.subTest(scene=relative):
                expected = support.cli_error("check", path)
                self.assertIsNotNone(expected, "the CLI accepted " + relative)
                with self.assertRaises(ValueError) as caught:  # swirl.SceneError or swirl.MeshError
                    swirl.Scene.load(path)
                self.assertEqual(str(caught.exception), expected)

    def test_a_missing_file_is_a_scene_error_with_the_clis_message(self):
        path = support.source("tests/data/no_such_scene.json")
        with self.assertRaises(swirl.SceneError) as caught:
            swirl.Scene.load(path)
        self.assertEqual(str(caught.exception), support.cli_error("check", path))

    def test_a_bad_override_raises_the_clis_message(self):
        path = support.source("assets/scenes/hydrostatic_2d.json")
        for override in ("simulation.particle_radius=-1", "simulation.particle_radus=0.01", "fluid.blocks[3].min=[0,0]"):
            with self.subTest(override=override):
                with self.assertRaises(swirl.SceneError) as caught:
                    swirl.Scene.load(path, [override])
                self.assertEqual(str(caught.exception), support.cli_error("check", path, "--set", override))

    def test_a_bad_dict_names_its_path(self):
        scene = {"simulation": {"dimension": 2, "particle_radus": 0.01},
                 "fluid": {"blocks": [{"min": [0, 0], "max": [0.1, 0.1]}]}}
        with self.assertRaises(swirl.SceneError) as caught:
            swirl.Scene.from_dict(scene, name="my_scene")
        self.assertTrue(str(caught.exception).startswith("my_scene: "), str(caught.exception))
        self.assertIn("particle_radus", str(caught.exception))
        with self.assertRaises(swirl.SceneError):
            swirl.Scene.from_dict([1, 2])
        with self.assertRaises(ValueError):  # not JSON: json.dumps refuses it
            swirl.Scene.from_dict({"simulation": {"end_time": float("nan")}})


class RunErrors(unittest.TestCase):
    def test_a_guard_stop_raises_the_clis_message(self):
        path = support.source("tests/data/guards/blow_up_min_step.json")
        out = support.scratch("guard")
        expected = support.cli_error("run", path, "--out", out, "--quiet")
        self.assertIsNotNone(expected)
        sim = swirl.Scene.load(path)
        with self.assertRaises(swirl.RunError) as caught:
            sim.run_to(sim.end_time)
        self.assertEqual(str(caught.exception), expected)
        self.assertIsInstance(caught.exception, RuntimeError)

    def test_a_missing_or_corrupt_checkpoint_raises_the_clis_message(self):
        empty = support.scratch("no_checkpoint")
        with self.assertRaises(swirl.CheckpointError) as caught:
            swirl.Scene.resume(empty)
        self.assertEqual(str(caught.exception), support.cli_error("resume", empty))
        corrupt = os.path.join(empty, "checkpoint.000000001.swck")
        with open(corrupt, "wb") as f:
            f.write(b"SWIRLCKP not really")
        with self.assertRaises(swirl.CheckpointError) as caught:
            swirl.Scene.resume(corrupt)
        self.assertEqual(str(caught.exception), support.cli_error("resume", corrupt))

    def test_a_checkpoint_of_another_scene_is_refused(self):
        out = support.scratch("other_scene")
        sim = swirl.Scene.load(support.source("assets/scenes/hydrostatic_2d.json"), ["simulation.particle_radius=0.01"])
        sim.step()
        path = sim.write_checkpoint(out)
        with self.assertRaises(swirl.CheckpointError) as caught:
            swirl.Scene.resume(path, support.source("assets/scenes/dam_break_2d.json"))
        self.assertIn("written for another scene", str(caught.exception))


if __name__ == "__main__":
    unittest.main()
