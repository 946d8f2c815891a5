#!/usr/bin/env python3
"""Ground control points against a COLMAP text model (standard library only).

  gcp_check.py MODEL_TXT_DIR GCP_LIST [-v]

GCP_LIST is OpenDroneMap's format: a projection line, then
"easting northing height pixel_x pixel_y image_name gcp_name" per
observation. Each GCP seen in at least two registered images is triangulated
from the model's cameras (the point nearest to all its rays, after undoing
the lens distortion). The model is levelled by its cameras' mean viewing
direction (nadir surveys look down), and a planar similarity (scale,
rotation about the vertical, shift) maps the levelled points to the GCPs'
easting / northing: planar only, because GCP lists often carry no heights
(copr's are all 0). Prints

  "fit_rms_m loo_rms_m max_m num_gcps metres_per_unit num_rejected"

the RMS planar residual of the fit, the leave-one-out RMS (each GCP
predicted by the fit to the others: an accuracy, not a fit), the largest
residual, the GCPs used, and the scale, so that distances in model units
(between two models of the same images, say) can be read in metres; last,
the GCPs rejected because their rays do not meet (MAX_RAY_ERROR_PX).
With -v, one line per GCP follows. "- - - 0 - 0" if fewer than 3 GCPs are
triangulated.
"""
import math
import sys


def quat_to_rot(w, x, y, z):
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def data_lines(path):
    with open(path) as f:
        return [l.rstrip("\n") for l in f if l.strip() and not l.startswith("#")]


def read_cameras(path):
    """camera_id -> (model, params, (width, height))."""
    cameras = {}
    for line in data_lines(path):
        p = line.split()
        cameras[int(p[0])] = (p[1], [float(v) for v in p[4:]], (int(p[2]), int(p[3])))
    return cameras


def read_images(path):
    """name -> (rotation world-to-camera, centre, camera_id)."""
    images = {}
    # Image lines have 10 fields; POINTS2D lines 3 per point, and they are
    # blank (so not listed by data_lines) for an image without points.
    for line in data_lines(path):
        p = line.split()
        if len(p) != 10:
            continue
        qw, qx, qy, qz, tx, ty, tz = map(float, p[1:8])
        r = quat_to_rot(qw, qx, qy, qz)
        t = (tx, ty, tz)
        c = tuple(-sum(r[i][j] * t[i] for i in range(3)) for j in range(3))
        images[p[9]] = (r, c, int(p[8]))
    return images


def normalized(model, params, u, v):
    """Pixel -> undistorted normalized image coordinates (x, y)."""
    if model in ("SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL"):
        fx = fy = params[0]
        cx, cy = params[1], params[2]
        k = params[3:]
    elif model in ("PINHOLE", "OPENCV"):
        fx, fy, cx, cy = params[:4]
        k = params[4:]
    else:
        raise ValueError("camera model %s is not supported" % model)
    xd, yd = (u - cx) / fx, (v - cy) / fy
    x, y = xd, yd
    for _ in range(100):  # fixed point of the distortion model
        r2 = x * x + y * y
        if model == "SIMPLE_RADIAL":
            radial, dx, dy = 1 + k[0] * r2, 0.0, 0.0
        elif model == "RADIAL":
            radial, dx, dy = 1 + k[0] * r2 + k[1] * r2 * r2, 0.0, 0.0
        elif model == "OPENCV":
            k1, k2, p1, p2 = k
            radial = 1 + k1 * r2 + k2 * r2 * r2
            dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
            dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        else:
            return x, y
        x, y = (xd - dx) / radial, (yd - dy) / radial
    return x, y


def solve3(a, b):
    """a x = b for a 3x3 matrix (Cramer's rule); None if singular."""
    def det(m):
        return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    d = det(a)
    if abs(d) < 1e-12:
        return None
    x = []
    for col in range(3):
        m = [row[:] for row in a]
        for i in range(3):
            m[i][col] = b[i]
        x.append(det(m) / d)
    return x


