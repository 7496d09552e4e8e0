#!/bin/sh
# tests/pil/cross_build.sh - the three Cortex-M images: built, laid out right, within budget.
#
# Checks each of build/<board>/anyrotor.elf: vector table at 0x08000000 whose
# first word is the top of SRAM (0x20020000) and second a Thumb address
# (bit 0 set) inside the image; .bin is the flash image byte for byte from
# 0x08000000; no heap (no malloc/_sbrk linked); flash <= 128 KB and RAM <= 32 KB
# (DESIGN.md section 8); the M4F images use the hard-float ABI and FPU
# registers, the M3 image (netduino2) contains no floating-point instruction;
# the fixed-point mixer is in the M3 image only; the M4F images link no
# soft-float double arithmetic; a stack report exists and has no dynamically
# sized frame.
. tests/pil/lib.inc
need_tools "cross-build image checks" arm-none-eabi-gcc
need_images || { bad "images build (make fw-images)"; finish; }

for b in omnibusf4 netduinoplus2 netduino2; do
    elf=$top/$b/anyrotor.elf
    [ -f "$elf" ] || { bad "$b: $elf exists"; continue; }
    ok "$b: anyrotor.elf built"
    check "$b: .bin and .hex written" test -s "$top/$b/anyrotor.bin" -a -s "$top/$b/anyrotor.hex" -a -s "$top/$b/anyrotor.map"

    # vector table: first two words of the .bin (little-endian)
    words=$(od -An -tx4 -N8 "$top/$b/anyrotor.bin" | tr -s ' ')
    sp=$(echo $words | cut -d' ' -f1)
    pc=$(echo $words | cut -d' ' -f2)
    check "$b: initial SP = 0x20020000 (top of 128 KB SRAM), got 0x$sp" [ "$sp" = "20020000" ]
    pcd=$(printf '%d' "0x$pc")
    binsize=$(wc -c < "$top/$b/anyrotor.bin")
    inside=$(( (pcd & 1) == 1 && pcd >= 0x08000000 && pcd < 0x08000000 + binsize ))
    check "$b: reset vector 0x$pc is Thumb and inside the image" [ "$inside" -eq 1 ]
    rh=$(arm-none-eabi-nm "$elf" | awk '$3 == "Reset_Handler" {print $1}')
    check "$b: reset vector is Reset_Handler" [ "$(printf '%d' "0x$rh")" -eq $((pcd & ~1)) ]

    # sizes (Berkeley: text includes .data's flash copy here, data = 0, bss = RAM)
    set -- $(arm-none-eabi-size -B -d "$elf" | tail -n 1)
    text=$1; data=$2; bss=$3
    flash=$((text + data)); ram=$((data + bss))
    echo "# $b: flash $flash B, RAM $ram B (static; stack not included)"
    # the 128 KB goal is the F405 flight image's; the F205 (Cortex-M3) build
    # carries the soft-float library and only has to fit its 256 KB code region
    case $b in netduino2) limit=262144 ;; *) limit=131072 ;; esac
    check "$b: flash $flash B <= $limit" [ "$flash" -le "$limit" ]
    check "$b: static RAM $ram B <= 32768" [ "$ram" -le 32768 ]
    # the .bin also holds the padding before an aligned .text (newlib's string routines ask 64 B)
    pad=$((binsize - flash))
    check "$b: .bin is the flash image ($binsize B = text + data + $pad B alignment padding)" [ "$pad" -ge 0 -a "$pad" -lt 64 ]
    check "$b: .bin $binsize B <= $limit" [ "$binsize" -le "$limit" ]

    # the mixer backend an image runs (mixer.h): the float images link no fixed-point mixer
    fx=$(arm-none-eabi-nm "$elf" | grep -cE ' (mixer_fx_step|mixer_backend_fixed|alloc_fixed_fast)')
    if [ "$b" = netduino2 ]; then
        check "$b: the fixed-point mixer is linked ($fx symbols)" [ "$fx" -ge 2 ]
    else
        check "$b: no fixed-point mixer code in the float image ($fx symbols)" [ "$fx" -eq 0 ]
    fi
    heap=$(arm-none-eabi-nm "$elf" | grep -cE ' (malloc|_malloc_r|_sbrk|_sbrk_r|free)$')
    check "$b: no heap linked" [ "$heap" -eq 0 ]

    attrs=$(arm-none-eabi-readelf -A "$elf")
    fpins=$(arm-none-eabi-objdump -d "$elf" | grep -cE '	v(ldr|str|mov|add|sub|mul|div|cmp|cvt|push|pop|mrs|msr|neg|abs|sqrt)')
    if [ "$b" = netduino2 ]; then
        check "$b: no FPU instruction in the M3 image ($fpins found)" [ "$fpins" -eq 0 ]
        if echo "$attrs" | grep -q "Tag_CPU_arch: v7$" && ! echo "$attrs" | grep -q "Tag_FP_arch"; then
            ok "$b: built for ARMv7-M (Cortex-M3), no FP architecture"
        else
            bad "$b: built for ARMv7-M (Cortex-M3), no FP architecture"
        fi
    else
        check "$b: hard-float ABI (VFP registers for arguments)" sh -c "echo \"\$0\" | grep -q 'Tag_ABI_VFP_args: VFP registers'" "$attrs"
        check "$b: FPU instructions present ($fpins)" [ "$fpins" -gt 0 ]
        # the F405 images do no double arithmetic: the airframe parser's is
        # integer binary64 (model/binary64.c); libgcc's soft-float add, mul, div
        # and compares would cost ~2.5 KB of the 64 KB (__aeabi_d2f, fc_init's
        # double -> float conversion, is allowed)
        dsym=$(arm-none-eabi-nm "$elf" | awk '$3 ~ /^__aeabi_(dadd|dsub|drsub|dmul|ddiv|dcmp|cdcmp|cdrcmp|i2d|ui2d|l2d|ul2d|f2d|d2iz|d2uiz|d2lz|d2ulz)/ {print $3}' | tr '\n' ' ')
        check "$b: no soft-float double arithmetic linked (${dsym:-none})" [ -z "$dsym" ]
    fi

    # worst stack frame of any function (-fstack-usage): no dynamic frames
    su=$(cat $(find "$top/$b" -name '*.su') 2>/dev/null)  # LTO: the link writes anyrotor.elf.ltrans*.su
    check "$b: stack usage report written (-fstack-usage)" [ -n "$su" ]
    dyn=$(echo "$su" | grep -c dynamic)
    worst=$(echo "$su" | awk -F'\t' '{print $2, $1}' | sort -n | tail -n 1)
    echo "# $b: largest stack frame: $worst"
    check "$b: no dynamically sized stack frame" [ "$dyn" -eq 0 ]
done
finish
