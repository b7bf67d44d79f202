#!/usr/bin/env bash
# Cargo runner for thumbv7em-none-eabihf: prints the firmware's flash and static RAM, then boots
# it on QEMU's mps2-an386 (Cortex-M4F) with the vector file's length (u32) at 0x21000000 and the
# file at 0x21000010, counting
# instructions deterministically (-icount shift=0). Exit status is the firmware's:
# 0 identical, 2 mismatch, 3 hard fault, 4 bad vector file, 1 panic, 124 timeout.
# GESTICAM_VECTORS overrides the vector file (default: tests/vectors/core.gcv).
# GESTICAM_SEQUENCE=FILE.gcs instead streams a whole pipeline sequence (`gesticam vectors
# sequence`) to the firmware through semihosting file reads (command line `sequence FILE`);
# the time limit is then GESTICAM_QEMU_TIMEOUT seconds (default 900).
set -euo pipefail
elf="$1"; shift
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
vectors="${GESTICAM_VECTORS:-$here/../tests/vectors/core.gcv}"
limit=120
if [ -n "${GESTICAM_SEQUENCE:-}" ]; then
  [ -f "$GESTICAM_SEQUENCE" ] || { echo "qemu-run: sequence file $GESTICAM_SEQUENCE not found" >&2; exit 4; }
  case "$GESTICAM_SEQUENCE" in *[,\ ]*) echo "qemu-run: the sequence path must not hold a comma or a space: $GESTICAM_SEQUENCE" >&2; exit 4;; esac
  seq_abs="$(cd "$(dirname "$GESTICAM_SEQUENCE")" && pwd)/$(basename "$GESTICAM_SEQUENCE")"
  semihosting="enable=on,target=native,arg=firmware,arg=sequence,arg=$seq_abs"
  limit="${GESTICAM_QEMU_TIMEOUT:-900}"
  # nothing is loaded into the vector window: the header and the frames are read into it
  load=(-device loader,addr=0x21000000,data=0,data-len=4)
else
  [ -f "$vectors" ] || { echo "qemu-run: vector file $vectors not found" >&2; exit 4; }
  semihosting="enable=on,target=native"
  load=(-device loader,addr=0x21000000,data="$(stat -c %s "$vectors")",data-len=4
        -device loader,file="$vectors",addr=0x21000010)
fi
command -v qemu-system-arm >/dev/null || { echo "qemu-run: qemu-system-arm not installed (apt-get install qemu-system-arm)" >&2; exit 5; }
if command -v arm-none-eabi-size >/dev/null; then
  arm-none-eabi-size -A "$elf" | awk '
    $1==".vector_table"||$1==".text"||$1==".rodata" {flash+=$2}
    $1==".data" {flash+=$2; ram+=$2}
    $1==".bss"||$1==".uninit" {ram+=$2}
    END {printf "firmware: flash %d bytes, static RAM %d bytes (stack not included)\n", flash, ram}'
fi
exec timeout "$limit" qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
  -serial none -semihosting-config "$semihosting" \
  -icount shift=0,align=off,sleep=off \
  "${load[@]}" \
  -kernel "$elf" "$@"
