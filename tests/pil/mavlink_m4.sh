#!/bin/sh
# tests/pil/mavlink_m4.sh BUILD - the MAVLink code (firmware/mavlink/) as the
# board images will carry it (the images do not call it yet): it compiles
# with the images' flags for the Cortex-M4F and the FPU-less Cortex-M3,
# links no soft-float double arithmetic and no libm (only __aeabi_d2f, as
# fc_init), and its flash and worst stack frame are reported.
. tests/pil/lib.inc
need_tools mavlink_m4.sh arm-none-eabi-gcc arm-none-eabi-nm arm-none-eabi-size
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
flags="-std=c11 -Wall -Wextra -Werror -Wshadow -Wvla -ffp-contract=off -fno-math-errno -Os -ffunction-sections -fdata-sections -fstack-usage -I. -DAR_MAX_ROTORS=8"
for cpu in m4 m3; do
    if [ $cpu = m4 ]; then cf="-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16"; else cf="-mcpu=cortex-m3 -mthumb -mfloat-abi=soft"; fi
    okc=1
    for f in firmware/mavlink/*.c; do
        arm-none-eabi-gcc $cf $flags -c "$f" -o "$tmp/$cpu-$(basename "$f" .c).o" 2>"$tmp/err" || { okc=0; cat "$tmp/err"; }
    done
    check "$cpu: firmware/mavlink compiles with the image flags" [ $okc -eq 1 ]
done
und=$(arm-none-eabi-nm -u "$tmp"/m4-*.o | awk '{print $2}' | sort -u)
dsym=$(echo "$und" | grep -E '^__aeabi_(dadd|dsub|drsub|dmul|ddiv|dcmp|cdcmp|cdrcmp|i2d|ui2d|l2d|ul2d|f2d|d2iz|d2uiz|d2lz|d2ulz)' | tr '\n' ' ')
check "m4: no soft-float double arithmetic (${dsym:-none})" [ -z "$dsym" ]
lm=$(echo "$und" | grep -E '^(sqrtf?|sinf?|cosf?|atan2f?|asinf?|expf?|logf?|powf?)$' | tr '\n' ' ')
check "m4: no libm (${lm:-none}; model/fmath.h kernels)" [ -z "$lm" ]
text=$(arm-none-eabi-size "$tmp"/m4-*.o | awk 'NR > 1 { t += $1 } END { print t }')
worst=$(cat "$tmp"/*.su 2>/dev/null | awk -F'\t' '{ print $2, $1 }' | sort -n | tail -n 1)
echo "# firmware/mavlink on the M4: $text bytes of code and tables; largest stack frame: $worst"
check "m4: within 32 KB of flash ($text B)" [ "$text" -lt 32768 ]
finish
