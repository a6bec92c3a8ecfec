#!/usr/bin/env python3
"""Independent camera clips for the tracker (issue 16): a lab's overhead camera, written from
public definitions only, sharing no code and no constants with perception/.

  clip_render.py --scene a|b|c --out DIR [--frames N] [--seed S] [--dictionary DICT_4X4_1000]

writes into DIR
  frames/f_00000.png ...   the clip, 8-bit grey PNGs (the tracker's image-sequence source)
  boards/board_00.png ...  chessboard views (9x6 inner corners, 60 mm squares), one bad view
  floor.png                the empty arena with four reference markers on the floor
  truth.csv                ground truth per frame per entity, in the tracker's pose CSV
  scene.txt                what was rendered (camera, optics, bad view, contact pairs)

Models (each written here from its public definition):
  * camera: pinhole (Hartley & Zisserman), world -> camera X_c = R X_w + t; its own pose,
    2.5 m above the floor, tilted a few degrees, principal point off centre;
  * lens: Brown-Conrady radial + tangential distortion (k1 k2 p1 p2 k3, the textbook formula)
    as a FORWARD model: the scene is rendered undistorted (ideal pinhole image, supersampled),
    then resampled into the sensor through a map computed here by inverting the distortion
    (Newton iteration) for every sensor sample;
  * vignetting: the cos^n law of off-axis illumination (cos^4 for a thin lens; n chosen so the
    image corner loses the scene's fraction);
  * motion blur: every moving body rendered at several instants over the exposure and averaged
    (blur along each body's own velocity and rotation), the defocus a Gaussian PSF;
  * sensor: additive Gaussian noise, seeded (numpy PCG64), 8-bit quantisation.

Scene (arena 2200 x 1800 mm, world frame: x along the 2.2 m side, y up as seen from above,
origin at the lower-left corner, z up): 10 e-puck-like robots (70 mm discs, 50 mm high) each
carrying a square plate with its ArUco marker (cv2.aruco's dictionary) on top at the marker
height, the marker printed to the plate's edge; three pairs drive into contact and park with
their plates touching, so the black borders of two 70 mm markers touch (no white between);
(50 mm markers: the plate is the robot's 70 mm top, the markers 20 mm apart at least);
one robot herds the beetle from behind, touching its tail; the beetle a dark ellipse with a
head, six legs and two mandibles, walking. Floor reference markers ids 30..33 at the corners,
100 mm inside the walls, on the floor (z = 0).

Ground truth (pose CSV of perception/README.md, `frame,entity_id,kind,x_mm,y_mm,theta_rad,
quality,state`, state TRUTH): robots: entity id = marker id, x, y = the marker's centre (the
robot's axis; the marker is centred on the robot), theta = the robot's forward direction, the
way the marker is mounted: the printed marker's TOP edge faces forward. The tracker documents
its robot heading as the direction of the marker's top edge, i.e. from the marker's centre
towards its top edge, counter-clockwise from +x, in [0, 2 pi); this file converts explicitly
(wrap_two_pi). Beetle: entity 0 (the tracker's default beetle id, the wire's INSECT_ENTITY_ID
since wire schema 8; 100 before), x, y = the centroid of its
drawn silhouette (body, head, legs, mandibles) on the floor, theta = towards its head, in
[0, 2 pi). Times: frame k is at k / fps; the exposure is centred on it.
"""

import argparse
import math
import os
import sys

try:
    import numpy as np
    import cv2
except ImportError as e:  # the caller (a ctest script) reports this as a skip
    print(f"clip_render.py: needs numpy and OpenCV's Python bindings (Debian: python3-opencv): {e}",
          file=sys.stderr)
    sys.exit(77)

ARENA_W, ARENA_H = 2200.0, 1800.0
FPS = 50.0
WIDTH, HEIGHT = 1024, 768
SUPERSAMPLE = 2

ROBOT_RADIUS = 35.0       # e-puck: 70 mm diameter
MARKER_HEIGHT = 50.0      # top of the robot = the marker plane (the config's default)
PLATE_MARGIN = 0.0        # white of a robot's plate around its marker: none (printed to the edge)
FLOOR_MARKERS = [(30, 100.0, 100.0), (31, 2100.0, 100.0), (32, 2100.0, 1700.0),
                 (33, 100.0, 1700.0)]
FLOOR_MARKER_MM = 80.0
BEETLE_ID = 0
BOARD_COLS, BOARD_ROWS, BOARD_SQUARE = 9, 6, 60.0  # inner corners, square mm

FLOOR_GREY = 178.0
ROBOT_SIDE_GREY = 150.0   # the e-puck's body seen from the side (light plastic)
PLATE_GREY = 238.0
INK_GREY = 22.0
BEETLE_GREY = 30.0

