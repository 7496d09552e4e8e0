# tests/cli/lib.inc - helpers for the shell tests: check NAME COMMAND... counts a
# pass when COMMAND succeeds; each test script ends with `finish`.
pass=0
fail=0
check() {
    _what=$1; shift
    if "$@" >/dev/null 2>&1; then
        pass=$((pass + 1)); echo "  ok    $_what"
    else
        fail=$((fail + 1)); echo "  FAIL  $_what"
    fi
}
finish() {
    echo "$pass passed, $fail failed"
    [ "$fail" -eq 0 ]
}
