"""The particle fields are numpy views of the particle store: no copy, and writing through them changes the run."""

import gc
import json
import unittest

import numpy as np

import support
import swirl

SCENE = support.source("assets/scenes/hydrostatic_2d.json")
COARSE = ["simulation.particle_radius=0.01"]


def zero_gravity_box(micropolar=False):
    """A 0.2 m x 0.2 m block of fluid alone in space (no walls, no gravity): a push moves it as a whole."""
    scene = {
        "name": "free_block",
        "simulation": {"dimension": 2, "particle_radius": 0.01, "end_time": 1.0, "fps": 10,
                       "time_step": {"max": 0.002}},
        "fluid": {"blocks": [{"min": [0, 0], "max": [0.2, 0.2]}]},
        "effects": {},
    }
    if micropolar:
        scene["effects"]["micropolar"] = {}
    return scene


class FieldViews(unittest.TestCase):
    def test_views_are_the_store_itself(self):
        sim = swirl.Scene.load(SCENE, COARSE)
        x = sim.x
        self.assertEqual(x.shape, (len(sim), 3))
        self.assertEqual(sim.v.shape, (sim.fluid_count, 3))
        self.assertEqual(sim.density.shape, (sim.fluid_count,))
        self.assertFalse(x.flags.owndata)
        self.assertTrue(x.flags.writeable)
        self.assertTrue(np.shares_memory(x, sim.x))  # two reads, one memory: no copy
        self.assertTrue(np.shares_memory(sim.kappa, sim.field("dfsph.kappa")))
        for name in ("x", "v", "density", "dfsph.kappa"):
            self.assertIn(name, sim.field_names)
        self.assertEqual(sim.boundary_x.shape[1], 3)
        self.assertGreater(len(sim.boundary_x), 0)  # the tank's wall samples
        self.assertFalse(sim.boundary_x.flags.writeable)
        self.assertAlmostEqual(sim.support_radius, 4 * sim.particle_radius)

    def test_writing_a_velocity_through_the_view_moves_the_fluid(self):
        sim = swirl.Scene.from_dict(zero_gravity_box())
        before = sim.checksum()
        sim.v[:, 0] = 0.5  # m/s to the right, every particle
        self.assertNotEqual(sim.checksum(), before)
        centre = sim.x[:, 0].mean()
        dt = sim.step()
        # A uniform velocity is divergence-free: the block translates by v Δt.
        self.assertAlmostEqual(sim.x[:, 0].mean() - centre, 0.5 * dt, delta=0.02 * 0.5 * dt)
        np.testing.assert_allclose(sim.v[:, 0], 0.5, atol=0.01)

    def test_writing_a_position_through_the_view_is_seen_by_the_checksum(self):
        a = swirl.Scene.load(SCENE, COARSE)
        b = swirl.Scene.load(SCENE, COARSE)
        self.assertEqual(a.checksum(), b.checksum())
        a.x[0, 1] += np.float32(1e-4)
        self.assertNotEqual(a.checksum(), b.checksum())

    def test_a_view_keeps_its_simulation_alive(self):
        sim = swirl.Scene.load(SCENE, COARSE)
        v = sim.v
        n = len(sim)
        del sim
        gc.collect()
        self.assertEqual(v.shape, (n, 3))
        v[:] = 0  # the store still exists: the view owns a reference to it
        self.assertEqual(float(np.abs(v).sum()), 0.0)

    def test_a_view_held_across_a_sort_is_the_same_memory_with_rows_in_the_new_order(self):
        # The store re-orders every sort_every steps, in place: an old view then shows the particles in their
        # new order (and emitters and sinks may move the memory). Reading the fields again after each step is
        # the rule (docs/python.md). A block at rest without gravity keeps its positions: only the order moves.
        sim = swirl.Scene.from_dict(zero_gravity_box(), ["simulation.sort_every=1"])
        old = sim.x
        before = np.array(old)
        sim.step()
        fresh = sim.x
        self.assertTrue(np.shares_memory(old, fresh))
        rows = lambda a: np.round(a, 5)[np.lexsort(np.round(a, 5).T[::-1])]  # in x, then y order
        np.testing.assert_allclose(rows(fresh), rows(before), atol=1e-6)

    def test_pressure_is_computed_from_kappa_and_density(self):
        sim = swirl.Scene.load(SCENE, COARSE)
        sim.run_to(0.05)
        p = sim.pressure()
        rho = sim.density.astype(np.float64)
        np.testing.assert_allclose(p, sim.kappa.astype(np.float64) * rho * rho / sim.rest_density, rtol=1e-6)
        deep = sim.x[:, 1] < 0.1
        shallow = sim.x[:, 1] > 0.4
        self.assertGreater(p[deep].mean(), p[shallow].mean())  # hydrostatic: more pressure below

    def test_omega_exists_only_with_the_micropolar_effect(self):
        plain = swirl.Scene.from_dict(zero_gravity_box())
        self.assertFalse(hasattr(plain, "omega"))
        with self.assertRaises(KeyError):
            plain.field("micropolar.omega")
        spinning = swirl.Scene.from_dict(zero_gravity_box(micropolar=True))
        self.assertEqual(spinning.omega.shape, (len(spinning), 3))
        spinning.omega[:, 2] = 1.0  # rad/s
        self.assertEqual(float(spinning.field("micropolar.omega")[:, 2].min()), 1.0)

    def test_the_scene_reads_back_resolved(self):
        sim = swirl.Scene.from_dict(zero_gravity_box())
        self.assertEqual(sim.scene["simulation"]["particle_radius"], 0.01)
        self.assertIn("sort_every", sim.scene["simulation"])  # the defaults are filled in
        self.assertEqual(swirl.Scene.resolve(zero_gravity_box()), sim.scene)
        json.dumps(sim.scene)
        self.assertEqual(sim.name, "free_block")
        self.assertEqual(sim.dimension, 2)
        self.assertGreater(sim.particle_mass, 0)


if __name__ == "__main__":
    unittest.main()
