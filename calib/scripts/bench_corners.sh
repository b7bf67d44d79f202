#!/usr/bin/env bash
# Corner detection time per image, gesticam and OpenCV in the same run (both one thread, decoded
# image in, refined corners out), on Bouguet's 13 stereo pairs. Five alternating rounds; quote the fastest (the machine is shared).
# Usage: calib/scripts/bench_corners.sh [DATA]   (needs target/release/gesticam; see BENCHMARKS.md)
set -euo pipefail
cd "$(dirname "$0")/../.."
DATA="${1:-${GESTICAM_DATA:-../shared/data}/calib/opencv-stereo}"
BIN="${CARGO_TARGET_DIR:-target}/release/gesticam"
OUT="$(mktemp -d)"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
for round in 1 2 3 4 5; do
  for win in 5 11; do
    printf 'round %s, window %s: gesticam  ' "$round" "$win"
    "$BIN" calibrate --pattern 9x6 --square-mm 30 --subpix-half-window "$win" \
      --left "$DATA/left*.jpg" --right "$DATA/right*.jpg" | grep 'Corner detection'
    sample=""; [ "$win" = 11 ] && sample="--sample-window"
    printf 'round %s, window %s: ' "$round" "$win"
    python3 calib/scripts/opencv_corners_bench.py $sample "$DATA" "$OUT" | grep 'opencv corner detection'
  done
done
rm -rf "$OUT"
