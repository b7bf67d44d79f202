#!/bin/bash
# Round 10's diagnostics on MSRC-12 p01-p10 (docs/rounds/round-10.md):
#   1. the five outer-fold models of `better` (trained on the other eight subjects), as in `cv`;
#   2. the upper bound: their decision settings chosen on the test pair itself (`tune`);
#   3. per-user calibration: each test subject's recordings split by file name into the plain
#      ones and the "A" ones; the fold's model tuned on one half, evaluated on the other, and
#      the other way round; with the validation subjects added (--with-validation) and without.
# Usage: tools/per_user_calibration.sh OUT [extra tune arguments, e.g. --grids common.toml]
# Environment: G (the gesticam binary, default target/release/gesticam), D (the MSRC-12 folder,
# default $GESTICAM_DATA/msrc12 or ../shared/data/msrc12). Models already in OUT are reused.
set -euo pipefail
OUT=${1:?usage: $0 OUT [extra tune arguments]}; shift
here=$(cd "$(dirname "$0")/.." && pwd)
G=${G:-$here/target/release/gesticam}
D=${D:-${GESTICAM_DATA:-$here/../shared/data}/msrc12}
pool="$here/tools/pool_eval.py"
[ -x "$G" ] || { echo "no gesticam binary at $G (cargo build --release -p gesticam-host)" >&2; exit 1; }
[ -d "$D" ] || { echo "no MSRC-12 folder at $D" >&2; exit 1; }
mkdir -p "$OUT"
folds=("3-10:1-2" "1-2,5-10:3-4" "1-4,7-10:5-6" "1-6,9-10:7-8" "1-8:9-10")
for f in "${folds[@]}"; do
  train=${f%%:*}; test=${f##*:}
  [ -f "$OUT/m-$test/model.json" ] || "$G" train --msrc12 "$D" --subjects "$train" --out "$OUT/m-$test" > "$OUT/train-$test.log" 2>&1
  "$G" eval --msrc12 "$D" --model "$OUT/m-$test" --subjects "$test" --json > "$OUT/eval-$test.json" 2>/dev/null
  "$G" tune --msrc12 "$D" --model "$OUT/m-$test" --subjects "$test" "$@" --out "$OUT/oracle-$test" > "$OUT/oracle-$test.log" 2>&1
  "$G" eval --msrc12 "$D" --model "$OUT/oracle-$test" --subjects "$test" --json > "$OUT/oracle-eval-$test.json" 2>/dev/null
done
[ -d "$OUT/rec/all" ] || "$G" export-recording --msrc12 "$D" --subjects 1-10 --out "$OUT/rec/all" > /dev/null
for f in "${folds[@]}"; do
  test=${f##*:}
  for s in ${test%-*} ${test#*-}; do
    p=$(printf p%02d "$s")
    mkdir -p "$OUT/rec/$p-plain" "$OUT/rec/$p-A"
    for r in "$OUT"/rec/all/*_"$p".gcrec; do
      b=$(basename "$r")
      case $b in *A_"$p".gcrec) half=A ;; *) half=plain ;; esac
      ln -sf "../all/$b" "$OUT/rec/$p-$half/$b"
    done
    for half in plain A; do
      other=$([ $half = plain ] && echo A || echo plain)
      for mode in user mix; do
        extra=(); [ $mode = mix ] && extra=(--with-validation "$D")
        m="$OUT/cal-$mode/m-$p-$half"; mkdir -p "$OUT/cal-$mode"
        "$G" tune --msrc12 "$OUT/rec/$p-$half" --model "$OUT/m-$test" "${extra[@]}" "$@" --out "$m" > "$m.log" 2>&1
        "$G" eval --msrc12 "$OUT/rec/$p-$other" --model "$m" --json > "$OUT/cal-$mode/eval-$p-on-$half.json" 2>/dev/null
      done
    done
  done
done
echo "== as trained (the outer CV)"; "$pool" "$OUT"/eval-*.json
echo "== upper bound: settings chosen on the test pair itself"; "$pool" "$OUT"/oracle-eval-*.json
echo "== tuned on the user's other half"; "$pool" "$OUT"/cal-user/eval-*.json
echo "== tuned on the user's other half + the validation subjects"; "$pool" "$OUT"/cal-mix/eval-*.json
