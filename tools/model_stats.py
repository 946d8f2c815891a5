#!/usr/bin/env python3
"""Model figures for the mapping benchmark (standard library only).

  model_stats.py analyzer LOG           "registered points track_length error"
                                        from `colmap model_analyzer` output
  model_stats.py centers IMAGES_TXT     "name X Y Z" camera centres of a text
                                        model (the ref_images_path format of
                                        `colmap model_aligner`)
  model_stats.py rms ALIGNED_TXT TRUTH_TXT
                                        RMS camera-centre error of the images
                                        in both, and their count
  model_stats.py rings ALIGNED_TXT TRUTH_TXT [N]
                                        the error's shape: RMS per axis, then
                                        the mean height error in N rings
                                        (default 5) of equal width around the
                                        true block's centre (a bowl or dome
                                        shows as a trend from ring to ring)
"""
import math
import re
import sys

from gcp_check import quat_to_rot  # the tools' one rotation


def centers(images_txt):
    result = {}
    with open(images_txt) as f:
        lines = [l for l in f if not l.startswith("#")]
    for line in lines[::2]:
        p = line.split()
        if len(p) < 10:
            continue
        qw, qx, qy, qz, tx, ty, tz = map(float, p[1:8])
        r = quat_to_rot(qw, qx, qy, qz)
        t = (tx, ty, tz)
        # C = -R^T t
        result[p[9]] = tuple(-sum(r[i][j] * t[i] for i in range(3)) for j in range(3))
    return result


def analyzer(log):
    text = open(log).read()
    def grab(label):
        m = re.search(label + r":\s*([0-9.]+)", text)
        return m.group(1) if m else "-"
    return " ".join(grab(l) for l in ("Registered images", "Points",
                                      "Mean track length", "Mean reprojection error"))


def ring_profile(aligned, truth, n):
    """(RMS error per axis, [(inner radius, outer radius, mean height error,
    images)] for n rings of equal width around the true centroid in XY) over
    the images in both; None when there are none."""
    common = [k for k in aligned if k in truth]
    if not common or n < 1:
        return None
    d = {k: [aligned[k][i] - truth[k][i] for i in range(3)] for k in common}
    axes = [math.sqrt(sum(d[k][i] ** 2 for k in common) / len(common)) for i in range(3)]
    cx = sum(truth[k][0] for k in common) / len(common)
    cy = sum(truth[k][1] for k in common) / len(common)
    radius = {k: math.hypot(truth[k][0] - cx, truth[k][1] - cy) for k in common}
    width = (max(radius.values()) or 1.0) / n
    members = [[] for _ in range(n)]
    for k in common:
        members[min(int(radius[k] / width), n - 1)].append(k)
    profile = [(r * width, (r + 1) * width, sum(d[k][2] for k in m) / len(m), len(m))
               for r, m in enumerate(members) if m]
    return axes, profile


def main(argv):
    if len(argv) == 2 and argv[0] == "analyzer":
        print(analyzer(argv[1]))
    elif len(argv) == 2 and argv[0] == "centers":
        for name, c in sorted(centers(argv[1]).items()):
            print(name, *c)
    elif len(argv) == 3 and argv[0] == "rms":
        a, t = centers(argv[1]), centers(argv[2])
        common = [n for n in a if n in t]
        if not common:
            print("- 0")
            return 0
        sq = sum(sum((a[n][i] - t[n][i]) ** 2 for i in range(3)) for n in common)
        print(f"{math.sqrt(sq / len(common)):.4f} {len(common)}")
    elif len(argv) in (3, 4) and argv[0] == "rings":
        result = ring_profile(centers(argv[1]), centers(argv[2]),
                              int(argv[3]) if len(argv) == 4 else 5)
        if result is None:
            print("- 0")
            return 0
        axes, profile = result
        print("rms x y z: " + " ".join(f"{a:.4f}" for a in axes))
        for i, (inner, outer, dz, count) in enumerate(profile):
            print(f"ring {i + 1} ({inner:.0f}-{outer:.0f} m): mean dz {dz:+.4f} m over {count} images")
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
