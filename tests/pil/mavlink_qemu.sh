#!/bin/sh
# tests/pil/mavlink_qemu.sh - a ground station that is not ours (node-mavlink
# 2.3.0, tests/mavlink/board.js) against the board image in QEMU over the
# image's MAVLink UART (netduinoplus2 USART2, QEMU's second -serial, bridged
# to UDP by QEMU's udp chardev):
#   1. the standalone image (built-in quad_x, no IMU in QEMU): HEARTBEAT
#      decodes, PARAM_REQUEST_LIST gives every index once with one count,
#      AF_MASS reads the airframe file's value, ARM is refused by the sensor
#      checks (COMMAND_ACK DENIED / TEMPORARILY_REJECTED) with a STATUSTEXT
#      saying why, still disarmed;
#   2. the same image with CRSF channel frames (board.js's own encoder) on its
#      RC UART (USART3, QEMU's third -serial, udp too): its CRSF telemetry
#      comes back with good CRCs, its flight-mode frame goes from failsafe
#      ("!FS!*") to "ANGL*" once our frames arrive (the receiver on the image
#      decodes them), the receiver's events reach the ground station, and its
#      arm switch does not arm without an IMU;
#   3. anyrotor hitl --mavlink udp:...: the HITL flight seen from the ground
#      station (armed by the scenario), its DISARM answered but not flown
#      (watch-only), and the HITL run still bit-identical to SITL (exit 0).
# Needs node and tests/mavlink/node_modules (cd tests/mavlink && npm ci);
# without them: SKIPPED, loudly.
. tests/pil/lib.inc
need_tools "MAVLink over the image's UART in QEMU" arm-none-eabi-gcc qemu-system-arm
if ! command -v node >/dev/null 2>&1 || [ ! -d tests/mavlink/node_modules/node-mavlink ]; then
    echo "SKIPPED: mavlink_qemu.sh (node or tests/mavlink/node_modules missing: cd tests/mavlink && npm ci)"
    mkdir -p "$build"
    echo "mavlink_qemu.sh: node-mavlink against the QEMU image (node or tests/mavlink/node_modules missing)" >>"$build/skipped.txt"
    echo "0 passed, 0 failed"
    exit 0
fi
need_images || { bad "images build (make fw-images)"; finish; }
ar=$build/anyrotor
[ -x "$ar" ] || ar=$top/anyrotor
[ -x "$ar" ] || { bad "host tool $ar built"; finish; }
elf=$(realpath "$top/netduinoplus2/anyrotor.elf")
out=$top/pil/mavlink
mkdir -p "$out"
for mode in qemu rc hitl; do
    if [ $mode != hitl ]; then node tests/mavlink/board.js $mode "$elf" > "$out/$mode.log" 2>&1
    else node tests/mavlink/board.js hitl "$(realpath "$ar")" "$elf" > "$out/$mode.log" 2>&1; fi
    rc=$?
    grep -E '^  (ok|FAIL) ' "$out/$mode.log" | sed "s/^  \(ok\|FAIL\)  *\(.*\)/\1 \2/" | while read -r v what; do
        echo "  $( [ "$v" = ok ] && echo 'ok   ' || echo 'FAIL ') $mode: $what"
    done
    pass=$((pass + $(grep -c '^  ok ' "$out/$mode.log")))
    f=$(grep -c '^  FAIL ' "$out/$mode.log")
    [ "$rc" -ne 0 ] && [ "$f" -eq 0 ] && { f=1; echo "  FAIL  $mode: board.js exited $rc"; tail -5 "$out/$mode.log"; }
    fail=$((fail + f))
done
finish
