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
overlap of the truth pairs missed, "-" if none), then, for each K, the recall of the union of each image's K pairs of
largest overlap: the strong-partner recall of docs/benchmarks.md with the
footprint in place of the verified inliers. The viewing-angle limit of the
simulator's truth (50 degrees) is not applied: it matters only for oblique
rigs, and this script is for nadir surveys.
"""
import math
import sys

MIN_OVERLAP = 0.2


def data_lines(path):
    with open(path) as f:
        return [l.split() for l in f if l.strip() and not l.startswith("#")]


def footprints(model):
    cams = {}
    for p in data_lines(model + "/cameras.txt"):
        w, h, f = float(p[2]), float(p[3]), float(p[4])
        cx, cy = (float(p[5]), float(p[6])) if len(p) > 6 else (w / 2, h / 2)
        cams[p[0]] = (w, h, f, cx, cy)
    out = {}
    # Image lines have 10 fields ending in the name; POINTS2D lines come in
    # threes (and are blank for an image without points).
    for p in data_lines(model + "/images.txt"):
        if len(p) != 10:
            continue
        qw, qx, qy, qz = map(float, p[1:5])
        t = list(map(float, p[5:8]))
        r = [[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
             [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
             [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]]
        c = [-sum(r[i][k] * t[i] for i in range(3)) for k in range(3)]
        w, h, f, cx, cy = cams[p[8]]
        poly = []
        for u, v in ((0, 0), (w, 0), (w, h), (0, h)):
            d_cam = ((u - cx) / f, (v - cy) / f, 1.0)
            d = [sum(r[i][k] * d_cam[i] for i in range(3)) for k in range(3)]
            if d[2] >= 0:
                poly = None
                break
            s = -c[2] / d[2]
            poly.append((c[0] + s * d[0], c[1] + s * d[1]))
        if poly:
            if area(poly) < 0:
                poly.reverse()
            out[p[9]] = poly
    return out


def area(poly):
    return 0.5 * sum(poly[i][0] * poly[i - 1][1] - poly[i - 1][0] * poly[i][1]
                     for i in range(len(poly))) * -1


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
    recall per K]) of the pairs `chosen` against the truth `ov`."""
    missed = sorted(o for pair, o in ov.items() if pair not in chosen)
    found = len(ov) - len(missed)
    quart = [missed[int(q * (len(missed) - 1))] if missed else None for q in (0.25, 0.5, 0.75)]
    partners = {}
    for (a, b), o in ov.items():
        partners.setdefault(a, []).append((o, b))
        partners.setdefault(b, []).append((o, a))
    recalls = []
    for k in ks:
        strong = set()
        for a, lst in partners.items():
            for o, b in sorted(lst, reverse=True)[:k]:
                strong.add(tuple(sorted((a, b))))
        recalls.append(sum(1 for s in strong if s in chosen) / len(strong))
    precision = found / len(chosen) if chosen else 0.0
    return precision, found / len(ov), quart, recalls


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    ks = [int(k) for k in argv[3:]] or [5, 10]
    chosen = {tuple(sorted(p[:2])) for p in data_lines(argv[2])}
    ov = truth_overlaps(footprints(argv[1]))
    precision, recall, quart, recalls = score(ov, chosen, ks)
    print(len(chosen), f"{precision:.3f}", f"{recall:.3f}", len(ov), *("-" if q is None else f"{q:.3f}" for q in quart),
          *(f"{r:.3f}" for r in recalls))


if __name__ == "__main__":
    main(sys.argv)
