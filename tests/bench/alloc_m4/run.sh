#!/bin/sh
# tests/bench/alloc_m4/run.sh [BUILD_DIR] - build the allocator cost probe for the
# Cortex-M4 (-O2, hard float) and count its instructions in QEMU (netduinoplus2,
# -icount shift=3: SysTick ticks / 1.344 = instructions). Prints `make bench`
# table rows; SKIPPED (exit 0) when arm-none-eabi-gcc or qemu-system-arm is absent.
here=$(dirname "$0")
root=$here/../../..
out=${1:-build/alloc_m4}
if ! command -v arm-none-eabi-gcc >/dev/null 2>&1 || ! command -v qemu-system-arm >/dev/null 2>&1; then
    echo "SKIPPED: alloc M4 instruction counts (needs arm-none-eabi-gcc and qemu-system-arm)"
    exit 0
fi
mkdir -p "$out" || exit 1
if ! arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 \
    -ffp-contract=off -fno-math-errno -std=c11 -I"$root" -ffunction-sections -nostartfiles \
    -T "$here/link.ld" "$here/start.c" "$here/main.c" "$root/mixer/alloc.c" "$root/model/fmath.c" \
    -Wl,--gc-sections -o "$out/alloc_m4.elf" -lc -lnosys >"$out/build.log" 2>&1; then
    cat "$out/build.log"
    echo "FAILED: alloc M4 probe does not build"
    exit 1
fi
rm -f "$out/out.txt"
# bounded: the probe ends by semihosting exit in well under a second of host time
timeout -k 5 60 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial none \
    -chardev file,id=sh0,path="$out/out.txt" -semihosting-config enable=on,target=native,chardev=sh0 \
    -icount shift=3 -kernel "$out/alloc_m4.elf" </dev/null >"$out/qemu.log" 2>&1 &
qpid=$!
wait $qpid
rc=$?
kill $qpid 2>/dev/null
if [ $rc -ne 0 ] || ! grep -q "octo warm_jitter run" "$out/out.txt" 2>/dev/null; then
    cat "$out/qemu.log"
    echo "FAILED: alloc M4 probe did not finish (qemu rc $rc)"
    exit 1
fi
tr -d '\r' <"$out/out.txt" | awk '
    function row(name, v) { printf "| alloc M4 instructions, %-32s | %6d | instr | <= 3000 (octo) |\n", name, v }
    $3 == "worst" || $3 == "mean" { ins[$1 " " $2 " " $3] = int($5 / 1.344 + 0.5) }
    $3 == "faces" { fac[$1 " " $2] = $4 }
    $3 == "capped" { cap[$1 " " $2] = $4 }
    $3 == "run" { run[$1 " " $2] = $4 }
    $3 == "dev" { dev[$1 " " $2] = $4 }
    END {
        n = split("quad hexa octo", af, " ")
        for (a = 1; a <= n; a++) {
            row(af[a] " fast path", ins[af[a] " hover worst"])
            row(af[a] " fast path, bounds moving", ins[af[a] " hover_jitter worst"])
            row(af[a] " saturated cold worst", ins[af[a] " sat_cold worst"])
            row(af[a] " saturated cold mean", ins[af[a] " sat_cold mean"])
            row(af[a] " warm turn worst", ins[af[a] " warm_turn worst"])
            row(af[a] " warm turn mean", ins[af[a] " warm_turn mean"])
            row(af[a] " warm sweep worst", ins[af[a] " warm_sweep worst"])
            row(af[a] " warm sweep mean", ins[af[a] " warm_sweep mean"])
            for (k = 1; k <= 4; k *= 2) {
                row(af[a] " warm turn worst, cap " k, ins[af[a] " warm_turn_cap" k " worst"])
                row(af[a] " warm turn mean, cap " k, ins[af[a] " warm_turn_cap" k " mean"])
                row(af[a] " warm sweep worst, cap " k, ins[af[a] " warm_sweep_cap" k " worst"])
                row(af[a] " warm sweep mean, cap " k, ins[af[a] " warm_sweep_cap" k " mean"])
            }
            row(af[a] " warm turn worst, RT bound", ins[af[a] " warm_turn_rt worst"])
            row(af[a] " warm turn mean, RT bound", ins[af[a] " warm_turn_rt mean"])
            row(af[a] " warm sweep worst, RT bound", ins[af[a] " warm_sweep_rt worst"])
            row(af[a] " warm sweep mean, RT bound", ins[af[a] " warm_sweep_rt mean"])
            row(af[a] " bounds moving, worst, RT bound", ins[af[a] " warm_jitter worst"])
            row(af[a] " bounds moving, mean, RT bound", ins[af[a] " warm_jitter mean"])
        }
        for (a = 1; a <= n; a++) {
            printf "  (%s: face solves per call, worst: cold %d, warm turn %d, warm sweep %d)\n", af[a],
                   fac[af[a] " sat_cold"], fac[af[a] " warm_turn"], fac[af[a] " warm_sweep"]
            for (k = 1; k <= 4; k *= 2)
                printf "  (%s, max_iter %d: %d of 400 turn and %d of 2560 sweep calls capped; optimum reached %d / %d calls after a transition starts, worst; largest |f - f*| of a call %.3f / %.3f N)\n",
                       af[a], k, cap[af[a] " warm_turn_cap" k], cap[af[a] " warm_sweep_cap" k],
                       run[af[a] " warm_turn_cap" k] + 1, run[af[a] " warm_sweep_cap" k] + 1,
                       dev[af[a] " warm_turn_cap" k] / 1e6, dev[af[a] " warm_sweep_cap" k] / 1e6
            printf "  (%s, RT bound: %d of 400 turn, %d of 2560 sweep and %d of 2560 moving-bounds calls capped; optimum %d / %d / %d calls after a transition starts; largest |f - f*| of a call %.3f / %.3f / %.3f N)\n",
                   af[a], cap[af[a] " warm_turn_rt"], cap[af[a] " warm_sweep_rt"], cap[af[a] " warm_jitter"],
                   run[af[a] " warm_turn_rt"] + 1, run[af[a] " warm_sweep_rt"] + 1, run[af[a] " warm_jitter"] + 1,
                   dev[af[a] " warm_turn_rt"] / 1e6, dev[af[a] " warm_sweep_rt"] / 1e6, dev[af[a] " warm_jitter"] / 1e6
        }
    }'
