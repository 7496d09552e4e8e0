#!/bin/sh
# tests/bench/fc_m4/run.sh [OUT] - build the fc_step cost probe for the Cortex-M4
# (the same flight-stack sources and configuration as the M4 images, -O2, hard float; the SITL
# plant alongside, in soft double) and count fc_step's instructions in QEMU
# (netduinoplus2, -icount shift=3: ticks / 1.344): mean and worst of fc_step and of
# fc_step without its alloc_solve call (the allocator's own cost is alloc_m4's);
# and, for octo_x and the omnicopter losing rotor 1 in a hover, fc_step in the
# period that declares the failure and the worst period after it; and fc_init
# (set-up) for the three.
# Needs arm-none-eabi-gcc (+ newlib) and qemu-system-arm; says so and exits 0 if absent.
set -e
here=$(dirname "$0")
root=$here/../../..
out=${1:-build/fc_m4}
if ! command -v arm-none-eabi-gcc >/dev/null || ! command -v qemu-system-arm >/dev/null; then
    echo "fc_m4: SKIPPED (needs arm-none-eabi-gcc and qemu-system-arm)"; exit 0
fi
mkdir -p "$out"
# the shipped airframe files as C strings
{
    for a in quad_x octo_x omnicopter; do
        up=$(echo "$a" | tr 'a-z' 'A-Z')
        printf '#define AF_%s \\\n' "$up"
        sed 's/\\/\\\\/g; s/"/\\"/g; s/^/    "/; s/$/\\n" \\/' "$root/firmware/airframes/$a.af"
        echo '    ""'
    done
} > "$out/fc_m4_airframes.h"
srcs="$root/firmware/fc.c $root/firmware/cmd_source.c $root/firmware/bench_mode.c $root/firmware/controller.c $root/firmware/estimator.c $root/firmware/failsafe.c
      $root/firmware/params.c $root/firmware/telemetry.c $root/model/model_f.c $root/model/fmath.c
      $root/model/airframe.c $root/model/binary64.c $(ls $root/mixer/*.c)
      $root/firmware/filter.c $root/firmware/loop.c $root/firmware/link_frame.c $(ls $root/firmware/rc/*.c $root/firmware/mavlink/*.c)
      $root/model/model_d.c $root/host_sim/plant.c $root/host_sim/sensors.c $root/host_sim/sitl.c
      $root/host_sim/rc_sim.c $root/host_sim/cli.c"
# built with the M4 images' configuration (at most 8 rotors, no fixed-point
# mixer state: hal/stm32f4/firmware.mk), as the image that flies an octo is
defs=$(sed -n 's/^FW_DEFS_netduinoplus2 *:= *//p' "$root/hal/stm32f4/firmware.mk")
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 $defs \
    -ffp-contract=off -fno-math-errno -std=c11 -I"$root" -I"$out" -ffunction-sections -fdata-sections -nostartfiles \
    -T "$here/../alloc_m4/link.ld" "$here/../alloc_m4/start.c" "$here/main.c" $srcs \
    -Wl,--gc-sections -Wl,--wrap=alloc_solve -Wl,--wrap=alloc_solve_bounded -o "$out/fc_m4.elf" -lm -lc -lnosys 2>&1 | grep -v "is not implemented" || true
rm -f "$out/out.txt"
timeout 300 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial none \
    -chardev file,id=sh0,path="$out/out.txt" -semihosting-config enable=on,target=native,chardev=sh0 \
    -icount shift=3 -kernel "$out/fc_m4.elf"
if ! grep -q "^octo_x" "$out/out.txt" 2>/dev/null; then
    echo "FAILED: fc_step M4 probe did not finish"; exit 1
fi
# one table row per figure (the rows of make bench); "not flying" if the flight failed
tr -d '\r' < "$out/out.txt" | awk '
    /^[a-z]/ { af = $1; next }
    /state/ { if ($NF != 1) printf "fc_m4: %s not flying (state %d): figures below are not a flight\n", af, $NF; next }
    /failed rotors mask/ { if ($NF != 1) printf "fc_m4: %s: rotor 1 not declared failed (mask %d)\n", af, $NF; next }
    /ref8 ticks/ { printf "| fc_init M4 instructions, %-44s | %8d | instr | %-14s |\n", af, int($NF * 8 / 1.344 + 0.5), "-"; next }
    / ticks / { t = $NF; sub(/ ticks [0-9]+$/, ""); sub(/^ +/, ""); sub(/^fc_step /, ""); sub(/less alloc_solve/, "w/o alloc_solve");
                goal = af == "octo_x" && $0 !~ /w\/o/ ? "<= 8000 (octo)" : (af ~ /failure/ ? "< 12000 (loop)" : "-");
                printf "| fc_step M4 instructions, %-44s | %8d | instr | %-14s |\n", af " " $0, int(t / 1.344 + 0.5), goal }'
