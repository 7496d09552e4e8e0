#!/bin/sh
# tests/scenario/rc_fly.sh BUILD - the radio in SITL end to end: the three
# rc-* scenarios flown through a CRSF and an SBUS receiver's byte stream (frame
# rates, corrupted, missing and gapped frames) with their bounds; the byte
# stream recorded by --rc-log decoded again by `anyrotor rc-decode` (CSV
# layout, counts against what was sent); bad arguments refused.
. tests/cli/lib.inc
bin=$1/anyrotor
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
af=firmware/airframes/quad_x.af

item() { # file name -> value
    awk -v n="$2" '$1 == n { print $2 }' "$1"
}
le() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 <= b + 0) }'; }
ge() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 >= b + 0) }'; }
between() { ge "$1" "$2" && le "$1" "$3"; }

for rc in "crsf --rc-rate 150" "sbus --rc-rate 7" "crsf --rc-rate 50 --rc-corrupt 0.05 --rc-drop 0.05 --rc-gap 0.05" \
          "crsf --rc-rate 500 --rc-corrupt 0.1 --rc-gap 0.1" "sbus --rc-rate 14 --rc-drop 0.05 --rc-gap 0.05"; do
    tag=$(echo "$rc" | tr -c 'a-z0-9\n' '_')
    "$bin" fly --airframe $af --scenario rc-acro --rc $rc >"$tmp/acro.$tag" 2>/dev/null
    check "rc-acro --rc $rc: runs" [ $? -eq 0 ]
    check "rc-acro --rc $rc: flip of 330-390 deg" between "$(item "$tmp/acro.$tag" flip_roll_deg)" 330 390
    check "rc-acro --rc $rc: level within 2.5 s" between "$(item "$tmp/acro.$tag" flip_level_s)" 0.1 2.5
    check "rc-acro --rc $rc: altitude loss < 1 m" le "$(item "$tmp/acro.$tag" flip_alt_loss_m)" 1.0
    check "rc-acro --rc $rc: armed at the end, no crash" grep -q "final state                  armed$" "$tmp/acro.$tag"
    "$bin" fly --airframe $af --scenario rc-angle --rc $rc >"$tmp/angle.$tag" 2>/dev/null
    check "rc-angle --rc $rc: box within 0.25 m" le "$(item "$tmp/angle.$tag" box_err_max_m)" 0.25
    check "rc-angle --rc $rc: corners within 0.15 m" le "$(item "$tmp/angle.$tag" corner_err_max_m)" 0.15
    "$bin" fly --airframe $af --scenario rc-failsafe --rc $rc >"$tmp/fs.$tag" 2>/dev/null
    check "rc-failsafe --rc $rc: hold, hover, land reported" sh -c "grep -q 'ok -> hold sticks (no frames)' '$tmp/fs.$tag' && grep -q 'hold sticks -> hover in place (hold elapsed)' '$tmp/fs.$tag' && grep -q 'hover in place -> land (hover elapsed)' '$tmp/fs.$tag'"
    check "rc-failsafe --rc $rc: disarmed" grep -q "final state                  disarmed$" "$tmp/fs.$tag"
    check "rc-failsafe --rc $rc: on the floor" le "$(item "$tmp/fs.$tag" final_z_m)" 0.01
    check "rc-failsafe --rc $rc: no crash" sh -c "! grep -q crash '$tmp/fs.$tag'"
done
f=$(ls "$tmp"/acro.crsf*rc_corrupt_0_05*)
check "corrupted CRSF frames are counted as CRC failures" ge "$(item "$f" rc_crc_errors)" 1
check "gapped CRSF frames are counted as malformed" ge "$(item "$f" rc_malformed)" 1

check "CRSF telemetry reaches the radio: battery, attitude, mode" grep -Eq "radio telemetry \(last\) +RxBt 1[0-3]\.[0-9] V  Curr [0-9.]+ A  Capa [0-9]+ mAh  Bat% [0-9]+  Ptch .* FM ANGL$" "$tmp/angle.crsf___rc_rate_150"
"$bin" fly --airframe $af --scenario rc-acro --duration 12 >"$tmp/acro12" 2>/dev/null
check "CRSF telemetry in rate mode shows ACRO" grep -q "FM ACRO$" "$tmp/acro12"
"$bin" fly --airframe $af --scenario rc-acro --duration 0.9 >"$tmp/acro1" 2>/dev/null
check "CRSF telemetry while disarmed shows the '*'" grep -q "FM ANGL\*$" "$tmp/acro1"
check "SBUS has no telemetry back" sh -c "! grep -q 'radio telemetry' '$tmp/angle.sbus___rc_rate_7'"

# dropouts in flight: 50 ms is under the 0.1 s timeout; 0.3 s at 10 s (the
# pilot holding a corner) goes to hold and hover and recovers, the box goes on
"$bin" fly --airframe $af --scenario rc-angle --rc-dropout 10,0.05 >"$tmp/d1" 2>/dev/null
check "a 50 ms dropout: no failsafe" sh -c "! grep -q 'RC failsafe: ok ->' '$tmp/d1'"
check "a 50 ms dropout: frames silenced" ge "$(item "$tmp/d1" rc_frames_silenced)" 5
"$bin" fly --airframe $af --scenario rc-angle --rc-dropout 10,0.3 >"$tmp/d2" 2>/dev/null
check "a 0.3 s dropout: hold, hover, recovered" sh -c "grep -q '10.097 s  RC failsafe: ok -> hold sticks (no frames)' '$tmp/d2' && grep -q 'hover in place -> ok (link recovered)' '$tmp/d2'"
check "a 0.3 s dropout: the box is still flown within 0.25 m" le "$(item "$tmp/d2" box_err_max_m)" 0.25
check "a 0.3 s dropout: armed at the end" grep -q "final state                  armed$" "$tmp/d2"
"$bin" fly --airframe $af --scenario rc-angle --rc-dropout 10 >/dev/null 2>&1; check "fly --rc-dropout without a length: exit 2" [ $? -eq 2 ]

