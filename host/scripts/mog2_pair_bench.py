#!/usr/bin/env python3
"""OpenCV MOG2 on both cameras' frames of a stereo sequence, one thread.

Called by `gesticam bench pipeline`: reads raw RGB frames (N x 2 x H x W x 3, uint8: left and
right of each stereo frame, written by gesticam from the same decoded YUYV frames its pipeline
runs on), runs one cv2.createBackgroundSubtractorMOG2() per camera with its defaults (shadow
detection off), times apply() alone, and prints one JSON object with ms per stereo frame.
"""
import json
import sys
import time

import cv2
import numpy as np

raw, n, h, w = sys.argv[1:5]
n, h, w = int(n), int(h), int(w)
cv2.setNumThreads(1)
frames = np.fromfile(raw, dtype=np.uint8).reshape(n, 2, h, w, 3)
bgr = [[np.ascontiguousarray(f[k][:, :, ::-1]) for k in range(2)] for f in frames]
mogs = [cv2.createBackgroundSubtractorMOG2(detectShadows=False) for _ in range(2)]
t = 0.0
for pair in bgr:
    t0 = time.perf_counter()
    for mog, f in zip(mogs, pair):
        mog.apply(f)
    t += time.perf_counter() - t0
print(json.dumps({"opencv": cv2.__version__, "ms_per_stereo_frame": t * 1e3 / n}))
