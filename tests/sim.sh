#!/bin/sh
# tests/sim.sh ANYROTOR OUT - `make sim`, the main job: the firmware flies the
# default airframe (quad_x) through the default scenario (waypoints: a 3-D
# square) in lockstep SITL with sensor noise and every plant extra on, writes
# the log and the figure to OUT and prints the metrics. Then the seed paper's
# three open-loop experiments (Section 4) for reference.
set -e
bin=$1
out=$2
mkdir -p "$out"
af=firmware/airframes/quad_x.af
echo "== quad_x flies 'waypoints' (SITL, 1 kHz, noise on, seed 1)"
"$bin" fly --airframe $af --scenario waypoints --seed 1 \
    --csv "$out/waypoints.csv" --svg "$out/waypoints.svg"
run() {
    name=$1; duty=$2
    echo "== open loop (seed Section 4) $name: duty $duty, 50 s at 100 Hz"
    "$bin" open-loop --airframe $af --duty "$duty" --duration 50 --rate 100 \
        --csv "$out/$name.csv" --svg "$out/$name.svg" | sed -n '2,5p'
}
run equal 0.48,0.48,0.48,0.48
run pitch 0.48,0.48,0.46,0.46
run yaw   0.48,0.46,0.48,0.46
echo "results in $out/: waypoints.{csv,svg} (the flight), equal/pitch/yaw.{csv,svg} (open loop)"
