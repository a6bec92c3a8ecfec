#!/usr/bin/env python3
"""Checks clip_render.py against OpenCV's public definitions, not against the tracker:
its projection = cv2.projectPoints, its distortion inverse = cv2.undistortPoints, a rendered
marker is decoded by cv2.aruco.detectMarkers with its corners (in their order) where the
ground truth puts them, with and without lens distortion, vignetting as specified, motion blur
centred on the mid-exposure pose, the beetle's truth at its silhouette's centroid, and the
same seed gives the same image. Exit 0 pass, 1 fail, 77 no OpenCV for Python (skipped)."""

import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

try:
    import numpy as np
    import cv2
except ImportError as e:
    ci = bool(os.environ.get("CI"))
    print(f"clip_render_selftest: needs python3-opencv ({e}): "
          + ("CI is set, so this is a failure" if ci else "SKIPPED"))
    sys.exit(1 if ci else 77)

import clip_render as cr  # noqa: E402

FAILED = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        FAILED.append(what)


def camera_and_optics(k1, vignetting=0.0):
    cam = cr.Camera(k1, 0.01, 0.0004, -0.0003, 0.0)
    scene = dict(marker_mm=70.0, k1=k1, k2=0.01, vignetting=vignetting, blur_sigma=0.8,
                 noise=0.0, exposure_s=0.0)
    return cam, cr.Optics(cam, scene)


def projection():
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(0, 2200, 200), rng.uniform(0, 1800, 200),
                           rng.uniform(0, 120, 200)])
    for k1 in (0.0, -0.05, -0.15):
        cam = cr.Camera(k1, 0.01, 0.0004, -0.0003, 0.001)
        rvec, _ = cv2.Rodrigues(cam.R)
        ref, _ = cv2.projectPoints(pts, rvec, cam.t, cam.K, cam.dist)
        err = np.abs(cam.project(pts) - ref.reshape(-1, 2)).max()
        check(err < 1e-6, f"projection = cv2.projectPoints (k1 {k1}): max {err:.2e} px")
        pix = cam.project(pts)
        und = cv2.undistortPointsIter(pix.reshape(-1, 1, 2), cam.K, cam.dist, None, None,
                                      (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200,
                                       1e-14)).reshape(-1, 2)
        x, y = cam.undistort_normalised((pix[:, 0] - cam.cx) / cam.fx,
                                        (pix[:, 1] - cam.cy) / cam.fy)
        err = max(np.abs(x - und[:, 0]).max(), np.abs(y - und[:, 1]).max()) * cam.fx
        check(err < 1e-4, f"distortion inverse = cv2.undistortPoints (k1 {k1}): max {err:.2e} px")


def marker_corners(x, y, z, theta, side):
    """World corners in cv2.aruco's order (top-left, top-right, bottom-right, bottom-left of
    the printed marker), its top facing theta."""
    f = np.array([math.cos(theta), math.sin(theta), 0.0])
    right = np.array([math.sin(theta), -math.cos(theta), 0.0])
    c = np.array([x, y, z])
    h = side / 2
    return np.array([c + h * f - h * right, c + h * f + h * right, c - h * f + h * right,
                     c - h * f - h * right])


def detected_markers():
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_1000)
    params = cv2.aruco.DetectorParameters_create()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    params.cornerRefinementWinSize = 5
    rng = np.random.Generator(np.random.PCG64(5))
    for k1 in (0.0, -0.15):
        cam, optics = camera_and_optics(k1)
        canvas = np.full((optics.ch, optics.cw), cr.FLOOR_GREY, np.float32)
        placed = {7: (300.0, 300.0, 50.0, 0.4), 12: (1100.0, 900.0, 50.0, 2.2),
                  33: (2050.0, 1650.0, 0.0, 4.0), 101: (1900.0, 250.0, 50.0, 5.5)}
        for mid, (x, y, z, th) in placed.items():
            # 100 mm with a 6 mm quiet zone: OpenCV's corner refinement is biased by ~0.5 px
            # on a 28 px marker whose white margin is under a pixel (the robots' plates).
            tex, mmpt, _ = cr.plate_texture(dictionary, mid, 100.0, robot=False)
            cr.draw_flat_marker(canvas, optics, tex, mmpt, x, y, z, th)
        img = optics.expose(canvas, rng)
        corners, ids, _ = cv2.aruco.detectMarkers(img, dictionary, parameters=params)
        found = {} if ids is None else {int(i): c.reshape(4, 2) for i, c in
                                        zip(ids.ravel(), corners)}
        check(sorted(found) == sorted(placed), f"k1 {k1}: markers decoded {sorted(found)}")
        for mid, (x, y, z, th) in placed.items():
            if mid not in found:
                continue
            truth = cam.project(marker_corners(x, y, z, th, 100.0))
            err = np.hypot(*(found[mid] - truth).T).max()
            centre = np.hypot(*(found[mid].mean(axis=0) - truth.mean(axis=0)))
            check(err < 0.5 and centre < 0.15, f"k1 {k1}: marker {mid}: corners (in cv2.aruco's "
                  f"order) at the truth within {err:.3f} px (< 0.5), centre {centre:.3f} px "
                  "(< 0.15)")


