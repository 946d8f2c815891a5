#!/usr/bin/env python3
"""How far a per-image prefix of a neighbour ranking can go (standard library
only). Used for issue 13 to ask what limits precision at a strong-partner
recall target on a survey with priors (docs/design.md, "What limits
brighton's precision").

  prefix_study.py EXHAUSTIVE_DB VLAD_DIR [--metres] [--target 0.98]

EXHAUSTIVE_DB: the survey matched exhaustively (the truth: >= 15 inliers).
VLAD_DIR: k1.txt ... kN.txt, the match lists of vlad_hnsw_matcher with
  --VladHnswMatching.selection fixed --VladHnswMatching.fixed_num_neighbors k
  --VladHnswMatching.use_priors off (scripts/study_prefix_depth.sh makes
  them). A pair's VLAD rank is the first k that lists it.
--metres: the priors are metres, not latitude / longitude / height.

For three rankings of each image's partners (GPS distance, VLAD rank, and
the sum of both ranks) it prints, with precision and recall@5 / @10 as in
pair_metrics.py strong:
  depth D     every image keeps its first D partners (k nearest);
  feedback    each image goes down its ranking one partner per round and
              stops at its first pair that fails verification;
  oracle K    per-image prefixes chosen knowing the truth (greedy: the
              fewest failing pairs per strong partner gained) until
              recall@K >= target: what a rule that knew each image's depth
              could reach with that ranking.
"""
import argparse
import math
import os
import sqlite3
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pair_metrics as pm  # noqa: E402
from quality_report import gps_to_enu  # noqa: E402

MIN_INLIERS = 15


def read_positions(db, metres):
    """{name: (x, y)}: priors in metres (latitude / longitude / height to
    east-north-up about their mean, quality_report.gps_to_enu), heights
    ignored."""
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    rows = con.execute("SELECT name, prior_tx, prior_ty, prior_tz FROM images").fetchall()
    if metres:
        return {n: (x, y) for n, x, y, _ in rows}
    enu = gps_to_enu({n: (lat, lon, h or 0.0) for n, lat, lon, h in rows})
    return {n: (east, north) for n, (east, north, _) in enu.items()}


def read_vlad_ranks(vlad_dir):
    ranks, k = {}, 1
    while os.path.exists(os.path.join(vlad_dir, f"k{k}.txt")):
        for pair in pm.read_pairs(os.path.join(vlad_dir, f"k{k}.txt")):
            ranks.setdefault(pair, k)
        k += 1
    return ranks, k


