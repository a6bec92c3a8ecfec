#!/usr/bin/env python3
"""Issue 16's scenes on independent clips (tests/equipment/clip_render.py, no code or
constants shared with perception/), through the tools as a lab runs them, scored here.

  clip_scene_test.py --scene a|b|c --calibrate BRIDS_CALIBRATE --track BRIDS_TRACK_OFFLINE
                     --work DIR [--frames N]

1. clip_render.py renders the clip, 12 chessboard views (one bad: three inner corners moved
   half a square) and the empty arena with four reference markers on the floor;
2. brids_calibrate intrinsics must drop and name the bad view; brids_calibrate homography with
   the four floor markers at Z = 0 and their printed side (the robots' markers ride at the
   default 50 mm) must accept, and with the intrinsics' k1 sign flipped must refuse;
3. brids_track_offline with default settings but the robots' physical marker and plate sizes;
4. scored against the renderer's truth by this file (not perception/tracker/pose_score.*):
   robots >= 99.5 % of robot-frames MEASURED within 10 mm of their own marker's truth,
   <= 1 mm rms, <= 1 deg rms, no MEASURED pose of a robot away from its own truth (a wrong id
   or a false detection), no other entity ids; beetle >= 99 %, <= 2 mm, <= 10 deg (heading
   from 1 s on: the tracker tells head from tail by the motion).
Exit 0 pass, 1 fail, 77 skipped (no OpenCV for Python in a dev build; under CI=... a failure).
"""

import argparse
import csv
import math
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
RENDER = os.path.join(HERE, "..", "..", "equipment", "clip_render.py")
BEETLE = 0  # the beetle's entity id in the pose CSVs (the wire's INSECT_ENTITY_ID, schema 8)
FLOOR_MARKERS = ["30,100,100,0", "31,2100,100,0", "32,2100,1700,0", "33,100,1700,0"]
# The floor markers' printed side, as a lab would measure it on the print.
FLOOR_MARKER_MM = 80
MARKER_MM = {"a": 70, "b": 50, "c": 70}
# The robots' plates: the marker printed to the edge, at least the e-puck's 70 mm top.
PLATE_MM = {"a": 70, "b": 70, "c": 70}
PARKED = [(3, 4), (7, 8), (9, 10)]
FPS = 50.0
HEADING_AFTER_FRAMES = 50


def flip_k1(cv2, intrinsics, work):
    """A copy of 'intrinsics' with k1's sign flipped, through cv2.FileStorage."""
    fs = cv2.FileStorage(intrinsics, cv2.FILE_STORAGE_READ)
    k, dist = fs.getNode("camera_matrix").mat(), fs.getNode("distortion_coefficients").mat()
    w, h = int(fs.getNode("image_width").real()), int(fs.getNode("image_height").real())
    rms = fs.getNode("rms_reprojection_px").real()
    fs.release()
    dist[0, 0] = -dist[0, 0]
    path = os.path.join(work, "intrinsics_k1_flipped.yaml")
    out = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
    for key, value in (("image_width", w), ("image_height", h), ("camera_matrix", k),
                       ("distortion_coefficients", dist), ("rms_reprojection_px", rms)):
        out.write(key, value)
    out.release()
    return path


def run(cmd, log):
    with open(log, "w") as f:
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, timeout=600)
    with open(log) as f:
        return r.returncode, f.read()


def read_poses(path):
    out = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            out[(int(row["frame"]), int(row["entity_id"]))] = row
    return out


def wrap_pi(a):
    return math.atan2(math.sin(a), math.cos(a))


class Score:
    def __init__(self):
        self.total = self.found = 0
        self.sq_pos = self.sq_head = 0.0
        self.n_head = 0
        self.max_pos = 0.0
        self.far = []  # MEASURED away from its own truth

    def rms_mm(self):
        return math.sqrt(self.sq_pos / self.found) if self.found else math.inf

    def rms_deg(self):
        return math.degrees(math.sqrt(self.sq_head / self.n_head)) if self.n_head else math.inf

    def pct(self):
        return 100.0 * self.found / self.total if self.total else 0.0

    def line(self):
        return (f"{self.pct():.2f} % ({self.found}/{self.total}), {self.rms_mm():.3f} mm rms "
                f"(max {self.max_pos:.2f}), "
                f"{self.rms_deg():.3f} deg rms, {len(self.far)} measured away from the truth")


