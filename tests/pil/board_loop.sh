#!/bin/sh
# tests/pil/board_loop.sh - the standalone image boots and flies its own loop in
# QEMU (netduinoplus2, USART1 link): built-in airframe, own clock, no arming
# without an IMU, HITL switched on and off by the host (tests/pil/board_host.c).
. tests/pil/lib.inc
need_tools "standalone loop in QEMU" arm-none-eabi-gcc qemu-system-arm
need_images || { bad "images build (make fw-images)"; finish; }
[ -x "$top/host/board_host" ] || make --no-print-directory "$top/host/board_host" >/dev/null
mkdir -p "$top/pil"
timeout -s KILL 90 "$top/host/board_host" --machine netduinoplus2 --elf "$top/netduinoplus2/anyrotor.elf" \
    --log "$top/pil/board-loop-qemu.log" > "$top/pil/board-loop.txt" 2>&1
cat "$top/pil/board-loop.txt" | sed 's/^\([0-9]* passed, [0-9]* failed\)$/# board_host: \1/'
line=$(sed -n 's/^\([0-9]* passed, [0-9]* failed\)$/\1/p' "$top/pil/board-loop.txt")
lp=$(echo "$line" | sed -n 's/^\([0-9]*\) passed.*/\1/p'); lf=$(echo "$line" | sed -n 's/.*, \([0-9]*\) failed/\1/p')
pass=$((pass + ${lp:-0})); fail=$((fail + ${lf:-1}))

# the image's airframe is chosen at build time: AIRFRAME= embeds another file
out=$top/pil/af-build
rm -rf "$out"
make --no-print-directory BUILD="$out" fw-netduinoplus2 AIRFRAME=firmware/airframes/hexa_x.af > "$out.log" 2>&1
check "make firmware AIRFRAME=hexa_x.af builds" [ -f "$out/netduinoplus2/anyrotor.elf" ]
check "and the image holds hexa_x's text, not quad_x's" \
    sh -c "grep -aq '^name      hexa_x' '$out/netduinoplus2/anyrotor.bin' && ! grep -aq '^name      quad_x' '$out/netduinoplus2/anyrotor.bin'"
check "the default image holds quad_x's (the board file's default)" grep -aq '^name      quad_x' "$top/netduinoplus2/anyrotor.bin"
make --no-print-directory BUILD="$out" fw-netduinoplus2 AIRFRAME=firmware/airframes/none.af > "$out.log2" 2>&1
check "AIRFRAME= of a missing file fails the build" [ $? -ne 0 ]
rm -rf "$out"
finish
