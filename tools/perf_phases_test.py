#!/usr/bin/env python3
"""Tests of perf_phases.py: stages and steps of hand-written `perf script`
stacks (leaf first, as perf prints them)."""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import perf_phases  # noqa: E402

# Three samples: Ceres inside a local BA of a cluster's mapper; the track
# completion that a local BA calls; a BA of our refinement on tie points.
SCRIPT = """colmap 10 1.0:   10101010 cpu-clock:ppp:
\t  1 ceres::internal::SchurEliminator<2, 3, 6>::Eliminate+0x1 (/bin/colmap)
\t  2 colmap::BundleAdjuster::Solve+0x2 (/bin/colmap)
\t  3 colmap::IncrementalMapper::AdjustLocalBundle+0x3 (/bin/colmap)
\t  4 colmap::IncrementalMapperController::Reconstruct+0x4 (/bin/colmap)
\t  5 colmap::IncrementalMapperController::Run+0x5 (/bin/colmap)

colmap 10 1.1:   10101010 cpu-clock:ppp:
\t  1 colmap::IncrementalTriangulator::CompleteTracks+0x1 (/bin/colmap)
\t  3 colmap::IncrementalMapper::AdjustLocalBundle+0x3 (/bin/colmap)
\t  5 colmap::IncrementalMapperController::Run+0x5 (/bin/colmap)

colmap 11 1.2:   10101010 cpu-clock:ppp:
\t  1 ceres::internal::ProgramEvaluator::Evaluate+0x1 (/bin/colmap)
\t  2 colmap::BundleAdjuster::Solve+0x2 (/bin/colmap)
\t  3 colmap_ext::parallel_sfm::AdjustOnTiePoints(a, b)+0x3 (/bin/colmap)
\t  4 colmap_ext::parallel_sfm::RefineGlobally(a, b)+0x4 (/bin/colmap)
\t  5 colmap_ext::parallel_sfm::ParallelMapper::RefineModels(a)+0x5 (/bin/colmap)

colmap 11 1.3:   10101010 cpu-clock:ppp:
\t  1 memcpy+0x1 (/lib/libc.so)
"""


class PhasesTest(unittest.TestCase):
    def setUp(self):
        self.samples = list(perf_phases.read_samples(SCRIPT.splitlines(True)))

    def test_reads_every_sample_leaf_first(self):
        self.assertEqual(len(self.samples), 4)
        self.assertTrue(self.samples[0][0].startswith("ceres::internal::SchurEliminator"))

    def test_innermost_step_outermost_stage(self):
        self.assertEqual([perf_phases.classify(s) for s in self.samples], [
            ("incremental mapping", "local BA"),
            ("incremental mapping", "track completion / merging"),
            ("refinement", "tie-point BA"),
            ("other", "other"),
        ])

    def test_shares_and_seconds(self):
        total, rows = perf_phases.tabulate(self.samples, frequency=2)
        self.assertEqual(total, 4)
        self.assertEqual(sum(r[2] for r in rows), 4)
        for stage, step, n, share, seconds in rows:
            self.assertAlmostEqual(share, n / 4)
            self.assertAlmostEqual(seconds, n / 2)


if __name__ == "__main__":
    unittest.main()
