#!/usr/bin/env python3
"""Where a recogniser's errors sit: a breakdown of `gesticam eval --events <csv>`.

Usage: tools/event_breakdown.py EVENTS.csv [--tolerance 15] [--near 45]

The CSV has rows `sequence,kind,frame,gesture` (kind = event or tag, gesture 1-based as written
by `eval --events`). Events are matched to tags exactly as issue 5's protocol does (same gesture,
at most `tolerance` frames apart, greedy by smallest distance, one to one, per sequence). Every
unmatched event is then put in one class:

- other:  in a recording that has no tag of the event's gesture (a confusion or a false alarm);
- timing: within `near` frames of a tag of its gesture that no event matched (right gesture,
          wrong time: it costs a false positive and a missed tag);
- repeat: within `near` frames of a tag of its gesture that another event matched;
- far:    more than `near` frames from every tag of its gesture.

It prints the counts, the signed offsets (event - tag) of the timing and repeat classes per
gesture, the missed tags per gesture, and the (recording's gesture, event's gesture) pairs of
the `other` class. Standard library only.
"""

import argparse
import collections
import csv
import sys


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("events", help="CSV written by `gesticam eval --events`")
    ap.add_argument("--tolerance", type=int, default=15, help="matching distance, frames (15)")
    ap.add_argument("--near", type=int, default=45, help="timing/repeat radius, frames (45)")
    a = ap.parse_args()
    seqs = collections.defaultdict(lambda: {"event": [], "tag": []})
    with open(a.events, newline="") as f:
        rows = csv.DictReader(f)
        if rows.fieldnames != ["sequence", "kind", "frame", "gesture"]:
            print(f"{a.events}: header {rows.fieldnames}, expected sequence,kind,frame,gesture",
                  file=sys.stderr)
            return 2
        for n, r in enumerate(rows, start=2):
            if r["kind"] not in ("event", "tag"):
                print(f"{a.events}:{n}: kind {r['kind']!r}, expected event or tag", file=sys.stderr)
                return 2
            try:
                seqs[r["sequence"]][r["kind"]].append((int(r["frame"]), int(r["gesture"])))
            except (TypeError, ValueError):
                print(f"{a.events}:{n}: frame and gesture must be integers", file=sys.stderr)
                return 2
    count = collections.Counter()
    offsets = {"timing": collections.defaultdict(list), "repeat": collections.defaultdict(list)}
    missed = collections.Counter()
    other = collections.Counter()
    for name, d in sorted(seqs.items()):
        ev, tg = d["event"], d["tag"]
        pairs = sorted(
            (abs(e[0] - t[0]), i, j)
            for i, e in enumerate(ev)
            for j, t in enumerate(tg)
            if e[1] == t[1] and abs(e[0] - t[0]) <= a.tolerance
        )
        me, mt = set(), set()
        for _, i, j in pairs:
            if i not in me and j not in mt:
                me.add(i)
                mt.add(j)
        count["tags"] += len(tg)
        count["events"] += len(ev)
        count["matched"] += len(me)
        for i, e in enumerate(ev):
            if i in me:
                continue
            own = [(j, t) for j, t in enumerate(tg) if t[1] == e[1]]
            if not own:
                count["other"] += 1
                rec = collections.Counter(t[1] for t in tg).most_common(1)
                other[(rec[0][0] if rec else 0, e[1])] += 1
                continue
            free = [e[0] - t[0] for j, t in own if j not in mt]
            nearest_free = min(free, key=abs) if free else None
            nearest = min((e[0] - t[0] for _, t in own), key=abs)
            if nearest_free is not None and abs(nearest_free) <= a.near:
                count["timing"] += 1
                offsets["timing"][e[1]].append(nearest_free)
            elif abs(nearest) <= a.near:
                count["repeat"] += 1
                offsets["repeat"][e[1]].append(nearest)
            else:
                count["far"] += 1
        for j, t in enumerate(tg):
            if j not in mt:
                missed[t[1]] += 1
    print(
        f"{count['tags']} tags, {count['events']} events, {count['matched']} matched; "
        f"unmatched events: {count['other']} other, {count['timing']} timing, "
        f"{count['repeat']} repeat, {count['far']} far"
    )
    for kind in ("timing", "repeat"):
        print(f"{kind} offsets (event - tag, frames):")
        for g, v in sorted(offsets[kind].items()):
            print(f"  G{g}: {sorted(v)}")
    print("missed tags: " + ", ".join(f"G{g} {n}" for g, n in sorted(missed.items())))
    print("other (recording's gesture -> event's gesture): "
          + ", ".join(f"G{r}->G{e} {n}" for (r, e), n in sorted(other.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
