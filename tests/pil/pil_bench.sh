#!/bin/sh
# tests/pil/pil_bench.sh - anyrotor bench --board: bench mode run by the firmware
# image in QEMU over the link (BENCH_START / BENCH_INPUT -> BENCH_LOG).
#
# Truth: the SITL bench (anyrotor bench without --board) with the same
# profile and seed. bench_step is float32 code built with -ffp-contract=off on
# both sides, so every record must be bit-identical (the host's shadow checks
# each period), the CSV log byte-identical to SITL's but for its "# source"
# line, the binary records byte-identical; benchfit on the PIL log must give
# the airframe's own motor numbers (within 1 %, as in tests/cli/benchfit.sh)
# and the same keys as on the SITL log. Safety: a stop command mid-profile
# gives the same ramp-down as SITL's --stop-at (2 duty/s from where it was,
# then aborted, duty 0); when the host goes silent the target notices on its
# own clock after the link timeout, ramps down and ends aborted (link-lost);
# both end with every ESC output at its disarmed value (PWM 1000 us). A corrupt
# and a short BENCH_INPUT frame are dropped and counted and change nothing.
. tests/pil/lib.inc
need_tools "PIL bench (anyrotor bench --board) in QEMU" arm-none-eabi-gcc qemu-system-arm
need_images || { bad "images build (make fw-images)"; finish; }
ar=$build/anyrotor
[ -x "$ar" ] || ar=$top/anyrotor
[ -x "$ar" ] || { bad "host tool $ar built"; finish; }
out=$top/pil/bench
mkdir -p "$out"
af=firmware/airframes/quad_x.af

# run NAME BOARD ARGS...: PIL into NAME-pil.*, its exit code in $prc
pil() {
    name=$1 board=$2; shift 2
    timeout -s KILL 120 "$ar" bench --airframe "$af" --board "$board" "$@" --csv "$out/$name-pil.csv" --qemu-log "$out/$name-qemu.log" \
        --timeout 100 > "$out/$name-pil.txt" 2> "$out/$name-pil.err"
    prc=$?
    sed -n 's/^\(  \(records\|ESC\|target\|after\)\)/# \1/p' "$out/$name-pil.txt"
}
sitl() {
    name=$1; shift
    timeout -s KILL 120 "$ar" bench --airframe "$af" "$@" --csv "$out/$name-sitl.csv" > "$out/$name-sitl.txt" 2>&1
    src=$?
}
same_log() { # the CSV logs of PIL and SITL, byte for byte, but for the "# source" line
    grep -q '^# source netduino' "$out/$1-pil.csv" && grep -q '^# source sitl$' "$out/$1-sitl.csv" &&
        grep -v '^# source' "$out/$1-pil.csv" > "$out/$1-pil.cmp" && grep -v '^# source' "$out/$1-sitl.csv" > "$out/$1-sitl.cmp" &&
        cmp -s "$out/$1-pil.cmp" "$out/$1-sitl.cmp"
}
near() { awk -v v="$1" -v w="$2" -v r="$3" 'BEGIN { d = v / w - 1; if (d < 0) d = -d; exit !(v != "" && d <= r) }'; }
key() { awk -v k="$1" '$1 == k { print $2 }' "$2"; }

# 1. the identify profile with noise (24 s of bench) on the M4F, and benchfit on its log
pil identify netduinoplus2 --noise --seed 3 --bin "$out/identify-pil.bin"
sitl identify --noise --seed 3 --bin "$out/identify-sitl.bin"
check "identify: exit 0, done (got $prc)" sh -c "[ $prc -eq 0 ] && grep -q ', done$' '$out/identify-pil.txt'"
check "identify: every record bit-identical to the host's bench_step" \
    grep -q "records vs SITL  *bit-identical (0 of 24351 periods" "$out/identify-pil.txt"
check "identify: CSV log identical to SITL's (but the source line)" same_log identify
check "identify: binary records identical to SITL's" cmp -s "$out/identify-pil.bin" "$out/identify-sitl.bin"
check "identify: ESC output is the PWM pulse of the duty every period, disarmed at the end" \
    grep -q "ESC output  *as commanded (0 periods.*at the end disarmed, 1000 us" "$out/identify-pil.txt"
"$ar" benchfit "$out/identify-pil.csv" --airframe "$af" --keys "$out/identify-pil.keys" > "$out/fit-pil.txt" 2>&1
frc=$?
"$ar" benchfit "$out/identify-sitl.csv" --airframe "$af" --keys "$out/identify-sitl.keys" > /dev/null 2>&1
check "benchfit on the PIL log: exit 0 (got $frc)" [ "$frc" -eq 0 ]
k=$out/identify-pil.keys
check "benchfit PIL: c_lift within 1 %" near "$(key c_lift "$k")" 8.9e-6 0.01
check "benchfit PIL: kappa within 1 %" near "$(key kappa "$k")" 0.016 0.01
check "benchfit PIL: k_t within 1 %" near "$(key k_t "$k")" 0.0104 0.01
check "benchfit PIL: r_motor within 1 %" near "$(key r_motor "$k")" 0.10 0.01
check "benchfit PIL: j_rotor within 1 %" near "$(key j_rotor "$k")" 3.0e-5 0.01
check "benchfit: the same keys from the PIL and the SITL log" \
    sh -c "grep -v '^# fitted' '$k' > '$k.cmp' && grep -v '^# fitted' '$out/identify-sitl.keys' > '$k.sitl' && cmp -s '$k.cmp' '$k.sitl'"

