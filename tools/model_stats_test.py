#!/usr/bin/env python3
"""Tests of model_stats.py: camera centres read from a hand-written text
model, and the ring profile of a block bent into a known bowl."""
import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import model_stats  # noqa: E402


def grid(n, spacing):
    """Camera centres of an n x n nadir block centred on the origin."""
    half = (n - 1) / 2
    return {f"{r}_{c}.png": ((c - half) * spacing, (r - half) * spacing, 100.0)
            for r in range(n) for c in range(n)}


class CentersTest(unittest.TestCase):
    def test_centre_is_minus_r_transpose_t(self):
        # A camera rotated 90 degrees about z (q = (cos 45, 0, 0, sin 45)).
        q = math.sqrt(0.5)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "images.txt")
            with open(path, "w") as f:
                f.write("# comment\n")
                f.write(f"1 {q} 0 0 {q} 1 2 3 1 a.png\n\n")
            (x, y, z), = model_stats.centers(path).values()
        # R = [[0,-1,0],[1,0,0],[0,0,1]]; C = -R^T t = (-2, 1, -3).
        self.assertAlmostEqual(x, -2.0)
        self.assertAlmostEqual(y, 1.0)
        self.assertAlmostEqual(z, -3.0)


class RingProfileTest(unittest.TestCase):
    def test_bowl_rises_from_centre_to_edge(self):
        truth = grid(21, 10.0)
        curvature = 1e-4  # dz = curvature * r^2: +0.02 m at 14 m, +2 m at 141 m
        bowl = {k: (x, y, z + curvature * (x * x + y * y)) for k, (x, y, z) in truth.items()}
        axes, profile = model_stats.ring_profile(bowl, truth, 5)
        self.assertEqual(sum(count for *_, count in profile), len(truth))
        self.assertEqual(axes[0], 0.0)
        self.assertEqual(axes[1], 0.0)
        self.assertGreater(axes[2], 0.0)
        heights = [dz for _, _, dz, _ in profile]
        self.assertEqual(heights, sorted(heights))
        for inner, outer, dz, _ in profile:
            self.assertGreaterEqual(dz, curvature * inner ** 2 - 1e-12)
            self.assertLessEqual(dz, curvature * outer ** 2 + 1e-12)

    def test_only_images_in_both_count(self):
        truth = grid(3, 1.0)
        shifted = {k: (x + 0.5, y, z) for k, (x, y, z) in truth.items()}
        shifted.pop("0_0.png")
        shifted["extra.png"] = (0.0, 0.0, 0.0)
        axes, profile = model_stats.ring_profile(shifted, truth, 2)
        self.assertEqual(sum(count for *_, count in profile), 8)
        self.assertAlmostEqual(axes[0], 0.5)

    def test_nothing_in_common(self):
        self.assertIsNone(model_stats.ring_profile({"a": (0, 0, 0)}, {"b": (0, 0, 0)}, 5))


if __name__ == "__main__":
    unittest.main()