def score(truth, tracked, kind, heading_after, radius_mm):
    s = Score()
    for (frame, eid), t in truth.items():
        if t["kind"] != kind:
            continue
        s.total += 1
        r = tracked.get((frame, eid))
        if r is None or r["state"] != "MEASURED":
            continue
        x, y, th = float(r["x_mm"]), float(r["y_mm"]), float(r["theta_rad"])
        if not all(map(math.isfinite, (x, y, th))):
            s.far.append((frame, eid, "not finite"))
            continue
        d = math.hypot(x - float(t["x_mm"]), y - float(t["y_mm"]))
        if d > radius_mm:
            s.far.append((frame, eid, f"{d:.1f} mm from its truth"))
            continue
        s.found += 1
        s.sq_pos += d * d
        s.max_pos = max(s.max_pos, d)
        if frame >= heading_after:
            s.sq_head += wrap_pi(th - float(t["theta_rad"])) ** 2
            s.n_head += 1
    return s


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--scene", choices=sorted(MARKER_MM), required=True)
    p.add_argument("--calibrate", required=True)
    p.add_argument("--track", required=True)
    p.add_argument("--work", required=True)
    p.add_argument("--frames", type=int, default=int(os.environ.get("BRIDS_TEST_CLIP_FRAMES",
                                                                    "125")))
    a = p.parse_args()
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)
            print("FAILED: " + what)

    try:
        import cv2  # the renderer's, and the contact check below
    except ImportError as e:
        msg = (f"clip_scene_test: OpenCV for Python is missing ({e}): install python3-opencv "
               "(./brids deps)")
        if os.environ.get("CI"):
            print(msg + "; CI is set, so this is a failure")
            return 1
        print(msg + ": SKIPPED")
        return 77

    d = os.path.join(a.work, a.scene)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    rc, log = run([sys.executable, RENDER, "--scene", a.scene, "--out", d, "--frames",
                   str(a.frames)], os.path.join(d, "render.log"))
    if rc != 0:
        print(f"clip_render.py failed ({rc}):\n{log}")
        return 1
    with open(os.path.join(d, "scene.txt")) as f:
        scene_txt = f.read()
    print(scene_txt, end="")
    boards = sorted(os.path.join(d, "boards", n) for n in os.listdir(os.path.join(d, "boards")))
    bad = os.path.join(d, "boards", "board_05.png")
    intr, homo = os.path.join(d, "intrinsics.yaml"), os.path.join(d, "homography.yaml")
    rc, log = run([a.calibrate, "intrinsics", "--board", "9x6", "--square-mm", "60", "--out",
                   intr] + boards, os.path.join(d, "intrinsics.log"))
    print(log, end="")
    check(rc == 0, f"brids_calibrate intrinsics exit {rc}")
    check(f"dropped {bad}: rms " in log, "the bad chessboard view is not dropped and named")
    check(f"intrinsics from {len(boards) - 1} views" in log, "not every good view used")
    if rc != 0:
        return 1
    cmd = [a.calibrate, "homography", "--intrinsics", intr, "--image",
           os.path.join(d, "floor.png"), "--out", homo]
    for m in FLOOR_MARKERS:
        cmd += ["--marker", m]
    cmd += ["--reference-marker-mm", str(FLOOR_MARKER_MM)]
    rc, log = run(cmd, os.path.join(d, "homography.log"))
    print(log, end="")
    check(rc == 0, f"brids_calibrate homography exit {rc}")
    if rc != 0:
        return 1
    # A lens model with its first radial coefficient's sign flipped (a hand-edited or mixed-up
    # intrinsics file, written here with OpenCV's own FileStorage): the pose from the four
    # centres absorbs it (the camera moves up, the leave-one-out check still agrees), so only
    # the markers' measured size can refuse it.
    flipped, flipped_out = flip_k1(cv2, intr, d), os.path.join(d, "flipped_homography.yaml")
    bad_cmd = [flipped if c == intr else flipped_out if c == homo else c for c in cmd]
    rc, log = run(bad_cmd, os.path.join(d, "flipped_homography.log"))
    print(log, end="")
    check(rc == 1 and "measures" in log and "distortion" in log,
          f"intrinsics with k1's sign flipped: brids_calibrate homography exit {rc} without "
          "naming the markers' size")
    check(not os.path.exists(flipped_out), "a refused calibration wrote its file")
    marker = MARKER_MM[a.scene]
    # The robots' physical marker side and plate are the lab's settings; the rest is default.
    plate = PLATE_MM[a.scene]
    sizes = ["--set", f"perception.aruco.marker_size_mm={marker}",
             "--set", f"perception.aruco.plate_size_mm={plate}"]
    out = os.path.join(d, "poses.csv")
    rc, log = run([a.track, "--input", os.path.join(d, "frames", "f_%05d.png"), "--intrinsics",
                   intr, "--homography", homo, "--out", out] + sizes,
                  os.path.join(d, "track.log"))
    print(log, end="")
    check(rc == 0, f"brids_track_offline exit {rc}")
    if rc != 0:
        return 1

    truth = read_poses(os.path.join(d, "truth.csv"))
    tracked = read_poses(out)
    # The scene has what it is named for: the parked pairs' plates touch, centres 81-88 mm
    # apart, from 1 s on (with 70 mm markers, their black borders touch).
    for k in range(int(FPS), a.frames):
        for i, j in PARKED:
            ti, tj = truth[(k, i)], truth[(k, j)]
            dist = math.hypot(float(ti["x_mm"]) - float(tj["x_mm"]),
                              float(ti["y_mm"]) - float(tj["y_mm"]))
            if not 81 <= dist <= 88:
                check(False, f"frame {k}: robots {i} and {j} are {dist:.1f} mm apart, not parked "
                      "in contact")
                break
    # With 70 mm markers the pairs touch black to black: OpenCV's detector alone, its defaults
    # on the whole frame, misses a parked robot in some of 10 contact frames (50 mm markers on
    # 70 mm plates keep 20 mm of white between them: no such check).
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_1000)
    step = max((a.frames - int(FPS)) // 10, 1)
    sampled = list(range(int(FPS), a.frames, step))[:10]
    missing_one = 0
    for k in sampled:
        image = cv2.imread(os.path.join(d, "frames", f"f_{k:05d}.png"), cv2.IMREAD_GRAYSCALE)
        _, found, _ = cv2.aruco.detectMarkers(image, dictionary)
        found = set() if found is None else set(found.ravel().tolist())
        missing_one += any(r not in found for pr in PARKED for r in pr)
    print(f"scene {a.scene}: OpenCV's detector alone misses a parked robot in {missing_one} of "
          f"{len(sampled)} contact frames")
    if marker == 70:
        check(missing_one > 0, "the detector alone finds every parked robot: no hard contact")
    # The herder (robot 5) touches the beetle's tail (17 mm behind its body origin, the
    # origin 0.9 mm behind the silhouette's centroid) with its 35 mm disc for part of the clip.
    touching = sum(1 for k in range(a.frames) if math.hypot(
        float(truth[(k, 5)]["x_mm"]) - float(truth[(k, BEETLE)]["x_mm"]),
        float(truth[(k, 5)]["y_mm"]) - float(truth[(k, BEETLE)]["y_mm"])) < 17 + 0.9 + 35 + 1.5)
    print(f"scene {a.scene}: robot 5 touches the beetle in {touching} frames")
    check(touching >= a.frames // 5, "robot 5 touches the beetle in fewer than 1/5 of the frames")
    # Extra entity ids or rows of frames the clip does not have: false positives.
    ids = {eid for (_, eid) in truth}
    extra = [(k, e) for (k, e) in tracked if e not in ids or k >= a.frames]
    check(not extra, f"{len(extra)} tracked rows of ids/frames not in the clip, e.g. {extra[:3]}")

    robots = score(truth, tracked, "ROBOT", 0, 10.0)
    beetle = score(truth, tracked, "INSECT", HEADING_AFTER_FRAMES, 30.0)
    parked = Score()
    for (k, eid), t in truth.items():
        if k >= FPS and any(eid in pr for pr in PARKED):
            parked.total += 1
            r = tracked.get((k, eid))
            parked.found += r is not None and r["state"] == "MEASURED"
    print(f"scene {a.scene}: robots: {robots.line()}")
    print(f"scene {a.scene}: parked robots in contact from 1 s: {parked.found} of "
          f"{parked.total} robot-frames measured")
    print(f"scene {a.scene}: beetle (heading from 1 s): {beetle.line()}")
    for f_, e, why in (robots.far + beetle.far)[:10]:
        print(f"  frame {f_} id {e}: MEASURED {why}")
    check(robots.pct() >= 99.5, f"robots found {robots.pct():.2f} % < 99.5 %")
    check(robots.rms_mm() <= 1.0, f"robot rms {robots.rms_mm():.3f} mm > 1 mm")
    check(robots.rms_deg() <= 1.0, f"robot heading rms {robots.rms_deg():.3f} deg > 1 deg")
    check(not robots.far, f"{len(robots.far)} robot poses MEASURED away from their own truth "
          "(wrong id or false detection)")
    check(beetle.pct() >= 99.0, f"beetle found {beetle.pct():.2f} % < 99 %")
    check(beetle.rms_mm() <= 2.0, f"beetle rms {beetle.rms_mm():.3f} mm > 2 mm")
    check(beetle.rms_deg() <= 10.0, f"beetle heading rms {beetle.rms_deg():.3f} deg > 10 deg")
    check(not beetle.far, f"{len(beetle.far)} beetle poses MEASURED away from the truth")
    check(parked.found >= 0.995 * parked.total, "parked robots in contact: "
          f"{parked.found} of {parked.total} < 99.5 %")
    if failures:
        print(f"scene {a.scene}: {len(failures)} failures (files in {d})")
        return 1
    print(f"scene {a.scene}: pass")
    return 0


if __name__ == "__main__":
    sys.exit(main())
