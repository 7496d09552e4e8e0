#!/bin/sh
# tests/pil/pil_ram_f405.sh - the F405 image fits 32 KB of RAM flying an octo (DESIGN.md section 8).
#
# The netduinoplus2 image is the F405 build (same sources, same per-image
# limits as omnibusf4: AR_MAX_ROTORS=8, hal/stm32f4/firmware.mk) that QEMU
# can run. It flies octo_x (take-off, hover, land: fc_init's authority search
# and the allocator's deepest face solves both run) and then reports its RAM
# (target_main.c BENCH_RAM, hal_ram_usage): static .data/.bss/.noinit plus the
# deepest the painted stack has been since boot. Fails above 32768 B.
. tests/pil/lib.inc
need_tools "F405 RAM budget (PIL in QEMU)" arm-none-eabi-gcc qemu-system-arm
need_images || { bad "images build (make fw-images)"; finish; }
ar=$build/anyrotor
[ -x "$ar" ] || ar=$top/anyrotor
[ -x "$ar" ] || { bad "host tool $ar built"; finish; }
out=$top/pil/ram
mkdir -p "$out"
for sc in takeoff-land motor-failure; do
    timeout -s KILL 150 "$ar" pil --board netduinoplus2 --airframe firmware/airframes/octo_x.af --scenario $sc \
        --duration 12 --timeout 130 > "$out/octo-$sc.txt" 2>&1
    check "octo_x $sc on the F405 image: anyrotor pil exits 0" [ $? -eq 0 ]
    set -- $(sed -n 's/.*target RAM *\([0-9]*\) B static + \([0-9]*\) B stack peak = \([0-9]*\) B.*/\1 \2 \3/p' "$out/octo-$sc.txt")
    echo "# F405 octo_x $sc: RAM $1 B static + $2 B stack peak = $3 B"
    check "octo_x $sc: RAM reported" [ -n "$3" ]
    check "octo_x $sc: RAM ${3:-?} B <= 32768 B" [ "${3:-99999}" -le 32768 ]
    check "octo_x $sc: the stack was painted and measured (peak ${2:-0} B > 4096 B)" [ "${2:-0}" -gt 4096 ]
done
finish
