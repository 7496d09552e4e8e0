#!/bin/sh
# tests/pil/hitl_flight.sh - anyrotor hitl: the board's own flight loop (the
# standalone image, booted on its built-in airframe) switched to HITL and flown
# against the SITL plant in QEMU.
#
# Truth: SITL. Every period the host turns the plant's readings into the
# board's terms (IMU in the sensor frame through the board's own mounting
# rotation, reported by the board; rotor speeds as eRPM; battery) and runs the
# same period code (firmware/period.h) on them; the board's ESC commands and
# telemetry must equal that to the bit, every period (M4F hardware float and
# M3 soft float with the fixed-point mixer alike). Independently, the flight
# summary (position and attitude error, motor-failure detection time, height
# lost, energy) must agree with `anyrotor fly`'s of the same scenario and seed
# to 2 % + 0.002 in every number (not to the bit: the eRPM the board reads is
# the plant's speed through a float conversion and back), and the
# netduino boards' mountings are not the identity (CW180, CW90), so a wrong
# rotation on either side would not fly. Also: HITL is refused at a bad loop
# rate, the summary shows the loop counters, a 2 kHz loop flies.
. tests/pil/lib.inc
need_tools "HITL flight (anyrotor hitl) in QEMU" arm-none-eabi-gcc qemu-system-arm
need_images || { bad "images build (make fw-images)"; finish; }
ar=$build/anyrotor
[ -x "$ar" ] || ar=$top/anyrotor
[ -x "$ar" ] || { bad "host tool $ar built"; finish; }
out=$top/pil/hitl
mkdir -p "$out"

flight() { # name board airframe scenario duration [extra hitl options]
    name=$1 board=$2 af=firmware/airframes/$3.af sc=$4 dur=$5
    shift 5
    timeout -s KILL 120 "$ar" hitl --board "$board" --airframe "$af" --scenario "$sc" --duration "$dur" \
        --seed 7 --csv "$out/$name-hitl.csv" --qemu-log "$out/$name-qemu.log" --timeout 100 "$@" \
        > "$out/$name-hitl.txt" 2> "$out/$name-hitl.err"
    hrc=$?
    mixer=float; [ "$board" = netduino2 ] && mixer=fixed
    rate=1000
    [ "$1" = --rate-hz ] && rate=$2
    timeout -s KILL 120 "$ar" fly --airframe "$af" --scenario "$sc" --duration "$dur" --seed 7 --mixer $mixer \
        > "$out/$name-fly.txt" 2>/dev/null
    sed -n 's/^\(  \(ESC\|telemetry\|board\|link\|period\|IMU\)\)/# \1/p' "$out/$name-hitl.txt"
    sed -n 's/^hitl: /# /p' "$out/$name-hitl.err"
    check "$name: anyrotor hitl exits 0 (got $hrc)" [ "$hrc" -eq 0 ]
    check "$name: ESC commands bit-identical to SITL every period" grep -q "ESC commands vs SITL  *bit-identical (0 of" "$out/$name-hitl.txt"
    check "$name: telemetry bit-identical to SITL every period" grep -q "telemetry vs SITL  *bit-identical (0 of" "$out/$name-hitl.txt"
    periods=$(sed -n 's/.*link  *[A-Za-z0-9]*, \([0-9]*\) periods.*/\1/p' "$out/$name-hitl.txt")
    want=$(awk -v d="$dur" -v r="$rate" 'BEGIN { printf "%d", d * r + 0.5 }')
    check "$name: $periods periods flown by the board's loop, $want wanted" [ "${periods:-0}" -eq "$want" ]
    check "$name: the board's loop counted them, none late" \
        grep -q "board loop  *mode 3, $want periods, 0 overruns" "$out/$name-hitl.txt"
    check "$name: the board booted its built-in airframe on its own" \
        grep -q "at boot  *built-in airframe quad_x, loop 1000 Hz, mode 1" "$out/$name-hitl.txt"
    if [ "$rate" -eq 1000 ]; then
        # the metric lines (everything up to the final state) agree with fly's, number by number
        sed -n '2,/final state/p' "$out/$name-hitl.txt" > "$out/$name-hitl.metrics"
        sed -n '2,/final state/p' "$out/$name-fly.txt" > "$out/$name-fly.metrics"
        check "$name: flight summary agrees with anyrotor fly's (2 % + 0.002 in every number)" \
            sh -c "grep -q 'position error' '$out/$name-hitl.metrics' && paste -d '|' '$out/$name-hitl.metrics' '$out/$name-fly.metrics' | awk -F'|' '
                { na = split(\$1, a, \" \"); nb = split(\$2, b, \" \"); if (na != nb) bad = 1
                  for (i = 1; i <= na; i++) if (a[i] ~ /^-?[0-9.]+\$/ && b[i] ~ /^-?[0-9.]+\$/) {
                      d = a[i] - b[i]; if (d < 0) d = -d; m = b[i] < 0 ? -b[i] : b[i]
                      if (d > 0.002 + 0.02 * m) bad = 1
                  } else if (a[i] != b[i]) bad = 1 }
                END { exit bad }'"
    fi
}

flight m4-quad-hover netduinoplus2 quad_x hover 8
check "m4-quad-hover: the board's mounting is CW180, reported by the board" \
    grep -q "IMU mounting  *body = \[-1 0 0; 0 -1 0; 0 0 1\]" "$out/m4-quad-hover-hitl.txt"
check "m4-quad-hover: QEMU: the ESC outputs are driven in HITL" \
    grep -q "board  *netduinoplus2 (STM32F405).*driven in HITL" "$out/m4-quad-hover-hitl.txt"
flight m4-hexa-motor-failure netduinoplus2 hexa_x motor-failure 9
check "m4-hexa-motor-failure: the failure was detected" \
    grep -q "detect_s  *0\.0[0-9]* s" "$out/m4-hexa-motor-failure-hitl.txt"
flight m4-quad-hover-2k netduinoplus2 quad_x hover 3 --rate-hz 2000
flight m3-quad-hover netduino2 quad_x hover 8 --icount 3
check "m3-quad-hover: the host reference runs the fixed mixer" grep -q "^  mixer  *fixed" "$out/m3-quad-hover-hitl.txt"
check "m3-quad-hover: the board's mounting is CW90" \
    grep -q "IMU mounting  *body = \[0 -1 0; 1 0 0; 0 0 1\]" "$out/m3-quad-hover-hitl.txt"
flight m3-hexa-motor-failure netduino2 hexa_x motor-failure 9

"$ar" hitl --board netduinoplus2 --airframe firmware/airframes/quad_x.af --scenario hover --rate-hz 3000 > /dev/null 2>&1
check "a loop rate other than 1/2/4/8 kHz is refused (exit 2)" [ $? -eq 2 ]
"$ar" hitl --board omnibusf4 --airframe firmware/airframes/quad_x.af --scenario hover > /dev/null 2>&1
check "a board QEMU does not model is refused (exit 2)" [ $? -eq 2 ]
"$ar" hitl --airframe firmware/airframes/quad_x.af --scenario hover --elf "$out/missing.elf" > /dev/null 2> "$out/missing.err"
mrc=$?
check "a missing image: exit 1 (got $mrc)" [ $mrc -eq 1 ]
finish
