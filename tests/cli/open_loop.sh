#!/bin/sh
# tests/cli/open_loop.sh BUILD - `anyrotor open-loop` end to end: the CSV has
# the DESIGN.md header and one row per 1/rate from t = 0, the summary's steady
# rotor speed matches the analytic root (computed here with awk from the
# airframe constants), and bad arguments are refused with a non-zero exit.
. tests/cli/lib.inc
bin=$1/anyrotor
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
af=firmware/airframes/quad_x.af

$bin open-loop --airframe $af --duty 0.48,0.48,0.48,0.48 --duration 2 --rate 50 \
    --csv "$tmp/a.csv" --svg "$tmp/a.svg" >"$tmp/out.txt" 2>&1
check "open-loop runs" test $? -eq 0
check "csv header" sh -c "head -n 1 '$tmp/a.csv' | grep -qx 't,px,py,pz,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz,phi1,phi2,phi3,phi4,u1,u2,u3,u4'"
check "101 rows after the header" sh -c "test \$(wc -l < '$tmp/a.csv') -eq 102"
check "rows at k/rate from t=0" awk -F, 'NR>1 { k=NR-2; if ((($1 - k/50) > 1e-9) || ((k/50 - $1) > 1e-9)) exit 1 } END { exit 0 }' "$tmp/a.csv"
check "starts at rest, level, rotors stopped" awk -F, 'NR==2 { exit !($2==0 && $4==0 && $8==1 && $15==0) }' "$tmp/a.csv"
check "falls first (no ground)" awk -F, 'NR==4 { exit !($4 < 0) }' "$tmp/a.csv"
check "svg written" grep -q "</svg>" "$tmp/a.svg"

# analytic steady speed: a phi^2 + Kt phi - Vcc alpha = 0, a = (R/Kt) kappa C_L
want=$(awk '$1=="c_lift"{cl=$2} $1=="kappa"{ka=$2} $1=="k_t"{kt=$2} $1=="r_motor"{r=$2} $1=="vcc"{v=$2}
  END { a=r/kt*ka*cl; c=v*0.48; printf "%.4f", (-kt+sqrt(kt*kt+4*a*c))/(2*a) }' $af)
check "summary shows analytic steady speed $want" grep -q "analytic) *$want" "$tmp/out.txt"
check "last row's speed is the steady speed" awk -F, -v w="$want" 'END { d=$15-w; exit !(d<1e-3 && d>-1e-3) }' "$tmp/a.csv"

refuse() { ! "$@" >/dev/null 2>&1; }
check "wrong duty count refused" refuse $bin open-loop --airframe $af --duty 0.5,0.5 --duration 1
check "duty > 1 refused" refuse $bin open-loop --airframe $af --duty 0.5,0.5,0.5,1.5 --duration 1
check "nan duty refused" refuse $bin open-loop --airframe $af --duty nan,0.5,0.5,0.5 --duration 1
check "negative duration refused" refuse $bin open-loop --airframe $af --duty 0.5,0.5,0.5,0.5 --duration -1
check "unknown option refused" refuse $bin open-loop --airframe $af --duty 0.5,0.5,0.5,0.5 --duration 1 --colour red
check "missing airframe refused" refuse $bin open-loop --airframe /nonexistent.af --duty 0.5 --duration 1
check "unknown extras refused" refuse $bin open-loop --airframe $af --duty 0.5,0.5,0.5,0.5 --duration 1 --extras turbo
check "unwritable csv fails" refuse $bin open-loop --airframe $af --duty 0.5,0.5,0.5,0.5 --duration 0.1 --csv /nonexistent/dir/a.csv
check "unknown command refused" refuse $bin fly-to-the-moon
finish
