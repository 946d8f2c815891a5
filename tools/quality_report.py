#!/usr/bin/env python3
"""Quality report of a vlad_hnsw_matcher or parallel_mapper run, or of any
COLMAP model: one self-contained HTML page (inline SVG, no script, nothing
fetched), from the database, the command's summary.json and the model.
Standard library only; deterministic (the same inputs give the same bytes).

  quality_report.py matcher DATABASE SUMMARY_JSON OUT_HTML
  quality_report.py mapper  DATABASE MODEL_DIR SUMMARY_JSON OUT_HTML
  quality_report.py model   DATABASE MODEL_DIR OUT_HTML
      (any COLMAP model, e.g. stock mapper's sparse/0: the model figures
       without the partition and merge sections)

MODEL_DIR is a binary COLMAP model (cameras.bin, images.bin, points3D.bin);
for `mapper` the largest model under it (0/, 1/, ...) is shown in full.
"""
import html
import json
import math
import os
import sqlite3
import struct
import sys

PAIR_ID_FACTOR = 2147483647
PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
           "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"]

# ---------------------------------------------------------------- reading


def read_database(path):
    """Images, features, pairs and priors of a COLMAP database (read-only)."""
    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    images = {}
    cols = [r[1] for r in con.execute("PRAGMA table_info(images)")]
    has_prior = "prior_tx" in cols
    query = "SELECT image_id, name" + (", prior_tx, prior_ty, prior_tz" if has_prior else "") + " FROM images"
    for row in con.execute(query):
        prior = row[2:5] if has_prior else (None, None, None)
        ok = all(v is not None and not (isinstance(v, float) and math.isnan(v)) for v in prior)
        images[row[0]] = {"name": row[1], "prior": tuple(prior) if ok and any(prior) else None}
    features = dict(con.execute("SELECT image_id, rows FROM keypoints"))
    geometries = {}
    for pair_id, rows in con.execute("SELECT pair_id, rows FROM two_view_geometries"):
        id2 = pair_id % PAIR_ID_FACTOR
        id1 = (pair_id - id2) // PAIR_ID_FACTOR
        geometries[(id1, id2)] = rows
    con.close()
    return images, features, geometries


def read_model(model_dir):
    """Camera centres {name: (x, y, z)}, points [(x, y, z, error, track)] and
    per-image observed point ids of a binary COLMAP model."""
    def unpack(f, fmt):
        size = struct.calcsize(fmt)
        return struct.unpack(fmt, f.read(size))

    centres, observed = {}, {}
    with open(os.path.join(model_dir, "images.bin"), "rb") as f:
        (num,) = unpack(f, "<Q")
        for _ in range(num):
            _, qw, qx, qy, qz, tx, ty, tz, _ = unpack(f, "<idddddddi")
            name = b""
            while (c := f.read(1)) != b"\0":
                name += c
            (n2d,) = unpack(f, "<Q")
            data = f.read(24 * n2d)
            ids = [struct.unpack_from("<q", data, 24 * k + 16)[0] for k in range(n2d)]
            r = quat_to_rot(qw, qx, qy, qz)
            t = (tx, ty, tz)
            key = name.decode()
            centres[key] = tuple(-sum(r[i][j] * t[i] for i in range(3)) for j in range(3))
            observed[key] = [i for i in ids if i >= 0]
    points = {}
    with open(os.path.join(model_dir, "points3D.bin"), "rb") as f:
        (num,) = unpack(f, "<Q")
        for _ in range(num):
            pid, x, y, z, _, _, _, error, track = unpack(f, "<QdddBBBdQ")
            f.read(8 * track)
            points[pid] = (x, y, z, error, track)
    return centres, points, observed


def largest_model(model_root):
    best, best_n = None, -1
    for entry in sorted(os.listdir(model_root)):
        d = os.path.join(model_root, entry)
        if os.path.isfile(os.path.join(d, "images.bin")):
            with open(os.path.join(d, "images.bin"), "rb") as f:
                (n,) = struct.unpack("<Q", f.read(8))
            if n > best_n:
                best, best_n = d, n
    return best


# ---------------------------------------------------------------- geometry


