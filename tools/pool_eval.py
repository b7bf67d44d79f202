#!/usr/bin/env python3
"""Pools the counts of several `gesticam eval --json` files and prints issue 5's figures.

Usage: tools/pool_eval.py EVAL.json [EVAL.json ...]

Each file's `per_gesture` entries hold tags, events and matched counts. They are summed over the
files, and then per gesture F1 = 2PR / (P + R) (0 when nothing matched). It prints macro-F1 over
the gestures with tags, arms-only macro-F1 over G1, G3, G4, G5, G6, G8, G9, G10, G11, micro-F1,
stray events per minute (30 frames per second), and F1 per gesture. Pooling the five outer-fold
evaluations gives the same figures as `gesticam cv`. Standard library only.
"""
import json
import sys

ARMS = [1, 3, 4, 5, 6, 8, 9, 10, 11]


def main(paths):
    if not paths:
        sys.exit(__doc__)
    tags, events, matched, stray = [0] * 12, [0] * 12, [0] * 12, 0
    frames = 0
    for p in paths:
        with open(p) as f:
            d = json.load(f)
        if len(d.get("per_gesture", [])) != 12:
            sys.exit(f"{p}: expected `per_gesture` with 12 entries (gesticam eval --json)")
        for g, x in enumerate(d["per_gesture"]):
            tags[g] += x["tags"]
            events[g] += x["events"]
            matched[g] += x["matched"]
            stray += x["stray"]
        frames += d["frames"]

    def f1(g):
        p = matched[g] / events[g] if events[g] else 0.0
        r = matched[g] / tags[g] if tags[g] else 0.0
        return 2 * p * r / (p + r) if p + r else 0.0

    present = [g for g in range(12) if tags[g]]
    arms = [g - 1 for g in ARMS if tags[g - 1]]
    if not present:
        sys.exit("no tags in these files")
    p = sum(matched) / max(sum(events), 1)
    r = sum(matched) / sum(tags)
    micro = 2 * p * r / (p + r) if p + r else 0.0
    print(
        f"files {len(paths)}  tags {sum(tags)}  events {sum(events)}  matched {sum(matched)}\n"
        f"macro-F1 {sum(f1(g) for g in present) / len(present):.4f}  "
        f"arms-only {sum(f1(g) for g in arms) / max(len(arms), 1):.4f}  micro-F1 {micro:.4f}  "
        f"stray/min {stray / (frames / 1800):.2f}\n"
        "per gesture: " + " ".join(f"G{g + 1} {f1(g):.2f}" for g in range(12))
    )


if __name__ == "__main__":
    main(sys.argv[1:])
