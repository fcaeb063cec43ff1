#!/bin/sh
# Runs every test program in the given directories (executables named
# test_* or slow_*) and every tests/cli/*.sh script, from the repository
# root. Exit 0 passes, 77 skips (missing hardware or package), anything
# else fails. Prints one line per test and a summary; exits 1 on failure.
# BUILD names the build directory the scripts use (default: build).
# A test still running after TEST_TIMEOUT seconds (default 1800: only a
# hang gets there; the whole suite takes minutes) is stopped (SIGTERM to
# its process group, SIGKILL 10 s later: a test that catches SIGTERM
# cannot hold the suite) and fails, so that a hang names its test instead
# of stalling CI.
: "${BUILD:=build}"
: "${TEST_TIMEOUT:=1800}"
export BUILD
export CMOCKA_MESSAGE_OUTPUT="${CMOCKA_MESSAGE_OUTPUT:-stdout}"
pass=0 fail=0 skip=0 failed=""
logdir="$BUILD/test-logs"
mkdir -p "$logdir"
for dir in "$@"; do
    [ -d "$dir" ] || continue
    for t in "$dir"/*; do
        case "$t" in
        *.sh) cmd="sh $t" ;;
        *.d | *.o) continue ;;
        *) [ -x "$t" ] && [ -f "$t" ] || continue; cmd="$t" ;;
        esac
        name=$(basename "$t")
        start=$(date +%s)
        timeout -k 10 "$TEST_TIMEOUT" $cmd >"$logdir/$name.log" 2>&1
        rc=$?
        [ $rc -eq 124 ] || [ $rc -eq 137 ] &&
            echo "run.sh: $name stopped after $TEST_TIMEOUT s (TEST_TIMEOUT): a hang?" >>"$logdir/$name.log"
        secs=$(( $(date +%s) - start ))
        case $rc in
        0) pass=$((pass + 1)); echo "PASS  $name (${secs}s)" ;;
        77) skip=$((skip + 1)); echo "SKIP  $name: $(tail -n 1 "$logdir/$name.log")" ;;
        *) fail=$((fail + 1)); failed="$failed $name"; echo "FAIL  $name (exit $rc)";
           tail -n 40 "$logdir/$name.log" | sed 's/^/      /' ;;
        esac
    done
done
echo "== $pass passed, $fail failed, $skip skipped (logs in $logdir)"
[ $fail -eq 0 ] || { echo "failed:$failed"; exit 1; }
