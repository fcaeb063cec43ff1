#!/bin/sh
# Every committed fuzz input through its harness, without libFuzzer: the
# seed corpora (tests/fuzz/corpus/NAME) and the crashes the fuzzers once
# found (tests/fuzz/regress/NAME, each fixed; README.md there says what
# each one was). The harnesses are built like the unit tests
# ($BUILD/replay/NAME, tests/fuzz/replay.c), with ASan and UBSan under
# SANITIZE=1; a harness checks the contract of what it calls and aborts
# when it is broken, so an input that crashes, trips a sanitizer or
# breaks a contract fails here.
: "${BUILD:=build}"
n=0
for src in tests/fuzz/fuzz_*.c; do
    name=$(basename "$src" .c)
    bin="$BUILD/replay/$name"
    if [ ! -x "$bin" ]; then
        # the detector's harness is built once lib/detect*.c exists
        if [ "$name" = fuzz_detect ] && ! ls lib/detect*.c >/dev/null 2>&1; then
            echo "$name: skipped, no detector in lib/ yet"
            continue
        fi
        echo "FAIL: no $bin (make tests builds it)"
        exit 1
    fi
    dirs=""
    for d in "tests/fuzz/corpus/$name" "tests/fuzz/regress/$name"; do
        [ -d "$d" ] && dirs="$dirs $d"
    done
    [ -n "$dirs" ] || { echo "FAIL: $name has no corpus (tests/fuzz/corpus/$name)"; exit 1; }
    log="$BUILD/test-logs/fuzz_corpus.$name.log"
    # shellcheck disable=SC2086
    if ! "$bin" $dirs > "$log" 2>&1; then
        echo "FAIL: $name: an input crashed or broke a contract:"
        tail -n 30 "$log"
        exit 1
    fi
    count=$(sed -n 's/^replayed \([0-9]*\) inputs$/\1/p' "$log")
    [ "${count:-0}" -gt 0 ] || { echo "FAIL: $name: no inputs replayed"; exit 1; }
    echo "$name: $count inputs ok"
    n=$((n + 1))
done
[ $n -gt 0 ] || { echo "FAIL: no harness ran"; exit 1; }
echo "fuzz corpora: $n harnesses replayed"