# Issue 16's three scenes; what its table leaves open is filled with a plain lab camera.
SCENES = {
    "a": dict(marker_mm=70.0, k1=-0.05, k2=0.0, vignetting=0.30, blur_sigma=1.0, noise=4.0,
              exposure_s=0.0),
    "b": dict(marker_mm=50.0, k1=-0.05, k2=0.0, vignetting=0.20, blur_sigma=0.6, noise=6.0,
              exposure_s=0.008),
    "c": dict(marker_mm=70.0, k1=-0.15, k2=0.0, vignetting=0.45, blur_sigma=0.6, noise=4.0,
              exposure_s=0.0),
}


def wrap_two_pi(a):
    a = math.fmod(a, 2.0 * math.pi)
    return a + 2.0 * math.pi if a < 0 else a


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=np.float64)


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=np.float64)


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=np.float64)


class Camera:
    """Pinhole + Brown-Conrady. Pixel coordinates: the centre of pixel (i, j) is (i, j)."""

    def __init__(self, k1, k2=0.0, p1=0.0, p2=0.0, k3=0.0):
        self.fx, self.fy = 1010.0, 1012.0
        self.cx, self.cy = 517.3, 379.1
        self.dist = np.array([k1, k2, p1, p2, k3], dtype=np.float64)
        # Looking down: camera x = world x, camera y = -world y, camera z = -world z (a proper
        # rotation), then tilted 2.5 deg about the camera's x, 1.5 about y, rolled 1 about z.
        base = np.diag([1.0, -1.0, -1.0])
        self.R = rot_z(math.radians(1.0)) @ rot_y(math.radians(1.5)) @ rot_x(
            math.radians(2.5)) @ base
        # Its centre 2.5 m above the floor, the optical axis through a point near the arena's
        # centre (the lab aimed it by eye).
        axis = self.R.T @ np.array([0.0, 0.0, 1.0])
        aim = np.array([1088.0, 912.0, 0.0])
        centre = aim - axis * (2500.0 / -axis[2])
        self.t = -self.R @ centre
        self.K = np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    def to_camera(self, pw):
        return pw @ self.R.T + self.t

    def distort_normalised(self, x, y):
        k1, k2, p1, p2, k3 = self.dist
        r2 = x * x + y * y
        radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return xd, yd

    def undistort_normalised(self, xd, yd, iterations=8):
        """Inverse of distort_normalised by Newton's method on the 2x2 Jacobian (converged to
        1e-13 after 5 steps at k1 -0.15 over the sensor)."""
        k1, k2, p1, p2, k3 = self.dist
        x, y = xd.copy(), yd.copy()
        for _ in range(iterations):
            r2 = x * x + y * y
            radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
            dradial = k1 + 2 * k2 * r2 + 3 * k3 * r2 * r2  # d radial / d r2
            fx_ = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) - xd
            fy_ = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y - yd
            a = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x
            b = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y
            c = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y
            d = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x
            det = a * d - b * c
            x = x - (d * fx_ - b * fy_) / det
            y = y - (-c * fx_ + a * fy_) / det
        return x, y

    def ideal_pixels(self, pw):
        """World points (N, 3) -> undistorted (pinhole) pixel coordinates (N, 2)."""
        pc = self.to_camera(np.asarray(pw, dtype=np.float64).reshape(-1, 3))
        return np.stack([self.fx * pc[:, 0] / pc[:, 2] + self.cx,
                         self.fy * pc[:, 1] / pc[:, 2] + self.cy], axis=1)

    def project(self, pw):
        """World points (N, 3) -> sensor pixel coordinates (N, 2), distortion applied."""
        pc = self.to_camera(np.asarray(pw, dtype=np.float64).reshape(-1, 3))
        xd, yd = self.distort_normalised(pc[:, 0] / pc[:, 2], pc[:, 1] / pc[:, 2])
        return np.stack([self.fx * xd + self.cx, self.fy * yd + self.cy], axis=1)


