#!/usr/bin/env python3
"""Footprint overlap of image pairs from a true text model (standard library only).

  footprint_overlap.py TRUTH_TXT_DIR PAIRS [K...]

Each image's footprint is its four image corners cast onto the ground plane
z = 0 from the true camera (survey_simulator's truth/, ground at z = 0 up to
its relief); a pair's overlap is the shared area as a fraction of the smaller
footprint, as the simulator's truth pairs define it (truth: >= 0.2). Prints

  "pairs precision recall truth_pairs missed_overlap_q25 q50 q75 recall_K..."

for the pairs in PAIRS ("name1 name2" lines) against every pair of overlap
>= 0.2 (precision: the share of PAIRS among them; the quartiles of the
overlap of the truth pairs missed, "-" if none), then, for each K, the
recall of the union of each image's K pairs of largest overlap: the
strong-partner recall of docs/benchmarks.md with the footprint in place of
the verified inliers. The viewing-angle limit of the
simulator's truth (50 degrees) is not applied: it matters only for oblique
rigs, and this script is for nadir surveys.
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gcp_check import normalized, read_cameras, read_images  # noqa: E402
from pair_metrics import read_pairs, strong_scores  # noqa: E402

MIN_OVERLAP = 0.2


def footprints(model):
    """name -> the image's corners cast onto z = 0 (counter-clockwise)."""
    cameras = read_cameras(model + "/cameras.txt")
    out = {}
    for name, (r, c, camera_id) in read_images(model + "/images.txt").items():
        camera_model, params, (w, h) = cameras[camera_id]
        poly = []
        for u, v in ((0, 0), (w, 0), (w, h), (0, h)):
            x, y = normalized(camera_model, params, u, v)
            d = [r[0][j] * x + r[1][j] * y + r[2][j] for j in range(3)]  # R^T (x, y, 1)
            if d[2] >= 0:
                break
            s = -c[2] / d[2]
            poly.append((c[0] + s * d[0], c[1] + s * d[1]))
        if len(poly) == 4:
            if area(poly) < 0:
                poly.reverse()
            out[name] = poly
    return out


def area(poly):
    """Signed (shoelace): positive when counter-clockwise."""
    return 0.5 * sum(poly[i - 1][0] * poly[i][1] - poly[i][0] * poly[i - 1][1]
                     for i in range(len(poly)))


def clip(subject, clipper):
    """Sutherland-Hodgman: subject polygon cut by a convex, counter-clockwise clipper."""
    out = subject
    for i in range(len(clipper)):
        a, b = clipper[i - 1], clipper[i]
        inp, out = out, []
        if not inp:
            break
        def inside(p):
            return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0
        def cut(p, q):
            x1, y1, x2, y2 = p[0], p[1], q[0], q[1]
            x3, y3, x4, y4 = a[0], a[1], b[0], b[1]
            den = (x1 - x2) * (y3 - y4) - (y1 - y2) * (x3 - x4)
            s = ((x1 - x3) * (y3 - y4) - (y1 - y3) * (x3 - x4)) / den
            return (x1 + s * (x2 - x1), y1 + s * (y2 - y1))
        for j in range(len(inp)):
            p, q = inp[j - 1], inp[j]
            if inside(q):
                if not inside(p):
                    out.append(cut(p, q))
                out.append(q)
            elif inside(p):
                out.append(cut(p, q))
    return out


def overlap(p, q):
    shared = clip(p, q)
    if len(shared) < 3:
        return 0.0
    return abs(area(shared)) / min(abs(area(p)), abs(area(q)))


def truth_overlaps(fp):
    """{(name1, name2): overlap} of every pair with overlap >= MIN_OVERLAP."""
    names = sorted(fp)
    centre = {n: (sum(x for x, _ in fp[n]) / 4, sum(y for _, y in fp[n]) / 4) for n in names}
    reach = max(math.dist(fp[n][0], fp[n][2]) for n in names)
    ov = {}
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if math.dist(centre[a], centre[b]) < reach:
                o = overlap(fp[a], fp[b])
                if o >= MIN_OVERLAP:
                    ov[(a, b)] = o
    return ov


def score(ov, chosen, ks):
    """(precision, recall, [missed overlap quartiles], [strong-partner
    recall per K]) of the pairs `chosen` against the truth `ov`: the
    strong-partner scores of pair_metrics.py with the overlap in place of
    the inliers."""
    missed = sorted(o for pair, o in ov.items() if pair not in chosen)
    quart = [missed[int(q * (len(missed) - 1))] if missed else None for q in (0.25, 0.5, 0.75)]
    precision, recalls = strong_scores(chosen, ov, ks, MIN_OVERLAP)
    return precision, (len(ov) - len(missed)) / len(ov), quart, recalls


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    ks = [int(k) for k in argv[3:]] or [5, 10]
    chosen = read_pairs(argv[2])
    ov = truth_overlaps(footprints(argv[1]))
    precision, recall, quart, recalls = score(ov, chosen, ks)
    print(len(chosen), f"{precision:.3f}", f"{recall:.3f}", len(ov),
          *("-" if q is None else f"{q:.3f}" for q in quart), *(f"{r:.3f}" for r in recalls))


if __name__ == "__main__":
    main(sys.argv)
