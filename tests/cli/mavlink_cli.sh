#!/bin/sh
# tests/cli/mavlink_cli.sh BUILD - the MAVLink options of `anyrotor fly`:
# bad --mavlink / --speed values exit 2 with a message; scenario gcs without a
# ground station link is not applicable (exit 3); with --mavlink and nobody
# listening the vehicle still flies its scenario, paced (--speed), and says
# what it sent.
. tests/cli/lib.inc
bin=$1/anyrotor
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
af=firmware/airframes/quad_x.af
"$bin" fly --airframe $af --scenario hover --mavlink udp:127.0.0.1:99999 >"$tmp/o" 2>&1
check "--mavlink bad port: exit 2" [ $? -eq 2 ]
check "--mavlink bad port: says so" grep -q "bad port" "$tmp/o"
"$bin" fly --airframe $af --scenario hover --mavlink udp:no.such.host.invalid:14550 >/dev/null 2>&1
check "--mavlink unresolvable host: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe $af --scenario hover --speed fast >/dev/null 2>&1
check "--speed not a number: exit 2" [ $? -eq 2 ]
"$bin" fly --airframe $af --scenario gcs >"$tmp/g" 2>&1
check "scenario gcs without --mavlink: exit 3 (not applicable)" [ $? -eq 3 ]
check "scenario gcs without --mavlink: says why" grep -q "needs a ground station" "$tmp/g"
start=$(date +%s)
"$bin" fly --airframe $af --scenario hover --duration 4 --mavlink udp:127.0.0.1:9 --speed 2 >"$tmp/h" 2>"$tmp/he"
rc=$?
end=$(date +%s)
check "hover with --mavlink (nobody listening): exit 0" [ $rc -eq 0 ]
check "paced: 4 s at 2x take about 2 s of wall time ($((end - start)) s)" [ $((end - start)) -ge 1 ]
check "telemetry sent (datagram count on stderr)" grep -qE "mavlink: [1-9][0-9]* datagrams sent" "$tmp/he"
finish
