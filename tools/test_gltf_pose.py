#!/usr/bin/env python3
"""Checks of tools/gltf_pose.py against values worked out by hand from the glTF 2.0 text, so that
the reference the posed-file tests trust is itself tested. numpy + unittest only:

  python3 tools/test_gltf_pose.py
"""

import math
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gltf_pose  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def qz(deg):
    h = math.radians(deg) / 2
    return np.array([0, 0, math.sin(h), math.cos(h)])


def angle_z(q):
    q = q if q[3] >= 0 else -q
    return math.degrees(2 * math.atan2(q[2], q[3]))


class Sampling(unittest.TestCase):
    times = np.array([1.0, 2.0, 4.0])

    def test_step_and_clamping(self):
        v = np.array([[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]])
        self.assertEqual(gltf_pose.sample("STEP", self.times, v, 0.0, False)[0], 1.0)  # before the first key
        self.assertEqual(gltf_pose.sample("STEP", self.times, v, 1.99, False)[0], 1.0)
        self.assertEqual(gltf_pose.sample("STEP", self.times, v, 2.0, False)[0], 2.0)
        self.assertEqual(gltf_pose.sample("STEP", self.times, v, 9.0, False)[0], 3.0)  # after the last

    def test_linear(self):
        v = np.array([[1.0, 0, 0], [2.0, 0, 0], [4.0, 0, 0]])
        self.assertAlmostEqual(gltf_pose.sample("LINEAR", self.times, v, 3.0, False)[0], 3.0)

    def test_slerp_constant_speed_and_shorter_arc(self):
        q = np.array([qz(0), qz(90), -qz(100)])  # the last key lies across the hemisphere
        self.assertAlmostEqual(angle_z(gltf_pose.sample("LINEAR", self.times, q, 1.25, True)), 22.5, places=9)
        self.assertAlmostEqual(angle_z(gltf_pose.sample("LINEAR", self.times, q, 3.0, True)), 95.0, places=9)

    def test_q_to_minus_q_stands_still(self):
        q = np.array([qz(40), -qz(40), qz(40)])
        for t in (1.3, 1.5, 1.9):
            self.assertAlmostEqual(angle_z(gltf_pose.sample("LINEAR", self.times, q, t, True)), 40.0, places=9)

    def test_cubicspline_hermite_with_scaled_tangents(self):
        # Keys at 1 and 2 (td = 1) and 4; at u = 1/2 the basis is 1/2, 1/8, 1/2, -1/8.
        a = [[9.0], [0.5], [7.0]]
        v = [[1.0], [3.0], [5.0]]
        b = [[2.0], [4.0], [8.0]]
        out = np.array([x for k in range(3) for x in (a[k], v[k], b[k])])
        self.assertAlmostEqual(gltf_pose.sample("CUBICSPLINE", self.times, out, 1.5, False)[0], 0.5 * 1 + 0.125 * 2 + 0.5 * 3 - 0.125 * 0.5)
        # Between 2 and 4 the tangents scale by td = 2.
        self.assertAlmostEqual(gltf_pose.sample("CUBICSPLINE", self.times, out, 3.0, False)[0], 0.5 * 3 + 2 * 0.125 * 4 + 0.5 * 5 - 2 * 0.125 * 7)
        self.assertEqual(gltf_pose.sample("CUBICSPLINE", self.times, out, 0.0, False)[0], 1.0)  # the value, not a tangent

    def test_cubicspline_rotation_is_normalised(self):
        out = np.array([[0, 0, 0, 0], qz(0), [0, 0, 1, 0], [0, 0, 1, 0], qz(90), [0, 0, 0, 0], [0, 0, 0, 0], qz(90), [0, 0, 0, 0]], float)
        q = gltf_pose.sample("CUBICSPLINE", self.times, out, 1.5, True)
        self.assertAlmostEqual(float(np.linalg.norm(q)), 1.0, places=12)


class Files(unittest.TestCase):
    def world(self, path, t, node, animation="all"):
        g = gltf_pose.Gltf(os.path.join(ROOT, path))
        return gltf_pose.Pose(g, animation, t).world[node]

    def test_animated_triangle(self):
        # Keys every 0.25 s: 0, 90, 180, 270 degrees about Z, then back to 0 (as 360).
        for t, deg in ((0.0, 0.0), (0.125, 45.0), (0.25, 90.0), (0.6, 216.0)):
            m = self.world("tests/data/khronos/AnimatedTriangle/AnimatedTriangle.gltf", t, 0)
            self.assertAlmostEqual(math.degrees(math.atan2(m[1, 0], m[0, 0])) % 360, deg, places=2, msg=f"t={t}")

    def test_animation_selection(self):
        box = "tests/data/khronos/BoxAnimated/BoxAnimated.gltf"
        self.assertAlmostEqual(self.world(box, 1.25 + 3.70833 / 4, 0, "1")[1, 3], 2.52, places=4)
        self.assertAlmostEqual(self.world(box, 1.25, 0, "none")[1, 3], 0.0)
        with self.assertRaises(gltf_pose.InputError):
            self.world(box, 0, 0, "2")

    def test_rest_pose_skin_is_the_bind_shape(self):
        for path in ("tests/data/khronos/RiggedSimple/RiggedSimple.gltf", "tests/data/animation/eight_influences.gltf"):
            g = gltf_pose.Gltf(os.path.join(ROOT, path))
            p = gltf_pose.Pose(g, "none", 0.0)
            ni = next(i for i, n in enumerate(g.doc["nodes"]) if "skin" in n)
            pos = p.deformed(ni)[0][0]
            orig = g.accessor(g.doc["meshes"][g.doc["nodes"][ni]["mesh"]]["primitives"][0]["attributes"]["POSITION"])
            if path.endswith("RiggedSimple.gltf"):  # its inverse bind matrices include the bind-shape transform
                m = p.world[ni]
                orig = orig @ m[:3, :3].T + m[:3, 3]
            self.assertLess(float(np.abs(pos - orig).max()), 1e-5, path)


