#!/usr/bin/env python3
"""Tests of footprint_overlap.py on a hand-made truth model: three nadir
cameras at 100 m whose footprints (200 x 100 m) overlap by known shares."""
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import footprint_overlap as fo  # noqa: E402

# Looking straight down: camera z = world -z (180 degrees about x).
CENTRES = {"a.jpg": (0, 0), "b.jpg": (100, 0), "c.jpg": (190, 0)}


def write_model(folder):
    with open(os.path.join(folder, "cameras.txt"), "w") as f:
        f.write("# camera\n1 SIMPLE_RADIAL 200 100 100 100 50 0\n")
    with open(os.path.join(folder, "images.txt"), "w") as f:
        f.write("# images\n")
        for i, (name, (x, y)) in enumerate(sorted(CENTRES.items())):
            f.write(f"{i + 1} 0 1 0 0 {-x} {y} 100 1 {name}\n\n")


class FootprintOverlapTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        write_model(self.dir.name)
        self.fp = fo.footprints(self.dir.name)

    def tearDown(self):
        self.dir.cleanup()

    def test_footprints_on_the_ground(self):
        xs = sorted(x for x, _ in self.fp["b.jpg"])
        ys = sorted(y for _, y in self.fp["b.jpg"])
        self.assertAlmostEqual(xs[0], 0)
        self.assertAlmostEqual(xs[-1], 200)
        self.assertAlmostEqual(ys[-1] - ys[0], 100)

    def test_shared_fraction_of_the_smaller_footprint(self):
        self.assertAlmostEqual(fo.overlap(self.fp["a.jpg"], self.fp["b.jpg"]), 0.5)
        self.assertAlmostEqual(fo.overlap(self.fp["b.jpg"], self.fp["c.jpg"]), 0.55)
        self.assertAlmostEqual(fo.overlap(self.fp["a.jpg"], self.fp["c.jpg"]), 0.05)

    def test_truth_and_strong_partners(self):
        ov = fo.truth_overlaps(self.fp)
        self.assertEqual(sorted(ov), [("a.jpg", "b.jpg"), ("b.jpg", "c.jpg")])
        # K = 1: a's best is b, b's and c's is c-b: the strong set is both.
        precision, recall, quart, recalls = fo.score(ov, {("a.jpg", "b.jpg")}, [1])
        self.assertAlmostEqual(precision, 1.0)
        self.assertAlmostEqual(recall, 0.5)
        self.assertAlmostEqual(quart[1], 0.55)
        self.assertAlmostEqual(recalls[0], 0.5)
        precision, recall, quart, recalls = fo.score(
            ov, {("a.jpg", "b.jpg"), ("b.jpg", "c.jpg"), ("a.jpg", "c.jpg")}, [1])
        self.assertAlmostEqual(precision, 2 / 3)
        self.assertEqual((recall, quart, recalls), (1.0, [None] * 3, [1.0]))


if __name__ == "__main__":
    unittest.main()
