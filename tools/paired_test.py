#!/usr/bin/env python3
"""The selection rule of the tuning rounds (docs/rounds/, rounds 8-15) on `gesticam cv --json` files.

Usage:
  tools/paired_test.py --baseline 'runs/inner-base-{seed}.json' \
      --candidate 'runs/inner-cand-{seed}.json' [--seeds 5-9] [--config NAME]

Each file is the output of `gesticam cv ... --json` for one seed (`{seed}` in the pattern is
replaced by the seed). `--config` picks an entry by its `config` name (default: the file's
first entry). The rule, with the two figures macro-F1 (`macro_f1`) and arms-only macro-F1
(`arms_macro_f1`):
  1. screening: on the first seed the candidate is not below the baseline on either figure;
  2. paired test: over all seeds, the mean per-seed difference (candidate - baseline) exceeds
     twice its standard error (sample standard deviation / sqrt(n)) on both figures.
Seeds whose candidate file is missing are reported and left out of the paired test (a candidate
stopped after screening). Prints one line per seed, the mean differences with their standard
errors and the verdict; exits with status 0 whatever the verdict, 2 on bad input. Standard
library only.
"""
import argparse
import json
import math
import os
import sys

FIGURES = [("macro", "macro_f1"), ("arms-only", "arms_macro_f1")]


def fail(msg):
    print(f"paired_test: {msg}", file=sys.stderr)
    sys.exit(2)


def seeds_of(text):
    out = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part:
                a, b = (int(x) for x in part.split("-", 1))
                if b < a:
                    fail(f"--seeds {text!r}: range {part!r} runs backwards")
                out.extend(range(a, b + 1))
            else:
                out.append(int(part))
        except ValueError:
            fail(f"--seeds {text!r}: {part!r} is not a seed or a range like 5-9")
    if not out:
        fail(f"--seeds {text!r}: no seeds")
    return out


def figures(path, config):
    try:
        with open(path) as f:
            d = json.load(f)
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    except json.JSONDecodeError as e:
        fail(f"{path}: not JSON ({e})")
    entries = d if isinstance(d, list) else [d]
    if config is not None:
        entries = [e for e in entries if isinstance(e, dict) and e.get("config") == config]
        if not entries:
            fail(f"{path}: no entry with config {config!r}")
    if not entries or not isinstance(entries[0], dict):
        fail(f"{path}: expected the output of `gesticam cv --json` (a list of results)")
    e = entries[0]
    out = []
    for _, key in FIGURES:
        v = e.get(key)
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            fail(f"{path}: `{key}` missing or not a number")
        out.append(float(v))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", required=True, help="file pattern with {seed}")
    ap.add_argument("--candidate", required=True, help="file pattern with {seed}")
    ap.add_argument("--seeds", default="5-9", help="seeds, e.g. 5-9 or 10,12 (default 5-9)")
    ap.add_argument("--config", help="the `config` entry to read (default: the first)")
    a = ap.parse_args()
    for name, pat in (("--baseline", a.baseline), ("--candidate", a.candidate)):
        if "{seed}" not in pat:
            fail(f"{name} {pat!r}: the pattern needs {{seed}}")
    seeds = seeds_of(a.seeds)
    rows = []
    for s in seeds:
        cpath = a.candidate.replace("{seed}", str(s))
        if not os.path.exists(cpath):
            print(f"seed {s}: no candidate file {cpath} (left out)")
            continue
        b = figures(a.baseline.replace("{seed}", str(s)), a.config)
        c = figures(cpath, a.config)
        rows.append((s, b, c))
        print(
            f"seed {s}: baseline {b[0]:.4f} / {b[1]:.4f}  candidate {c[0]:.4f} / {c[1]:.4f}"
            f"  difference {c[0] - b[0]:+.4f} / {c[1] - b[1]:+.4f}"
        )
    if not rows:
        fail("no seed has both files")
    s0, b0, c0 = rows[0]
    screened = all(c >= b for b, c in zip(b0, c0))
    print(f"screening (seed {s0}): {'passed' if screened else 'failed'}")
    if len(rows) < 2:
        print("paired test: needs at least two seeds")
        print("verdict: " + ("screening passed, run the other seeds" if screened else "no"))
        return
    passed = True
    for k, (label, _) in enumerate(FIGURES):
        d = [c[k] - b[k] for _, b, c in rows]
        m = sum(d) / len(d)
        sd = math.sqrt(sum((x - m) ** 2 for x in d) / (len(d) - 1))
        se = sd / math.sqrt(len(d))
        ok = m > 2 * se
        passed &= ok
        print(f"{label}: mean difference {m:+.4f} (SE {se:.4f}, n = {len(d)}): {'above' if ok else 'not above'} 2 SE")
    print("verdict: " + ("yes" if screened and passed else "no"))


if __name__ == "__main__":
    main()