class Optics:
    """The ideal (undistorted, supersampled) canvas and its resampling into the sensor."""

    def __init__(self, cam, scene):
        self.cam, self.scene, self.s = cam, scene, SUPERSAMPLE
        s = self.s
        # Sensor samples (supersampled): sample (a, b) is at sensor pixel ((a + .5)/s - .5, ...).
        us = (np.arange(WIDTH * s, dtype=np.float64) + 0.5) / s - 0.5
        vs = (np.arange(HEIGHT * s, dtype=np.float64) + 0.5) / s - 0.5
        uu, vv = np.meshgrid(us, vs)
        x, y = cam.undistort_normalised((uu - cam.cx) / cam.fx, (vv - cam.cy) / cam.fy)
        iu, iv = cam.fx * x + cam.cx, cam.fy * y + cam.cy  # ideal pixel seen by each sample
        margin = 4.0
        self.ox = math.ceil(-iu.min() + margin)
        self.oy = math.ceil(-iv.min() + margin)
        self.cw = int(math.ceil((iu.max() + self.ox + margin) * s))
        self.ch = int(math.ceil((iv.max() + self.oy + margin) * s))
        self.map_x = ((iu + self.ox + 0.5) * s - 0.5).astype(np.float32)
        self.map_y = ((iv + self.oy + 0.5) * s - 0.5).astype(np.float32)
        # cos^n vignetting over the sensor pixels: cos of the angle between the ray and the
        # optical axis; n so that the farthest image corner keeps (1 - vignetting).
        pu, pv = np.meshgrid(np.arange(WIDTH, dtype=np.float64),
                             np.arange(HEIGHT, dtype=np.float64))
        x, y = cam.undistort_normalised((pu - cam.cx) / cam.fx, (pv - cam.cy) / cam.fy)
        cos_t = 1.0 / np.sqrt(1.0 + x * x + y * y)
        v = scene["vignetting"]
        n = math.log(1.0 - v) / math.log(cos_t.min()) if v > 0 else 0.0
        self.gain = (cos_t ** n).astype(np.float32)

    def canvas_points(self, pw):
        """World points -> canvas coordinates (float, supersampled ideal image)."""
        ip = self.cam.ideal_pixels(pw)
        return (ip + np.array([self.ox, self.oy]) + 0.5) * self.s - 0.5

    def homography_to_canvas(self, plane_origin, e_u, e_v):
        """Homography from plane coordinates (a, b) -> canvas, point = o + a e_u + b e_v."""
        o, eu, ev = (np.asarray(v, dtype=np.float64) for v in (plane_origin, e_u, e_v))
        src = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=np.float64) * 100.0
        dst = self.canvas_points(np.array([o + a * eu + b * ev for a, b in src]))
        return cv2.getPerspectiveTransform(src.astype(np.float32), dst.astype(np.float32))

    def expose(self, canvas, rng, gain=1.0):
        """Ideal canvas (float32 radiance) -> 8-bit sensor image."""
        sensor = cv2.remap(canvas, self.map_x, self.map_y, cv2.INTER_LINEAR,
                           borderMode=cv2.BORDER_REPLICATE)
        sensor = cv2.resize(sensor, (WIDTH, HEIGHT), interpolation=cv2.INTER_AREA)
        sensor = sensor * self.gain * gain
        if self.scene["blur_sigma"] > 0:
            sensor = cv2.GaussianBlur(sensor, (0, 0), self.scene["blur_sigma"])
        sensor = sensor + self.scene["noise"] * rng.standard_normal(sensor.shape, np.float32)
        return np.clip(np.rint(sensor), 0, 255).astype(np.uint8)


