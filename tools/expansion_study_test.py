#!/usr/bin/env python3
"""Tests of expansion_study.py on a hand-made database of four images whose
inlier keypoints are chosen so that each rule's candidates are known."""
import os
import sqlite3
import struct
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pair_metrics as pm  # noqa: E402
import expansion_study as es  # noqa: E402

# a-b and b-c verified (b's keypoints 0-39 with a, 20-59 with c: 20
# chained); b-d verified (b's keypoints 100-139: none chained with a or c);
# a-c verifies, a-d and c-d do not.
NAMES = ["a", "b", "c", "d"]
MATCHES = {
    ("a", "b"): [(k, k) for k in range(40)],
    ("b", "c"): [(k, k) for k in range(20, 60)],
    ("b", "d"): [(k, k) for k in range(100, 140)],
    ("a", "c"): [(k, k) for k in range(30)],
    ("a", "d"): [(k, k) for k in range(5)],
    ("c", "d"): [(k, k) for k in range(5)],
}


def make_db(path):
    con = sqlite3.connect(path)
    con.execute("CREATE TABLE images (image_id INTEGER, name TEXT)")
    con.execute("CREATE TABLE two_view_geometries (pair_id INTEGER, rows INTEGER, data BLOB)")
    ids = {n: i + 1 for i, n in enumerate(NAMES)}
    for name, i in ids.items():
        con.execute("INSERT INTO images VALUES (?, ?)", (i, name))
    for (a, b), matches in MATCHES.items():
        flat = [x for m in matches for x in m]
        con.execute("INSERT INTO two_view_geometries VALUES (?, ?, ?)",
                    (ids[a] * pm.PAIR_ID_FACTOR + ids[b], len(matches),
                     struct.pack("<%dI" % len(flat), *flat)))
    con.commit()
    con.close()


class ExpansionStudyTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        db = os.path.join(self.dir.name, "ex.db")
        make_db(db)
        self.counts = pm.inlier_counts(db)
        self.keypoints = es.read_inlier_keypoints(db)
        self.tried = {("a", "b"), ("b", "c"), ("b", "d")}

    def tearDown(self):
        self.dir.cleanup()

    def test_keypoints_of_both_sides(self):
        self.assertEqual(self.keypoints[("b", "c")], list(range(20, 60)))
        self.assertEqual(self.keypoints[("c", "b")], list(range(20, 60)))

    def test_candidates_count_chained_matches(self):
        support = es.candidates(self.tried, self.counts, self.keypoints)
        self.assertEqual(support[("a", "c")], [20, 1, 40])
        self.assertEqual(support[("a", "d")], [0, 1, 40])
        self.assertEqual(support[("c", "d")], [0, 1, 40])

    def test_chained_rule_keeps_the_pair_that_verifies(self):
        support = es.candidates(self.tried, self.counts, self.keypoints)
        self.assertEqual(es.select(support, 8, 15), {("a", "c")})
        self.assertEqual(es.select(support, 8, 0), {("a", "c"), ("a", "d"), ("c", "d")})

    def test_gaining_images_beat_their_strongest(self):
        # Before: a-b (40), b-c (40), b-d (40) verified. With 1 strong
        # partner, a-c (30) beats neither a's best (40) nor c's (40); with
        # 2, a and c had one partner each, so any new one counts.
        before = self.tried
        added = before | {("a", "c"), ("a", "d")}
        self.assertEqual(es.gaining(before, added, self.counts, 1), set())
        self.assertEqual(es.gaining(before, added, self.counts, 2), {"a", "c"})

    def test_follow_up_rounds_only_for_gaining_images(self):
        # Round 1 matches a-c (20 chained >= 15); round 2 has nothing left
        # with 15 chained, and nobody gains afterwards: the rounds stop.
        out = es.follow_up(self.tried, self.counts, self.keypoints, rounds=1,
                           strong=2, max_follow_up=3, min_chained=15)
        self.assertEqual(out[0][1], self.tried | {("a", "c")})
        self.assertEqual(out[0][2], {"a", "c"})
        self.assertEqual(len(out), 2)
        self.assertEqual(out[1][1], out[0][1])
        self.assertEqual(out[1][2], set())
        # No rounds: no follow-ups either.
        self.assertEqual(es.follow_up(self.tried, self.counts, self.keypoints, rounds=0), [])


if __name__ == "__main__":
    unittest.main()
