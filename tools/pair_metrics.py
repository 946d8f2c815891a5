#!/usr/bin/env python3
"""Match-pair bookkeeping for the benchmark scripts (standard library only).

  pair_metrics.py truth DB [MIN_INLIERS]   pairs with >= MIN_INLIERS (15)
                                           verified inliers, "name1 name2"
  pair_metrics.py matched DB               every pair the database has matched
                                           (a row in its matches table)
  pair_metrics.py retriever LOG [TOP_K]    pairs from vocab_tree_retriever's
                                           output (self matches dropped)
  pair_metrics.py score PAIRS TRUTH        "pairs precision recall"
  pair_metrics.py strong PAIRS DB [K...]   "pairs precision recall_K..." against
                                           an exhaustively matched DB:
                                           precision = share of PAIRS with >= 15
                                           verified inliers there; recall_K =
                                           share of the union of each image's K
                                           partners with the most inliers
                                           (default K = 5 10)
  pair_metrics.py spatial DB [K [MAX_M]]   COLMAP 3.8 spatial_matcher's rule on
                                           the position priors: each image's K
                                           (50) nearest within MAX_M (100) m,
                                           ignore_z, "name1 name2"
  pair_metrics.py agree REF_DB DB          how DB's verifications agree with
                                           REF_DB's on the same pairs: "verified
                                           in REF_DB, in DB, share of REF_DB's
                                           also verified in DB, mean inlier
                                           ratio DB/REF_DB over the pairs both
                                           verify, median of that ratio"
"""
import math
import re
import sqlite3
import sys

PAIR_ID_FACTOR = 2147483647


def canonical(a, b):
    return (a, b) if a < b else (b, a)


def read_pairs(path):
    pairs = set()
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) == 2 and parts[0] != parts[1]:
                pairs.add(canonical(*parts))
    return pairs


def pairs_of_table(db, table, min_rows):
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    names = dict(con.execute("SELECT image_id, name FROM images"))
    pairs = set()
    for pair_id, rows in con.execute(f"SELECT pair_id, rows FROM {table}"):
        if rows >= min_rows:
            id2 = pair_id % PAIR_ID_FACTOR
            id1 = (pair_id - id2) // PAIR_ID_FACTOR
            pairs.add(canonical(names[id1], names[id2]))
    return pairs


def inlier_counts(db):
    """{(name1, name2): verified inliers} of every pair in two_view_geometries."""
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    names = dict(con.execute("SELECT image_id, name FROM images"))
    counts = {}
    for pair_id, rows in con.execute("SELECT pair_id, rows FROM two_view_geometries"):
        id2 = pair_id % PAIR_ID_FACTOR
        id1 = (pair_id - id2) // PAIR_ID_FACTOR
        counts[canonical(names[id1], names[id2])] = rows
    return counts


def strong_partners(counts, k, min_inliers=15):
    """The union over images of each image's k verified partners with the most
    inliers (ties broken by name)."""
    partners = {}
    for (a, b), n in counts.items():
        if n >= min_inliers:
            partners.setdefault(a, []).append((-n, b))
            partners.setdefault(b, []).append((-n, a))
    strong = set()
    for image, ranked in partners.items():
        for _, other in sorted(ranked)[:k]:
            strong.add(canonical(image, other))
    return strong


def strong_scores(pairs, counts, ks, min_inliers=15):
    """(precision, [recall_K for K in ks]) of `pairs` against `counts`."""
    verified = {p for p, n in counts.items() if n >= min_inliers}
    precision = len(pairs & verified) / len(pairs) if pairs else 0.0
    recalls = []
    for k in ks:
        strong = strong_partners(counts, k, min_inliers)
        recalls.append(len(pairs & strong) / len(strong) if strong else 0.0)
    return precision, recalls


def truth(db, min_inliers=15):
    return pairs_of_table(db, "two_view_geometries", min_inliers)


def retriever(log, top_k=None):
    pairs, query, rank = set(), None, 0
    query_re = re.compile(r"Querying for image (\S+) \[")
    result_re = re.compile(r"image_id=\d+, image_name=(\S+), score=")
    with open(log) as f:
        for line in f:
            m = query_re.search(line)
            if m:
                query, rank = m.group(1), 0
                continue
            m = result_re.search(line)
            if m and query and m.group(1) != query:
                rank += 1
                if top_k is None or rank <= top_k:
                    pairs.add(canonical(query, m.group(1)))
    return pairs


def spatial(db, k=50, max_distance=100.0):
    """Pairs of spatial_matcher's rule: each image's k nearest position
    priors within max_distance metres (ignore_z; latitude / longitude
    projected with a local equirectangular scale)."""
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    rows = [r for r in con.execute("SELECT name, prior_tx, prior_ty FROM images")
            if r[1] is not None and r[2] is not None]
    con.close()
    if not rows:
        return set()
    lat0 = sorted(r[1] for r in rows)[len(rows) // 2]
    pos = {n: (lon * 111320 * math.cos(math.radians(lat0)), lat * 110540)
           for n, lat, lon in rows}
    pairs = set()
    for a in pos:
        near = sorted((math.dist(pos[a], pos[b]), b) for b in pos if b != a)
        for d, b in near[:k]:
            if d <= max_distance:
                pairs.add(canonical(a, b))
    return pairs


def main(argv):
    if len(argv) >= 2 and argv[0] == "truth":
        pairs = truth(argv[1], int(argv[2]) if len(argv) > 2 else 15)
    elif len(argv) == 2 and argv[0] == "matched":
        pairs = pairs_of_table(argv[1], "matches", 0)
    elif len(argv) >= 2 and argv[0] == "spatial":
        pairs = spatial(argv[1], int(argv[2]) if len(argv) > 2 else 50,
                        float(argv[3]) if len(argv) > 3 else 100.0)
    elif len(argv) >= 2 and argv[0] == "retriever":
        pairs = retriever(argv[1], int(argv[2]) if len(argv) > 2 else None)
    elif len(argv) == 3 and argv[0] == "score":
        found, true = read_pairs(argv[1]), read_pairs(argv[2])
        hits = len(found & true)
        precision = hits / len(found) if found else 0.0
        recall = hits / len(true) if true else 0.0
        print(f"{len(found)} {precision:.3f} {recall:.3f}")
        return 0
    elif len(argv) >= 3 and argv[0] == "strong":
        found = read_pairs(argv[1])
        ks = [int(k) for k in argv[3:]] or [5, 10]
        precision, recalls = strong_scores(found, inlier_counts(argv[2]), ks)
        print(len(found), f"{precision:.3f}", " ".join(f"{r:.3f}" for r in recalls))
        return 0
    elif len(argv) == 3 and argv[0] == "agree":
        ref, ours = inlier_counts(argv[1]), inlier_counts(argv[2])
        ref_ok = {p for p, n in ref.items() if n >= 15}
        ours_ok = {p for p, n in ours.items() if n >= 15}
        both = sorted(ref_ok & ours_ok)
        ratios = sorted(ours[p] / ref[p] for p in both)
        share = len(both) / len(ref_ok) if ref_ok else 0.0
        mean = sum(ratios) / len(ratios) if ratios else 0.0
        median = ratios[len(ratios) // 2] if ratios else 0.0
        print(len(ref_ok), len(ours_ok), f"{share:.4f}", f"{mean:.4f}", f"{median:.4f}")
        return 0
    else:
        print(__doc__, file=sys.stderr)
        return 2
    for a, b in sorted(pairs):
        print(a, b)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