def median(values):
    """The upper median, as Median() in retrieval/position_priors.cc."""
    return sorted(values)[len(values) // 2]


class Study:
    def __init__(self, counts, positions, vlad_ranks, unranked, across_scale=1.0):
        self.counts = counts
        self.names = sorted(positions)
        self.pos = positions
        self.vlad = vlad_ranks
        self.unranked = unranked
        self.across_scale = across_scale
        self._layout()

    def _layout(self):
        """Each image's local spacing as retrieval/position_priors.cc has it
        (the median over itself and its 8 nearest of the distance to the
        second nearest prior) and its track as PriorGate::Track: through its
        two nearest when they lie on either side (> 135 degrees apart), else
        towards the nearest."""
        near = {i: sorted((math.dist(self.pos[i], self.pos[j]), j)
                          for j in self.names if j != i) for i in self.names}
        spacing = {i: near[i][min(1, len(near[i]) - 1)][0] for i in self.names}
        self.spacing = {i: median([spacing[i]] + [spacing[j] for _, j in near[i][:8]])
                        for i in self.names}
        self.track = {}
        for i in self.names:
            steps = [(self.pos[j][0] - self.pos[i][0], self.pos[j][1] - self.pos[i][1])
                     for d, j in near[i] if d > 0][:2]
            unit = [(x / math.hypot(x, y), y / math.hypot(x, y)) for x, y in steps]
            if len(unit) == 2 and unit[0][0] * unit[1][0] + unit[0][1] * unit[1][1] < -0.7:
                x, y = steps[1][0] - steps[0][0], steps[1][1] - steps[0][1]
                self.track[i] = (x / math.hypot(x, y), y / math.hypot(x, y))
            else:
                self.track[i] = unit[0] if unit else (1.0, 0.0)

    def footprint_distance(self, i, j):
        """The planar distance with its component across i's track divided
        by across_scale: an image's ground is wider across its track."""
        dx, dy = self.pos[j][0] - self.pos[i][0], self.pos[j][1] - self.pos[i][1]
        tx, ty = self.track[i]
        return math.hypot(dx * tx + dy * ty, (dy * tx - dx * ty) / self.across_scale)

    def verified(self, a, b):
        return self.counts.get(pm.canonical(a, b), 0) >= MIN_INLIERS

    def ranking(self, image, mode):
        others = [j for j in self.names if j != image]
        by_distance = sorted(others, key=lambda j: (self.footprint_distance(image, j), j))
        gps = {j: r for r, j in enumerate(by_distance)}
        vlad = {j: self.vlad.get(pm.canonical(image, j), self.unranked) for j in others}
        key = {"gps": lambda j: (gps[j], j),
               "vlad": lambda j: (vlad[j], gps[j], j),
               "fused": lambda j: (vlad[j] + gps[j], gps[j], j)}[mode]
        return sorted(others, key=key)

    def rankings(self, mode):
        return {i: self.ranking(i, mode) for i in self.names}

    def depth(self, ranked, d):
        return {pm.canonical(i, j) for i in self.names for j in ranked[i][:d]}

    def feedback(self, ranked):
        """One partner per round for each image still going; an image stops
        after its first failing pair (a pair already matched by its partner
        is free and is judged the same way)."""
        matched, depth, going = set(), dict.fromkeys(self.names, 0), set(self.names)
        while going:
            for i in sorted(going):
                matched.add(pm.canonical(i, ranked[i][depth[i]]))
            stopped = set()
            for i in going:
                depth[i] += 1
                if (not self.verified(i, ranked[i][depth[i] - 1])
                        or depth[i] == len(ranked[i])):
                    stopped.add(i)
            going -= stopped
        return matched

    def oracle(self, ranked, k, target):
        strong = pm.strong_partners(self.counts, k, MIN_INLIERS)
        need = math.ceil(len(strong) * target - 1e-9)
        prefix = dict.fromkeys(self.names, 0)
        chosen = set()
        while len(chosen & strong) < need:
            best = None
            for i in self.names:
                for end in range(prefix[i] + 1, len(ranked[i]) + 1):
                    new = {pm.canonical(i, j) for j in ranked[i][prefix[i]:end]} - chosen
                    gain = len(new & strong)
                    if not gain:
                        continue
                    cost = sum(1 for p in new if self.counts.get(p, 0) < MIN_INLIERS)
                    key = (cost / gain, -gain, i, end)
                    if best is None or key < best:
                        best = key
            if best is None:
                break
            _, _, i, end = best
            chosen |= {pm.canonical(i, j) for j in ranked[i][prefix[i]:end]}
            prefix[i] = end
        return chosen

    def gate(self, spacings):
        """Every pair within `spacings` local spacings of either image
        (footprint distance): the prior gate alone, before any floor."""
        return {pm.canonical(i, j) for i in self.names for j in self.names
                if i != j and self.footprint_distance(i, j) <= spacings * self.spacing[i]}

    def row(self, label, pairs):
        precision, (r5, r10) = pm.strong_scores(pairs, self.counts, [5, 10], MIN_INLIERS)
        fails = sum(1 for p in pairs if self.counts.get(p, 0) < MIN_INLIERS)
        return f"| {label} | {len(pairs)} | {fails} | {precision:.3f} | {r5:.3f} | {r10:.3f} |"


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("exhaustive_db")
    parser.add_argument("vlad_dir")
    parser.add_argument("--metres", action="store_true")
    parser.add_argument("--target", type=float, default=0.98)
    parser.add_argument("--max_depth", type=int, default=12)
    parser.add_argument("--across_scale", type=float, default=1.0,
                        help="distances across an image's track count this much less")
    parser.add_argument("--gates", default="",
                        help="comma-separated gate radii (local spacings) to score")
    args = parser.parse_args(argv)
    vlad, unranked = read_vlad_ranks(args.vlad_dir)
    if not vlad:
        sys.exit(f"error: no k1.txt in {args.vlad_dir}; run scripts/study_prefix_depth.sh")
    study = Study(pm.inlier_counts(args.exhaustive_db),
                  read_positions(args.exhaustive_db, args.metres), vlad, unranked,
                  args.across_scale)
    print("| rule | pairs | failing | precision | recall@5 | recall@10 |")
    print("|---|---|---|---|---|---|")
    for g in [float(x) for x in args.gates.split(",") if x]:
        print(study.row(f"gate {g:g} spacings", study.gate(g)))
    for mode in ("gps", "vlad", "fused"):
        ranked = study.rankings(mode)
        for d in range(1, min(args.max_depth, len(study.names) - 1) + 1):
            print(study.row(f"{mode} depth {d}", study.depth(ranked, d)))
        print(study.row(f"{mode} feedback (stop at the first failure)", study.feedback(ranked)))
        for k in (5, 10):
            print(study.row(f"{mode} oracle recall@{k} >= {args.target}",
                            study.oracle(ranked, k, args.target)))


if __name__ == "__main__":
    main(sys.argv[1:])
