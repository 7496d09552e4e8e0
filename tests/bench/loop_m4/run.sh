#!/bin/sh
# tests/bench/loop_m4/run.sh [OUT] - build the standalone loop's cost probe for
# the Cortex-M4 (the flight-stack and loop-body sources with the M4 images'
# configuration, -O2, hard float; the SITL plant alongside, in soft double) and
# count the instructions of each period's work in QEMU (netduinoplus2,
# -icount shift=3: ticks / 1.344): loop_step, the DShot outputs and the link's
# background work when it lands, at 1, 2, 4 and 8 kHz for quad_x and octo_x
# (tests/bench/loop_m4/main.c). One table row per rate and airframe: mean and
# worst per period; the goal is the octo at 8 kHz, worst <= 12,000.
# Needs arm-none-eabi-gcc (+ newlib) and qemu-system-arm; says so and exits 0 if absent.
set -e
here=$(dirname "$0")
root=$here/../../..
out=${1:-build/loop_m4}
if ! command -v arm-none-eabi-gcc >/dev/null || ! command -v qemu-system-arm >/dev/null; then
    echo "loop_m4: SKIPPED (needs arm-none-eabi-gcc and qemu-system-arm)"; exit 0
fi
mkdir -p "$out"
{
    for a in quad_x octo_x; do
        up=$(echo "$a" | tr 'a-z' 'A-Z')
        printf '#define AF_%s \\\n' "$up"
        sed 's/\\/\\\\/g; s/"/\\"/g; s/^/    "/; s/$/\\n" \\/' "$root/firmware/airframes/$a.af"
        echo '    ""'
    done
} > "$out/loop_m4_airframes.h"
srcs="$root/firmware/fc.c $root/firmware/bench_mode.c $root/firmware/controller.c $root/firmware/estimator.c
      $root/firmware/failsafe.c $root/firmware/params.c $root/firmware/telemetry.c $root/firmware/cmd_source.c
      $root/firmware/filter.c $root/firmware/loop.c $root/firmware/link_frame.c $(ls $root/firmware/rc/*.c $root/firmware/mavlink/*.c)
      $root/model/model_f.c $root/model/fmath.c $root/model/airframe.c $root/model/binary64.c $(ls $root/mixer/*.c)
      $root/model/model_d.c $root/host_sim/plant.c $root/host_sim/sensors.c $root/host_sim/sitl.c
      $root/host_sim/rc_sim.c $root/host_sim/cli.c"
defs=$(sed -n 's/^FW_DEFS_netduinoplus2 *:= *//p' "$root/hal/stm32f4/firmware.mk")
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 $defs \
    -ffp-contract=off -fno-math-errno -std=c11 -I"$root" -I"$out" -ffunction-sections -fdata-sections -nostartfiles \
    -T "$here/../alloc_m4/link.ld" "$here/../alloc_m4/start.c" "$here/main.c" $srcs \
    -Wl,--gc-sections -Wl,--wrap=loop_step -Wl,--wrap=fc_step -o "$out/loop_m4.elf" -lm -lc -lnosys 2>&1 | grep -v "is not implemented" || true
rm -f "$out/out.txt"
timeout 1200 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial none \
    -chardev file,id=sh0,path="$out/out.txt" -semihosting-config enable=on,target=native,chardev=sh0 \
    -icount shift=3 -kernel "$out/loop_m4.elf"
if ! grep -q "^done" "$out/out.txt" 2>/dev/null; then
    echo "FAILED: loop M4 probe did not finish"; exit 1
fi
tr -d '\r' < "$out/out.txt" | awk '
    function ins(t) { return int(t / 1.344 + 0.5) }
    /^[a-z]+_x Hz/ { af = $1; hz = $3; next }
    /state/ { if ($NF != 1) printf "loop_m4: %s at %d Hz not flying (state %d): figures below are not a flight\n", af, hz, $NF; next }
    /period mean/ { mean = $NF; next }
    /period worst/ { worst = $NF; next }
    /less fc_step mean/ { over = $NF; next }
    /background mean/ {
        goal = (af == "octo_x" && hz == 8000) ? "<= 12000 (octo)" : "-";
        what = sprintf("%s %d Hz", af, hz);
        printf "| loop period M4 instructions, %-13s mean  | %6d | instr | -              |\n", what, ins(mean);
        printf "| loop period M4 instructions, %-13s worst | %6d | instr | %-14s |\n", what, ins(worst), goal;
        if (hz == 8000) {
            printf "|   of it: loop body around fc_step, %-13s | %6d | instr | -              |\n", what, ins(over);
            # the link work of 20 ms against the idle time of 20 ms (168 MHz, 1 instr ~ 1 cycle)
            idle = (168000000 / hz - ins(mean)) * hz / 50;
            printf "|   link background per 20 ms, %-13s       | %6d | instr | < idle %d |\n", what, ins($NF), idle;
        }
    }'
