#!/bin/sh
# tests/cli/benchfit.sh - `anyrotor bench` and `anyrotor benchfit` end to end:
# the firmware bench mode in SITL writes a noisy log of quad_x's motor, benchfit
# gives the airframe's own numbers back (within 1 %), from the CSV and from the
# binary records; the real Crazyflie sweep gives its C_L; bad input and safety
# stops give the documented exit codes and messages.
# Usage: tests/cli/benchfit.sh BUILD_DIR (uses BUILD_DIR/anyrotor)
build=${1:-build/san}
bin=$build/anyrotor
af=firmware/airframes/quad_x.af
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0

ok() { pass=$((pass + 1)); echo "  ok    $1"; }
bad() { fail=$((fail + 1)); echo "  FAIL  $1"; [ -f "$tmp/out" ] && sed 's/^/        /' "$tmp/out" | tail -n 8; }
check() { name=$1; shift; if "$@" >/dev/null 2>&1; then ok "$name"; else bad "$name"; fi; }

# within REL of WANT: near VALUE WANT REL
near() { awk -v v="$1" -v w="$2" -v r="$3" 'BEGIN { d = v / w - 1; if (d < 0) d = -d; exit !(v != "" && d <= r) }'; }
# the value of an airframe key in a keys file
key() { awk -v k="$1" '$1 == k { print $2 }' "$2"; }

if [ ! -x "$bin" ]; then
    echo "no $bin"
    echo "0 passed, 1 failed"
    exit 1
fi

"$bin" bench --airframe "$af" --noise --seed 3 --csv "$tmp/b.csv" --bin "$tmp/b.bin" >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 0 ] && grep -q ', done$' "$tmp/out" && [ -s "$tmp/b.csv" ] && [ -s "$tmp/b.bin" ]; then
    ok "bench writes the log and the records"
else
    bad "bench writes the log and the records (exit $rc)"
fi
check "bench log header" grep -q '^t_s,state,duty,vbat_v,current_a,erpm1,thrust_n,torque_nm$' "$tmp/b.csv"

"$bin" benchfit "$tmp/b.csv" --airframe "$af" --keys "$tmp/keys" --svg "$tmp/fit.svg" >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 0 ]; then ok "benchfit exit 0"; else bad "benchfit exit $rc"; fi
check "c_lift within 1 %" near "$(key c_lift "$tmp/keys")" 8.9e-6 0.01
check "kappa within 1 %" near "$(key kappa "$tmp/keys")" 0.016 0.01
check "k_t within 1 %" near "$(key k_t "$tmp/keys")" 0.0104 0.01
check "r_motor within 1 %" near "$(key r_motor "$tmp/keys")" 0.10 0.01
check "j_rotor within 1 %" near "$(key j_rotor "$tmp/keys")" 3.0e-5 0.01
check "report has the hover time constant" grep -q 'time constant at hover *0.02[34]' "$tmp/out"
check "report has the K_t(alpha) table" grep -q 'effective K_t(alpha)' "$tmp/out"
check "svg written" sh -c "head -c 200 '$tmp/fit.svg' | grep -q '<svg' && tail -c 20 '$tmp/fit.svg' | grep -q '</svg>'"

"$bin" benchfit "$tmp/b.bin" --poles 14 --keys "$tmp/keys_bin" >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 0 ]; then ok "benchfit on the binary records"; else bad "benchfit on the binary records (exit $rc)"; fi
check "records: k_t within 1 %" near "$(key k_t "$tmp/keys_bin")" 0.0104 0.01
check "records: j_rotor within 1 %" near "$(key j_rotor "$tmp/keys_bin")" 3.0e-5 0.01
check "records: no load cell, c_lift said unidentifiable" grep -q '^# c_lift  *not identifiable' "$tmp/keys_bin"

"$bin" benchfit "$tmp/b.bin" >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 1 ] && grep -q -- '--poles' "$tmp/out"; then ok "records without --poles refused"; else bad "records without --poles (exit $rc)"; fi

cf=tests/data/crazyflie21/cf2.1-stock-prop.csv
"$bin" benchfit "$cf" --keys "$tmp/keys_cf" >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 0 ] && awk '$1 == "c_lift" { exit !($2 > 1.9e-8 && $2 < 2.2e-8) }' "$tmp/keys_cf"; then
    ok "crazyflie C_L in 1.9e-8..2.2e-8"
else
    bad "crazyflie C_L (exit $rc)"
fi
check "crazyflie: no J from a sweep" grep -q '^# j_rotor  *not identifiable' "$tmp/keys_cf"

printf 'time,duty,rpm,thrust (furlong)\n0,0.5,100,1\n' >"$tmp/bad.csv"
"$bin" benchfit "$tmp/bad.csv" >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 1 ] && grep -q "bad.csv:1: .*unknown unit 'furlong'" "$tmp/out"; then ok "bad unit refused with file and line"; else bad "bad unit (exit $rc)"; fi
"$bin" benchfit "$tmp/nonexistent.csv" >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 1 ] && grep -q 'cannot open' "$tmp/out"; then ok "missing file"; else bad "missing file (exit $rc)"; fi
"$bin" benchfit "$tmp/b.csv" --frobnicate >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 2 ]; then ok "unknown option exit 2"; else bad "unknown option (exit $rc)"; fi
"$bin" benchfit >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 2 ]; then ok "no log exit 2"; else bad "no log (exit $rc)"; fi

"$bin" bench --airframe "$af" --profile step:0.5:1 --current-max 5 --csv "$tmp/abort.csv" >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 3 ] && grep -q 'aborted: overcurrent' "$tmp/out"; then ok "bench over-current abort exit 3"; else bad "bench over-current abort (exit $rc)"; fi
check "aborted log ends at duty 0" sh -c "tail -n 1 '$tmp/abort.csv' | awk -F, '\$2 == 4 && \$3 == 0 { ok = 1 } END { exit !ok }'"
"$bin" bench --airframe "$af" --profile step:1.5:1 >"$tmp/out" 2>&1
rc=$?
if [ $rc -eq 2 ] && grep -q 'refused' "$tmp/out"; then ok "bad profile refused"; else bad "bad profile (exit $rc)"; fi
check "bench --help" "$bin" bench --help
check "benchfit --help" "$bin" benchfit --help

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
