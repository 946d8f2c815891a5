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
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
