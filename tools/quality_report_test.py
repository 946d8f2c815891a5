#!/usr/bin/env python3
"""Tests of quality_report.py's match-graph layout for surveys without
priors: a survey's graph is laid out like a map, not collapsed onto the few
weakly tied images; the same graph gives the same layout; other components
go around the largest."""
import math
import os
import random
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import quality_report  # noqa: E402


def block(rows, cols):
    """A nadir block's match graph: images on a grid in flight order
    (serpentine strips), each matched with its 8 neighbours."""
    ids = {}
    for r in range(rows):
        for c in range(cols):
            ids[(r, c)] = r * cols + (c if r % 2 == 0 else cols - 1 - c) + 1
    edges = []
    for (r, c), i in ids.items():
        for dr, dc in ((0, 1), (1, -1), (1, 0), (1, 1)):
            j = ids.get((r + dr, c + dc))
            if j:
                edges.append((min(i, j), max(i, j)))
    return ids, edges


def distance(p, q):
    return math.hypot(p[0] - q[0], p[1] - q[1])


def neighbour_ratio(pos, edges, seed=1):
    """Mean length of an edge over the mean distance of random pairs: small
    when the layout keeps neighbours together and the rest apart."""
    nodes = sorted(pos)
    rng = random.Random(seed)
    pairs = [rng.sample(nodes, 2) for _ in range(2000)]
    far = sum(distance(pos[a], pos[b]) for a, b in pairs) / len(pairs)
    near = sum(distance(pos[a], pos[b]) for a, b in edges) / len(edges)
    return near / far


def spacing(pos, nodes):
    """The median distance from a node of `nodes` to its nearest other one,
    over the extent of the whole layout: near 0 when they collapse into a
    blot (an 8 x 12 grid laid out evenly: about 1/12)."""
    extent = max(max(p[0] for p in pos.values()) - min(p[0] for p in pos.values()),
                 max(p[1] for p in pos.values()) - min(p[1] for p in pos.values()))
    points = [pos[i] for i in nodes]
    nearest = sorted(min(distance(p, q) for k, q in enumerate(points) if k != j)
                     for j, p in enumerate(points))
    return nearest[len(nearest) // 2] / extent


class GraphLayoutTest(unittest.TestCase):
    def test_a_block_is_laid_out_like_a_map(self):
        ids, edges = block(8, 12)
        pos = quality_report.graph_layout(sorted(ids.values()), edges)
        self.assertEqual(len(pos), 96)
        self.assertLess(neighbour_ratio(pos, edges), 0.3)
        # (The attraction-only layout before 2026-12-22: 0.008.)
        self.assertGreater(spacing(pos, ids.values()), 0.03)

    def test_weakly_tied_images_do_not_collapse_the_rest(self):
        # Two images hanging off one corner by one pair each (as copr's
        # images with 2 partners): the slowest plain modes would sit on them.
        ids, edges = block(8, 12)
        edges = edges + [(1, 97), (97, 98)]
        pos = quality_report.graph_layout(list(range(1, 99)), edges)
        grid = [pos[i] for i in ids.values()]
        xs, ys = [p[0] for p in grid], [p[1] for p in grid]
        width = max(max(p[0] for p in pos.values()) - min(p[0] for p in pos.values()),
                    max(p[1] for p in pos.values()) - min(p[1] for p in pos.values()))
        # The block keeps most of the plot, not a dot beside the tail.
        self.assertGreater(max(max(xs) - min(xs), max(ys) - min(ys)), 0.5 * width)
        self.assertLess(neighbour_ratio({i: pos[i] for i in ids.values()},
                                        [e for e in edges if e[1] <= 96]), 0.3)
        self.assertGreater(spacing(pos, ids.values()), 0.03)

    def test_the_same_graph_gives_the_same_layout(self):
        ids, edges = block(5, 9)
        nodes = sorted(ids.values())
        self.assertEqual(quality_report.graph_layout(nodes, edges),
                         quality_report.graph_layout(nodes, edges))

    def test_other_components_go_around_the_largest(self):
        ids, edges = block(5, 9)
        nodes = sorted(ids.values()) + [100, 101, 102]
        pos = quality_report.graph_layout(nodes, edges + [(100, 101)])
        reach = max(max(abs(pos[i][0]), abs(pos[i][1])) for i in ids.values())
        for i in (100, 101, 102):
            self.assertGreater(math.hypot(pos[i][0], pos[i][1]), reach)

    def test_tiny_graphs(self):
        self.assertEqual(quality_report.graph_layout([], []), {})
        self.assertEqual(len(quality_report.graph_layout([7], [])), 1)
        self.assertEqual(len(quality_report.graph_layout([1, 2], [(1, 2)])), 2)
        self.assertEqual(len(quality_report.graph_layout([1, 2, 3], [])), 3)


if __name__ == "__main__":
    unittest.main()
