#!/bin/sh
# tests/pil/pil_semihost.sh - the fast PIL link: the same netduinoplus2 (M4F) and netduino2 (M3)
# images with QEMU semihosting on, the link carried by SYS_READ/SYS_WRITE on two host FIFOs
# (hal/stm32f4/link_semihost.h) instead of USART1. The same checks as pil_echo.sh (lockstep
# duties bit-identical, injected errors counted, icount cost, fault disarm and reboot), plus
# HELLO's board flags naming the semihosting link and a throughput run of ~100-byte frames
# each way (frames/s printed, not asserted: no test fails because the machine is slow).
. tests/pil/lib.inc
need_tools "PIL over semihosting, netduinoplus2 + netduino2 in QEMU" arm-none-eabi-gcc qemu-system-arm
need_images || { bad "images build (make fw-images pil-host)"; finish; }
mkdir -p "$top/pil"
# run one pil_host session, echo its output, add its "N passed, M failed" to ours
session() {
    out=$("$@" 2>&1); st=$?
    echo "$out"
    line=$(echo "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -n 1)
    if [ -z "$line" ]; then fail=$((fail + 1)); return; fi
    pass=$((pass + $(echo "$line" | sed -E 's/^([0-9]+) passed.*/\1/')))
    f=$(echo "$line" | sed -E 's/^[0-9]+ passed, ([0-9]+) failed.*/\1/')
    [ "$st" -ne 0 ] && [ "$f" -eq 0 ] && f=1
    fail=$((fail + f))
}
session timeout -s KILL 120 "$top/host/pil_host" --machine netduinoplus2 --elf "$top/netduinoplus2/anyrotor.elf" \
    --board netduinoplus2 --link semihost --frames 2000 --rate 5000 --icount 3 --fault-test 21000 \
    --timeout 100 --log "$top/pil/qemu-semihost-netduinoplus2.log"
session timeout -s KILL 120 "$top/host/pil_host" --machine netduino2 --elf "$top/netduino2/anyrotor.elf" \
    --board netduino2 --link semihost --frames 500 --rate 2000 --icount 3 --fault-test 20000 \
    --timeout 100 --log "$top/pil/qemu-semihost-netduino2.log"
finish
