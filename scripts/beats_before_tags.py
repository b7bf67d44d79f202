#!/usr/bin/env python3
"""Where MSRC-12 puts a gesture's action point within repeated movements.

Usage: scripts/beats_before_tags.py [--msrc12 DIR] [--subjects 1-10] GESTURE [GESTURE ...]

For each gesture (MSRC-12 number, 11 = G11 beat both) it reads every sequence of that gesture
(`P*_<g>_pNN.csv.gz` and `P*_<g>A_pNN.csv.gz`) and its tags, takes the mean height of both
hands over the shoulder centre per frame (5-frame box filter), and finds its local maxima (the
highest frame within 8 frames either side; frames without a skeleton skipped). Per tag it
counts the maxima in the 45 frames before it (to 3 after) and in the 45 after, and the offset of
the last maximum at or before it. A gesture tagged at the last of several beats has maxima
before its tags and few after. Standard library only (the tag-to-frame rule of
../shared/README.md).
"""
import argparse
import glob
import gzip
import os
import statistics as st
import sys


def subjects(spec):
    out = set()
    for part in spec.split(","):
        a, _, b = part.partition("-")
        out.update(range(int(a), int(b or a) + 1))
    return out


def tag_frames(path, stamps):
    frames = []
    with open(path) as f:
        lines = f.read().split("\n")[1:]
    for line in lines:
        if not line.strip():
            continue
        tick = int(line.split(";")[0])
        t_ms = (tick * 1000 + 49875 // 2) // 49875
        frames.append(min(range(len(stamps)), key=lambda i: abs(stamps[i] - t_ms)))
    return frames


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--msrc12", default=os.path.join(os.environ.get("GESTICAM_DATA", "../shared/data"), "msrc12"))
    ap.add_argument("--subjects", default="1-10")
    ap.add_argument("gestures", nargs="+", type=int)
    a = ap.parse_args()
    keep = subjects(a.subjects)
    for g in a.gestures:
        files = sorted(glob.glob(f"{a.msrc12}/P*_{g}_p*.csv*") + glob.glob(f"{a.msrc12}/P*_{g}A_p*.csv*"))
        files = [f for f in files if int(f.split("_p")[-1].split(".")[0]) in keep]
        if not files:
            print(f"no sequences of G{g} in {a.msrc12}", file=sys.stderr)
            return 2
        before, after, last = [], [], []
        for path in files:
            opener = gzip.open if path.endswith(".gz") else open
            with opener(path, "rt") as f:
                rows = [list(map(float, line.split())) for line in f if line.strip()]
            stamps = [r[0] for r in rows]
            tags = tag_frames(path.split(".csv")[0] + ".tagstream", stamps)
            joint = lambda r, j, k: r[1 + 4 * j + k]
            ok = [any(joint(r, 2, k) != 0.0 for k in range(3)) for r in rows]
            h = [(joint(r, 7, 1) + joint(r, 11, 1)) / 2 - joint(r, 2, 1) for r in rows]
            n = len(h)
            sm = [sum(h[max(0, i - 2):i + 3]) / len(h[max(0, i - 2):i + 3]) for i in range(n)]
            peaks = [i for i in range(8, n - 8) if ok[i] and sm[i] == max(sm[i - 8:i + 9])]
            for t in tags:
                b = [p for p in peaks if t - 45 <= p <= t + 3]
                before.append(len(b))
                after.append(sum(1 for p in peaks if t + 3 < p <= t + 45))
                if b:
                    last.append(b[-1] - t)
        share = sum(1 for x in before if x >= 2) / len(before)
        print(
            f"G{g}: {len(before)} tags in {len(files)} sequences; maxima in [t-45, t+3]: mean "
            f"{st.mean(before):.2f} ({share:.0%} of tags with 2 or more); in (t+3, t+45]: mean "
            f"{st.mean(after):.2f}; last maximum at or before the tag: median {st.median(last):+.0f} frames"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
