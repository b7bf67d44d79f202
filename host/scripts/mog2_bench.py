#!/usr/bin/env python3
"""OpenCV MOG2 on the same decoded frames gesticam uses, one thread.

Called by `gesticam bench background`: reads raw RGB frames (N x H x W x 3, uint8, the file
written by gesticam from its own decoder), runs cv2.createBackgroundSubtractorMOG2() with its
defaults (shadow detection off, to match gesticam's default), times apply() alone, scores
frames FIRST..LAST against the ground truth with the CDnet rules, and prints one JSON object.
"""
import json
import sys
import time

import cv2
import numpy as np

raw, n, h, w, gt_dir, first, last = sys.argv[1:8]
n, h, w, first, last = int(n), int(h), int(w), int(first), int(last)
cv2.setNumThreads(1)
frames = np.fromfile(raw, dtype=np.uint8).reshape(n, h, w, 3)
bgr = [np.ascontiguousarray(f[:, :, ::-1]) for f in frames]
mog = cv2.createBackgroundSubtractorMOG2(detectShadows=False)
masks = []
t = 0.0
for f in bgr:
    t0 = time.perf_counter()
    m = mog.apply(f)
    t += time.perf_counter() - t0
    masks.append(m)
tp = fp = fn = 0
for i in range(first, last + 1):
    g = cv2.imread(f"{gt_dir}/gt{i:06d}.png", cv2.IMREAD_GRAYSCALE)
    fg = masks[i - 1] == 255
    tp += int(np.sum(fg & (g == 255)))
    fn += int(np.sum(~fg & (g == 255)))
    fp += int(np.sum(fg & ((g == 0) | (g == 50))))
p = tp / max(tp + fp, 1)
r = tp / max(tp + fn, 1)
print(json.dumps({
    "opencv": cv2.__version__,
    "update_ns_per_pixel": t * 1e9 / (n * h * w),
    "precision": p, "recall": r, "f_measure": 2 * p * r / max(p + r, 1e-12),
}))
