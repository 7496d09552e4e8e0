#!/bin/sh
# tests/pil/hitl_flight.sh - anyrotor hitl: the board's own flight loop (the
# standalone image, booted on its built-in airframe) switched to HITL and flown
# against the SITL plant in QEMU.
#
# Truth: SITL (anyrotor fly) with the same airframe, scenario and seed. Every
# period the host sends SITL's own loop sample (eRPM as bidirectional DShot
# reports it, battery, position) with the IMU turned into the board's sensor
# frame through the mounting the board reports (exact: axis swaps and sign
# flips), and the scenario's command as the link's command frame; the board's
# loop body (filters, command selection, fc_step) answers. Its ESC commands and
# telemetry must equal the host's loop body on the same sample to the bit,
# every period (M4F hardware float; M3 soft float with the fixed-point
# mixer), and the whole CSV log (plant state, duties, telemetry) must be
# byte-identical to anyrotor fly's. The netduino boards' mountings are not the
# identity (yaw 180 and yaw 90), so a rotation wrong on either side would
# differ from fly. Also: the board booted on its built-in airframe before the
# host took it to HITL, the loop counters (icount runs: none overrun, missed,
# late), the same flight through a serial port (a pty) with the outputs held
# disarmed, the loop-rate setting over it (anyrotor loop-rate, status), armed at the end of the hover it refuses a parameter save and a HITL
# restart, a 2 kHz loop, refusals of a bad loop rate, an unknown board, a
# missing image.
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
    rate=1000 icount=""
    [ "$1" = --rate-hz ] && rate=$2
    case " $* " in *" --icount "*) icount=1;; esac
    timeout -s KILL 120 "$ar" fly --airframe "$af" --scenario "$sc" --duration "$dur" --seed 7 --mixer $mixer \
        --csv "$out/$name-fly.csv" > "$out/$name-fly.txt" 2>/dev/null
    sed -n 's/^\(  \(ESC\|telemetry\|board\|link\|period\|IMU\)\)/# \1/p' "$out/$name-hitl.txt"
    sed -n 's/^hitl: /# /p' "$out/$name-hitl.err"
    check "$name: anyrotor hitl exits 0 (got $hrc)" [ "$hrc" -eq 0 ]
    check "$name: ESC commands bit-identical to SITL every period" grep -q "ESC commands vs SITL  *bit-identical (0 of" "$out/$name-hitl.txt"
    check "$name: telemetry bit-identical to SITL every period" grep -q "telemetry vs SITL  *bit-identical (0 of" "$out/$name-hitl.txt"
    periods=$(sed -n 's/.*link  *[A-Za-z0-9]*, \([0-9]*\) periods.*/\1/p' "$out/$name-hitl.txt")
    want=$(awk -v d="$dur" -v r="$rate" 'BEGIN { printf "%d", d * r + 0.5 }')
    check "$name: $periods periods flown by the board's loop, $want wanted" [ "${periods:-0}" -eq "$want" ]
    check "$name: the board's loop counted them" grep -q "board loop  *mode 3, $want periods," "$out/$name-hitl.txt"
    [ -n "$icount" ] && check "$name: (icount) none overran, none missed, none late" \
        grep -q "board loop  *mode 3, $want periods, 0 overruns, 0 missed, 0 late" "$out/$name-hitl.txt"
    check "$name: the board booted its built-in airframe on its own" \
        grep -q "at boot  *built-in airframe quad_x, loop 1000 Hz, mode 1" "$out/$name-hitl.txt"
    if [ "$rate" -eq 1000 ]; then
        check "$name: CSV log byte-identical to anyrotor fly's" cmp -s "$out/$name-hitl.csv" "$out/$name-fly.csv"
        sed -n '2,/final state/p' "$out/$name-hitl.txt" > "$out/$name-hitl.metrics"
        sed -n '2,/final state/p' "$out/$name-fly.txt" > "$out/$name-fly.metrics"
        check "$name: summary metrics identical to fly's" \
            sh -c "grep -q 'position error' '$out/$name-hitl.metrics' && cmp -s '$out/$name-hitl.metrics' '$out/$name-fly.metrics'"
    fi
}

flight m4-quad-hover netduinoplus2 quad_x hover 8 --icount 3
check "m4-quad-hover: the board's mounting is yaw 180 (the Omnibus F4's), reported by the board" \
    grep -q "IMU mounting  *body = \[-1 0 0; 0 -1 0; 0 0 1\]" "$out/m4-quad-hover-hitl.txt"
check "m4-quad-hover: armed at the end, the board refuses a parameter save and a HITL restart" \
    grep -q "armed interlocks  *parameter save refused (-7), HITL restart refused (-104)" "$out/m4-quad-hover-hitl.txt"
check "m4-quad-hover: QEMU: the ESC outputs are driven in HITL" \
    grep -q "board  *netduinoplus2 (STM32F405).*driven in HITL" "$out/m4-quad-hover-hitl.txt"
flight m4-hexa-motor-failure netduinoplus2 hexa_x motor-failure 9
check "m4-hexa-motor-failure: the failure was detected" \
    grep -q "detect_s  *0\.0[0-9]* s" "$out/m4-hexa-motor-failure-hitl.txt"
