#!/usr/bin/env python3
"""Does a person's threshold level show in the networks' unlabelled scores?

Usage: tools/score_levels.py SCORES.csv:TUNED_MODEL [SCORES.csv:TUNED_MODEL ...]

Each SCORES.csv is written by `gesticam eval --scores` (rows `sequence,frame,g1..g12,
preparation,retraction`) for one person; TUNED_MODEL is the folder `gesticam tune --grids
common.toml` wrote for the same person and model, so all its tuned thresholds are one level.
For every person it prints that level and statistics of the top gesture score per frame (mean,
median, 90th and 99th percentile, share above 0.5), then the correlation of each statistic with
the level over the people. Standard library only.
"""
import csv
import json
import math
import statistics as st
import sys


def pearson(a, b):
    ma, mb = st.mean(a), st.mean(b)
    den = math.sqrt(sum((x - ma) ** 2 for x in a) * sum((y - mb) ** 2 for y in b))
    return sum((x - ma) * (y - mb) for x, y in zip(a, b)) / den if den else float("nan")


def main(args):
    if len(args) < 3:
        sys.exit(__doc__)
    names = ["mean", "median", "q90", "q99", "share>0.5"]
    rows = []
    for arg in args:
        scores, _, model = arg.rpartition(":")
        if not scores:
            sys.exit(f"{arg}: expected SCORES.csv:TUNED_MODEL")
        with open(f"{model}/model.json") as f:
            level = json.load(f)["thresholds"][0]
        top = []
        with open(scores) as f:
            r = csv.reader(f)
            if next(r, [None, None])[:2] != ["sequence", "frame"]:
                sys.exit(f"{scores}: not a `gesticam eval --scores` file")
            for row in r:
                top.append(max(float(x) for x in row[2:14]))
        if not top:
            sys.exit(f"{scores}: no scored frames")
        top.sort()
        q = lambda p: top[int(p * (len(top) - 1))]
        stats = [st.mean(top), q(0.5), q(0.9), q(0.99), sum(x > 0.5 for x in top) / len(top)]
        rows.append((scores, level, stats))
        print(f"{scores}: level {level:.2f}  " + "  ".join(f"{n} {v:.3f}" for n, v in zip(names, stats)))
    levels = [r[1] for r in rows]
    for k, n in enumerate(names):
        print(f"correlation of {n} with the level: {pearson(levels, [r[2][k] for r in rows]):+.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
