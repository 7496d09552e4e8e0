#!/bin/sh
# tests/scenario/fly_cli.sh BUILD - `anyrotor fly` end to end: the metrics
# block, the CSV (the DESIGN.md columns first, in order, then the setpoint and
# estimate columns; one row per 1/rate s from t = 0), the SVG, the same bytes
# for the same seed and different ones for another, a scenario that does not
# apply (exit 3, with the reason), and bad arguments refused (exit 2).
. tests/cli/lib.inc
bin=$1/anyrotor
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
af=firmware/airframes/quad_x.af

"$bin" fly --airframe $af --scenario hover --duration 8 --seed 5 --rate 50 \
    --csv "$tmp/a.csv" --svg "$tmp/a.svg" >"$tmp/a.out" 2>"$tmp/a.err"
check "fly hover runs" [ $? -eq 0 ]
check "metrics printed" grep -q "position error vs reference  rms" "$tmp/a.out"
check "energy printed" grep -q "energy drawn" "$tmp/a.out"
check "the arming is reported" grep -q "disarmed -> armed (arm request)" "$tmp/a.out"
check "speed line on stderr, not stdout" sh -c "grep -q 'real time' '$tmp/a.err' && ! grep -q 'real time' '$tmp/a.out'"
head -n 1 "$tmp/a.csv" >"$tmp/head"
check "CSV starts with the DESIGN.md columns" grep -q '^t,px,py,pz,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz,phi1,phi2,phi3,phi4,u1,u2,u3,u4,' "$tmp/head"
check "CSV has reference and estimate columns" sh -c "grep -q ',ref_x,ref_y,ref_z,cmd_x,cmd_y,cmd_z,est_px,' '$tmp/head'"
rows=$(($(wc -l <"$tmp/a.csv") - 1))
check "one row per 1/50 s from t = 0 to 8 s ($rows rows)" [ "$rows" -eq 401 ]
check "first row at t = 0" sh -c "sed -n 2p '$tmp/a.csv' | grep -q '^0,'"
check "last row at t = 8" sh -c "tail -n 1 '$tmp/a.csv' | grep -q '^8,'"
check "SVG written" grep -q "<svg" "$tmp/a.svg"

"$bin" fly --airframe $af --scenario hover --duration 8 --seed 5 --rate 50 --csv "$tmp/b.csv" >"$tmp/b.out" 2>/dev/null
grep -v '^  wrote' "$tmp/a.out" >"$tmp/a.m"; grep -v '^  wrote' "$tmp/b.out" >"$tmp/b.m"
check "same seed: same stdout (but the file names)" cmp -s "$tmp/a.m" "$tmp/b.m"
check "same seed: same CSV bytes" cmp -s "$tmp/a.csv" "$tmp/b.csv"
"$bin" fly --airframe $af --scenario hover --duration 8 --seed 6 --rate 50 --csv "$tmp/c.csv" >/dev/null 2>&1
check "another seed: another flight" sh -c "! cmp -s '$tmp/a.csv' '$tmp/c.csv'"

"$bin" fly --airframe $af --scenario tilt-hover >"$tmp/na.out" 2>&1
check "tilt-hover does not apply to a quad (exit 3)" [ $? -eq 3 ]
check "and says why" grep -q "cannot push sideways" "$tmp/na.out"

"$bin" fly --airframe firmware/airframes/tilted_hexa.af --scenario motor-failure --duration 9 >"$tmp/mf.out" 2>&1
check "a fully actuated frame's switch to underactuated flight is printed" \
    grep -q "without rotor 1: flies underactuated along [12] force direction" "$tmp/mf.out"

"$bin" fly --airframe $af --scenario nosuch >/dev/null 2>&1; check "unknown scenario: exit 2" [ $? -eq 2 ]
"$bin" fly --scenario hover >/dev/null 2>&1; check "no airframe: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe $af --scenario hover --duration -1 >/dev/null 2>&1; check "negative duration: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe $af --scenario hover --seed x >/dev/null 2>&1; check "bad seed: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe $af --scenario hover --noise maybe >/dev/null 2>&1; check "bad --noise: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe /nonexistent.af --scenario hover >/dev/null 2>&1; check "missing airframe file: exit 1" [ $? -eq 1 ]
"$bin" fly --list >"$tmp/list" 2>&1
for s in hover takeoff-land waypoints figure8 step tilt-hover motor-failure gust link-loss; do
    check "scenario $s listed" grep -q "^$s " "$tmp/list"
done
finish