flight m4-quad-hover-2k netduinoplus2 quad_x hover 3 --rate-hz 2000
flight m3-quad-hover netduino2 quad_x hover 8 --icount 3
check "m3-quad-hover: the host reference runs the fixed mixer" grep -q "^  mixer  *fixed" "$out/m3-quad-hover-hitl.txt"
check "m3-quad-hover: the board's mounting is yaw 90" \
    grep -q "IMU mounting  *body = \[0 -1 0; 1 0 0; 0 0 1\]" "$out/m3-quad-hover-hitl.txt"
flight m3-hexa-motor-failure netduino2 hexa_x motor-failure 9

# --port: the same run through a serial port, here QEMU's USART1 on a pty (the
# host's termios code, as for /dev/ttyUSB0; ~15 periods/s: 0.1 s of flight). Not
# emulated as far as the host knows: without --props-off-ok the board holds its
# ESC outputs disarmed, and its commands still come back and fly the plant.
dir=$(mktemp -d /tmp/anyrotor-hitl-pty-XXXXXX)
timeout -s KILL 60 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial pty \
    -kernel "$top/netduinoplus2/anyrotor.elf" > "$dir/qemu.log" 2>&1 &
qpid=$!
pty=""
for i in 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20; do
    pty=$(sed -n 's/.*redirected to \(\/dev\/pts\/[0-9]*\).*/\1/p' "$dir/qemu.log" 2>/dev/null)
    [ -n "$pty" ] && break
    sleep 0.25
done
if [ -n "$pty" ]; then
    timeout -s KILL 50 "$ar" hitl --port "$pty" --airframe firmware/airframes/quad_x.af --scenario hover --duration 0.1 \
        --seed 7 --csv "$out/port-hitl.csv" > "$out/port-hitl.txt" 2> "$out/port-hitl.err"
    prc=$?
    "$ar" fly --airframe firmware/airframes/quad_x.af --scenario hover --duration 0.1 --seed 7 --csv "$out/port-fly.csv" \
        > /dev/null 2>&1
    sed -n 's/^\(  \(ESC\|board\|link\)\)/# \1/p' "$out/port-hitl.txt"
    check "--port (a pty): anyrotor hitl exits 0 (got $prc)" [ "$prc" -eq 0 ]
    check "--port: ESC commands bit-identical to SITL, 100 periods" \
        grep -q "ESC commands vs SITL  *bit-identical (0 of 100 periods" "$out/port-hitl.txt"
    check "--port: CSV log byte-identical to anyrotor fly's" cmp -s "$out/port-hitl.csv" "$out/port-fly.csv"
    check "--port: without --props-off-ok the outputs are held disarmed" \
        grep -q "board  *netduinoplus2 (STM32F405).*held disarmed in HITL" "$out/port-hitl.txt"
    # the loop-rate setting over the same port: refused with nothing stored, then
    # stored with an uploaded airframe, and the board's loop runs at it
    sleep 0.5   # HITL's timeout: the board is out of HITL
    "$ar" loop-rate --port "$pty" --rate-hz 4000 > "$out/rate1.txt" 2>&1
    check "loop-rate with no airframe stored: refused (exit 1)" sh -c "[ $? -eq 1 ] && grep -q 'anyrotor upload first' '$out/rate1.txt'"
    "$ar" upload --port "$pty" --airframe firmware/airframes/quad_x.af > "$out/upload.txt" 2>&1
    check "upload quad_x (exit 0)" [ $? -eq 0 ]
    "$ar" loop-rate --port "$pty" --rate-hz 4000 > "$out/rate2.txt" 2>&1
    check "loop-rate 4000 stored (exit 0)" [ $? -eq 0 ]
    "$ar" status --port "$pty" > "$out/status.txt" 2>&1
    check "status: the board's loop runs at 4000 Hz on the stored quad_x" \
        sh -c "grep -q 'loop  *4000 Hz' '$out/status.txt' && grep -q 'airframe  *quad_x' '$out/status.txt'"
else
    bad "QEMU put USART1 on a pty"
fi
kill "$qpid" 2>/dev/null; wait "$qpid" 2>/dev/null; rm -rf "$dir"

"$ar" hitl --port /dev/null/none --airframe firmware/airframes/quad_x.af --scenario hover > /dev/null 2>&1
check "--port of no device: exit 1 with the reason" [ $? -eq 1 ]
"$ar" hitl --board netduinoplus2 --port /dev/ttyUSB0 --airframe firmware/airframes/quad_x.af --scenario hover > /dev/null 2>&1
check "--board and --port together are refused (exit 2)" [ $? -eq 2 ]
"$ar" hitl --board netduinoplus2 --airframe firmware/airframes/quad_x.af --scenario hover --rate-hz 3000 > /dev/null 2>&1
check "a loop rate other than 1/2/4/8 kHz is refused (exit 2)" [ $? -eq 2 ]
"$ar" hitl --board omnibusf4 --airframe firmware/airframes/quad_x.af --scenario hover > /dev/null 2>&1
check "a board QEMU does not model is refused (exit 2)" [ $? -eq 2 ]
"$ar" hitl --airframe firmware/airframes/quad_x.af --scenario hover --elf "$out/missing.elf" > /dev/null 2> "$out/missing.err"
mrc=$?
check "a missing image: exit 1 (got $mrc)" [ $mrc -eq 1 ]
finish
