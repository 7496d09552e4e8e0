#!/bin/sh
# tests/sim.sh ANYROTOR OUT - `make sim`: the seed paper's three open-loop
# experiments on quad_x (Section 4: equal duty 0.48 for 50 s at 100 Hz, the
# pitch command, the yaw command), CSV and SVG into OUT, with a summary.
set -e
bin=$1
out=$2
mkdir -p "$out"
af=firmware/airframes/quad_x.af
run() {
    name=$1; duty=$2
    echo "== $name: duty $duty, 50 s at 100 Hz"
    "$bin" open-loop --airframe $af --duty "$duty" --duration 50 --rate 100 \
        --csv "$out/$name.csv" --svg "$out/$name.svg"
}
run equal 0.48,0.48,0.48,0.48
run pitch 0.48,0.48,0.46,0.46
run yaw   0.48,0.46,0.48,0.46
echo "results in $out/: equal, pitch, yaw (.csv, .svg)"
