#!/bin/sh
# tests/scenario/fw_no_libm.sh BUILD - the flight stack must not call libm
# (its float kernels are model/fmath.h, so host and Cortex-M round alike) nor
# the heap: no undefined reference to a math or allocation function in the
# objects of firmware/ (and model/ mixer/ used by fc_step).
build=${1:-build/san}
objs=$(ls "$build"/obj/firmware/*.o "$build"/obj/mixer/*.o 2>/dev/null)
if [ -z "$objs" ]; then echo "no objects under $build/obj"; echo "0 passed, 1 failed"; exit 1; fi
command -v nm >/dev/null 2>&1 || { echo "SKIP: nm not found"; echo "0 passed, 0 failed"; exit 0; }
bad=$(nm -u $objs 2>/dev/null | grep -E ' U (sinf?|cosf?|tanf?|asinf?|acosf?|atanf?|atan2f?|expf?|logf?|log10f?|powf?|sincosf?|sqrtf?|fabsf?|floorf?|ceilf?|roundf?|fmodf?|hypotf?|malloc|calloc|realloc|free)$' | sort -u)
if [ -n "$bad" ]; then
    echo "firmware objects reference libm/heap symbols:"
    echo "$bad"
    echo "0 passed, 1 failed"
    exit 1
fi
echo "  ok    no libm or heap symbols in $(echo $objs | wc -w) firmware/mixer objects"
echo "1 passed, 0 failed"
