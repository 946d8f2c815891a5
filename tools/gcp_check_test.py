#!/usr/bin/env python3
"""Tests of gcp_check.py on a hand-made model: known cameras, ground points
projected through a distorted camera, and a GCP list in a frame that is a
known similarity of the model's."""
import cmath
import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gcp_check  # noqa: E402

FOCAL, CX, CY, K1 = 1000.0, 500.0, 400.0, -0.05
# The GCP frame: planar scale, rotation about the vertical and shift of the
# model's frame, then a tilt of the whole model (which levelling undoes).
SCALE, ANGLE, SHIFT = 2.5, 0.7, complex(235000.0, 3811000.0)


def project(r, c, x):
    """World point -> pixel of a SIMPLE_RADIAL camera (R world-to-camera)."""
    p = [sum(r[i][j] * (x[j] - c[j]) for j in range(3)) for i in range(3)]
    u, v = p[0] / p[2], p[1] / p[2]
    radial = 1 + K1 * (u * u + v * v)
    return FOCAL * radial * u + CX, FOCAL * radial * v + CY


def rot_x(a):
    return [[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def rot_to_quat(r):
    """Rotation matrix -> (w, x, y, z), by its largest component."""
    t = r[0][0] + r[1][1] + r[2][2]
    if t > 0:
        w = math.sqrt(1 + t) / 2
        return (w, (r[2][1] - r[1][2]) / (4 * w), (r[0][2] - r[2][0]) / (4 * w),
                (r[1][0] - r[0][1]) / (4 * w))
    i = max(range(3), key=lambda k: r[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1 + r[i][i] - r[j][j] - r[k][k]) * 2
    q = [0.0] * 4
    q[0] = (r[k][j] - r[j][k]) / s
    q[1 + i] = s / 4
    q[1 + j] = (r[j][i] + r[i][j]) / s
    q[1 + k] = (r[k][i] + r[i][k]) / s
    return tuple(q)


class GcpCheckTest(unittest.TestCase):
    def write_model(self, folder, tilt, noise_gcp=None, pitch=0.0):
        # Nadir cameras (looking down -z: camera z axis = world -z) at
        # height 10 over a 3 x 3 grid, the whole scene tilted by `tilt`.
        tilt_r = rot_x(tilt)
        nadir = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]  # world-to-camera
        # Cameras pitched by `pitch` about x: their mean viewing direction
        # is then not the vertical, and levelling by it is off.
        nadir = matmul(nadir, [list(row) for row in zip(*rot_x(pitch))])
        cams = []
        for i in range(3):
            for j in range(3):
                c = [4.0 * i, 4.0 * j, 10.0]
                cams.append(("img%d.jpg" % (3 * i + j), nadir, c))
        ground = [(1.0, 1.5, 0.3), (6.5, 2.0, -0.2), (3.0, 7.0, 0.1),
                  (7.5, 7.5, 0.4), (4.0, 4.0, 0.0), (2.0, 4.5, -0.6),
                  (5.5, 6.0, 0.8), (7.0, 4.0, -0.4)]
        tilted = lambda x: [sum(tilt_r[i][k] * x[k] for k in range(3)) for i in range(3)]
        with open(folder + "/cameras.txt", "w") as f:
            f.write("1 SIMPLE_RADIAL 1000 800 %g %g %g %g\n" % (FOCAL, CX, CY, K1))
        with open(folder + "/images.txt", "w") as f:
            for k, (name, r, c) in enumerate(cams):
                rw = matmul(r, [list(row) for row in zip(*tilt_r)])  # R tilt^T
                cw = tilted(c)
                q = rot_to_quat(rw)
                t = [-sum(rw[i][j] * cw[j] for j in range(3)) for i in range(3)]
                f.write("%d %r %r %r %r %r %r %r 1 %s\n\n" % ((k + 1,) + q + tuple(t) + (name,)))
        with open(folder + "/gcp_list.txt", "w") as f:
            f.write("+proj=utm +zone=11 +ellps=WGS84 +datum=WGS84 +units=m +no_defs\n")
            for g, x in enumerate(ground):
                q = SCALE * cmath.exp(1j * ANGLE) * complex(x[0], x[1]) + SHIFT
                if g == noise_gcp:
                    q += complex(0.5, 0.0)  # a GCP surveyed 0.5 m off
                for name, r, c in cams[:6]:
                    rw = matmul(r, [list(row) for row in zip(*tilt_r)])
                    u, v = project(rw, tilted(c), tilted(x))
                    f.write("%.6f\t%.6f\t0.0\t%.6f\t%.6f\t%s\tgcp%d\n"
                            % (q.real, q.imag, u, v, name, g))

    def test_recovers_the_scale_and_fits_exact_points(self):
        with tempfile.TemporaryDirectory() as d:
            self.write_model(d, tilt=0.3)
            result = gcp_check.check(d, d + "/gcp_list.txt")
        self.assertEqual(len(result["per_gcp"]), 8)
        self.assertAlmostEqual(result["scale"], SCALE, places=4)
        self.assertLess(result["fit_rms"], 1e-4)
        self.assertLess(result["loo_rms"], 1e-4)

    def test_the_tilt_is_fit_where_the_gcps_differ_in_height(self):
        with tempfile.TemporaryDirectory() as d:
            self.write_model(d, tilt=0.0, pitch=0.15)
            result = gcp_check.check(d, d + "/gcp_list.txt")
        self.assertLess(result["fit_rms"], 1e-3)
        self.assertAlmostEqual(result["scale"], SCALE, places=3)

    def test_a_wrong_gcp_shows_in_the_residuals(self):
        with tempfile.TemporaryDirectory() as d:
            self.write_model(d, tilt=0.0, noise_gcp=3)
            result = gcp_check.check(d, d + "/gcp_list.txt")
        self.assertGreater(result["fit_rms"], 0.1)
        worst = max(result["per_gcp"], key=lambda g: g[2])
        self.assertEqual(worst[0], "gcp3")  # left out, it is predicted worst
        self.assertGreater(result["loo_rms"], result["fit_rms"])

    def test_a_gcp_whose_rays_do_not_meet_is_rejected(self):
        with tempfile.TemporaryDirectory() as d:
            self.write_model(d, tilt=0.0)
            with open(d + "/gcp_list.txt") as f:
                lines = f.readlines()
            # gcp2's first observation moved by 40 px
            for i, l in enumerate(lines):
                if l.rstrip().endswith("gcp2"):
                    p = l.split("\t")
                    p[3] = "%.6f" % (float(p[3]) + 40)
                    lines[i] = "\t".join(p)
                    break
            with open(d + "/gcp_list.txt", "w") as f:
                f.writelines(lines)
            result = gcp_check.check(d, d + "/gcp_list.txt")
        self.assertEqual(result["rejected"], ["gcp2"])
        self.assertEqual(len(result["per_gcp"]), 7)
        self.assertLess(result["fit_rms"], 1e-4)

    def test_too_few_gcps_give_no_result(self):
        with tempfile.TemporaryDirectory() as d:
            self.write_model(d, tilt=0.0)
            with open(d + "/gcp_list.txt") as f:
                lines = f.readlines()
            with open(d + "/gcp_list.txt", "w") as f:
                f.writelines(l for l in lines if "gcp0" in l or "gcp1" in l or "+proj" in l)
            self.assertIsNone(gcp_check.check(d, d + "/gcp_list.txt"))


if __name__ == "__main__":
    unittest.main()
