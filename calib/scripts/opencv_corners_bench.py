#!/usr/bin/env python3
"""OpenCV's side of the calibration benchmark and cross-check (one thread).

For every leftNN.jpg / rightNN.jpg in DATA (default ../shared/data/calib/opencv-stereo):
findChessboardCorners + cornerSubPix (11x11, 30 iterations, 0.01 px, as OpenCV's stereo_calib
sample), timed per image; writes the corners as gesticam correspondence CSVs
(`view,X,Y,Z,u,v`, 30 mm squares) to OUT (default /tmp/opencv-corners/{left,right}.csv) and prints
OpenCV's calibrateCamera / stereoCalibrate figures on them.

Usage: python3 calib/scripts/opencv_corners_bench.py [DATA] [OUT]
"""
import glob
import os
import sys
import time

import cv2
import numpy as np

cv2.setNumThreads(1)
here = os.path.dirname(os.path.abspath(__file__))
data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "../../../shared/data/calib/opencv-stereo")
out = sys.argv[2] if len(sys.argv) > 2 else "/tmp/opencv-corners"
os.makedirs(out, exist_ok=True)
pattern = (9, 6)
square = 30.0
obj = np.zeros((pattern[0] * pattern[1], 3), np.float32)
obj[:, :2] = np.mgrid[0:pattern[0], 0:pattern[1]].T.reshape(-1, 2) * square
crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.01)

corners = {}
times = []
for side in ("left", "right"):
    for path in sorted(glob.glob(os.path.join(data, f"{side}[0-9][0-9].jpg"))):
        img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
        t0 = time.perf_counter()
        ok, c = cv2.findChessboardCorners(img, pattern, cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
        if ok:
            c = cv2.cornerSubPix(img, c, (5, 5), (-1, -1), crit)
        times.append(time.perf_counter() - t0)
        if not ok:
            print(f"{path}: no board", file=sys.stderr)
            continue
        corners[(side, os.path.basename(path)[len(side):-4])] = c.reshape(-1, 2)

ms = 1e3 * np.array(times)
print(f"opencv corner detection: {len(times)} images, mean {ms.mean():.2f} ms, median {np.median(ms):.2f} ms per image (1 thread)")

ids = sorted({k[1] for k in corners if ("left", k[1]) in corners and ("right", k[1]) in corners})
for side in ("left", "right"):
    with open(os.path.join(out, f"{side}.csv"), "w") as f:
        f.write("view,X,Y,Z,u,v\n")
        for v, i in enumerate(ids):
            for o, p in zip(obj, corners[(side, i)]):
                f.write(f"{v},{o[0]:g},{o[1]:g},{o[2]:g},{p[0]:.6f},{p[1]:.6f}\n")
print(f"wrote {out}/left.csv, {out}/right.csv ({len(ids)} views)")

size = (640, 480)
res = {}
for side in ("left", "right"):
    pts = [corners[(side, i)] for i in ids]
    rms, K, D, _, _ = cv2.calibrateCamera([obj] * len(ids), pts, size, None, None)
    res[side] = (K, D)
    print(f"opencv {side}: rms {rms:.4f} fx {K[0,0]:.3f} fy {K[1,1]:.3f} cx {K[0,2]:.3f} cy {K[1,2]:.3f} D {np.round(D.ravel(), 5).tolist()}")
rms, K1, D1, K2, D2, R, T, _, _ = cv2.stereoCalibrate(
    [obj] * len(ids), [corners[("left", i)] for i in ids], [corners[("right", i)] for i in ids],
    res["left"][0], res["left"][1], res["right"][0], res["right"][1], size, flags=cv2.CALIB_USE_INTRINSIC_GUESS,
    criteria=(cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-5))
print(f"opencv stereo: rms {rms:.4f} T {np.round(T.ravel(), 3).tolist()} |T| {np.linalg.norm(T):.3f} rv {np.round(cv2.Rodrigues(R)[0].ravel(), 5).tolist()}")
