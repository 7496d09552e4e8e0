#!/bin/sh
# tests/pil/pil_netduino2.sh - netduino2 (STM32F205, Cortex-M3, no FPU) image in QEMU.
#
# Link: boots, 200 lockstep frames (soft-float duties bit-identical to the
# host's), icount cost measurement at 120 MHz, HardFault disarm and reboot.
# Flight: the image runs the fixed-point mixer (built with AR_MIXER_FIXED=1;
# mixer/mixer_fixed.h) and flies quad_x and octo_x against SITL with the same
# mixer (anyrotor fly --mixer fixed). Truth: integer arithmetic is exact and
# the remaining float32 code rounds alike on both sides, so every period's
# ESC commands and telemetry, and the whole CSV log, must match to the bit.
. tests/pil/lib.inc
need_tools "PIL netduino2 (Cortex-M3) in QEMU" arm-none-eabi-gcc qemu-system-arm
need_images || { bad "images build (make fw-images pil-host)"; finish; }
mkdir -p "$top/pil"
# TIM kernel = 2 x APB1 = 2 x 120/4 MHz = 60 MHz; 400 Hz needs /3 -> 20 MHz: 1000 us = 20000 ticks.
timeout -s KILL 120 "$top/host/pil_host" --machine netduino2 --elf "$top/netduino2/anyrotor.elf" \
    --board netduino2 --frames 200 --icount 0 --fault-test 20000 --timeout 90 \
    --log "$top/pil/qemu-netduino2.log" | sed 's/^[0-9]* passed, [0-9]* failed$/# link: &/' > "$top/pil/netduino2-link.txt"
cat "$top/pil/netduino2-link.txt"
line=$(sed -n 's/^# link: //p' "$top/pil/netduino2-link.txt")
lp=$(echo "$line" | sed -n 's/^\([0-9]*\) passed.*/\1/p'); lf=$(echo "$line" | sed -n 's/.*, \([0-9]*\) failed/\1/p')
pass=$((pass + ${lp:-0})); fail=$((fail + ${lf:-1}))

ar=$build/anyrotor
[ -x "$ar" ] || ar=$top/anyrotor
[ -x "$ar" ] || { bad "host tool $ar built"; finish; }
out=$top/pil/netduino2
mkdir -p "$out"
fixed_flight() { # airframe scenario duration
    name=m3-fixed-$1-$2 af=firmware/airframes/$1.af
    timeout -s KILL 150 "$ar" pil --board netduino2 --airframe "$af" --scenario "$2" --duration "$3" --seed 3 \
        --icount 3 --csv "$out/$name-pil.csv" --qemu-log "$out/$name-qemu.log" --timeout 130 \
        > "$out/$name-pil.txt" 2> "$out/$name-pil.err"
    prc=$?
    timeout -s KILL 120 "$ar" fly --airframe "$af" --scenario "$2" --duration "$3" --seed 3 --mixer fixed \
        --csv "$out/$name-fly.csv" > "$out/$name-fly.txt" 2>/dev/null
    sed -n 's/^\(  \(ESC\|telemetry\|fc_step\|target RAM\|mixer\)\)/# \1/p' "$out/$name-pil.txt"
    check "$name: anyrotor pil exits 0 (got $prc)" [ "$prc" -eq 0 ]
    check "$name: the host reference runs the fixed mixer" grep -q "^  mixer  *fixed" "$out/$name-pil.txt"
    check "$name: and so does anyrotor fly --mixer fixed" grep -q "^  mixer  *fixed" "$out/$name-fly.txt"
    check "$name: ESC commands bit-identical to SITL every period" grep -q "ESC commands vs SITL  *bit-identical (0 of" "$out/$name-pil.txt"
    check "$name: telemetry bit-identical to SITL every period" grep -q "telemetry vs SITL  *bit-identical (0 of" "$out/$name-pil.txt"
    check "$name: CSV log byte-identical to anyrotor fly --mixer fixed" cmp -s "$out/$name-pil.csv" "$out/$name-fly.csv"
    check "$name: the float SITL flies differently (the comparison can fail)" sh -c \
        "'$ar' fly --airframe '$af' --scenario '$2' --duration '$3' --seed 3 --mixer float --csv '$out/$name-float.csv' >/dev/null 2>&1 && ! cmp -s '$out/$name-pil.csv' '$out/$name-float.csv'"
}
fixed_flight quad_x hover 6
fixed_flight octo_x waypoints 12
"$ar" pil --board netduino2 --airframe firmware/airframes/quad_x.af --scenario hover --mixer nonsense > /dev/null 2>&1
check "pil --mixer nonsense is refused (exit 2)" [ $? -eq 2 ]
finish
