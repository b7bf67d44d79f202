#!/usr/bin/env python3
"""OpenCV's connected components on the same binary masks gesticam labels, one thread.

Called by `gesticam bench blobs`: reads raw masks (N x H x W, uint8, written by gesticam),
times cv2.connectedComponentsWithStats(connectivity=8) (labels, areas, boxes, centroids; OpenCV
picks its Spaghetti/BBDT algorithm), and prints one JSON object.
"""
import json
import sys
import time

import cv2
import numpy as np

raw, n, h, w = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
cv2.setNumThreads(1)
masks = np.fromfile(raw, dtype=np.uint8).reshape(n, h, w)
t = 0.0
comps = 0
for m in masks:
    t0 = time.perf_counter()
    k, labels, stats, cents = cv2.connectedComponentsWithStats(m, connectivity=8, ltype=cv2.CV_16U)
    t += time.perf_counter() - t0
    comps += k - 1
print(json.dumps({"opencv": cv2.__version__, "ns_per_pixel": t * 1e9 / (n * h * w), "components": comps}))
