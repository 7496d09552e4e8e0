#!/bin/sh
# tests/pil/serial_pty.sh - anyrotor status / upload through a pseudo-terminal to the
# netduinoplus2 image in QEMU (its link USART1 on `-serial pty`): the host opens the
# pty by path with the same termios code that opens /dev/ttyACM0 on a bench.
# Truths: the image's board and link protocol (hal/boards/netduinoplus2.h,
# LINK_PROTOCOL_VERSION 4); the shipped airframes' names; a copy of quad_x.af
# whose line 18 (mass) is made unparsable must be refused at line 18 with the
# stored airframe unchanged; an upload cut off after 3 chunks must leave the
# stored airframe unchanged. QEMU drops flash writes: this board's store is RAM
# (hal/boards/netduinoplus2.h); the flash path is tested on the host
# (tests/test_hal_param_store.c). bench --port: the board steps the profile on
# its own clock (500 Hz) and ends "done" with its outputs disarmed; when the
# host goes silent it aborts "link-lost" on its own; the log is the bench log
# v1 that benchfit reads (QEMU has no bidirectional DShot: the eRPM column is
# empty, which benchfit reports by name).
. tests/pil/lib.inc
need_tools "serial port over a pty to QEMU (status, upload)" arm-none-eabi-gcc qemu-system-arm
need_images || { bad "images build (make fw-images)"; finish; }
ar=$build/anyrotor
[ -x "$ar" ] || ar=$top/anyrotor
dir=$(mktemp -d /tmp/anyrotor-pty-XXXXXX)
log=$dir/qemu.log
timeout -s KILL 60 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial pty \
    -kernel "$top/netduinoplus2/anyrotor.elf" > "$log" 2>&1 &
qpid=$!
cleanup() { kill "$qpid" 2>/dev/null; wait "$qpid" 2>/dev/null; rm -rf "$dir"; }
trap cleanup EXIT
pty=""
for i in 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20; do
    pty=$(sed -n 's/.*redirected to \(\/dev\/pts\/[0-9]*\).*/\1/p' "$log" 2>/dev/null)
    [ -n "$pty" ] && break
    sleep 0.25
done
check "QEMU put USART1 on a pty ($pty)" [ -n "$pty" -a -c "$pty" ]
[ -n "$pty" ] || finish

out=$dir/out; err=$dir/err
run() { "$ar" "$@" > "$out" 2> "$err"; echo $? > "$dir/rc"; }
rc() { cat "$dir/rc"; }
has() { grep -q -- "$1" "$out" "$err"; }

run status --port "$pty"
check "status answers (exit 0, got $(rc))" [ "$(rc)" -eq 0 ]
check "status: board netduinoplus2, STM32F405" has "netduinoplus2 (STM32F405"
check "status: link protocol 4 and the firmware version" has "link protocol 4"
check "status: nothing stored after a cold boot" has "none stored"
check "status: battery 'no data' (never 0 V), arming disarmed" sh -c "grep -q 'battery        no data' $out && grep -q 'disarmed' $out"

run upload --port "$pty:460800" --airframe firmware/airframes/quad_x.af
check "upload quad_x.af (exit 0, got $(rc))" [ "$(rc)" -eq 0 ]
check "the board answers with what it stored: quad_x, its size" has "stored         quad_x ($(wc -c < firmware/airframes/quad_x.af) bytes"
run status --port "$pty"
check "status shows the stored airframe quad_x" has "airframe       quad_x"

sed '18s/^mass .*/mass      heavy/' firmware/airframes/quad_x.af > "$dir/bad.af"
run upload --port "$pty" --airframe "$dir/bad.af"
check "a bad airframe is refused (exit 1, got $(rc))" [ "$(rc)" -eq 1 ]
check "with its line and the parser's reason ($(head -n 1 "$err"))" grep -q "bad.af:18: ." "$err"
check "the refusal says the board keeps quad_x" grep -q "keeps quad_x" "$err"
run status --port "$pty"
check "the stored airframe survives the refusal" has "airframe       quad_x"

run upload --port "$pty" --airframe firmware/airframes/octo_x.af --cut-after 3
check "an upload cut off after 3 chunks fails (exit 5, got $(rc))" [ "$(rc)" -eq 5 ]
run status --port "$pty"
check "the cut-off upload keeps the old airframe" has "airframe       quad_x"
run upload --port "$pty" --airframe firmware/airframes/octo_x.af
check "a full upload after it replaces it (exit $(rc))" sh -c "[ $(rc) -eq 0 ] && grep -q 'stored         octo_x' $out"

run bench --port "$pty" --airframe firmware/airframes/quad_x.af --profile step:0.2:0.3 --csv "$dir/bench.csv"
check "bench --port: the board's run ends done (exit 0, got $(rc))" sh -c "[ $(rc) -eq 0 ] && grep -q 'board clock.*done' $out"
check "bench --port: every output disarmed at the end, no record lost" sh -c "grep -q 'at the end       disarmed' $out && grep -q 'lost on the link     0' $out"
n=$(grep -c '^[0-9]' "$dir/bench.csv")
check "bench --port: the log is bench log v1 from the board, $n records (>= 100 for 0.3 s at 500 Hz)" \
    sh -c "head -n 1 $dir/bench.csv | grep -q '# anyrotor bench log v1' && grep -q '# source netduinoplus2' $dir/bench.csv && [ $n -ge 100 ]"
"$ar" benchfit "$dir/bench.csv" > "$out" 2> "$err"
check "benchfit reads it (and names the empty eRPM column QEMU leaves)" grep -q "erpm1" "$err"
run bench --port "$pty" --airframe firmware/airframes/quad_x.af --profile step:0.3:3 --silence-at 0.3
check "bench --port, host silent at 0.3 s: the board aborts link-lost on its own clock (exit 3, got $(rc))" \
    sh -c "[ $(rc) -eq 3 ] && grep -q 'aborted: link-lost' $out && grep -q 'at the end       disarmed' $out"

run status --port /dev/ttyACM-not-here
check "a missing device: exit 5 and 'no such device'" sh -c "[ $(rc) -eq 5 ] && grep -q 'no such device' $err"
run status --port "$pty:12345"
check "a baud termios does not have: exit 5 and a message" sh -c "[ $(rc) -eq 5 ] && grep -q 'not supported' $err"
run status
check "status without --port: usage, exit 2" [ "$(rc)" -eq 2 ]
finish
