#!/bin/sh
# tests/pil/loop_bits.sh - the loop body gives the same bits on the host and on
# the Cortex-M4: tests/pil/loop_bits/stream.c (a synthetic closed-loop flight
# through loop_step: IMU filters with moving rotor notches, command selection,
# fc_step) built for the host (-ffp-contract=off, as SITL) and for the M4
# (hard float, the M4 images' configuration, run in QEMU); the hashes of every
# period's ESC values, duties, filtered IMU and failsafe state must agree, for
# quad_x and octo_x at 1 and 8 kHz. Truth: the other machine's run.
. tests/pil/lib.inc
need_tools "loop body bits (host vs Cortex-M4)" arm-none-eabi-gcc qemu-system-arm
here=tests/pil/loop_bits
out=$top/loop_bits
mkdir -p "$out"
srcs="firmware/fc.c firmware/bench_mode.c firmware/controller.c firmware/estimator.c firmware/failsafe.c
      firmware/params.c firmware/telemetry.c firmware/cmd_source.c firmware/filter.c firmware/loop.c
      $(ls firmware/rc/*.c firmware/mavlink/*.c)
      model/model_f.c model/fmath.c model/airframe.c model/binary64.c $(ls mixer/*.c) $here/stream.c"
{
    for a in quad_x octo_x; do
        up=$(echo "$a" | tr 'a-z' 'A-Z')
        printf '#define AF_%s \\\n' "$up"
        sed 's/\\/\\\\/g; s/"/\\"/g; s/^/    "/; s/$/\\n" \\/' "firmware/airframes/$a.af"
        echo '    ""'
    done
} > "$out/loop_bits_airframes.h"
check "host build" cc -std=c11 -D_POSIX_C_SOURCE=200809L -Wall -Wextra -Werror -O2 -ffp-contract=off -fno-math-errno \
    -I. $here/host_main.c $srcs -o "$out/loop_bits_host" -lm
defs=$(sed -n 's/^FW_DEFS_netduinoplus2 *:= *//p' hal/stm32f4/firmware.mk)
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 $defs -Wall -Wextra \
    -ffp-contract=off -fno-math-errno -std=c11 -I. -I"$out" -ffunction-sections -fdata-sections -nostartfiles \
    -T tests/bench/alloc_m4/link.ld tests/bench/alloc_m4/start.c $here/m4_main.c $srcs \
    -Wl,--gc-sections -o "$out/loop_bits.elf" -lc -lnosys 2>&1 | grep -v "is not implemented" | grep . && bad "M4 build clean" || ok "M4 build"
"$out/loop_bits_host" firmware/airframes/quad_x.af firmware/airframes/octo_x.af > "$out/host.txt"
rm -f "$out/m4.txt"
timeout 600 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial none \
    -chardev file,id=sh0,path="$out/m4.txt" -semihosting-config enable=on,target=native,chardev=sh0 \
    -kernel "$out/loop_bits.elf"
tr -d '\r' < "$out/m4.txt" | grep -v '^done' > "$out/m4_lines.txt"
check "M4 run finished" grep -q '^done' "$out/m4.txt"
check "4 runs on each side" test "$(wc -l < "$out/host.txt")" -eq 4 -a "$(wc -l < "$out/m4_lines.txt")" -eq 4
while read -r name rate hash state; do
    m4=$(grep "^$name $rate " "$out/m4_lines.txt" | cut -d' ' -f3)
    check "$name $rate Hz: M4 hash $m4 = host $hash" test "$m4" = "$hash"
    check "$name $rate Hz: the flight stack armed (state $state)" test "$state" -ne 0
done < "$out/host.txt"
finish