class Skinning(unittest.TestCase):
    def test_blend_normal_and_tangent(self):
        g = gltf_pose.Gltf.__new__(gltf_pose.Gltf)
        data = {0: np.array([[1.0, 0, 0]]), 1: np.array([[1.0, 1.0, 0]]) / math.sqrt(2), 2: np.array([[1.0, 1.0, 0, -1]]),
                3: np.array([[0, 1, 0, 0]], float), 4: np.array([[0.5, 0.5, 0, 0]])}
        g.accessor = lambda i, what="": data[i].astype(float)
        g.raw_accessor = lambda i: data[i].astype(np.int64)
        prim = {"attributes": {"POSITION": 0, "NORMAL": 1, "TANGENT": 2, "JOINTS_0": 3, "WEIGHTS_0": 4}}
        j0 = np.eye(4)
        j1 = np.diag([3.0, 1.0, 1.0, 1.0])  # the blend is diag(2, 1, 1), plus a translation
        j1[:3, 3] = [0, 4, 0]
        pos, nrm, tan = gltf_pose.deform_primitive(g, prim, [], np.stack([j0, j1]), "test")
        np.testing.assert_allclose(pos[0], [2.0, 2.0, 0.0])
        np.testing.assert_allclose(nrm[0], np.array([0.5, 1.0, 0]) / math.sqrt(1.25))  # inverse transpose
        np.testing.assert_allclose(tan[0], [2 / math.sqrt(5), 1 / math.sqrt(5), 0, -1])  # the blend itself, w kept
        # A mirroring blend, diag(-1, 1, 1): the inverse transpose keeps the normal's handedness.
        j1m = np.diag([-3.0, 1.0, 1.0, 1.0])
        nrm = gltf_pose.deform_primitive(g, prim, [], np.stack([j0, j1m]), "test")[1]
        np.testing.assert_allclose(nrm[0], np.array([-1.0, 1.0, 0]) / math.sqrt(2), atol=1e-12)
        # A joint out of the skin's range with a non-zero weight is an input error.
        data[3] = np.array([[0, 2, 0, 0]])
        with self.assertRaises(gltf_pose.InputError):
            gltf_pose.deform_primitive(g, prim, [], np.stack([j0, j1]), "test")

    def test_morph_weight_sources(self):
        g = gltf_pose.Gltf(os.path.join(ROOT, "tests/data/animation/weights_node_vs_mesh.gltf"))
        p = gltf_pose.Pose(g, "all", 0.5)
        widths = {}
        for ni, n in enumerate(g.doc["nodes"]):
            if "mesh" in n:
                pos = p.deformed(ni)[0][0]
                widths[n["name"]] = (pos.max(0) - pos.min(0))[:2]
        np.testing.assert_allclose(widths["node_weights"], [0.8, 1.8], atol=1e-6)  # node.weights [0, 1]
        np.testing.assert_allclose(widths["mesh_weights"], [1.8, 0.8], atol=1e-6)  # mesh.weights [1, 0]
        np.testing.assert_allclose(widths["animated_weights"], [1.15, 1.15], atol=1e-6)  # 0.35 each at t = 0.5


class BadInput(unittest.TestCase):
    def test_each_bad_file_is_one_line_exit_two_and_writes_nothing(self):
        import contextlib
        import io
        import tempfile
        cases = {"input_not_increasing": "animation 0 'falling_times'", "output_count_mismatch": "animation 0 'too_many_outputs'",
                 "weights_wrong_count": "animation 0 'three_weights'", "joints_out_of_range": "(skin 0)"}
        with tempfile.TemporaryDirectory() as tmp:
            for name, names in cases.items():
                path = os.path.join(ROOT, "tests", "data", "animation", "bad", name + ".gltf")
                out = os.path.join(tmp, name + ".gltf")
                err = io.StringIO()
                with contextlib.redirect_stderr(err):
                    rc = gltf_pose.main([path, "--time", "0.5", "--out", out])
                self.assertEqual(rc, 2, name)
                self.assertEqual(err.getvalue().count("\n"), 1, err.getvalue())
                self.assertIn(path, err.getvalue())
                self.assertIn(names, err.getvalue())
                self.assertEqual(os.listdir(tmp), [], name)
            err = io.StringIO()
            with contextlib.redirect_stderr(err):
                rc = gltf_pose.main([os.path.join(ROOT, "tests/data/animation/step.gltf"), "--animation", "walk", "--print-nodes"])
            self.assertEqual(rc, 2)
            self.assertIn("no animation 'walk'", err.getvalue())


if __name__ == "__main__":
    unittest.main()