def quat_to_rot(w, x, y, z):
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def gps_to_enu(priors):
    """{key: (lat, lon, h)} -> {key: (e, n, u)} metres around their mean."""
    a, e2 = 6378137.0, 6.69437999014e-3
    def ecef(lat, lon, h):
        la, lo = math.radians(lat), math.radians(lon)
        n = a / math.sqrt(1 - e2 * math.sin(la) ** 2)
        return ((n + h) * math.cos(la) * math.cos(lo), (n + h) * math.cos(la) * math.sin(lo),
                (n * (1 - e2) + h) * math.sin(la))
    keys = sorted(priors)
    lat0 = sum(priors[k][0] for k in keys) / len(keys)
    lon0 = sum(priors[k][1] for k in keys) / len(keys)
    h0 = sum(priors[k][2] for k in keys) / len(keys)
    o = ecef(lat0, lon0, h0)
    la, lo = math.radians(lat0), math.radians(lon0)
    result = {}
    for k in keys:
        p = ecef(*priors[k])
        d = [p[i] - o[i] for i in range(3)]
        e = -math.sin(lo) * d[0] + math.cos(lo) * d[1]
        n = -math.sin(la) * math.cos(lo) * d[0] - math.sin(la) * math.sin(lo) * d[1] + math.cos(la) * d[2]
        u = math.cos(la) * math.cos(lo) * d[0] + math.cos(la) * math.sin(lo) * d[1] + math.sin(la) * d[2]
        result[k] = (e, n, u)
    return result


