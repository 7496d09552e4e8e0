# tests/pil/lib.inc - shared by the tests/pil/*.sh scripts (sourced, not run by tests/run.sh).
# Sets: build (test build dir, $1), top (where the images are), pass/fail counters.
build=${1:-build/san}
top=${ANYROTOR_BUILD:-build}
pass=0
fail=0

ok()   { pass=$((pass + 1)); echo "  ok    $*"; }
bad()  { fail=$((fail + 1)); echo "  FAIL  $*"; }
check() { # check "what" command...
    what=$1; shift
    if "$@"; then ok "$what"; else bad "$what"; fi
}
finish() { echo "$pass passed, $fail failed"; [ "$fail" -eq 0 ]; exit $?; }

# Skip loudly (and tell tests/run.sh) when the cross tools are missing.
need_tools() { # name, tools...
    name=$1; shift
    missing=""
    for t in "$@"; do command -v "$t" >/dev/null 2>&1 || missing="$missing $t"; done
    if [ -n "$missing" ]; then
        echo "SKIPPED: $name (arm-none-eabi-gcc / qemu-system-arm not found:$missing)"
        mkdir -p "$build"
        echo "$name (arm-none-eabi-gcc / qemu-system-arm not found:$missing)" >> "$build/skipped.txt"
        echo "0 passed, 0 failed"
        exit 0
    fi
}

# Build what is missing (make test builds it already; this is for running a script alone).
need_images() {
    for b in omnibusf4 netduinoplus2 netduino2; do
        [ -f "$top/$b/anyrotor.elf" ] || { make --no-print-directory fw-images pil-host >/dev/null || return 1; break; }
    done
    [ -x "$top/host/pil_host" ] || make --no-print-directory pil-host >/dev/null
}
