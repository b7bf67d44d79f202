#!/usr/bin/env bash
# Cargo runner for thumbv7em-none-eabihf: prints the firmware's flash and static RAM, then boots
# it on QEMU's mps2-an386 (Cortex-M4F) with the vector file's length (u32) at 0x21000000 and the
# file at 0x21000010, counting
# instructions deterministically (-icount shift=0). Exit status is the firmware's:
# 0 identical, 2 mismatch, 3 hard fault, 4 bad vector file, 1 panic, 124 timeout.
# GESTICAM_VECTORS overrides the vector file (default: tests/vectors/core.gcv).
set -euo pipefail
elf="$1"; shift
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
vectors="${GESTICAM_VECTORS:-$here/../tests/vectors/core.gcv}"
[ -f "$vectors" ] || { echo "qemu-run: vector file $vectors not found" >&2; exit 4; }
command -v qemu-system-arm >/dev/null || { echo "qemu-run: qemu-system-arm not installed (apt-get install qemu-system-arm)" >&2; exit 5; }
if command -v arm-none-eabi-size >/dev/null; then
  arm-none-eabi-size -A "$elf" | awk '
    $1==".vector_table"||$1==".text"||$1==".rodata" {flash+=$2}
    $1==".data" {flash+=$2; ram+=$2}
    $1==".bss"||$1==".uninit" {ram+=$2}
    END {printf "firmware: flash %d bytes, static RAM %d bytes (stack not included)\n", flash, ram}'
fi
exec timeout 120 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
  -serial none -semihosting-config enable=on,target=native \
  -icount shift=0,align=off,sleep=off \
  -device loader,addr=0x21000000,data="$(stat -c %s "$vectors")",data-len=4 \
  -device loader,file="$vectors",addr=0x21000010 \
  -kernel "$elf" "$@"
