#!/bin/sh
# tests/cli/mix.sh BUILD - `anyrotor mix` end to end: the hover wrench on quad_x
# gives every rotor the analytic hover duty (computed here with awk from the
# airframe constants, at two battery voltages), --json is one object with the
# documented keys and lengths (checked with python3's json module when python3
# exists - skipped loudly otherwise - and always with grep/awk), a sideways
# force on the tilted hexa is met while level, and bad input is refused.
. tests/cli/lib.inc
bin=$1/anyrotor
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
af=firmware/airframes/quad_x.af

# hover duty from the constants: f = m g / N, phi = sqrt(f / C_L),
# alpha = (K_t phi + (R/K_t) kappa C_L phi^2) / Vcc
hover_duty() {  # airframe vcc(or "") -> duty
    awk -v vcc_opt="$2" '$1=="mass"{m=$2} $1=="c_lift"{cl=$2} $1=="kappa"{ka=$2} $1=="k_t"{kt=$2}
        $1=="r_motor"{r=$2} $1=="vcc"{v=$2} $1=="rotor"{n++}
        END { if (vcc_opt != "") v = vcc_opt; f = m * 9.80665 / n; phi = sqrt(f / cl);
              printf "%.6f", (kt * phi + r / kt * ka * cl * phi * phi) / v }' "$1"
}
mg=$(awk '$1=="mass" { printf "%.6f", $2 * 9.80665 }' $af)

# every duty in the JSON within tol of want
duties_are() {  # json want tol
    awk -v w="$2" -v t="$3" '/"duty"/ { sub(/.*\[/, ""); sub(/\].*/, ""); n = split($0, d, ",");
        for (i = 1; i <= n; i++) { e = d[i] - w; if (e > t || -e > t) exit 1 } ok = (n > 0) }
        END { exit !ok }' "$1"
}

want=$(hover_duty $af "")
echo "  analytic hover duty of quad_x: $want"
$bin mix --airframe $af --wrench 0,0,$mg,0,0,0 --json >"$tmp/h.json" 2>"$tmp/h.err"
check "mix --json runs" test $? -eq 0
check "hover duties equal the analytic $want" duties_are "$tmp/h.json" "$want" 2e-5
check "hover duty rounds to 0.4706" duties_are "$tmp/h.json" 0.4706 5e-5

want11=$(hover_duty $af 11.0)
$bin mix --airframe $af --wrench 0,0,$mg,0,0,0 --vcc 11 --json >"$tmp/v.json" 2>&1
check "at 11 V the duties equal the analytic $want11" duties_are "$tmp/v.json" "$want11" 2e-5

$bin mix --airframe $af --wrench 0,0,$mg,0,0,0 >"$tmp/h.txt" 2>&1
check "table runs" test $? -eq 0
check "table shows the duty" grep -qE "^ +1 .* 0\.4706[0-9] " "$tmp/h.txt"
check "table names the uncontrollable axes" grep -q "rank 4 of 6; not controllable: fx fy" "$tmp/h.txt"

# JSON keys and lengths, without python
has_key() {  # json key length
    awk -v k="\"$2\"" -v len="$3" 'index($0, k ":") { s = $0; sub(/.*\[/, "", s); sub(/\].*/, "", s);
        found = (split(s, a, ",") == len) } END { exit !found }' "$1"
}
for k in weights wrench_wanted wrench_achieved; do
    check "json has $k (6)" has_key "$tmp/h.json" $k 6
done
for k in thrust_min thrust_max thrust speed_rad_s duty; do
    check "json has $k (4)" has_key "$tmp/h.json" $k 4
done

if command -v python3 >/dev/null 2>&1; then
    check "json parses (python3) with the documented keys and lengths" python3 -c '
import json, sys
o = json.load(open(sys.argv[1]))
n = o["n_rotors"]
assert all(len(o[k]) == 6 for k in ("weights", "wrench_wanted", "wrench_achieved"))
assert all(len(o[k]) == n for k in ("thrust_min", "thrust_max", "thrust", "speed_rad_s", "duty"))
assert all(abs(a - b) < 1e-4 for a, b in zip(o["wrench_wanted"], o["wrench_achieved"]))
assert all(lo <= f <= hi for lo, f, hi in zip(o["thrust_min"], o["thrust"], o["thrust_max"]))
' "$tmp/h.json"
else
    echo "  SKIPPED json parse check: python3 not found"
    echo "mix.sh: JSON parse check (no python3)" >>"$1/skipped.txt"
fi

# a level sideways push on the fully actuated tilted hexa is met
th=firmware/airframes/tilted_hexa.af
thg=$(awk '$1=="mass" { printf "%.6f", $2 * 9.80665 }' $th)
$bin mix --airframe $th --wrench 1.0,0,$thg,0,0,0 --json >"$tmp/t.json" 2>&1
check "tilted hexa meets a sideways force" awk '/"wrench_achieved"/ { s = $0; sub(/.*\[/, "", s);
    split(s, a, ","); e = a[1] - 1.0; exit !(e < 1e-4 && -e < 1e-4) }' "$tmp/t.json"

refuse() { ! "$@" >/dev/null 2>&1; }
check "wrong wrench count refused" refuse $bin mix --airframe $af --wrench 0,0,9.8
check "seven values refused" refuse $bin mix --airframe $af --wrench 0,0,9.8,0,0,0,0
check "nan in the wrench refused" refuse $bin mix --airframe $af --wrench 0,0,nan,0,0,0
check "inf in the wrench refused" refuse $bin mix --airframe $af --wrench 0,0,inf,0,0,0
check "junk in the wrench refused" refuse $bin mix --airframe $af --wrench 0,0,9.8N,0,0,0
check "missing --wrench refused" refuse $bin mix --airframe $af
check "bad --vcc refused" refuse $bin mix --airframe $af --wrench 0,0,9.8,0,0,0 --vcc -3
check "nan --vcc refused" refuse $bin mix --airframe $af --wrench 0,0,9.8,0,0,0 --vcc nan
check "missing airframe refused" refuse $bin mix --airframe /nonexistent.af --wrench 0,0,9.8,0,0,0
printf 'name bad\nmass 1.0kg\n' >"$tmp/bad.af"
$bin mix --airframe "$tmp/bad.af" --wrench 0,0,9.8,0,0,0 >"$tmp/bad.out" 2>"$tmp/bad.err"
check "malformed airframe refused" test $? -ne 0
check "the message names the file and line" grep -q "$tmp/bad.af:2:" "$tmp/bad.err"
check "nothing printed on stdout for it" test ! -s "$tmp/bad.out"
check "unknown --priority refused" refuse $bin mix --airframe $af --wrench 0,0,9.8,0,0,0 --priority lexical
# within reach the two modes agree (both reproduce the wanted wrench)
$bin mix --airframe $af --wrench 0,0,9.8,0.1,0,0 --priority weighted --json >"$tmp/w.json" 2>&1
$bin mix --airframe $af --wrench 0,0,9.8,0.1,0,0 --priority strict --json >"$tmp/s.json" 2>&1
check "weighted and strict agree within reach" cmp -s "$tmp/w.json" "$tmp/s.json"
finish