def triangulate(rays):
    """The point nearest (least squares) to rays (centre, unit direction)."""
    a = [[0.0] * 3 for _ in range(3)]
    b = [0.0] * 3
    for c, d in rays:
        for i in range(3):
            for j in range(3):
                m = (1.0 if i == j else 0.0) - d[i] * d[j]
                a[i][j] += m
                b[i] += m * c[j]
    return solve3(a, b)


# A GCP whose rays pass farther than this from its triangulated point (in
# pixels of the observing camera), or meet behind a camera, is rejected: its
# observations disagree (copr's gcp04: 200-530 px).
MAX_RAY_ERROR_PX = 5.0


def ray_error_px(point, rays):
    """Largest distance of `point` from its rays (centre, unit direction,
    focal length), as an angle in pixels; infinite behind a camera."""
    worst = 0.0
    for c, d, focal in rays:
        w = [point[j] - c[j] for j in range(3)]
        depth = sum(w[j] * d[j] for j in range(3))
        if depth <= 0:
            return math.inf
        off = math.sqrt(sum((w[j] - depth * d[j]) ** 2 for j in range(3)))
        worst = max(worst, focal * off / depth)
    return worst


def level(images):
    """Rotation taking the cameras' mean viewing direction to -z."""
    down = [0.0, 0.0, 0.0]
    for r, _, _ in images.values():
        for j in range(3):
            down[j] += r[2][j]  # the optical axis in the world: R^T (0, 0, 1)
    n = math.sqrt(sum(v * v for v in down))
    up = [-v / n for v in down]
    # Rodrigues: rotate `up` onto (0, 0, 1).
    axis = [up[1], -up[0], 0.0]  # up x z
    s = math.sqrt(axis[0] ** 2 + axis[1] ** 2)
    cos = up[2]
    if s < 1e-12:
        return [[1, 0, 0], [0, 1, 0], [0, 0, 1]] if cos > 0 else \
               [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
    kx, ky, kz = (v / s for v in axis)
    k = [[0, -kz, ky], [kz, 0, -kx], [-ky, kx, 0]]
    k2 = [[sum(k[i][m] * k[m][j] for m in range(3)) for j in range(3)]
          for i in range(3)]
    return [[(1 if i == j else 0) + s * k[i][j] + (1 - cos) * k2[i][j]
             for j in range(3)] for i in range(3)]


def fit_similarity(pairs):
    """Planar similarity q = a p + b (complex numbers), least squares."""
    n = len(pairs)
    pm = sum(p for p, _ in pairs) / n
    qm = sum(q for _, q in pairs) / n
    den = sum(abs(p - pm) ** 2 for p, _ in pairs)
    a = sum((q - qm) * (p - pm).conjugate() for p, q in pairs) / den
    return a, qm - a * pm


def tilted(points, wx, wy):
    """Points (levelled, 3D) turned by small angles about x and y, as complex
    planar coordinates."""
    cx, sx, cy, sy = math.cos(wx), math.sin(wx), math.cos(wy), math.sin(wy)
    out = []
    for x, y, z in points:
        y, z = cx * y - sx * z, sx * y + cx * z  # about x
        x = cy * x + sy * z  # about y (the new z is not needed)
        out.append(complex(x, y))
    return out


def fit_planar(points, targets):
    """The tilt (about x, y) and planar similarity that map the levelled 3D
    points' (x, y) best to the GCPs' (easting, northing): the heights are
    free, so only where the GCPs differ in height does the tilt show;
    Levenberg-Marquardt on the tilt, the similarity solved in closed form.
    Returns a function from a levelled 3D point to its fitted (complex)
    easting / northing, and the scale."""
    def residuals(w):
        planar = tilted(points, *w)
        a, b = fit_similarity(list(zip(planar, targets)))
        r = []
        for p, q in zip(planar, targets):
            e = a * p + b - q
            r += [e.real, e.imag]
        return r, a, b

    w, damping = [0.0, 0.0], 1e-3
    r, a, b = residuals(w)
    cost = sum(v * v for v in r)
    for _ in range(50):
        step = 1e-6
        cols = []
        for k in range(2):
            wk = list(w)
            wk[k] += step
            cols.append([(v - u) / step for v, u in zip(residuals(wk)[0], r)])
        jtj = [[sum(cols[i][m] * cols[j][m] for m in range(len(r))) for j in range(2)]
               for i in range(2)]
        jtr = [sum(cols[i][m] * r[m] for m in range(len(r))) for i in range(2)]
        improved = False
        while damping < 1e12:
            m00 = jtj[0][0] * (1 + damping) + 1e-12
            m11 = jtj[1][1] * (1 + damping) + 1e-12
            det = m00 * m11 - jtj[0][1] * jtj[1][0]
            trial = [w[0] - (m11 * jtr[0] - jtj[0][1] * jtr[1]) / det,
                     w[1] - (m00 * jtr[1] - jtj[1][0] * jtr[0]) / det]
            tr, ta, tb = residuals(trial)
            tcost = sum(v * v for v in tr)
            if tcost < cost:
                improved = cost - tcost > 1e-12 * (1 + cost)
                w, r, a, b, cost, damping = trial, tr, ta, tb, tcost, damping / 10
                break
            damping *= 10
        if not improved:
            break
    return (lambda p: a * tilted([p], *w)[0] + b), abs(a)


def check(model_dir, gcp_list):
    cameras = read_cameras(model_dir + "/cameras.txt")
    images = read_images(model_dir + "/images.txt")
    observations = {}  # name -> (easting, northing, [rays])
    for line in data_lines(gcp_list)[1:]:
        p = line.split()
        if len(p) < 7 or p[5] not in images:
            continue
        r, c, camera_id = images[p[5]]
        model, params, _ = cameras[camera_id]
        x, y = normalized(model, params, float(p[3]), float(p[4]))
        d = [r[0][j] * x + r[1][j] * y + r[2][j] for j in range(3)]  # R^T (x, y, 1)
        norm = math.sqrt(sum(v * v for v in d))
        entry = observations.setdefault(p[6], (float(p[0]), float(p[1]), []))
        entry[2].append((c, [v / norm for v in d], params[0]))
    rot = level(images)
    points, targets, names, rejected = [], [], [], []
    for name, (east, north, rays) in sorted(observations.items()):
        if len(rays) < 2:
            continue
        point = triangulate([(c, d) for c, d, _ in rays])
        if point is None or ray_error_px(point, rays) > MAX_RAY_ERROR_PX:
            rejected.append(name)
            continue
        points.append(tuple(sum(rot[i][j] * point[j] for j in range(3))
                            for i in range(3)))
        targets.append(complex(east, north))
        names.append(name)
    if len(points) < 3:
        return None
    mapping, scale = fit_planar(points, targets)
    residuals = [abs(mapping(p) - q) for p, q in zip(points, targets)]
    loo = []
    for i in range(len(points)):
        mapping_i, _ = fit_planar(points[:i] + points[i + 1:],
                                  targets[:i] + targets[i + 1:])
        loo.append(abs(mapping_i(points[i]) - targets[i]))
    rms = lambda v: math.sqrt(sum(e * e for e in v) / len(v))
    return {"fit_rms": rms(residuals), "loo_rms": rms(loo),
            "max": max(residuals), "scale": scale, "rejected": rejected,
            "per_gcp": list(zip(names, residuals, loo))}


def main(argv):
    verbose = "-v" in argv
    args = [a for a in argv if a != "-v"]
    if len(args) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    result = check(args[0], args[1])
    if result is None:
        print("- - - 0 - 0")
        return 0
    print("%.4f %.4f %.4f %d %.6f %d" % (result["fit_rms"], result["loo_rms"],
                                         result["max"], len(result["per_gcp"]),
                                         result["scale"], len(result["rejected"])))
    if verbose:
        for name, fit, loo in result["per_gcp"]:
            print("%s %.4f %.4f" % (name, fit, loo))
        for name in result["rejected"]:
            print("%s rejected: its rays do not meet" % name)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
