#!/usr/bin/env python3
"""Tests of prefix_study.py on a hand-made strip of five images: positions,
VLAD ranks and inlier counts chosen so that each rule's answer is known."""
import os
import sqlite3
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pair_metrics as pm  # noqa: E402
import prefix_study as ps  # noqa: E402

# Images a..e on a line, 10 m apart. Neighbours verify, two apart verify
# weakly except (b, d), which fails; farther pairs fail.
NAMES = ["a", "b", "c", "d", "e"]
INLIERS = {("a", "b"): 100, ("b", "c"): 100, ("c", "d"): 100, ("d", "e"): 100,
           ("a", "c"): 30, ("c", "e"): 30, ("b", "d"): 5}


def make_db(path):
    con = sqlite3.connect(path)
    con.execute("CREATE TABLE images (image_id INTEGER, name TEXT, prior_tx REAL, prior_ty REAL, "
                "prior_tz REAL)")
    con.execute("CREATE TABLE two_view_geometries (pair_id INTEGER, rows INTEGER)")
    for i, name in enumerate(NAMES):
        con.execute("INSERT INTO images VALUES (?, ?, ?, 0, 0)", (i + 1, name, 10.0 * i))
    ids = {n: i + 1 for i, n in enumerate(NAMES)}
    for (a, b), n in INLIERS.items():
        con.execute("INSERT INTO two_view_geometries VALUES (?, ?)",
                    (ids[a] * pm.PAIR_ID_FACTOR + ids[b], n))
    con.commit()
    con.close()


class PrefixStudyTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        db = os.path.join(self.dir.name, "ex.db")
        make_db(db)
        # VLAD ranks: the descriptor prefers (b, d) to the true (a, c).
        vlad = {("a", "b"): 1, ("b", "c"): 1, ("c", "d"): 1, ("d", "e"): 1, ("b", "d"): 2}
        self.study = ps.Study(pm.inlier_counts(db), ps.read_positions(db, True), vlad, 5)

    def tearDown(self):
        self.dir.cleanup()

    def test_depth_one_by_distance_is_the_neighbours(self):
        pairs = self.study.depth(self.study.rankings("gps"), 1)
        self.assertEqual(pairs, {("a", "b"), ("b", "c"), ("c", "d"), ("d", "e")})

    def test_vlad_ranking_puts_the_descriptor_first(self):
        self.assertEqual(self.study.ranking("b", "vlad")[:3], ["a", "c", "d"])
        # Distance breaks the tie of a and c (both 10 m), then the name.
        self.assertEqual(self.study.ranking("b", "gps")[:2], ["a", "c"])

    def test_feedback_stops_at_the_first_failure(self):
        pairs = self.study.feedback(self.study.rankings("vlad"))
        # Rankings (VLAD rank, then distance): a b c d e | b: a c d e |
        # c: b d a e | d: c e b a | e: d c b a. Rounds 1-2 all verify; in
        # round 3 a, b, d and e each meet a failing pair and stop, c goes on
        # to its last partner e (verified) and ends there.
        self.assertEqual(pairs, {("a", "b"), ("b", "c"), ("c", "d"), ("d", "e"),
                                 ("a", "c"), ("c", "e"),
                                 ("a", "d"), ("b", "d"), ("b", "e")})

    def test_oracle_reaches_the_target_without_a_failing_pair(self):
        # Strong partners (K = 2): every verified pair. The oracle can reach
        # them all along the distance ranking at no failure.
        pairs = self.study.oracle(self.study.rankings("gps"), 2, 1.0)
        strong = pm.strong_partners(self.study.counts, 2)
        self.assertTrue(strong <= pairs)
        self.assertEqual([p for p in pairs if INLIERS.get(p, 0) < 15], [])

    def test_row_counts_failing_pairs(self):
        row = self.study.row("x", {("a", "b"), ("b", "d")})
        self.assertTrue(row.startswith("| x | 2 | 1 | 0.500 |"), row)


if __name__ == "__main__":
    unittest.main()
