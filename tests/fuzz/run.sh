#!/bin/sh
# run.sh [--merge] NAME...: runs the libFuzzer harnesses $FUZZ_DIR/NAME
# (make fuzz builds them), one after the other (the machine has two cores
# shared by everyone), each for $FUZZ_SECONDS seconds of fuzzing:
#   - corpus: $FUZZ_DIR/corpus/NAME (new inputs are written there), then
#     the committed seeds tests/fuzz/corpus/NAME and the crashes once found,
#     tests/fuzz/regress/NAME (read only);
#   - dictionary tests/fuzz/NAME.dict when there is one;
#   - an input that runs longer than $FUZZ_TIMEOUT seconds (10) counts as a
#     hang, and one that needs more than 2 GB as a leak of memory: both
#     are failures like a crash;
#   - a failure leaves the input in $FUZZ_DIR/artifacts/NAME/ and the log
#     in $FUZZ_DIR/logs/NAME.log; reproduce with $FUZZ_DIR/NAME FILE, then
#     copy FILE into tests/fuzz/regress/NAME/ with the fix (README.md).
# --merge folds $FUZZ_DIR/corpus/NAME into tests/fuzz/corpus/NAME, keeping
# only inputs that add coverage (libFuzzer -merge=1).
# Prints one line per harness (runs, coverage, corpus size, time) and exits
# 1 when any harness failed.
: "${FUZZ_DIR:=build/fuzz}"
: "${FUZZ_SECONDS:=60}"
: "${FUZZ_TIMEOUT:=10}"
merge=0
[ "${1:-}" = --merge ] && { merge=1; shift; }
failed=""
for name in "$@"; do
    bin="$FUZZ_DIR/$name"
    [ -x "$bin" ] || { echo "fuzz: no $bin (make fuzz)" >&2; exit 1; }
    seeds="tests/fuzz/corpus/$name"
    regress="tests/fuzz/regress/$name"
    work="$FUZZ_DIR/corpus/$name"
    arts="$FUZZ_DIR/artifacts/$name"
    log="$FUZZ_DIR/logs/$name.log"
    mkdir -p "$work" "$arts" "$FUZZ_DIR/logs" "$seeds"
    dict=""
    [ -f "tests/fuzz/$name.dict" ] && dict="-dict=tests/fuzz/$name.dict"
    dirs="$seeds"
    [ -d "$regress" ] && dirs="$dirs $regress"
    if [ $merge = 1 ]; then
        # shellcheck disable=SC2086
        "$bin" -merge=1 $dict "$seeds" "$work" > "$log" 2>&1 ||
            { echo "FAIL  $name: merge failed (log $log)"; failed="$failed $name"; continue; }
        echo "merged $name: $(ls "$seeds" | wc -l) inputs in $seeds"
        continue
    fi
    start=$(date +%s)
    # shellcheck disable=SC2086
    ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}" UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}" \
        "$bin" -max_total_time="$FUZZ_SECONDS" -timeout="$FUZZ_TIMEOUT" -rss_limit_mb=2048 \
        -print_final_stats=1 -artifact_prefix="$arts/" $dict "$work" $dirs > "$log" 2>&1
    rc=$?
    secs=$(( $(date +%s) - start ))
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1 | cut -d' ' -f2)
    corpus=$(ls "$work" | wc -l)
    if [ $rc -eq 0 ]; then
        echo "PASS  $name: ${runs:-?} runs in ${secs}s, coverage ${cov:-?} edges, $corpus new inputs"
    else
        failed="$failed $name"
        echo "FAIL  $name (exit $rc after ${secs}s): input in $arts/ (log $log)"
        grep -E '^(==[0-9]+==ERROR|SUMMARY|.*contract broken|.*runtime error)' "$log" | head -n 5 |
            sed 's/^/      /'
    fi
done
[ -z "$failed" ] || { echo "fuzz: failed:$failed"; exit 1; }
exit 0
