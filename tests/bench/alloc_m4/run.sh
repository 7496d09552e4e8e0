#!/bin/sh
# tests/bench/alloc_m4/run.sh - build the allocator cost probe for the Cortex-M4 and
# count its instructions in QEMU (netduinoplus2, -icount shift=3: ticks / 1.344).
# Needs arm-none-eabi-gcc (+ newlib) and qemu-system-arm; says so and exits 0 if absent.
set -e
here=$(dirname "$0")
root=$here/../../..
out=${1:-build/alloc_m4}
if ! command -v arm-none-eabi-gcc >/dev/null || ! command -v qemu-system-arm >/dev/null; then
    echo "alloc_m4: SKIPPED (needs arm-none-eabi-gcc and qemu-system-arm)"; exit 0
fi
mkdir -p "$out"
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 \
    -ffp-contract=off -fno-math-errno -std=c11 -I"$root" -ffunction-sections -nostartfiles \
    -T "$here/link.ld" "$here/start.c" "$here/main.c" "$root/mixer/alloc.c" "$root/model/fmath.c" \
    -Wl,--gc-sections -o "$out/alloc_m4.elf" -lc -lnosys 2>&1 | grep -v "is not implemented" || true
rm -f "$out/out.txt"
timeout 120 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial none \
    -chardev file,id=sh0,path="$out/out.txt" -semihosting-config enable=on,target=native,chardev=sh0 \
    -icount shift=3 -kernel "$out/alloc_m4.elf"
tr -d '\r' < "$out/out.txt" | awk '/ticks/ { t = $NF; sub(/ ticks [0-9]+$/, ""); printf "%-28s %6d ticks = %6d Cortex-M4 instructions\n", $0, t, t / 1.344; next } { print }'
