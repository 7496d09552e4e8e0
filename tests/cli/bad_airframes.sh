#!/bin/sh
# tests/cli/bad_airframes.sh BUILD - every malformed airframe file is refused by
# every subcommand that takes --airframe: non-zero exit, a message naming the
# file (and the line where there is one), and no output file written.
. tests/cli/lib.inc
bin=$1/anyrotor
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
good=firmware/airframes/quad_x.af

mk() { printf '%b' "$2" > "$tmp/$1.af"; }
head9=$(sed -n '/^name/,/^vcc/p' $good | grep -v '^#')
rot='rotor 0.12 0.12 0 0 0 1 cw\nrotor 0.12 -0.12 0 0 0 1 ccw\nrotor -0.12 -0.12 0 0 0 1 cw\nrotor -0.12 0.12 0 0 0 1 ccw\n'
mk unknown_key   "$head9\ncolour red\n$rot"
mk junk_number   "$(echo "$head9" | sed 's/^mass .*/mass 1.0kg/')\n$rot"
mk nan           "$(echo "$head9" | sed 's/^c_lift .*/c_lift nan/')\n$rot"
mk zero_axis     "$head9\nrotor 0.1 0 0 0 0 0 cw\n"
mk bad_spin      "$head9\nrotor 0.1 0 0 0 0 1 left\n"
mk missing_key   "$(echo "$head9" | grep -v '^k_t')\n$rot"
mk not_pd        "$(echo "$head9" | sed 's/^inertia .*/inertia 0.01 0.01 0.02 0.02 0 0/')\n$rot"
mk short_rotor   "$head9\nrotor 0.1 0 0 0 0 1\n"
mk binary        "\001\002\003\377\376garbage\000\n"
mk empty         ""

# the subcommands that take an airframe (as the binary lists them)
cmds=$($bin --help 2>&1 | awk '/^  [a-z]/ {print $1}')
for f in "$tmp"/*.af; do
    name=$(basename "$f" .af)
    for c in $cmds; do
        case $c in
            open-loop) args="--duty 0.5,0.5,0.5,0.5 --duration 0.1 --csv $tmp/out.csv" ;;
            mix) args="--wrench 0,0,9.8,0,0,0" ;;
            fly) args="--scenario hover --duration 0.1 --csv $tmp/out.csv" ;;
            pil) args="--board netduinoplus2 --scenario hover --duration 0.1 --csv $tmp/out.csv" ;;
            analyze) args="" ;;
            bench) args="--csv $tmp/out.csv" ;;
            benchfit) args="--keys $tmp/out.csv" ;;
            *) continue ;;
        esac
        rm -f "$tmp/out.csv"
        if [ "$c" = benchfit ]; then
            $bin $c tests/data/crazyflie21/cf2.1-stock-prop.csv --airframe "$f" $args >"$tmp/stdout" 2>"$tmp/stderr"
        else
            $bin $c --airframe "$f" $args >"$tmp/stdout" 2>"$tmp/stderr"
        fi
        rc=$?
        check "$c refuses $name (exit $rc)" test $rc -ne 0
        check "$c names the file for $name" grep -q "$f" "$tmp/stderr"
        check "$c writes nothing for $name" test ! -e "$tmp/out.csv"
        case $name in binary|empty|missing_key) ;; *)
            check "$c names a line for $name" grep -qE "$f:[0-9]+:" "$tmp/stderr" ;;
        esac
    done
done
finish
