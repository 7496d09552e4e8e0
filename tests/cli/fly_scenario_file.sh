#!/bin/sh
# tests/cli/fly_scenario_file.sh BUILD - `anyrotor fly --scenario FILE.csv`:
# the vehicle flies to the file's waypoints (the final position against the
# last row's numbers), a land row lands and disarms it, bad files are refused
# with exit 2 and the line at fault.
. tests/cli/lib.inc
bin=$1/anyrotor
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
af=firmware/airframes/quad_x.af
cat >"$tmp/wp.csv" <<'CSV'
# waypoints (world: x north, y west, z up)
t, x, y, z, yaw
2, 0, 0, 1, 0
6, 1.5, -1, 2, 0.5
CSV
"$bin" fly --airframe $af --scenario "$tmp/wp.csv" --duration 16 --csv "$tmp/wp_log.csv" >"$tmp/wp.out" 2>&1
check "waypoint file flown (exit 0)" [ $? -eq 0 ]
last=$(tail -n 1 "$tmp/wp_log.csv")
check "ends at (1.5, -1, 2) within 0.1 m" awk -F, -v l="$last" 'BEGIN { split(l, a, ","); d = sqrt((a[2]-1.5)^2 + (a[3]+1)^2 + (a[4]-2)^2); exit !(d < 0.1) }'
check "item final_dist_to_last_row_m printed" grep -q final_dist_to_last_row_m "$tmp/wp.out"
cat >"$tmp/land.csv" <<'CSV'
t,x,y,z,land
2,0,0,1.5,0
8,0,0,1.5,1
CSV
"$bin" fly --airframe $af --scenario "$tmp/land.csv" --duration 16 >"$tmp/land.out" 2>&1
check "land row: lands and disarms" grep -q "land -> disarmed (landed)" "$tmp/land.out"
check "land row: final state disarmed" grep -q "final state *disarmed" "$tmp/land.out"
printf 't,x,y\n1,2,3\n' >"$tmp/bad1.csv"
"$bin" fly --airframe $af --scenario "$tmp/bad1.csv" >"$tmp/bad1.out" 2>&1
check "missing z column: exit 2" [ $? -eq 2 ]
check "missing z column: says so" grep -q "needs t, x, y, z" "$tmp/bad1.out"
printf 't,x,y,z\n2,0,0,1\n1,0,0,1\n' >"$tmp/bad2.csv"
"$bin" fly --airframe $af --scenario "$tmp/bad2.csv" >"$tmp/bad2.out" 2>&1
check "times going back: exit 2, line 3" sh -c "[ $? -eq 2 ] && grep -q 'line 3' '$tmp/bad2.out'"
printf 't,x,y,z\n2,0,zero,1\n' >"$tmp/bad3.csv"
"$bin" fly --airframe $af --scenario "$tmp/bad3.csv" >/dev/null 2>&1
check "not a number: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe $af --scenario "$tmp/none.csv" >/dev/null 2>&1
check "missing file: exit 2" [ $? -eq 2 ]
finish