# 2. a stop command at 1.5 s into a steps profile (duty 0.2 then)
pil stop netduinoplus2 --profile steps --duration 3 --seed 5 --noise --stop-at 1.5
sitl stop --profile steps --duration 3 --seed 5 --noise --stop-at 1.5
check "stop: exit 3, aborted: stop (got $prc)" sh -c "[ $prc -eq 3 ] && grep -q 'aborted: stop$' '$out/stop-pil.txt'"
check "stop: log identical to SITL's --stop-at" same_log stop
check "stop: ramp-down at 2 /s from 0.2, then aborted at duty 0" awk -F, '
    /^[0-9]/ { if ($2 == 2) { n++; want = 0.2 - 2 * ($1 - 1.5); d = $3 - want; if (d < -2e-3 || d > 2e-3 || $1 < 1.5) bad = 1 }
               last2 = $2; last3 = $3 }
    END { exit !(n >= 90 && !bad && last2 == 4 && last3 == 0) }' "$out/stop-pil.csv"
check "stop: outputs disarmed at the end" grep -q "at the end disarmed, 1000 us" "$out/stop-pil.txt"

# 3. the host goes silent at 1.5 s: the target's own clock, link timeout 0.5 s
pil silence netduinoplus2 --profile steps --duration 3 --seed 5 --noise --silence-at 1.5
check "silence: exit 3, aborted: link-lost (got $prc)" sh -c "[ $prc -eq 3 ] && grep -q 'aborted: link-lost$' '$out/silence-pil.txt'"
check "silence: bit-identical up to the silence" grep -q "records vs SITL  *bit-identical (0 of 1500 periods" "$out/silence-pil.txt"
check "silence: the target kept logging on its own clock" grep -q "after the host went silent  *[1-9][0-9]* records" "$out/silence-pil.txt"
check "silence: ramp-down only after the 0.5 s timeout, duty falling to 0, then aborted" awk -F, '
    /^[0-9]/ { if ($1 > 1.5) { if ($2 == 2) { n++; if ($1 < 1.99 || (n > 1 && $3 > prev)) bad = 1; prev = $3 }
                               else if ($2 != 4) bad = 1 }
               last2 = $2; last3 = $3 }
    END { exit !(n >= 20 && !bad && last2 == 4 && last3 == 0) }' "$out/silence-pil.csv"
check "silence: outputs disarmed at the end" grep -q "at the end disarmed, 1000 us" "$out/silence-pil.txt"

# 4. a corrupt and a short BENCH_INPUT at 1 s: dropped, counted, nothing changes
pil corrupt netduinoplus2 --profile steps --duration 3 --seed 5 --noise --corrupt-at 1.0
sitl corrupt --profile steps --duration 3 --seed 5 --noise
check "corrupt: exit 0 (got $prc)" [ "$prc" -eq 0 ]
check "corrupt: 1 frame dropped (CRC) and 1 payload refused (length)" \
    grep -q "target link  *1 frames dropped, 1 payloads refused" "$out/corrupt-pil.txt"
check "corrupt: log identical to the undisturbed SITL run" same_log corrupt

# 5. a limit: over-current at 0.5 duty, judged on the target, ramps down as in SITL
pil amps netduinoplus2 --profile step:0.5:1 --current-max 5 --seed 5
sitl amps --profile step:0.5:1 --current-max 5 --seed 5
check "over-current: exit 3, aborted: overcurrent (got $prc)" sh -c "[ $prc -eq 3 ] && grep -q 'aborted: overcurrent$' '$out/amps-pil.txt'"
amps_ok() { grep -q '^[0-9.]*,2,' "$out/amps-pil.csv" && same_log amps; }
check "over-current: log identical to SITL's, with a ramp-down" amps_ok

# 6. the Cortex-M3 (soft float), and the USART link with a silence
pil m3 netduino2 --profile steps --duration 2 --seed 9
sitl m3 --profile steps --duration 2 --seed 9
check "m3: exit 0 and bit-identical (got $prc)" sh -c "[ $prc -eq 0 ] && grep -q 'records vs SITL  *bit-identical (0 of' '$out/m3-pil.txt'"
check "m3: log identical to SITL's" same_log m3
pil usart netduinoplus2 --profile step:0.4:0.5 --rate 200 --seed 5 --silence-at 0.3 --link usart
check "usart: silence ends aborted: link-lost, disarmed (got $prc)" \
    sh -c "[ $prc -eq 3 ] && grep -q 'link USART1' '$out/usart-pil.txt' && grep -q 'aborted: link-lost' '$out/usart-pil.txt' && grep -q 'at the end disarmed' '$out/usart-pil.txt'"

# 7. refusals
"$ar" bench --airframe "$af" --board omnibusf4 > /dev/null 2>&1
check "a board QEMU does not model is refused (exit 2)" [ $? -eq 2 ]
"$ar" bench --airframe "$af" --silence-at 1 > /dev/null 2>&1
check "--silence-at without --board is refused (exit 2)" [ $? -eq 2 ]
"$ar" bench --airframe "$af" --board netduinoplus2 --elf "$out/missing.elf" > /dev/null 2> "$out/missing.err"
mrc=$?
check "a missing image: exit 1 naming it (got $mrc)" sh -c "[ $mrc -eq 1 ] && grep -q missing.elf '$out/missing.err'"
finish
