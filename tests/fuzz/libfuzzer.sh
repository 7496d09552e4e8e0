#!/bin/sh
# tests/fuzz/libfuzzer.sh - `make fuzz`: each fuzz target under clang's libFuzzer
# for FUZZ_SECONDS (default 60) with its seed corpus. Needs clang.
secs=${FUZZ_SECONDS:-60}
command -v clang >/dev/null 2>&1 || { echo "make fuzz: clang not found (apt-get install clang)"; exit 1; }
mkdir -p build/fuzz
rc=0
srcs=$(ls model/*.c mixer/*.c firmware/*.c firmware/mavlink/*.c hal/host/*.c host_sim/*.c 2>/dev/null | grep -v -e target_main.c -e anyrotor_main.c)
for t in tests/fuzz/fuzz_*.c; do
    name=$(basename "$t" .c)
    clang -std=c11 -D_POSIX_C_SOURCE=200809L -I. -g -O1 -ffp-contract=off -fsanitize=fuzzer,address,undefined \
        "$t" $srcs -o "build/fuzz/$name" -lm || { rc=1; continue; }
    mkdir -p "build/fuzz/corpus-$name"
    "build/fuzz/$name" -max_total_time="$secs" "build/fuzz/corpus-$name" "tests/fuzz/corpus/$name" || rc=1
done
exit $rc