def vignetting():
    cam, optics = camera_and_optics(-0.05, vignetting=0.3)
    g = optics.gain
    corner_min = min(g[0, 0], g[0, -1], g[-1, 0], g[-1, -1])
    centre = g[int(round(cam.cy)), int(round(cam.cx))]
    check(abs(corner_min - 0.7) < 1e-3, f"vignetting 30 %: darkest corner keeps {corner_min:.4f}")
    check(abs(centre - 1.0) < 1e-4, f"vignetting: principal point keeps {centre:.5f}")
    # cos^n: log(gain) / log(cos of the ray's angle) is one exponent n over the image.
    def cos_ray(u, v):
        x, y = cam.undistort_normalised(np.array([(u - cam.cx) / cam.fx]),
                                        np.array([(v - cam.cy) / cam.fy]))
        return 1 / math.sqrt(1 + x[0] ** 2 + y[0] ** 2)
    exps = [math.log(g[v, u]) / math.log(cos_ray(u, v))
            for u, v in ((0, 0), (1023, 767), (100, 600), (700, 100), (300, 300))]
    check(max(exps) - min(exps) < 1e-3, f"vignetting is cos^n, n = {exps[0]:.3f} "
          f"(spread {max(exps) - min(exps):.1e})")


def motion_blur_and_seed():
    cam, optics = camera_and_optics(0.0)
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_1000)
    tex, mmpt, _ = cr.plate_texture(dictionary, 3, 70.0)
    base = np.full((optics.ch, optics.cw), cr.FLOOR_GREY, np.float32)

    def pose(t):  # 500 mm/s along +x, so 8 ms smear 4 mm
        return (1000.0 + 500.0 * t, 900.0, 0.7)

    def dark_centroid(canvas):
        w = np.clip(cr.FLOOR_GREY - canvas, 0, None)
        ys, xs = np.mgrid[0:canvas.shape[0], 0:canvas.shape[1]]
        return np.array([(w * xs).sum() / w.sum(), (w * ys).sum() / w.sum()])

    sharp = base.copy()
    cr.draw_robot(sharp, optics, tex, mmpt, pose(0.0))
    blurred = base.copy()
    times = [0.008 * ((j + 0.5) / 7 - 0.5) for j in range(7)]
    cr.draw_blurred(blurred, optics, times, lambda c, tt: cr.draw_robot(c, optics, tex, mmpt,
                                                                        pose(tt)),
                    lambda tt: cr.robot_footprint(pose(tt)))
    shift = np.hypot(*(dark_centroid(blurred) - dark_centroid(sharp))) / optics.s
    check(shift < 0.05, f"motion blur centred on the mid-exposure pose: {shift:.3f} px")
    check(np.abs(blurred - sharp).max() > 30, "motion blur changes the image")
    rows = np.nonzero((base - blurred).max(axis=1) > 1)[0]
    check(len(rows) > 0, "the blurred robot is drawn")
    optics.scene["noise"] = 4.0
    a = optics.expose(sharp, np.random.Generator(np.random.PCG64(9)))
    b = optics.expose(sharp, np.random.Generator(np.random.PCG64(9)))
    c = optics.expose(sharp, np.random.Generator(np.random.PCG64(10)))
    check(np.array_equal(a, b) and not np.array_equal(a, c), "same seed, same image")


def beetle_centroid():
    # The abdomen alone is an ellipse: its centroid is its centre (-2, 0), its area pi a b.
    only = cr.BEETLE_POLYS[0]
    m = cv2.moments(only.astype(np.float32))
    cx = m["m10"] / m["m00"]
    check(abs(cx + 2) < 0.01 and abs(m["m00"] - math.pi * 15 * 9.5) < 0.01 * math.pi * 15 * 9.5,
          f"beetle abdomen centroid x {cx:.3f} (-2), area {m['m00']:.0f}")
    check(abs(cr.BEETLE_CENTROID[1]) < 0.05 and 0 < cr.BEETLE_CENTROID[0] < 3,
          f"beetle silhouette centroid {cr.BEETLE_CENTROID} on its axis, ahead of the abdomen "
          "(head and mandibles)")
    check(300 < cr.BEETLE_AREA < 3000, f"beetle area {cr.BEETLE_AREA:.0f} mm2")


def main():
    projection()
    detected_markers()
    vignetting()
    motion_blur_and_seed()
    beetle_centroid()
    if FAILED:
        print(f"{len(FAILED)} checks failed")
        return 1
    print("clip_render.py: all checks pass")
    return 0


if __name__ == "__main__":
    sys.exit(main())
