#!/bin/sh
# valgrind.sh DIR: every unit test program in DIR (test_*) under valgrind,
# $VALGRIND_JOBS at a time (default 2; valgrind runs a program on one
# core, and the slowest tests take minutes under it). A test passes when
# it passes and valgrind finds no error and no definite, indirect or
# possible leak outside tests/valgrind.supp (VALGRIND_FLAGS, from the
# Makefile, sets that up: --error-exitcode=99). Children that a test forks
# and kills (test_daemon_faults) are silenced. Logs in
# $BUILD/valgrind-logs/NAME.log; one line per test, a summary, exit 1 on
# failure. RECTCAL_UNDER_VALGRIND=1 is set for the tests: those that run
# long statistics take fewer samples (test_props_solver 3 random scenes per
# family instead of 10, test_calib_random 60 instead of 300,
# test_calib_start 25 instead of 100, its required shares not held).
: "${BUILD:=build}"
: "${VALGRIND:=valgrind}"
: "${VALGRIND_JOBS:=2}"
logdir="$BUILD/valgrind-logs"
if [ "${1:-}" = --one ]; then
    t=$2
    name=$(basename "$t")
    start=$(date +%s)
    # TEST_TIMEOUT as in tests/run.sh: a hang fails, named, after 30 min
    # shellcheck disable=SC2086
    CMOCKA_MESSAGE_OUTPUT=stdout timeout -k 10 "${TEST_TIMEOUT:-1800}" $VALGRIND $VALGRIND_FLAGS "$t" \
        > "$logdir/$name.log" 2>&1
    rc=$?
    secs=$(( $(date +%s) - start ))
    if [ $rc -eq 0 ]; then
        echo "PASS  $name (${secs}s)"
    else
        what="test failed"
        [ $rc -eq 124 ] || [ $rc -eq 137 ] && what="stopped after ${TEST_TIMEOUT:-1800} s (TEST_TIMEOUT): a hang?"
        [ $rc -eq 99 ] && what="valgrind: $(grep -m1 -E '== (ERROR SUMMARY|[A-Z][a-z]+ (read|write)|.*lost in loss)' "$logdir/$name.log" | sed 's/^==[0-9]*== //')"
        echo "FAIL  $name (exit $rc, ${secs}s): $what"
        grep -E '^==[0-9]+== (Invalid|Conditional|Use of|Mismatched|[0-9,]+ bytes in)' "$logdir/$name.log" |
            head -n 5 | sed 's/^/      /'
        touch "$logdir/$name.failed"
    fi
    exit 0
fi
dir=${1:?usage: valgrind.sh DIR}
mkdir -p "$logdir"
rm -f "$logdir"/*.failed
start=$(date +%s)
# Tests that run long statistics may take fewer samples under valgrind.
RECTCAL_UNDER_VALGRIND=1
export BUILD VALGRIND VALGRIND_FLAGS logdir RECTCAL_UNDER_VALGRIND
for t in "$dir"/test_*; do
    case "$t" in *.d | *.o) continue ;; esac
    [ -x "$t" ] && [ -f "$t" ] && echo "$t"
done | xargs -P "$VALGRIND_JOBS" -n 1 sh "$0" --one
n=$(ls "$dir"/test_* | grep -cvE '\.(d|o)$')
failed=$(ls "$logdir"/*.failed 2>/dev/null | sed 's|.*/||; s|\.failed$||' | tr '\n' ' ')
echo "== valgrind: $n test programs in $(( $(date +%s) - start )) s, failed: ${failed:-none} (logs in $logdir)"
[ -z "$failed" ]
