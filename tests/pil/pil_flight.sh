#!/bin/sh
# tests/pil/pil_flight.sh - anyrotor pil: the firmware image in QEMU flies the SITL plant.
#
# Truth: SITL (anyrotor fly) with the same airframe, scenario and seed. The
# firmware is float32 code built with -ffp-contract=off and its own math
# kernels on both sides, so the Cortex-M4F (hardware float) and the Cortex-M3
# (soft float) must compute every period's ESC commands and telemetry to the
# bit: anyrotor pil compares each period against the host's fc_step on the
# same input, and the CSV logs of pil and fly (plant state, duties, telemetry)
# must be byte-identical. Also: the airframe crossed the link and was parsed
# on the target (FC_READY), the summary names the target, a missing image
# is a clear error. Flights: quad_x hover (8 s) and waypoints (30 s) on the
# M4F, octo_x hover on the M4F, quad_x hover on the M3.
. tests/pil/lib.inc
need_tools "PIL flight (anyrotor pil) in QEMU" arm-none-eabi-gcc qemu-system-arm
need_images || { bad "images build (make fw-images)"; finish; }
ar=$build/anyrotor
[ -x "$ar" ] || ar=$top/anyrotor
[ -x "$ar" ] || { bad "host tool $ar built"; finish; }
out=$top/pil/flight
mkdir -p "$out"

flight() { # name board airframe scenario duration
    name=$1 board=$2 af=firmware/airframes/$3.af sc=$4 dur=$5
    timeout -s KILL 120 "$ar" pil --board "$board" --airframe "$af" --scenario "$sc" --duration "$dur" \
        --seed 7 --csv "$out/$name-pil.csv" --qemu-log "$out/$name-qemu.log" --timeout 100 \
        > "$out/$name-pil.txt" 2> "$out/$name-pil.err"
    prc=$?
    mixer=float; [ "$board" = netduino2 ] && mixer=fixed   # the image's mixer (AR_MIXER_FIXED)
    timeout -s KILL 120 "$ar" fly --airframe "$af" --scenario "$sc" --duration "$dur" --seed 7 --mixer $mixer \
        --csv "$out/$name-fly.csv" > "$out/$name-fly.txt" 2>/dev/null
    sed -n 's/^\(  \(ESC\|telemetry\|target\|link\|fc_step\)\)/# \1/p' "$out/$name-pil.txt"
    sed -n 's/^pil: /# /p' "$out/$name-pil.err"
    check "$name: anyrotor pil exits 0 (got $prc)" [ "$prc" -eq 0 ]
    check "$name: ESC commands bit-identical to SITL every period" grep -q "ESC commands vs SITL  *bit-identical (0 of" "$out/$name-pil.txt"
    check "$name: telemetry bit-identical to SITL every period" grep -q "telemetry vs SITL  *bit-identical (0 of" "$out/$name-pil.txt"
    periods=$(sed -n 's/.*link  *[A-Za-z0-9]*, \([0-9]*\) periods.*/\1/p' "$out/$name-pil.txt")
    want=$(awk -v d="$dur" 'BEGIN { printf "%d", d * 1000 + 0.5 }')
    check "$name: $periods periods flown on the target, $want wanted" [ "${periods:-0}" -eq "$want" ]
    check "$name: CSV log byte-identical to anyrotor fly's" cmp -s "$out/$name-pil.csv" "$out/$name-fly.csv"
    # the metric lines (everything before the PIL-only lines) match fly's
    sed -n '2,/final state/p' "$out/$name-pil.txt" > "$out/$name-pil.metrics"
    sed -n '2,/final state/p' "$out/$name-fly.txt" > "$out/$name-fly.metrics"
    check "$name: summary metrics identical to fly's" \
        sh -c "grep -q 'position error' '$out/$name-pil.metrics' && cmp -s '$out/$name-pil.metrics' '$out/$name-fly.metrics'"
}

flight m4-quad-hover netduinoplus2 quad_x hover 8
check "m4-quad-hover: the target is the STM32F405 on the semihosting link" \
    grep -q "target  *netduinoplus2 (STM32F405).*" "$out/m4-quad-hover-pil.txt"
flight m4-quad-waypoints netduinoplus2 quad_x waypoints 30
flight m4-octo-hover netduinoplus2 octo_x hover 8
flight m3-quad-hover netduino2 quad_x hover 8
check "m3-quad-hover: the target is the STM32F205" grep -q "target  *netduino2 (STM32F205)" "$out/m3-quad-hover-pil.txt"

"$ar" pil --airframe firmware/airframes/quad_x.af --scenario hover --elf "$out/missing.elf" > /dev/null 2> "$out/missing.err"
mrc=$?
check "a missing image: exit 1 with a message naming it (got $mrc)" sh -c "[ $mrc -eq 1 ] && grep -q missing.elf '$out/missing.err'"
"$ar" pil --airframe firmware/airframes/quad_x.af --scenario hover --board omnibusf4 > /dev/null 2>&1
check "a board QEMU does not model is refused (exit 2)" [ $? -eq 2 ]
finish
