#!/bin/sh
# tests/run.sh - run every test program and script, sum their results.
# Usage: tests/run.sh BUILD_DIR
# Each test prints "N passed, M failed" as its last such line; this script adds
# them up and ends with the suite's own line. A test that crashes or prints no
# count counts as one failure. Skipped groups are said loudly.
build=${1:-build}
total_pass=0
total_fail=0
log_dir="$build/test-logs"
mkdir -p "$log_dir"

run_one() {  # name, command...
    name=$1; shift
    log="$log_dir/$name.log"
    "$@" >"$log" 2>&1
    rc=$?
    line=$(grep -E '^[0-9]+ passed, [0-9]+ failed' "$log" | tail -n 1)
    if [ -z "$line" ]; then
        p=0; f=1
        echo "FAIL  $name: no result line (exit $rc); last lines of $log:"
        tail -n 15 "$log" | sed 's/^/        /'
    else
        p=$(echo "$line" | sed -E 's/^([0-9]+) passed.*/\1/')
        f=$(echo "$line" | sed -E 's/^[0-9]+ passed, ([0-9]+) failed.*/\1/')
        if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
        if [ "$f" -ne 0 ]; then
            echo "FAIL  $name: $line (exit $rc)"
            grep -E '^\s+(FAIL|.*:[0-9]+:)' "$log" | head -n 20 | sed 's/^/        /'
        else
            echo "ok    $name: $line"
        fi
    fi
    total_pass=$((total_pass + p))
    total_fail=$((total_fail + f))
}

for t in "$build"/tests/test_*; do
    [ -x "$t" ] || continue
    run_one "$(basename "$t")" "$t"
done
for t in "$build"/tests/fuzz/fuzz_*; do
    [ -x "$t" ] || continue
    n=$(basename "$t")
    run_one "$n" "$t" tests/fuzz/corpus/"$n"/*
done
for s in tests/cli/*.sh tests/scenario/*.sh tests/pil/*.sh; do
    [ -f "$s" ] || continue
    run_one "$(basename "$s" .sh)" sh "$s" "$build"
done
if [ -f "$build/skipped.txt" ]; then
    while IFS= read -r l; do echo "SKIPPED: $l"; done < "$build/skipped.txt"
fi
echo "$total_pass passed, $total_fail failed"
[ "$total_fail" -eq 0 ]