# the receiver monitor on a recorded stream
"$bin" fly --airframe $af --scenario rc-angle --duration 4 --rc crsf --rc-log "$tmp/clean.crsf" >"$tmp/clean.out" 2>/dev/null
"$bin" rc-decode --protocol crsf "$tmp/clean.crsf" >"$tmp/clean.csv"
check "rc-decode: exit 0" [ $? -eq 0 ]
check "rc-decode: CSV header" sh -c "head -n 1 '$tmp/clean.csv' | grep -qx 'frame,ch1,ch2,ch3,ch4,ch5,ch6,ch7,ch8,ch9,ch10,ch11,ch12,ch13,ch14,ch15,ch16,failsafe,frame_lost,lq'"
check "rc-decode: 20 fields a row" sh -c "sed -n '2,\$p' '$tmp/clean.csv' | grep -v '^#' | awk -F, 'NF != 20 { exit 1 }'"
sent=$(item "$tmp/clean.out" rc_frames_sent)
check "rc-decode: every frame sent is valid ($sent)" grep -q "^# valid frames $sent (channels [0-9]*), CRC failures 0, malformed 0, resyncs 0$" "$tmp/clean.csv"
check "rc-decode: lq empty before the first link statistics, 100 after" sh -c "sed -n 2p '$tmp/clean.csv' | grep -q ',0,0,\$' && tail -n 2 '$tmp/clean.csv' | head -n 1 | grep -q ',0,0,100\$'"
check "rc-decode: sticks at rest at power-on (1500, throttle 1000, AUX1 off)" sh -c "sed -n 2p '$tmp/clean.csv' | grep -q '^1,1500,1500,1000,1500,1000,1500,'"
check "rc-decode: AUX1 on after arming" sh -c "tail -n 2 '$tmp/clean.csv' | head -n 1 | cut -d, -f6 | grep -qx 2000"
"$bin" rc-decode --protocol crsf - <"$tmp/clean.crsf" >"$tmp/stdin.csv"
check "rc-decode: stdin as the file" cmp -s "$tmp/clean.csv" "$tmp/stdin.csv"

"$bin" fly --airframe $af --scenario rc-angle --duration 4 --rc crsf --rc-corrupt 0.2 --rc-log "$tmp/bad.crsf" >"$tmp/bad.out" 2>/dev/null
"$bin" rc-decode --protocol crsf "$tmp/bad.crsf" >"$tmp/bad.csv"
sent=$(item "$tmp/bad.out" rc_frames_sent); corr=$(item "$tmp/bad.out" rc_frames_corrupted)
summary=$(tail -n 1 "$tmp/bad.csv")
valid=$(echo "$summary" | sed -E 's/^# valid frames ([0-9]+).*/\1/')
crc=$(echo "$summary" | sed -E 's/.*CRC failures ([0-9]+).*/\1/')
check "rc-decode: corrupted stream: valid = sent - corrupted ($valid = $sent - $corr)" [ "$valid" -eq $((sent - corr)) ]
check "rc-decode: corrupted stream: CRC failures counted ($crc of $corr)" sh -c "[ $crc -ge 1 ] && [ $crc -le $corr ]"

"$bin" fly --airframe $af --scenario rc-failsafe --duration 3 --rc sbus --rc-log "$tmp/s.sbus" >"$tmp/s.out" 2>/dev/null
"$bin" rc-decode --protocol sbus "$tmp/s.sbus" >"$tmp/s.csv"
sent=$(item "$tmp/s.out" rc_frames_sent)
check "rc-decode sbus: every frame sent is valid ($sent)" grep -q "^# valid frames $sent (channels $sent), CRC failures 0, malformed 0, resyncs 0$" "$tmp/s.csv"
check "rc-decode sbus: lq empty in every row" sh -c "! sed -n '2,\$p' '$tmp/s.csv' | grep -v '^#' | grep -qv ',\$'"
check "rc-decode sbus: rows end in failsafe,frame_lost,(no lq)" sh -c "sed -n 2p '$tmp/s.csv' | grep -q ',0,0,\$'"

"$bin" rc-decode "$tmp/s.sbus" >/dev/null 2>&1; check "rc-decode without --protocol: exit 2" [ $? -eq 2 ]
"$bin" rc-decode --protocol ppm "$tmp/s.sbus" >/dev/null 2>&1; check "rc-decode --protocol ppm: exit 2" [ $? -eq 2 ]
"$bin" rc-decode --protocol crsf /nonexistent >/dev/null 2>&1; check "rc-decode missing file: exit 1" [ $? -eq 1 ]
"$bin" fly --airframe $af --scenario hover --rc crsf >/dev/null 2>&1; check "fly --rc on a scenario without sticks: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe $af --scenario rc-acro --rc ppm >/dev/null 2>&1; check "fly --rc ppm: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe $af --scenario rc-acro --rc crsf --rc-rate 100 >/dev/null 2>&1; check "fly CRSF at 100 Hz: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe $af --scenario rc-acro --rc sbus --rc-rate 150 >/dev/null 2>&1; check "fly SBUS every 150 ms: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe $af --scenario rc-acro --rc-drop 2 >/dev/null 2>&1; check "fly --rc-drop 2: exit 2" [ $? -eq 2 ]
"$bin" fly --list >"$tmp/list" 2>&1
for s in rc-acro rc-angle rc-failsafe; do check "scenario $s listed" grep -q "^$s " "$tmp/list"; done
finish
