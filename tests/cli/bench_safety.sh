#!/bin/sh
# tests/cli/bench_safety.sh - `anyrotor bench` (SITL) safety options: a stop
# command (--stop-at) ramps the duty down at --abort-ramp (default: the
# --ramp-down rate) from where it was, then ends aborted at duty 0;
# --abort-ramp 0 cuts at once; the over-current limit ramps down the same way;
# bad values and PIL-only options without --board are refused (exit 2).
# Truth: the closed form d(t) = d_stop - rate (t - t_stop) of a linear ramp.
# Usage: tests/cli/bench_safety.sh BUILD_DIR (uses BUILD_DIR/anyrotor)
build=${1:-build/san}
bin=$build/anyrotor
af=firmware/airframes/quad_x.af
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); echo "  ok    $1"; }
bad() { fail=$((fail + 1)); echo "  FAIL  $1"; }
check() { name=$1; shift; if "$@" >/dev/null 2>&1; then ok "$name"; else bad "$name"; fi; }
if [ ! -x "$bin" ]; then echo "no $bin"; echo "0 passed, 1 failed"; exit 1; fi

# ramp RATE FILE: the rows after the stop at 1 s follow 0.6 - RATE (t - 1) until 0, then aborted at 0
ramp() {
    awk -F, -v r="$1" '
        /^[0-9]/ && $1 >= 1.0 { want = 0.6 - r * ($1 - 1.0); if (want < 0) want = 0
                                if ($2 == 2) { n++; d = $3 - want; if (d < -2e-3 || d > 2e-3) bad = 1 }
                                else if ($2 != 4 || $3 != 0) bad = 1 }
        /^[0-9]/ { last2 = $2; last3 = $3 }
        END { exit !(n >= 0.6 / r * 1000 - 5 && !bad && last2 == 4 && last3 == 0) }' "$2"
}

"$bin" bench --airframe "$af" --profile step:0.6:3 --stop-at 1 --csv "$tmp/a.csv" > "$tmp/out" 2>&1
rc=$?
check "stop: exit 3, aborted: stop (got $rc)" sh -c "[ $rc -eq 3 ] && grep -q 'aborted: stop$' '$tmp/out'"
check "stop: ramp-down at the default 2 /s" ramp 2 "$tmp/a.csv"
"$bin" bench --airframe "$af" --profile step:0.6:3 --stop-at 1 --abort-ramp 6 --csv "$tmp/b.csv" > /dev/null 2>&1
check "stop: --abort-ramp 6 ramps at 6 /s" ramp 6 "$tmp/b.csv"
"$bin" bench --airframe "$af" --profile step:0.6:3 --stop-at 1 --abort-ramp 0 --csv "$tmp/c.csv" > /dev/null 2>&1
check "stop: --abort-ramp 0 cuts at once" awk -F, '/^[0-9]/ && $1 >= 1.0 { n++; if ($2 != 4 || $3 != 0) bad = 1 }
    END { exit !(n == 1 && !bad) }' "$tmp/c.csv"
"$bin" bench --airframe "$af" --profile step:0.5:1 --current-max 5 --csv "$tmp/d.csv" > "$tmp/out" 2>&1
rc=$?
check "over-current: ramps down, then aborted: overcurrent (got $rc)" sh -c "[ $rc -eq 3 ] && grep -q 'aborted: overcurrent' '$tmp/out' &&
    awk -F, '/^[0-9]/ && \$2 == 2 { n++ } END { exit !(n > 100) }' '$tmp/d.csv'"
for a in "--abort-ramp 0.001" "--abort-ramp -1" "--link-timeout 0" "--stop-at -1" "--corrupt-at 1" "--icount 3" "--link usart"; do
    # shellcheck disable=SC2086
    "$bin" bench --airframe "$af" $a > /dev/null 2>&1
    check "refused: $a (exit 2)" [ $? -eq 2 ]
done
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
