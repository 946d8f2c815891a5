#!/usr/bin/env python3
"""Simulates match-graph expansion rules (retrieval/expansion_pairs.h) on an
exhaustively matched database, without matching anything: a pair's
verification is the one the database holds.

  expansion_study.py EXHAUSTIVE_DB PAIRS [ROUNDS [CAP [MIN_CHAINED ...]]]
  expansion_study.py --follow_up EXHAUSTIVE_DB PAIRS [ROUNDS [STRONG [MAX]]]

PAIRS: the retrieved pairs ("name1 name2" lines, e.g. a retrieval_only
match list). For the triangle rule (MIN_CHAINED 0: candidates ranked by
common verified neighbours, then the weaker inliers summed) and for each
MIN_CHAINED (default 15: keypoints of a common neighbour inlier with both
images, summed over the neighbours), each round prints
"rule round pairs precision recall@5 recall@10" for the union so far
(pair_metrics.py strong). CAP (8) candidates are kept per image and round.

--follow_up replays the matcher's rule (retrieval/expansion_pairs.h): ROUNDS
(2) rounds for every image with >= 30 chained matches, then up to MAX (8)
follow-up rounds in which only the images the last round gave a partner
among their STRONG (10) strongest keep candidates; each round prints
"follow-up round pairs precision recall@5 recall@10 gaining".
"""
import sqlite3
import struct
import sys
from collections import defaultdict

import pair_metrics as pm


def read_inlier_keypoints(db):
    """{(name_a, name_b): sorted keypoints of a inlier with b}, both orders."""
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    names = dict(con.execute("SELECT image_id, name FROM images"))
    keypoints = {}
    for pair_id, rows, data in con.execute(
            "SELECT pair_id, rows, data FROM two_view_geometries WHERE rows > 0"):
        id2 = pair_id % pm.PAIR_ID_FACTOR
        id1 = (pair_id - id2) // pm.PAIR_ID_FACTOR
        m = struct.unpack("<%dI" % (2 * rows), data)
        keypoints[(names[id1], names[id2])] = sorted(m[0::2])
        keypoints[(names[id2], names[id1])] = sorted(m[1::2])
    return keypoints


def candidates(tried, counts, keypoints, min_inliers=15):
    """{(a, c): (chained, common neighbours, strength)} of the pairs closing
    verified triangles among `tried` that are not tried themselves."""
    neighbours = defaultdict(list)
    for a, b in tried:
        if counts.get((a, b), 0) >= min_inliers:
            neighbours[a].append(b)
            neighbours[b].append(a)
    support = defaultdict(lambda: [0, 0, 0])
    for b, ns in neighbours.items():
        ns.sort()
        for i, a in enumerate(ns):
            for c in ns[i + 1:]:
                if (a, c) in tried:
                    continue
                s = support[(a, c)]
                s[0] += len(set(keypoints[(b, a)]) & set(keypoints[(b, c)]))
                s[1] += 1
                s[2] += min(counts[pm.canonical(a, b)], counts[pm.canonical(b, c)])
    return support


def select(support, cap, min_chained, keep=None):
    """Each image's `cap` best candidates (the chained count first unless
    min_chained is 0) with at least min_chained chained matches; with
    `keep`, only the images in it choose."""
    per_image = defaultdict(list)
    for pair, (chained, common, strength) in support.items():
        if chained < min_chained:
            continue
        rank = (-chained if min_chained > 0 else 0, -common, -strength, pair)
        for image in pair:
            if keep is None or image in keep:
                per_image[image].append(rank)
    kept = set()
    for ranked in per_image.values():
        kept |= {r[3] for r in sorted(ranked)[:cap]}
    return kept


def gaining(before, added, counts, strong, min_inliers=15):
    """The images to which a verified pair of `added` (not in `before`)
    gives a partner among their `strong` strongest: more inliers than their
    strong-th strongest verified partner in `before`, or any while they have
    fewer (ImagesGainingStrongPartners)."""
    partners = defaultdict(list)
    for a, b in before:
        n = counts.get((a, b), 0)
        if n >= min_inliers:
            partners[a].append(n)
            partners[b].append(n)
    bar = {i: sorted(v, reverse=True)[strong - 1]
           for i, v in partners.items() if len(v) >= strong}
    images = set()
    for a, b in set(added) - set(before):
        n = counts.get((a, b), 0)
        if n < min_inliers:
            continue
        images |= {i for i in (a, b) if n > bar.get(i, -1)}
    return images


def follow_up(retrieved, counts, keypoints, rounds=2, strong=10, max_follow_up=8,
              cap=8, min_chained=30):
    """[(round, tried pairs, gaining images)] of the matcher's expansion:
    `rounds` for every image, then follow-ups for the gaining ones."""
    tried, keep, out = set(retrieved), None, []
    for round_ in range(1, rounds + max_follow_up + 1 if rounds else 1):
        if round_ > rounds and not keep:
            break
        new = select(candidates(tried, counts, keypoints), cap, min_chained,
                     keep if round_ > rounds else None)
        before = set(tried)
        tried |= new
        keep = gaining(before, tried, counts, strong)
        out.append((round_, set(tried), keep))
    return out


def main_follow_up(argv):
    db, pairs_path = argv[0], argv[1]
    rounds = int(argv[2]) if len(argv) > 2 else 2
    strong = int(argv[3]) if len(argv) > 3 else 10
    max_follow_up = int(argv[4]) if len(argv) > 4 else 8
    counts = pm.inlier_counts(db)
    retrieved = pm.read_pairs(pairs_path)
    for round_, pairs, keep in [(0, set(retrieved), set())] + follow_up(
            retrieved, counts, read_inlier_keypoints(db), rounds, strong, max_follow_up):
        precision, (r5, r10) = pm.strong_scores(pairs, counts, [5, 10])
        print(f"follow-up {round_} {len(pairs)} {precision:.3f} {r5:.3f} {r10:.3f} {len(keep)}")
    return 0


def main(argv):
    if len(argv) > 1 and argv[1] == "--follow_up":
        if len(argv) < 4:
            print(__doc__, file=sys.stderr)
            return 2
        return main_follow_up(argv[2:])
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    db, pairs_path = argv[1], argv[2]
    rounds = int(argv[3]) if len(argv) > 3 else 2
    cap = int(argv[4]) if len(argv) > 4 else 8
    minimums = [int(x) for x in argv[5:]] or [15]
    counts = pm.inlier_counts(db)
    keypoints = read_inlier_keypoints(db)
    retrieved = pm.read_pairs(pairs_path)

    def line(rule, round_, pairs):
        precision, (r5, r10) = pm.strong_scores(pairs, counts, [5, 10])
        print(f"{rule} {round_} {len(pairs)} {precision:.3f} {r5:.3f} {r10:.3f}")

    line("retrieved", 0, retrieved)
    for min_chained in [0] + minimums:
        rule = "triangles" if min_chained == 0 else f"chained>={min_chained}"
        tried = set(retrieved)
        for round_ in range(1, rounds + 1):
            tried |= select(candidates(tried, counts, keypoints), cap, min_chained)
            line(rule, round_, tried)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
