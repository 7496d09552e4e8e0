#!/bin/sh
# tests/cli/mavlink_interop.sh BUILD - a MAVLink implementation that is not
# ours (node-mavlink 2.3.0, tests/mavlink/interop.js) against `anyrotor fly
# --scenario gcs --mavlink udp:...`: every frame's CRC, the parameter
# protocol, arm / takeoff / position target / land / disarm in the telemetry,
# a mission uploaded, downloaded and flown, bad frames ignored. Needs node and
# tests/mavlink/node_modules (.ci/run installs it); without them: SKIPPED.
bin=$1/anyrotor
if ! command -v node >/dev/null 2>&1 || [ ! -d tests/mavlink/node_modules/node-mavlink ]; then
    echo "SKIPPED: mavlink_interop.sh (node or tests/mavlink/node_modules missing: cd tests/mavlink && npm install)"
    echo "mavlink_interop.sh: MAVLink interop with node-mavlink (node or tests/mavlink/node_modules missing)" >>"$1/skipped.txt"
    echo "0 passed, 0 failed"
    exit 0
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
node tests/mavlink/interop.js "$bin" firmware/airframes/quad_x.af 5 "$tmp/params.txt" >"$tmp/a.log" 2>&1
a=$?
node tests/mavlink/interop.js "$bin" firmware/airframes/quad_x.af 5 "$tmp/params.txt" readback >"$tmp/b.log" 2>&1
b=$?
cat "$tmp/a.log" "$tmp/b.log" | grep -v -E '^[0-9]+ passed, [0-9]+ failed'
pa=$(cat "$tmp/a.log" "$tmp/b.log" | grep -c '^  ok ')
fa=$(cat "$tmp/a.log" "$tmp/b.log" | grep -c '^  FAIL ')
[ $a -ne 0 ] && [ $fa -eq 0 ] && fa=1
[ $b -ne 0 ] && [ $fa -eq 0 ] && fa=1
echo "$pa passed, $fa failed"
[ "$fa" -eq 0 ]
