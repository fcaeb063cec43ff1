#!/bin/sh
# A full disk, as rectcal's users meet it: every file it writes (solve -o's
# set, report's SVG, simulate's .obs) reports "No space left on device"
# with the README's advice, and the previous files stay. build/fsfault.so
# (FSFAULT_FULL=1) backs the temporary file with /dev/full, so no mount or
# privilege is needed. The files here are larger than the stdio buffer, so
# the disk fills while the writer writes (not at the final flush): the case
# that used to say "Input/output error" and lose the advice.
set -eu
. tests/cli/lib/common.sh
S=tests/data/scenes
FSFAULT="$PWD/$BUILD/fsfault.so"
[ -f "$FSFAULT" ] || fail "no $FSFAULT: run make tests"
[ -w /dev/full ] || { echo "no writable /dev/full"; exit 77; }
ENOSPC_ADVICE='No space left on device; .*free some space, or write elsewhere'

"$RECTCAL" simulate $S/noisy3.json -o "$T/n3" >/dev/null 2>&1
mkdir -p "$T/prev"
"$RECTCAL" solve -q -o "$T/prev/cam" "$T/n3.obs" >/dev/null
cp "$T/prev/cam.json" "$T/n3.json"
# stdio buffers st_blksize bytes (4096 for /dev/full): a larger file fails
# inside the writer.
BUF=$(stat -c %o /dev/full 2>/dev/null || echo 4096)
bigger() { # FILE: larger than the buffer, or the test would not test
    [ "$(wc -c <"$1")" -gt "$BUF" ] || fail "$1 is no larger than the stdio buffer ($BUF bytes)"
}
bigger "$T/n3.json"

full() { # DIR MATCH ARGS...: run rectcal with DIR's temporary files full
    d=$1 m=$2; shift 2
    ASAN_OPTIONS="verify_asan_link_order=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}" \
        LD_PRELOAD="$FSFAULT" FSFAULT_DIR="$d" FSFAULT_FULL=1 FSFAULT_MATCH="$m" run "$@"
}
kept() { # FILE...: each still as its copy FILE.before
    for f; do cmp -s "$f" "$f.before" || fail "$f was replaced or lost"; done
}

# ---- solve -o: the JSON of the set fills the disk -------------------------------------
for f in cam.yaml cam.ros.yaml cam.json; do cp "$T/prev/$f" "$T/prev/$f.before"; done
full "$T/prev" .cam.json. solve -q -o "$T/prev/cam" "$T/n3.obs"
expect_exit 2
expect_json '.status == "io_error"'
expect_json ".message | test(\"cannot write .*/prev/cam.json: write the temporary file: $ENOSPC_ADVICE\")"
expect_json ".file == \"$T/prev/cam.json\""
kept "$T/prev/cam.yaml" "$T/prev/cam.ros.yaml" "$T/prev/cam.json"
[ "$(ls -A "$T/prev" | wc -l)" = 6 ] || fail "temporary files left: $(ls -A "$T/prev")"

# ---- report -o ------------------------------------------------------------------------
mkdir -p "$T/rep"
"$RECTCAL" report "$T/n3.json" -o "$T/rep/r.svg" >/dev/null 2>&1
bigger "$T/rep/r.svg"
cp "$T/rep/r.svg" "$T/rep/r.svg.before"
full "$T/rep" "" report "$T/n3.json" -o "$T/rep/r.svg"
expect_exit 2
expect_json ".status == \"io_error\" and (.message | test(\"cannot write .*/rep/r.svg: write the temporary file: $ENOSPC_ADVICE\"))"
kept "$T/rep/r.svg"

# ---- simulate -o ----------------------------------------------------------------------
mkdir -p "$T/sim"
cp "$T/n3.obs" "$T/sim/n3.obs"
cp "$T/n3.obs" "$T/sim/n3.obs.before"
bigger "$T/n3.obs"
full "$T/sim" "" simulate $S/noisy3.json -o "$T/sim/n3"
[ "$rc" != 0 ] || fail "simulate succeeded on a full disk"
expect_json ".status == \"io_error\" and (.message | test(\"cannot write .*/sim/n3.obs: write the temporary file: $ENOSPC_ADVICE\"))"
kept "$T/sim/n3.obs"

# ---- render: a frame (written from memory in one go) and the truth file ---------------
"$RECTCAL" render tests/data/scenes/issue3-sheet.json -o "$T/ren" >/dev/null 2>&1
bigger "$T/ren/truth.json"
bigger "$T/ren/01.png"
full "$T/ren" .01.png. render tests/data/scenes/issue3-sheet.json -o "$T/ren"
[ "$rc" != 0 ] || fail "render succeeded on a full disk"
expect_json ".status == \"io_error\" and (.message | test(\"/ren/01.png: write the temporary file: $ENOSPC_ADVICE\"))"
full "$T/ren" .truth.json. render tests/data/scenes/issue3-sheet.json -o "$T/ren"
[ "$rc" != 0 ] || fail "render succeeded on a full disk"
expect_json ".status == \"io_error\" and (.message | test(\"/ren/truth.json: write the temporary file: $ENOSPC_ADVICE\"))"

echo "full_disk: $tests runs passed"