def paste_texture(canvas, optics, tex, h_tex_to_canvas):
    """Composite a grey texture (float32, alpha 1 inside) through a homography; bilinear with
    a transparent border, premultiplied, so the edge sits where the texture's edge maps."""
    h, w = tex.shape
    corners = np.array([[-1, -1], [w, -1], [w, h], [-1, h]], dtype=np.float64)
    cc = cv2.perspectiveTransform(corners.reshape(-1, 1, 2), h_tex_to_canvas).reshape(-1, 2)
    x0 = max(int(math.floor(cc[:, 0].min())) - 2, 0)
    y0 = max(int(math.floor(cc[:, 1].min())) - 2, 0)
    x1 = min(int(math.ceil(cc[:, 0].max())) + 3, canvas.shape[1])
    y1 = min(int(math.ceil(cc[:, 1].max())) + 3, canvas.shape[0])
    if x1 <= x0 or y1 <= y0:
        return
    shift = np.array([[1, 0, -x0], [0, 1, -y0], [0, 0, 1]], dtype=np.float64)
    m = shift @ h_tex_to_canvas
    two = np.dstack([tex, np.ones_like(tex)])
    warped = cv2.warpPerspective(two, m, (x1 - x0, y1 - y0), flags=cv2.INTER_LINEAR,
                                 borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    roi = canvas[y0:y1, x0:x1]
    roi *= 1.0 - warped[:, :, 1]
    roi += warped[:, :, 0]


def plate_texture(dictionary, marker_id, marker_mm, texels_per_cell=16, robot=True):
    """A robot's plate: the marker (cv2.aruco.drawMarker, 1-cell black border) in a white
    margin. Returns (texture, mm per texel, plate side mm)."""
    cells = dictionary.markerSize + 2
    side_px = cells * texels_per_cell
    img = cv2.aruco.drawMarker(dictionary, marker_id, side_px, borderBits=1)
    mm_per_texel = marker_mm / side_px
    # The plate covers the robot's top (70 mm) or the marker + PLATE_MARGIN, the larger.
    white = max(PLATE_MARGIN, ROBOT_RADIUS - marker_mm / 2) if robot else PLATE_MARGIN * 4
    margin = int(round(white / mm_per_texel))
    tex = np.full((side_px + 2 * margin, side_px + 2 * margin), PLATE_GREY, np.float32)
    tex[margin:margin + side_px, margin:margin + side_px] = np.where(img > 127, PLATE_GREY,
                                                                     INK_GREY)
    return tex, mm_per_texel, (side_px + 2 * margin) * mm_per_texel


def marker_axes(x, y, theta):
    """Texture axes on the floor for a marker whose top faces `theta`: texture u (columns,
    left to right as printed) = the robot's right, texture v (rows, top to bottom) = backwards."""
    f = np.array([math.cos(theta), math.sin(theta), 0.0])
    right = np.array([math.sin(theta), -math.cos(theta), 0.0])
    return f, right


def draw_flat_marker(canvas, optics, tex, mm_per_texel, x, y, z, theta):
    f, right = marker_axes(x, y, theta)
    h, w = tex.shape
    # Texel (i, j)'s centre is at plate coords ((i + .5) mmpt - W/2, ...); origin = texel -0.5.
    centre = np.array([x, y, z])
    origin = centre - right * (w * mm_per_texel / 2) + f * (h * mm_per_texel / 2)
    o_tex = origin + right * (0.5 * mm_per_texel) - f * (0.5 * mm_per_texel)
    hom = optics.homography_to_canvas(o_tex, right * mm_per_texel, -f * mm_per_texel)
    paste_texture(canvas, optics, tex, hom)


def fill_world_polygon(canvas, optics, pw, grey):
    pts = optics.canvas_points(pw)
    cv2.fillPoly(canvas, [np.round(pts * 16).astype(np.int32).reshape(-1, 1, 2)], float(grey),
                 lineType=cv2.LINE_8, shift=4)


def draw_robot(canvas, optics, tex, mmpt, pose):
    x, y, theta = pose
    a = np.linspace(0, 2 * math.pi, 72, endpoint=False)
    ring = np.stack([x + ROBOT_RADIUS * np.cos(a), y + ROBOT_RADIUS * np.sin(a)], axis=1)
    bottom = np.hstack([ring, np.zeros((len(a), 1))])
    top = np.hstack([ring, np.full((len(a), 1), MARKER_HEIGHT - 1.0)])
    # The cylinder's silhouette: convex hull of its two end circles in the (ideal) image.
    pts = optics.canvas_points(np.vstack([bottom, top]))
    hull = cv2.convexHull(np.round(pts * 16).astype(np.int32))
    cv2.fillPoly(canvas, [hull], ROBOT_SIDE_GREY, lineType=cv2.LINE_8, shift=4)
    draw_flat_marker(canvas, optics, tex, mmpt, x, y, MARKER_HEIGHT, theta)


# --- the beetle: body frame (mm), x forward, y left; drawn on the floor -------------------
def beetle_polygons():
    polys = []
    a = np.linspace(0, 2 * math.pi, 64, endpoint=False)
    polys.append(np.stack([-2 + 15 * np.cos(a), 9.5 * np.sin(a)], axis=1))      # abdomen
    polys.append(np.stack([14 + 5.5 * np.cos(a), 6 * np.sin(a)], axis=1))       # head
    for side in (1, -1):
        polys.append(np.array([[17, 3 * side], [24, 4.5 * side], [25, 2.5 * side],
                               [19, 1.5 * side]]))                               # mandible
        for (bx, ex, ey) in ((6, 14, 17), (-1, -1, 19), (-8, -17, 17)):         # legs
            d = np.array([ex - bx, ey - 7.0])
            n = np.array([-d[1], d[0]]) / np.hypot(*d) * 0.8
            p0, p1 = np.array([bx, 7.0]), np.array([ex, float(ey)])
            leg = np.array([p0 + n, p1 + n, p1 - n, p0 - n])
            leg[:, 1] *= side
            polys.append(leg)
    return polys


BEETLE_POLYS = beetle_polygons()


def beetle_centroid():
    """Area centroid of the union of the beetle's polygons (rasterised at 0.05 mm)."""
    scale, off = 20.0, 40.0
    img = np.zeros((int(2 * off * scale), int(2 * off * scale)), np.uint8)
    for p in BEETLE_POLYS:
        q = np.round((p + off) * scale * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.fillPoly(img, [q], 1, lineType=cv2.LINE_8, shift=4)
    ys, xs = np.nonzero(img)
    return np.array([xs.mean() / scale - off, ys.mean() / scale - off]), len(xs) / scale ** 2


BEETLE_CENTROID, BEETLE_AREA = beetle_centroid()


def draw_beetle(canvas, optics, pose):
    """pose = (x, y, theta) of the body frame's origin."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    for p in BEETLE_POLYS:
        w = np.stack([x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1],
                      np.zeros(len(p))], axis=1)
        fill_world_polygon(canvas, optics, w, BEETLE_GREY)


# --- motion ------------------------------------------------------------------------------
def smooth_path(rng, duration, speed, start, bounds):
    """A smooth closed-form path: a sum of a few sinusoids per axis (analytic derivative)."""
    comps = []
    for _ in range(2):
        amp = rng.uniform(0.4, 1.0, 2)
        freq = rng.uniform(0.05, 0.12, 2)
        phase = rng.uniform(0, 2 * math.pi, 2)
        comps.append((amp, freq, phase))
    sx = speed / sum(2 * math.pi * c[0][0] * c[1][0] for c in comps)
    sy = speed / sum(2 * math.pi * c[0][1] * c[1][1] for c in comps)

    def at(t):
        p = np.array(start, dtype=np.float64)
        v = np.zeros(2)
        for amp, freq, phase in comps:
            w = 2 * math.pi * freq
            p += np.array([sx, sy]) * amp * (np.sin(w * t + phase) - np.sin(phase))
            v += np.array([sx, sy]) * amp * w * np.cos(w * t + phase)
        p = np.clip(p, bounds[0], bounds[1])
        return p, v
    return at


def square(cx, cy, th, side):
    h = side / 2
    c, s = math.cos(th), math.sin(th)
    loc = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    return np.stack([cx + c * loc[:, 0] - s * loc[:, 1], cy + s * loc[:, 0] + c * loc[:, 1]],
                    axis=1)


def convex_gap(a, b):
    """Distance between two convex polygons (negative when they overlap: -1)."""
    for poly in (a, b):
        for i in range(len(poly)):
            e = poly[(i + 1) % len(poly)] - poly[i]
            n = np.array([-e[1], e[0]]) / np.hypot(*e)
            pa, pb = a @ n, b @ n
            if pa.max() < pb.min() or pb.max() < pa.min():
                break
        else:
            continue
        break
    else:
        return -1.0

    def pt_seg(p, q0, q1):
        d = q1 - q0
        t = np.clip(np.dot(p - q0, d) / np.dot(d, d), 0, 1)
        return np.hypot(*(p - q0 - t * d))
    best = math.inf
    for p_, q_ in ((a, b), (b, a)):
        for p in p_:
            for i in range(len(q_)):
                best = min(best, pt_seg(p, q_[i], q_[(i + 1) % len(q_)]))
    return best


def parked_pair(rng, anchor, plate_mm, d_range, gap_mm=0.3):
    """Two robots whose plates touch (gap_mm apart) with centres d_range apart."""
    for _ in range(2000):
        th_a, th_b, phi = rng.uniform(0, 2 * math.pi, 3)
        lo, hi = 60.0, 140.0
        sa = square(anchor[0], anchor[1], th_a, plate_mm)
        for _ in range(40):
            mid = (lo + hi) / 2
            bx, by = anchor[0] + mid * math.cos(phi), anchor[1] + mid * math.sin(phi)
            g = convex_gap(sa, square(bx, by, th_b, plate_mm))
            lo, hi = (mid, hi) if g < gap_mm else (lo, mid)
        d = (lo + hi) / 2
        if d_range[0] <= d <= d_range[1] and d > 2 * ROBOT_RADIUS + 1:
            return ((anchor[0], anchor[1], th_a),
                    (anchor[0] + d * math.cos(phi), anchor[1] + d * math.sin(phi), th_b), d)
    raise RuntimeError("no touching pose found")


class Script:
    """Every body's pose as a function of time (seconds)."""

    def __init__(self, rng, plate_mm, duration):
        self.duration = duration
        self.arrive = 0.8  # the pairs drive into contact over the first 0.8 s, then park
        lo, hi = np.array([150.0, 150.0]), np.array([ARENA_W - 150, ARENA_H - 150])
        # Beetle: walks a smooth path at ~40 mm/s, heading = its velocity.
        self.beetle_path = smooth_path(rng, duration, 40.0, (1000.0, 900.0), (lo, hi))
        self.herder_touch = (0.15 * duration, 0.85 * duration)
        self.herder_ramp = min(1.0, 0.2 * duration)  # closing/opening 30 mm: <= 94 mm/s
        d_range = (81.0, 88.0)  # issue 16's pairs in contact
        self.pairs = {}
        anchors = {(3, 4): (450.0, 450.0), (7, 8): (1750.0, 1350.0), (9, 10): (1650.0, 500.0)}
        for (a, b), anc in anchors.items():
            pa, pb, d = parked_pair(rng, anc, plate_mm, d_range)
            # Approach: b comes from 160 mm further out along the line, decelerating.
            away = np.array([pb[0] - pa[0], pb[1] - pa[1]]) / d
            self.pairs[a] = (pa, np.zeros(2))
            self.pairs[b] = (pb, away * 160.0)
            self.pair_d = getattr(self, "pair_d", []) + [(a, b, d)]
        # Free robots: smooth paths at 70-110 mm/s, drawn again until no two bodies collide.
        starts = {1: (400.0, 1400.0), 2: (1100.0, 1500.0), 6: (700.0, 800.0)}
        for _ in range(500):
            self.free = {rid: smooth_path(rng, duration, rng.uniform(70, 110), st, (lo, hi))
                         for rid, st in starts.items()}
            if self.collision_free(plate_mm):
                return
            self.beetle_path = smooth_path(rng, duration, 40.0, (1000.0, 900.0), (lo, hi))
        raise RuntimeError("no collision-free script found")

    def collision_free(self, plate_mm):
        """Plates never overlap (but the parked pairs'), no robot on the beetle (but the
        herder touching its tail), at 25 Hz over the clip."""
        partner = {3: 4, 4: 3, 7: 8, 8: 7, 9: 10, 10: 9}
        for t in np.arange(0, self.duration + 0.02, 0.04):
            poses = {rid: self.robot(rid, t) for rid in range(1, 11)}
            bx, by, _ = self.beetle(t)
            for a in range(1, 11):
                xa, ya, _ = poses[a]
                if a != 5 and math.hypot(xa - bx, ya - by) < plate_mm + 40:
                    return False
                for b in range(a + 1, 11):
                    if partner.get(a) == b:
                        continue
                    xb, yb, _ = poses[b]
                    if math.hypot(xa - xb, ya - yb) < plate_mm * 1.45 + 5:
                        return False
        return True

    def beetle(self, t):
        p, v = self.beetle_path(t)
        th = math.atan2(v[1], v[0])
        return (p[0], p[1], th)

    def robot(self, rid, t):
        if rid in self.pairs:
            (x, y, th), off = self.pairs[rid]
            u = min(t / self.arrive, 1.0)
            k = (1 - u) ** 2  # ease in: at rest from self.arrive on
            return (x + off[0] * k, y + off[1] * k, th + 0.6 * k * (1 if rid % 2 else -1))
        if rid == 5:
            # The herder: behind the beetle, touching its tail during herder_touch, else 30 mm
            # further back, closing and opening the gap smoothly (an e-puck's speed).
            # Tail tip at body x = -17 mm; robot disc radius 35; 0.5 mm contact.
            bx, by, bth = self.beetle(t)
            t0, t1 = self.herder_touch
            r = self.herder_ramp
            u = min(max((t - t0) / r, 0), 1) * min(max((t1 - t) / r, 0), 1)
            ramp = 0.5 - 0.5 * math.cos(math.pi * u)
            back = 17.0 + ROBOT_RADIUS + 0.5 + 30.0 * (1 - ramp)
            return (bx - back * math.cos(bth), by - back * math.sin(bth), bth)
        p, v = self.free[rid](t)
        return (p[0], p[1], math.atan2(v[1], v[0]))


# --- images ------------------------------------------------------------------------------
def floor_canvas(optics, rng, with_markers, dictionary):
    """Floor: grey with a faint low-frequency texture (seeded), optional reference markers."""
    canvas = np.full((optics.ch, optics.cw), FLOOR_GREY, np.float32)
    low = rng.normal(0, 1, (optics.ch // 64 + 2, optics.cw // 64 + 2)).astype(np.float32)
    low = cv2.resize(low, (optics.cw, optics.ch), interpolation=cv2.INTER_CUBIC)
    canvas *= 1.0 + 0.02 * low
    if with_markers:
        for mid, x, y in FLOOR_MARKERS:
            tex, mmpt, _ = plate_texture(dictionary, mid, FLOOR_MARKER_MM, robot=False)
            draw_flat_marker(canvas, optics, tex, mmpt, x, y, 0.0, math.pi / 2)
    return canvas


def board_texture(texels=24):
    cols, rows = BOARD_COLS + 1, BOARD_ROWS + 1
    margin = texels
    tex = np.full((rows * texels + 2 * margin, cols * texels + 2 * margin), 235.0, np.float32)
    for r in range(rows):
        for c in range(cols):
            if (r + c) % 2 == 0:
                tex[margin + r * texels:margin + (r + 1) * texels,
                    margin + c * texels:margin + (c + 1) * texels] = 25.0
    return tex, BOARD_SQUARE / texels, margin


def board_views(optics, rng, count=12):
    """Board poses in the camera frame (R board -> camera, board centre in camera mm): held
    1.2-2.0 m from the camera, tilted up to 35 deg, over the whole image (the distortion is
    seen), every corner of the board inside the image by 25 px."""
    cam = optics.cam
    views = []
    hw = np.array([(BOARD_COLS + 1) * BOARD_SQUARE / 2 + 30, (BOARD_ROWS + 1) * BOARD_SQUARE / 2
                   + 30])
    outline = np.array([[-hw[0], -hw[1], 0], [hw[0], -hw[1], 0], [hw[0], hw[1], 0],
                        [-hw[0], hw[1], 0]])
    grid = [(-0.9, -0.85), (0.9, -0.85), (0.9, 0.85), (-0.9, 0.85), (0, 0), (-0.9, 0),
            (0.9, 0), (0, -0.85), (0, 0.85), (-0.45, 0.4), (0.45, -0.4), (0.5, 0.5)]
    for i in range(count):
        gx, gy = grid[i % len(grid)]
        for _ in range(1000):
            z = rng.uniform(1200, 2000)
            r = rot_x(math.radians(rng.uniform(-35, 35))) @ rot_y(
                math.radians(rng.uniform(-35, 35))) @ rot_z(math.radians(rng.uniform(-25, 25)))
            u = cam.cx + gx * (WIDTH / 2 - 150) + rng.uniform(-40, 40)
            v = cam.cy + gy * (HEIGHT / 2 - 110) + rng.uniform(-30, 30)
            centre = np.array([(u - cam.cx) / cam.fx * z, (v - cam.cy) / cam.fy * z, z])
            pc = outline @ r.T + centre
            xd, yd = cam.distort_normalised(pc[:, 0] / pc[:, 2], pc[:, 1] / pc[:, 2])
            pu, pv = cam.fx * xd + cam.cx, cam.fy * yd + cam.cy
            if pu.min() > 25 and pv.min() > 25 and pu.max() < WIDTH - 25 and \
                    pv.max() < HEIGHT - 25:
                views.append((r, centre))
                break
        else:
            raise RuntimeError(f"board view {i}: no pose inside the image")
    return views


def render_board(optics, rng, background, view, bump=None):
    cam = optics.cam
    r, centre = view
    tex, mmpt, margin = board_texture()
    h, w = tex.shape
    # Texture texel (i, j) -> board plane point (mm, origin at the board's centre).
    half = np.array([w * mmpt / 2, h * mmpt / 2])

    def to_world(a, b):
        """board-plane (mm) -> world: the view is given in the camera frame."""
        pc = centre + r @ np.array([a, b, 0.0])
        return cam.R.T @ (pc - cam.t)
    o = to_world(-half[0] + 0.5 * mmpt, -half[1] + 0.5 * mmpt)
    eu = to_world(-half[0] + 1.5 * mmpt, -half[1] + 0.5 * mmpt) - o
    ev = to_world(-half[0] + 0.5 * mmpt, -half[1] + 1.5 * mmpt) - o
    canvas = background.copy()
    paste_texture(canvas, optics, tex, optics.homography_to_canvas(o, eu, ev))
    corners = []
    for j in range(BOARD_ROWS):
        for i in range(BOARD_COLS):
            a = -half[0] + margin * mmpt + (i + 1) * BOARD_SQUARE
            b = -half[1] + margin * mmpt + (j + 1) * BOARD_SQUARE
            corners.append(to_world(a, b))
    corners = np.array(corners)
    if bump is not None:
        # The bad view: three neighbouring inner corners displaced by a smooth local warp of
        # the canvas (a bent board, a misprint): each moves by `bump` of a square along the row.
        canvas = bent(canvas, optics, corners, bump)
    return canvas, corners


def bent(canvas, optics, corners, fraction):
    idx = [BOARD_COLS * 2 + 3, BOARD_COLS * 2 + 4, BOARD_COLS * 2 + 5]
    pts = optics.canvas_points(corners)
    sq = np.hypot(*(pts[idx[0] + 1] - pts[idx[0]]))
    dx, dy = (pts[idx[0] + 1] - pts[idx[0]]) / sq
    h, w = canvas.shape
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    mx, my = xx.copy(), yy.copy()
    sigma = 0.3 * sq
    for k in idx:
        px, py = pts[k]
        g = np.exp(-((xx - px) ** 2 + (yy - py) ** 2) / (2 * sigma ** 2))
        # Backward map: the content at p - shift appears at p.
        mx -= (fraction * sq * dx * g).astype(np.float32)
        my -= (fraction * sq * dy * g).astype(np.float32)
    return cv2.remap(canvas, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def write_png(path, img):
    if not cv2.imwrite(path, img, [cv2.IMWRITE_PNG_COMPRESSION, 1]):
        raise RuntimeError(f"{path}: cannot write")


def render(args):
    scene = dict(SCENES[args.scene])
    rng = np.random.Generator(np.random.PCG64(args.seed))
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, args.dictionary))
    cam = Camera(scene["k1"], scene["k2"], 0.0004, -0.0003, 0.0)
    optics = Optics(cam, scene)
    os.makedirs(os.path.join(args.out, "frames"), exist_ok=True)
    os.makedirs(os.path.join(args.out, "boards"), exist_ok=True)
    notes = [f"scene {args.scene}: {scene}", f"camera fx {cam.fx} fy {cam.fy} cx {cam.cx} "
             f"cy {cam.cy} dist {list(cam.dist)} centre {list(-cam.R.T @ cam.t)}",
             f"beetle silhouette area {BEETLE_AREA:.0f} mm2, centroid {list(BEETLE_CENTROID)}"]

    empty = floor_canvas(optics, rng, True, dictionary)
    write_png(os.path.join(args.out, "floor.png"), optics.expose(empty, rng))
    # Chessboards: held up in front of the camera, the floor behind.
    plain = floor_canvas(optics, rng, False, dictionary)
    for i, view in enumerate(board_views(optics, rng)):
        canvas, _ = render_board(optics, rng, plain, view,
                                 bump=args.bad_bump if i == args.bad_view else None)
        write_png(os.path.join(args.out, "boards", f"board_{i:02d}.png"), optics.expose(canvas,
                                                                                        rng))
    notes.append(f"bad board view: board_{args.bad_view:02d}.png (three inner corners moved "
                 f"{args.bad_bump} of a square)")

    duration = args.frames / FPS
    textures = {}
    plate_mm = None
    for rid in range(1, 11):
        tex, mmpt, plate_mm = plate_texture(dictionary, rid, scene["marker_mm"])
        textures[rid] = (tex, mmpt)
    script = Script(rng, plate_mm, duration)
    notes.append(f"plate {plate_mm:.2f} mm; parked pairs (id, id, centre distance mm): "
                 f"{[(a, b, round(d, 1)) for a, b, d in script.pair_d]}")
    exposure = scene["exposure_s"]
    samples = 1 if exposure <= 0 else 7
    rows = ["frame,entity_id,kind,x_mm,y_mm,theta_rad,quality,state"]
    for k in range(args.frames):
        t = k / FPS
        canvas = empty.copy()
        times = [t] if samples == 1 else [t + exposure * ((j + 0.5) / samples - 0.5)
                                          for j in range(samples)]
        # The beetle first (robots' plates ride above it), each body over the exposure.
        draw_blurred(canvas, optics, times, lambda c, tt: draw_beetle(c, optics,
                                                                      script.beetle(tt)),
                     lambda tt: beetle_footprint(script.beetle(tt)))
        for rid in range(1, 11):
            tex, mmpt = textures[rid]
            draw_blurred(canvas, optics, times,
                         lambda c, tt, rid=rid, tex=tex, mmpt=mmpt:
                         draw_robot(c, optics, tex, mmpt, script.robot(rid, tt)),
                         lambda tt, rid=rid: robot_footprint(script.robot(rid, tt)))
        write_png(os.path.join(args.out, "frames", f"f_{k:05d}.png"), optics.expose(canvas, rng))
        for rid in range(1, 11):
            x, y, th = script.robot(rid, t)
            rows.append(f"{k},{rid},ROBOT,{x:.4f},{y:.4f},{wrap_two_pi(th):.6f},1,TRUTH")
        bx, by, bth = script.beetle(t)
        c, s = math.cos(bth), math.sin(bth)
        gx = bx + c * BEETLE_CENTROID[0] - s * BEETLE_CENTROID[1]
        gy = by + s * BEETLE_CENTROID[0] + c * BEETLE_CENTROID[1]
        rows.append(f"{k},{BEETLE_ID},INSECT,{gx:.4f},{gy:.4f},{wrap_two_pi(bth):.6f},1,TRUTH")
    with open(os.path.join(args.out, "truth.csv"), "w") as f:
        f.write("\n".join(rows) + "\n")
    with open(os.path.join(args.out, "scene.txt"), "w") as f:
        f.write("\n".join(notes) + "\n")


def robot_footprint(pose):
    x, y, _ = pose
    r = ROBOT_RADIUS * 1.6 + 10
    return [(x - r, y - r, 0), (x + r, y + r, MARKER_HEIGHT)]


def beetle_footprint(pose):
    x, y, _ = pose
    return [(x - 40, y - 40, 0), (x + 40, y + 40, 0)]


def draw_blurred(canvas, optics, times, draw, footprint):
    """Draw a body at each instant of the exposure into a copy of its region and average:
    the blur follows the body's own motion (translation and rotation)."""
    if len(times) == 1:
        draw(canvas, times[0])
        return
    pts = []
    for tt in times:
        (x0, y0, z0), (x1, y1, z1) = footprint(tt)
        for xx in (x0, x1):
            for yy in (y0, y1):
                for zz in (z0, z1):
                    pts.append((xx, yy, zz))
    cp = optics.canvas_points(np.array(pts))
    xa = max(int(cp[:, 0].min()) - 4, 0)
    ya = max(int(cp[:, 1].min()) - 4, 0)
    xb = min(int(cp[:, 0].max()) + 5, canvas.shape[1])
    yb = min(int(cp[:, 1].max()) + 5, canvas.shape[0])
    base = canvas[ya:yb, xa:xb].copy()
    acc = np.zeros_like(base)
    for tt in times:
        canvas[ya:yb, xa:xb] = base  # the region as it was, then the body at this instant
        draw(canvas, tt)
        acc += canvas[ya:yb, xa:xb]
    canvas[ya:yb, xa:xb] = acc / len(times)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scene", choices=sorted(SCENES), required=True)
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--frames", type=int, default=150, help="clip length (default 150 = 3 s)")
    p.add_argument("--seed", type=int, default=16, help="seed of every random stream (16)")
    p.add_argument("--dictionary", default="DICT_4X4_1000",
                   help="cv2.aruco dictionary name, as perception.aruco.dictionary "
                        "(default DICT_4X4_1000)")
    p.add_argument("--bad-view", type=int, default=5, help="index of the bad board view (5)")
    p.add_argument("--bad-bump", type=float, default=0.5,
                   help="how far the bad view's three corners move, in squares (0.5)")
    args = p.parse_args()
    if not hasattr(cv2.aruco, args.dictionary):
        print(f"clip_render.py: --dictionary {args.dictionary}: not a cv2.aruco dictionary",
              file=sys.stderr)
        return 2
    if args.frames < 1:
        print("clip_render.py: --frames must be >= 1", file=sys.stderr)
        return 2
    render(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
