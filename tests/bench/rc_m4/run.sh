#!/bin/sh
# tests/bench/rc_m4/run.sh [OUT] - build the RC path's cost probe for the Cortex-M4
# (firmware/rc/ as the M4 images build it, -Os, hard float) and count its
# instructions in QEMU (netduinoplus2, -icount shift=3: ticks / 1.344): a byte
# through rc_rx_feed and a period of rc_rx_step, mean and worst, CRSF and SBUS.
# Needs arm-none-eabi-gcc (+ newlib) and qemu-system-arm; says so and exits 0 if absent.
set -e
here=$(dirname "$0")
root=$here/../../..
out=${1:-build/rc_m4}
if ! command -v arm-none-eabi-gcc >/dev/null || ! command -v qemu-system-arm >/dev/null; then
    echo "rc_m4: SKIPPED (needs arm-none-eabi-gcc and qemu-system-arm)"; exit 0
fi
mkdir -p "$out"
defs=$(sed -n 's/^FW_DEFS_netduinoplus2 *:= *//p' "$root/hal/stm32f4/firmware.mk")
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os $defs \
    -ffp-contract=off -fno-math-errno -std=c11 -I"$root" -ffunction-sections -fdata-sections -nostartfiles \
    -T "$here/../alloc_m4/link.ld" "$here/../alloc_m4/start.c" "$here/main.c" $(ls "$root"/firmware/rc/*.c) \
    "$root/firmware/cmd_source.c" "$root/model/fmath.c" \
    -Wl,--gc-sections -o "$out/rc_m4.elf" -lc -lnosys 2>&1 | grep -v "is not implemented" || true
rm -f "$out/out.txt"
timeout 300 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial none \
    -chardev file,id=sh0,path="$out/out.txt" -semihosting-config enable=on,target=native,chardev=sh0 \
    -icount shift=3 -kernel "$out/rc_m4.elf"
if ! grep -q "^sbus" "$out/out.txt" 2>/dev/null; then
    echo "FAILED: RC M4 probe did not finish"; exit 1
fi
tr -d '\r' < "$out/out.txt" | awk '
    /^[a-z]/ { p = $1; next }
    /stage/ { if ($NF != 0) printf "rc_m4: %s link not up (stage %d): figures below are not a link\n", p, $NF; next }
    /sizeof/ { printf "| RC path state (rc_rx_t), %-30s | %6d | B     | -              |\n", p, $NF; next }
    / ticks / { t = $NF; sub(/ ticks [0-9]+$/, ""); sub(/^ +/, "");
                printf "| RC path M4 instructions, %-30s | %6d | instr | -              |\n", p " " $0, int(t / 1.344 + 0.5) }'
