# common.sh: sourced by the tests/cli/*.sh scripts of the rectcal command.
# They run from the repository root with $BUILD naming the build directory
# (tests/run.sh sets it). Provides:
#   RECTCAL   the binary;  T  a fresh temporary directory, removed at exit
#   fail MSG            print MSG (and the last command's output) and exit 1
#   run ARGS...         run rectcal, stdout in $T/out.json, stderr in $T/err,
#                       exit status in $rc
#   expect_exit N       the last run exited N
#   jqv FILTER          jq -r FILTER on the last run's JSON (fails if not JSON)
#   expect_json FILTER  jq -e FILTER holds on the last run's JSON
: "${BUILD:=build}"
RECTCAL="$BUILD/rectcal"
[ -x "$RECTCAL" ] || { echo "no $RECTCAL: run make first" >&2; exit 1; }
command -v jq >/dev/null || {
    echo "jq is missing: it is in tools/deps.sh TEST_PKGS (sh tools/deps.sh test)" >&2; exit 1; }
T=$(mktemp -d "${TMPDIR:-/tmp}/rectcal-cli.XXXXXX")
trap 'rm -rf "$T"' EXIT INT TERM
tests=0

fail() {
    echo "FAIL: $*" >&2
    if [ -f "$T/out.json" ]; then echo "--- stdout:" >&2; cat "$T/out.json" >&2; fi
    if [ -f "$T/err" ]; then echo "--- stderr:" >&2; cat "$T/err" >&2; fi
    exit 1
}

run() {
    rc=0
    "$RECTCAL" "$@" >"$T/out.json" 2>"$T/err" || rc=$?
    tests=$((tests + 1))
    jq -e . "$T/out.json" >/dev/null 2>&1 || fail "rectcal $*: stdout is not one JSON object"
    [ "$(jq -s length "$T/out.json")" = 1 ] || fail "rectcal $*: stdout holds more than one JSON value"
    # A NaN or Inf would be a bare token: as a value after a key or alone
    # on an array line (the output is pretty-printed, one value per line).
    grep -qiE '^[[:space:]]*("[^"]*":[[:space:]]*)?[-+]?(nan|inf|infinity)[[:space:]]*,?[[:space:]]*$' \
        "$T/out.json" && fail "rectcal $*: NaN or Inf in the JSON"
    return 0
}

expect_exit() {
    [ "$rc" = "$1" ] || fail "expected exit $1, got $rc"
}

jqv() {
    jq -r "$1" "$T/out.json"
}

expect_json() {
    jq -e "$1" "$T/out.json" >/dev/null || fail "expected JSON to satisfy: $1"
}
