#!/usr/bin/env python3
"""Where MSRC-12 puts a gesture's action point within repeated movements.

Usage: tools/beats_before_tags.py RECORDINGS_DIR GESTURE [GESTURE ...]

RECORDINGS_DIR holds `.gcrec` recordings with all 42 features, as written by
`gesticam export-recording --msrc12 DIR --subjects 1-10 --out RECORDINGS_DIR` (the project's own
MSRC-12 loader: its gaps and its tag frames). For each gesture (MSRC-12 number, 11 = G11 beat
both) and every recording with tags of it, the script takes the mean height of both hands over
the shoulder centre in the torso frame (features 11 and 14, the hands' `up` components), box-
filtered over 5 frames, and finds its local maxima (the highest frame within 8 frames either
side; gap frames are never maxima). Per tag it counts the maxima in the 45 frames before it (to
3 after) and in the 45 after, and the offset of the last maximum at or before it. A gesture
tagged at the last of several beats has maxima before its tags and few after. Standard library
only.
"""
import glob
import os
import statistics as st
import sys

UP = (11, 14)  # left, right hand `up` (features 9..15: left, right hand (forward, left, up))


def read(path):
    """Frames (mean hand height or None for a gap) and tags [(frame, gesture number)]."""
    frames, tags = [], []
    with open(path) as f:
        for line in f:
            p = line.split("#")[0].split()
            if not p:
                continue
            if p[0] == "features" and p[1] != "42":
                raise SystemExit(f"{path}: {p[1]} features; export with --features 42")
            if p[0] == "f":
                frames.append(None if p[1] == "-" else sum(float(p[1 + k]) for k in UP) / 2)
            elif p[0] == "tag":
                tags.append((int(p[1]), int(p[2].lstrip("G"))))
    return frames, tags


def main():
    if len(sys.argv) < 3:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    files = sorted(glob.glob(os.path.join(sys.argv[1], "*.gcrec")))
    if not files:
        print(f"no .gcrec recordings in {sys.argv[1]}", file=sys.stderr)
        return 2
    data = [read(p) for p in files]
    for g in map(int, sys.argv[2:]):
        before, after, last, nseq = [], [], [], 0
        for frames, tags in data:
            ts = [t for t, tg in tags if tg == g]
            if not ts:
                continue
            nseq += 1
            n = len(frames)
            sm = []
            for i in range(n):
                w = [v for v in frames[max(0, i - 2):i + 3] if v is not None]
                sm.append(sum(w) / len(w) if frames[i] is not None else None)
            peaks = [
                i for i in range(8, n - 8)
                if sm[i] is not None and sm[i] == max(v for v in sm[i - 8:i + 9] if v is not None)
            ]
            for t in ts:
                b = [p for p in peaks if t - 45 <= p <= t + 3]
                before.append(len(b))
                after.append(sum(1 for p in peaks if t + 3 < p <= t + 45))
                if b:
                    last.append(b[-1] - t)
        if not before:
            print(f"no tags of G{g} in {sys.argv[1]}", file=sys.stderr)
            return 2
        share = sum(1 for x in before if x >= 2) / len(before)
        print(
            f"G{g}: {len(before)} tags in {nseq} recordings; maxima in [t-45, t+3]: mean "
            f"{st.mean(before):.2f} ({share:.0%} of tags with 2 or more); in (t+3, t+45]: mean "
            f"{st.mean(after):.2f}; last maximum at or before the tag: median "
            f"{st.median(last) if last else float('nan'):+.0f} frames"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