def similarity_align(src, dst):
    """Horn's closed form: s, R, t minimising |s R src + t - dst|^2; the
    largest eigenvector of his 4x4 matrix by power iteration (shifted so
    that it is also the largest in magnitude)."""
    n = len(src)
    cs = [sum(p[i] for p in src) / n for i in range(3)]
    cd = [sum(p[i] for p in dst) / n for i in range(3)]
    a = [[p[i] - cs[i] for i in range(3)] for p in src]
    b = [[p[i] - cd[i] for i in range(3)] for p in dst]
    m = [[sum(a[k][i] * b[k][j] for k in range(n)) for j in range(3)] for i in range(3)]
    (sxx, sxy, sxz), (syx, syy, syz), (szx, szy, szz) = m
    big = [[sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
           [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
           [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
           [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz]]
    shift = sum(abs(v) for row in big for v in row) + 1.0
    for i in range(4):
        big[i][i] += shift
    q = [1.0, 0.0, 0.0, 0.0]
    for _ in range(500):
        nq = [sum(big[i][j] * q[j] for j in range(4)) for i in range(4)]
        norm = math.sqrt(sum(v * v for v in nq))
        q = [v / norm for v in nq]
    r = quat_to_rot(*q)
    ra = [[sum(r[i][j] * p[j] for j in range(3)) for i in range(3)] for p in a]
    var = sum(v * v for p in a for v in p)
    s = sum(ra[k][i] * b[k][i] for k in range(n) for i in range(3)) / var if var else 1.0
    t = [cd[i] - s * sum(r[i][j] * cs[j] for j in range(3)) for i in range(3)]
    return lambda p: tuple(s * sum(r[i][j] * p[j] for j in range(3)) + t[i] for i in range(3))


def graph_layout(nodes, edges, max_work=100_000_000):
    """Deterministic positions for a graph without priors: its spectral
    embedding, the two slowest non-constant modes of the lazy random walk on
    the graph (the Laplacian's Fiedler vector and the next). A survey's
    match graph is a mesh over the ground, and these two modes lay it out
    like a map up to a rotation and stretch (a strip stays a strip).
    Power iteration from the nodes' order (images are usually named in
    flight order), orthogonal to the constant and to each other in the
    degree-weighted inner product; O(edges) per iteration, the iterations
    capped so a graph of millions of edges still takes seconds. Nodes of
    other components than the largest are placed on a ring around it."""
    nodes = list(nodes)
    n = len(nodes)
    if n == 0:
        return {}
    neighbours = {v: [] for v in nodes}
    for u, v in edges:
        if u in neighbours and v in neighbours and u != v:
            neighbours[u].append(v)
            neighbours[v].append(u)
    # The largest connected component.
    seen, best = set(), []
    for v in nodes:
        if v in seen:
            continue
        component, stack = [], [v]
        seen.add(v)
        while stack:
            u = stack.pop()
            component.append(u)
            for w in neighbours[u]:
                if w not in seen:
                    seen.add(w)
                    stack.append(w)
        if len(component) > len(best):
            best = component
    index = {v: k for k, v in enumerate(nodes)}
    best.sort(key=index.get)
    # Regularised (every node also tied weakly to all, with the mean degree
    # as weight): without it the slowest modes sit on the few images with
    # one or two partners and the rest collapses to a point.
    tau = sum(len(neighbours[v]) for v in best) / max(1, len(best))
    degree = {v: len(neighbours[v]) + tau for v in best}
    total = sum(degree.values()) or 1

    def centred(x):
        # Without the constant mode (degree-weighted mean), unit D-norm.
        mean = sum(x[v] * degree[v] for v in best) / total
        x = {v: x[v] - mean for v in best}
        norm = math.sqrt(sum(x[v] * x[v] * degree[v] for v in best)) or 1.0
        return {v: x[v] / norm for v in best}

    def step(x):
        mean = sum(x.values()) / len(x)
        return {v: 0.5 * x[v] + 0.5 * (sum(x[w] for w in neighbours[v]) + tau * mean)
                / degree[v] for v in best}

    m = len(best)
    xs = centred({v: k / max(1, m - 1) for k, v in enumerate(best)})
    ys = centred({v: math.sin(2.7 * k + 0.3) for k, v in enumerate(best)})
    iterations = int(max(20, min(500, max_work // max(1, 2 * (total + m)))))
    for _ in range(iterations if m > 2 else 0):
        xs = centred(step(xs))
        ys = step(ys)
        along = sum(ys[v] * xs[v] * degree[v] for v in best)
        ys = centred({v: ys[v] - along * xs[v] for v in best})
    pos = {v: (xs[v], ys[v], 0.0) for v in best} if m > 1 else {best[0]: (0.0, 0.0, 0.0)}
    rest = [v for v in nodes if v not in pos]
    if rest:
        radius = 1.5 * max(max(abs(p[0]), abs(p[1])) for p in pos.values()) or 1.0
        for k, v in enumerate(rest):
            angle = 2 * math.pi * k / len(rest)
            pos[v] = (radius * math.cos(angle), radius * math.sin(angle), 0.0)
    return pos


# ---------------------------------------------------------------- SVG


def fmt(v):
    return f"{v:.1f}"


class Plot:
    """An SVG plot with a data-to-pixel mapping (y up) and an axis frame."""

    def __init__(self, title, xs, ys, width=460, height=300, equal=False, xlabel="", ylabel=""):
        self.w, self.h, self.m = width, height, 42
        x0, x1 = (min(xs), max(xs)) if xs else (0, 1)
        y0, y1 = (min(ys), max(ys)) if ys else (0, 1)
        if x1 == x0:
            x0, x1 = x0 - 1, x1 + 1
        if y1 == y0:
            y0, y1 = y0 - 1, y1 + 1
        if equal:
            span = max(x1 - x0, y1 - y0)
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            x0, x1, y0, y1 = cx - span / 2, cx + span / 2, cy - span / 2, cy + span / 2
        self.x0, self.x1, self.y0, self.y1 = x0, x1, y0, y1
        self.parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
                      f'viewBox="0 0 {width} {height}" role="img">',
                      f'<title>{html.escape(title)}</title>',
                      f'<rect width="{width}" height="{height}" fill="#fff"/>',
                      f'<text x="{width / 2}" y="16" text-anchor="middle" font-size="13" '
                      f'font-weight="bold">{html.escape(title)}</text>']
        m = self.m
        self.parts.append(f'<rect x="{m}" y="{m - 16}" width="{width - m - 10}" '
                          f'height="{height - 2 * m + 6}" fill="none" stroke="#999"/>')
        for v, anchor in ((x0, "start"), (x1, "end")):
            self.parts.append(f'<text x="{fmt(self.px(v))}" y="{height - m + 24}" font-size="10" '
                              f'text-anchor="{anchor}">{v:.3g}</text>')
        for v in (y0, y1):
            self.parts.append(f'<text x="{m - 4}" y="{fmt(self.py(v) + 4)}" font-size="10" '
                              f'text-anchor="end">{v:.3g}</text>')
        if xlabel:
            self.parts.append(f'<text x="{width / 2}" y="{height - 6}" font-size="11" '
                              f'text-anchor="middle">{html.escape(xlabel)}</text>')
        if ylabel:
            self.parts.append(f'<text x="12" y="{height / 2}" font-size="11" text-anchor="middle" '
                              f'transform="rotate(-90 12 {height / 2})">{html.escape(ylabel)}</text>')

    def px(self, x):
        return self.m + (x - self.x0) / (self.x1 - self.x0) * (self.w - self.m - 10)

    def py(self, y):
        return self.h - self.m - (y - self.y0) / (self.y1 - self.y0) * (self.h - 2 * self.m - 10) + 0

    def line(self, points, color="#1f77b4", width=1.5, dash=None):
        if len(points) < 2:
            return
        d = " ".join(f"{fmt(self.px(x))},{fmt(self.py(y))}" for x, y in points)
        extra = f' stroke-dasharray="{dash}"' if dash else ""
        self.parts.append(f'<polyline points="{d}" fill="none" stroke="{color}" '
                          f'stroke-width="{width}"{extra}/>')

    def segments(self, segs, color, width=0.6, opacity=0.5):
        d = "".join(f"M{fmt(self.px(a[0]))} {fmt(self.py(a[1]))}L{fmt(self.px(b[0]))} {fmt(self.py(b[1]))}"
                    for a, b in segs)
        if d:
            self.parts.append(f'<path d="{d}" stroke="{color}" stroke-width="{width}" '
                              f'stroke-opacity="{opacity}" fill="none"/>')

    def dots(self, points, color="#1f77b4", r=2.5, stroke=None):
        extra = f' stroke="{stroke}" stroke-width="1.5"' if stroke else ""
        for x, y in points:
            self.parts.append(f'<circle cx="{fmt(self.px(x))}" cy="{fmt(self.py(y))}" r="{r}" '
                              f'fill="{color}"{extra}/>')

    def bars(self, edges, counts, color="#1f77b4"):
        for k, c in enumerate(counts):
            x, x2 = self.px(edges[k]), self.px(edges[k + 1])
            y = self.py(c)
            self.parts.append(f'<rect x="{fmt(x)}" y="{fmt(y)}" width="{fmt(max(x2 - x - 1, 1))}" '
                              f'height="{fmt(self.py(0) - y)}" fill="{color}"/>')

    def legend(self, entries):
        for k, (label, color) in enumerate(entries):
            y = self.m - 4 + 14 * k
            self.parts.append(f'<rect x="{self.w - 185}" y="{y - 8}" width="10" height="10" fill="{color}"/>'
                              f'<text x="{self.w - 171}" y="{y + 1}" font-size="10">{html.escape(label)}</text>')

    def svg(self):
        return "\n".join(self.parts + ["</svg>"])


def histogram(title, values, xlabel, bins=20, color="#1f77b4"):
    if not values:
        return f"<p>{html.escape(title)}: no values.</p>"
    lo, hi = min(values), max(values)
    if hi == lo:
        hi = lo + 1
    edges = [lo + (hi - lo) * k / bins for k in range(bins + 1)]
    counts = [0] * bins
    for v in values:
        counts[min(int((v - lo) / (hi - lo) * bins), bins - 1)] += 1
    plot = Plot(title, [lo, hi], [0, max(counts)], xlabel=xlabel, ylabel="count")
    plot.bars(edges, counts, color)
    return plot.svg()


def table(header, rows):
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def page(title, sections):
    style = ("body{font-family:sans-serif;margin:24px;max-width:1000px}"
             "table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;"
             "padding:3px 8px;font-size:13px;text-align:right}th{background:#eee}"
             ".plots{display:flex;flex-wrap:wrap;gap:12px}")
    body = "\n".join(f"<h2>{html.escape(h)}</h2>\n{c}" for h, c in sections)
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{style}</style></head><body><h1>{html.escape(title)}</h1>\n{body}\n</body></html>\n")


def r3(v):
    return f"{v:.3f}" if isinstance(v, float) else v


# ---------------------------------------------------------------- sections


def priors_in_metres(priors):
    """{key: prior} in metres: GPS (values that look like degrees) to a local
    east-north-up frame, anything else taken as metres already."""
    if all(abs(p[0]) <= 90 and abs(p[1]) <= 180 for p in priors.values()):
        return gps_to_enu(priors)
    return priors


def positions_of(images):
    """Prior positions as metres {image_id: (x, y, z)}, or None: GPS when the
    values look like degrees, else taken as metres. Images sharing one
    position (the cameras of a rig) are spread on a small circle around it,
    so that each stays visible."""
    priors = {i: im["prior"] for i, im in images.items() if im["prior"]}
    if len(priors) < max(2, len(images) // 2):
        return None
    priors = priors_in_metres(priors)
    xs = [p[0] for p in priors.values()]
    ys = [p[1] for p in priors.values()]
    groups = {}
    for i in sorted(priors):
        groups.setdefault((round(priors[i][0], 1), round(priors[i][1], 1)), []).append(i)
    spacing = math.sqrt(max((max(xs) - min(xs)) * (max(ys) - min(ys)), 1e-6) / len(groups))
    spread = {}
    for members in groups.values():
        for k, i in enumerate(members):
            x, y, z = priors[i]
            if len(members) > 1:
                angle = 2 * math.pi * k / len(members)
                x += 0.25 * spacing * math.cos(angle)
                y += 0.25 * spacing * math.sin(angle)
            spread[i] = (x, y, z)
    return spread


def graph_plot(title, images, geometries, positions, colors=None, rings=()):
    ids = sorted(images)
    if positions is None:
        edges = [p for p, n in sorted(geometries.items()) if n >= 15]
        positions = graph_layout(ids, edges)
        title += " (graph layout: no priors)"
    xs = [positions[i][0] for i in ids if i in positions]
    ys = [positions[i][1] for i in ids if i in positions]
    plot = Plot(title, xs, ys, width=560, height=460, equal=True)
    drawn = [(p, n) for p, n in sorted(geometries.items()) if p[0] in positions and p[1] in positions]
    ok = [(positions[a], positions[b]) for (a, b), n in drawn if n >= 15]
    bad = [(positions[a], positions[b]) for (a, b), n in drawn if n < 15]
    num_ok, num_bad = len(ok), len(bad)
    # At most ~30,000 edges of each kind drawn (a fixed stride): the page
    # stays a few MB for 100,000 images.
    ok, bad = ok[::max(1, len(ok) // 30000)], bad[::max(1, len(bad) // 30000)]
    plot.segments(bad, "#d62728", 0.5, 0.35)
    plot.segments(ok, "#2ca02c", 0.4, 0.3)
    for i in ids:
        if i in positions:
            color = colors.get(i, "#555") if colors else "#1f77b4"
            plot.dots([positions[i][:2]], color, 3.5, "#000" if i in rings else None)
    legend = [(f"verified pairs ({num_ok})", "#2ca02c"), (f"failed pairs ({num_bad})", "#d62728")]
    if rings:
        legend.append(("ringed: overlap image", "#000"))
    plot.legend(legend)
    return plot.svg()


def similarity_curves(summary):
    svgs = []
    for c in summary.get("retrieval", {}).get("similarity_curves", []):
        scores = c["scores"]
        ranks = list(range(1, len(scores) + 1))
        plot = Plot(f"{c['image']}: kept {c['kept']} (cut {c['cut']})", ranks, scores + [0, 1],
                    width=300, height=220, xlabel="rank", ylabel="similarity")
        plot.dots(list(zip(ranks, scores)), "#1f77b4", 1.5)
        plot.line([(x, min(1.0, c["fit_a"] * x ** c["fit_b"])) for x in ranks], "#ff7f0e", 1.5)
        plot.line([(c["cut"] + 0.5, 0), (c["cut"] + 0.5, 1)], "#d62728", 1, "4 3")
        svgs.append(plot.svg())
    if not svgs:
        return "<p>No similarity curves in the summary.</p>"
    return ("<p>Ranked similarities (Eq. 4), the fitted power law y = a x<sup>b</sup> (orange, "
            "Eq. 3) and the adaptive cut (red).</p><div class=\"plots\">" + "".join(svgs) + "</div>")


def descriptor_table(summary):
    """The global descriptors and the search the retrieval chose for this
    survey's size (run_summary.cc: retrieval.descriptor_dimension, pca,
    index); nothing for a summary written before they were recorded."""
    retrieval = summary.get("retrieval", {})
    if "descriptor_dimension" not in retrieval:
        return ""
    dimension = retrieval["descriptor_dimension"]
    what = (f"PCA of the VLADs to {dimension} dimensions" if retrieval["pca"]
            else f"{dimension}-D VLADs")
    return table(["codebook words", "global descriptors", "search"],
                 [[retrieval.get("codebook_words", "-"), what, retrieval["index"]]])


def prior_gate_table(summary):
    """How the position priors chose the pairs (run_summary.cc:
    retrieval.priors): the veto's reach."""
    priors = summary.get("retrieval", {}).get("priors")
    if not priors or not priors.get("gated"):
        return ""
    return table(["priors", "veto beyond (local spacings)", "median spacing (m)"],
                 [[f"{priors['usable'] - priors['rig']} images gated",
                   f"{priors['veto_spacings']:.0f}", f"{priors['median_spacing']:.2f}"]])


def pretested(stage):
    """A stage's pretest as "passed / candidates", or "-" without one."""
    if "pretest" not in stage:
        return "-"
    return f"{stage['pretest']['passed']} / {stage['pretest']['candidates']}"


def matcher_page(database, summary):
    images, features, geometries = read_database(database)
    stages = summary.get("stages", [])
    verified = sum(1 for n in geometries.values() if n >= 15)
    feats = [features.get(i, 0) for i in sorted(images)]
    per_image = {i: 0 for i in images}
    for a, b in geometries:
        per_image[a] = per_image.get(a, 0) + 1
        per_image[b] = per_image.get(b, 0) + 1
    overview = table(["images", "features per image (mean / min / max)", "pairs", "verified (>= 15 inliers)",
                      "pairs per image", "seconds"],
                     [[len(images), f"{sum(feats) / max(1, len(feats)):.0f} / {min(feats, default=0)} / {max(feats, default=0)}",
                       len(geometries), verified, f"{2 * len(geometries) / max(1, len(images)):.1f}",
                       r3(summary.get("seconds", 0.0))]])
    t = summary.get("retrieval", {}).get("seconds", {})
    stage_rows = [[k, r3(v)] for k, v in t.items()]
    for s in stages:
        stage_rows.append([s["name"], r3(s["seconds"])])
        if "pretest" in s:
            # Part of the stage's time, block by block (on several ranks the
            # sum can exceed it).
            stage_rows.append([f"{s['name']}: of it pretest (summed over its blocks)",
                               r3(s["pretest"]["seconds"])])
    times = table(["stage", "seconds"], stage_rows)
    match_rows = [[s["name"], pretested(s), s["pairs"], s["already_matched"], s["matched_now"],
                   s["verified"]] for s in stages]
    positions = positions_of(images)
    inliers = [n for n in geometries.values() if n >= 15]
    return page("vlad_hnsw_matcher quality report", [
        ("Overview", overview + table(["matching stage", "pretest: passed / candidates", "pairs",
                                        "already matched", "matched now", "verified"], match_rows) +
                     descriptor_table(summary) +
                     prior_gate_table(summary)),
        ("Features and pairs", '<div class="plots">' +
         histogram("features per image", feats, "features") +
         histogram("matched pairs per image", [per_image[i] for i in sorted(images)], "pairs") + "</div>"),
        ("Adaptive number of pairs (paper Fig. 5)", similarity_curves(summary)),
        ("Match graph", graph_plot("match graph on the image positions" if positions else "match graph",
                                   images, geometries, positions)),
        ("Verification", histogram("verified inliers per pair", inliers, "inliers", color="#2ca02c")),
        ("Time of every stage", times),
    ])


def model_sections(model_dir, images):
    centres, points, observed = read_model(model_dir)
    by_name = {im["name"]: i for i, im in images.items()}
    errors = []
    for name in sorted(observed):
        ids = [p for p in observed[name] if p in points]
        if ids:
            errors.append(sum(points[p][3] for p in ids) / len(ids))
    tracks = [p[4] for p in points.values()]
    mean_error = sum(p[3] for p in points.values()) / max(1, len(points))
    overview = table(["registered", "of images", "points", "mean track length", "mean reprojection error (px)"],
                     [[len(centres), len(images), len(points), f"{sum(tracks) / max(1, len(tracks)):.3f}",
                       f"{mean_error:.4f}"]])
    # Top view of cameras and (a deterministic subsample of) points, in
    # metres east / north when the priors allow an alignment, else in the
    # model's own frame; the view spans the cameras and 98 % of the points.
    common, enu = prior_frame(images, centres)
    align = (similarity_align([centres[n] for n in common], [enu[n] for n in common])
             if len(common) >= 3 else None)
    to_view = align if align else (lambda p: p)
    pts = sorted(points.items())
    step = max(1, len(pts) // 20000)
    pts = [to_view(p[:3]) for _, p in pts[::step]]
    cams = [to_view(centres[n]) for n in sorted(centres)]
    def spread(values):
        v = sorted(values)
        return [v[len(v) // 100], v[-1 - len(v) // 100]] if v else []
    xs = spread([p[0] for p in pts]) + [c[0] for c in cams]
    ys = spread([p[1] for p in pts]) + [c[1] for c in cams]
    frame = "east / north (m), aligned to the priors" if align else "model frame x / y"
    plot = Plot(f"top view: cameras (red) and points; {frame}", xs, ys, width=560, height=460, equal=True)
    inside = [(p[0], p[1]) for p in pts if plot.x0 <= p[0] <= plot.x1 and plot.y0 <= p[1] <= plot.y1]
    plot.dots(inside, "#888", 0.6)
    plot.dots([(c[0], c[1]) for c in cams], "#d62728", 2.2)
    sections = [("Model", overview),
                ("Top view", plot.svg()),
                ("Reprojection error", histogram("mean error of the points each image observes (px)",
                                                 errors, "px", color="#9467bd"))]
    missing = sorted(n for n in by_name if n not in centres)
    sections.append(("Priors", prior_differences(common, enu, align, centres)))
    return sections, centres, missing


def prior_frame(images, centres):
    """(names, metres of their priors) for the registered images with priors."""
    priors = {im["name"]: im["prior"] for im in images.values() if im["prior"]}
    common = sorted(n for n in centres if n in priors)
    if len(common) < 3:
        return common, {}
    return common, priors_in_metres({n: priors[n] for n in common})


def height_color(v):
    """The colour of a vertical offset `v` in [-1, 1] of the largest: up red, down blue."""
    return f"rgb({int(128 + 127 * max(v, 0))},{int(128 - 127 * abs(v))},{int(128 + 127 * max(-v, 0))})"


def height_legend(vmax):
    """The legend entries of height_color for offsets up to `vmax` metres."""
    return [(f"up +{vmax:.3g} m", height_color(1)), (f"down -{vmax:.3g} m", height_color(-1))]


def prior_differences(common, enu, align, centres):
    """The camera centres `align`ed to the priors `enu` of the `common`
    images, minus those priors; `align` is None without enough priors."""
    if align is None:
        return "<p>No position priors to compare with.</p>"
    diffs = {n: [a - b for a, b in zip(align(centres[n]), enu[n])] for n in common}
    norms = [math.sqrt(sum(v * v for v in diffs[n])) for n in common]
    rms = math.sqrt(sum(v * v for v in norms) / len(norms))
    plot = Plot("camera centre minus prior after a similarity alignment (colour: vertical)",
                [enu[n][0] for n in common], [enu[n][1] for n in common], width=560, height=460, equal=True)
    vmax = max(abs(diffs[n][2]) for n in common) or 1.0
    for n in common:
        color = height_color(diffs[n][2] / vmax)
        plot.dots([enu[n][:2]], color, 3.5)
    plot.legend(height_legend(vmax))
    return (f"<p>{len(common)} images with priors; RMS difference {rms:.3f} m, largest {max(norms):.3f} m "
            f"(a dome shows as a vertical pattern from the centre out).</p><div class=\"plots\">" + plot.svg() +
            histogram("|centre - prior| (m)", norms, "m", color="#8c564b") + "</div>")


def georeference_section(summary, centres):
    """The first model's camera centres against their GPS priors with no
    alignment (summary.json: georeference, models[0].priors), or None when
    the run did not georeference."""
    geo = summary.get("georeference")
    if not geo:
        return None
    models = summary.get("models", [])
    fit = models[0].get("priors") if models else None
    if not geo.get("georeferenced") or not fit:
        return f"<p>Not georeferenced: {html.escape(geo.get('decision', ''))}.</p>"
    frame = geo.get("frame", {})
    head = (f"<p>Model 0 is in east-north-up metres about latitude {frame.get('origin_latitude', 0):.7f}, "
            f"longitude {frame.get('origin_longitude', 0):.7f}, height {frame.get('origin_height', 0):.2f} m "
            f"(georeference.txt). {html.escape(geo.get('decision', ''))}.</p>")
    rows = [[fit["registered"], fit["with_prior"], fit["rejected"], f"{100 * fit['rejected_share']:.1f} %",
             f"{fit['rms_horizontal']:.3f}", f"{fit['rms_height']:.3f}"]]
    head += table(["registered", "with a prior", "rejected", "share rejected",
                   "RMS east-north (m)", "RMS height (m)"], rows)
    residuals = [r for r in fit.get("residuals", []) if r["image"] in centres]
    if not residuals:
        return head
    kept = [r for r in residuals if not r["rejected"]]
    far = [r for r in residuals if r["rejected"]]
    plot = Plot("camera centre minus its prior, no alignment (colour: height; red ring: rejected)",
                [centres[r["image"]][0] for r in residuals], [centres[r["image"]][1] for r in residuals],
                width=560, height=460, equal=True)
    vmax = max((abs(r["up"]) for r in kept), default=0) or 1.0
    for r in kept:
        color = height_color(r["up"] / vmax)
        plot.dots([centres[r["image"]][:2]], color, 3.5)
    for r in far:
        plot.dots([centres[r["image"]][:2]], "none", 5, stroke="#d62728")
    plot.legend([*height_legend(vmax),
                 ("rejected prior", "#d62728")])
    norms = [math.sqrt(r["east"] ** 2 + r["north"] ** 2 + r["up"] ** 2) for r in kept]
    body = head + "<div class=\"plots\">" + plot.svg() + histogram(
        "|centre - prior| of the accepted priors (m)", norms, "m", color="#8c564b") + "</div>"
    if far:
        body += table(["rejected prior", "east (m)", "north (m)", "up (m)"],
                      [[r["image"], f"{r['east']:.2f}", f"{r['north']:.2f}", f"{r['up']:.2f}"] for r in far])
    return body


def mapper_page(database, model_root, summary):
    images, _, geometries = read_database(database)
    model_dir = largest_model(model_root)
    sections = []
    clusters = summary.get("clusters", [])
    by_name = {im["name"]: i for i, im in images.items()}
    colors, rings = {}, set()
    for c in clusters:
        for name in c.get("core_images", []):
            if name in by_name:
                colors[by_name[name]] = PALETTE[c["index"] % len(PALETTE)]
        for name in c.get("overlap_images", []):
            if name in by_name:
                rings.add(by_name[name])
    rows = [[c["index"] + 1, c["images"], len(c.get("overlap_images", [])), c["registered"], c["points"],
             c["models"], f"{c.get('mean_reprojection_error', 0):.4f}", r3(c["seconds"]),
             "yes" if c.get("reused") else ""] for c in clusters]
    sections.append(("Clusters", table(["cluster", "images", "overlap", "registered", "points", "models",
                                        "error (px)", "seconds", "reused"], rows)))
    centres = {}
    if model_dir:
        model, centres, missing = model_sections(model_dir, images)
    positions = positions_of(images)
    if positions is None and centres:
        positions = {by_name[n]: c for n, c in centres.items() if n in by_name}
    sections.append(("View graph and partition",
                     graph_plot("view graph coloured by cluster", images, geometries, positions, colors, rings)))
    merges = [[m["model_a"], m["model_b"], m["common_points"], m["inliers"],
               f"{m['inliers'] / m['common_points']:.3f}" if m["common_points"] else "-",
               ("yes, in the priors' frame" if m.get("by_priors") else "yes") if m["success"] else "no",
               " / ".join(str(m.get(k, "-")) for k in ("points_kept", "points_fused",
                                                      "points_dropped_conflicting")) if m["success"] else "",
               m.get("reason", "")] for m in summary.get("merges", [])]
    sections.append(("Merges", table(["model a", "model b", "common points", "Sim3 inliers", "inlier ratio",
                                      "merged", "points of b kept / fused / dropped", "note"], merges)
                     if merges else "<p>No merges (one cluster).</p>"))
    refine = []
    for k, m in enumerate(summary.get("models", [])):
        r = m.get("final_refinement")
        if r:
            schedule = {"colmap": "COLMAP's (all points, squared)"}.get(r.get("schedule"), "tie points")
            refine.append([k, schedule, r["tie_adjustment"], r.get("all_points_adjustment", "not run"),
                           r["points_before"], r["tie_points"], r["points_after"],
                           f"{r['reprojection_error_before']:.4f}", f"{r['reprojection_error_after']:.4f}",
                           f"{r.get('camera_shift_rms', 0):.4g} / {r.get('camera_shift_max', 0):.4g}",
                           r3(r["seconds"])])
    sections.append(("Final refinement", table(["model", "schedule", "tie-point BA", "all-points BA",
                                                "points before", "tie points",
                                                "points after", "error before (px)", "error after (px)",
                                                "camera centres moved, RMS / max (model units)", "seconds"],
                                               refine) if refine else "<p>Not run.</p>"))
    geo = georeference_section(summary, centres)
    if geo is not None:
        sections.append(("Georeference", geo))
    if model_dir:
        sections += model
        in_cluster = set()
        for c in clusters:
            in_cluster.update(c.get("core_images", []))
        reasons = [[n, "in no cluster: no verified pair in the view graph" if n not in in_cluster
                    else "in a cluster, not in the final model (cluster failed or merge refused)"]
                   for n in missing]
        sections.append(("Images not registered", table(["image", "why"], reasons) if reasons
                         else "<p>Every image is registered.</p>"))
    s = summary.get("seconds", {})
    sections.append(("Time of every stage", table(["stage", "seconds"], [[k, r3(v)] for k, v in s.items()])))
    return page("parallel_mapper quality report", sections)


def model_page(database, model_dir):
    images, _, _ = read_database(database)
    sections, _, missing = model_sections(model_dir, images)
    sections.append(("Images not registered", table(["image"], [[n] for n in missing]) if missing
                     else "<p>Every image is registered.</p>"))
    return page(f"model quality report: {model_dir}", sections)


def write_atomically(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def main(argv):
    if len(argv) == 4 and argv[0] == "matcher":
        text = matcher_page(argv[1], json.load(open(argv[2])))
    elif len(argv) == 5 and argv[0] == "mapper":
        text = mapper_page(argv[1], argv[2], json.load(open(argv[3])))
    elif len(argv) == 4 and argv[0] == "model":
        text = model_page(argv[1], argv[2])
    else:
        print(__doc__, file=sys.stderr)
        return 2
    write_atomically(argv[-1], text)
    print(f"Report: written to {argv[-1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
