# daemon.sh: sourced by the tests/cli/daemon_*.sh scripts, which run the
# real rectcald binary, unmodified, from the repository root ($BUILD names
# the build directory; tests/run.sh sets it). Provides:
#   RECTCALD  the binary;  SET  the bundled recording (tests/data/rectcald-replay)
#   T         a fresh temporary directory, removed at exit (with any daemon left)
#   fail MSG                  print MSG and the last run's log, exit 1
#   rcd NAME ARGS...          run rectcald to the end; log in $T/NAME.log, status in $rc
#   rcd_bg NAME ARGS...       start it in the background; its pid in $pid
#   wait_log NAME RE [SEC]    wait (default 60 s) until the log matches RE
#   wait_count NAME RE N [SEC] wait (default 60 s) until N lines of the log match RE
#   wait_exit [SEC]           wait for the background daemon; its status in $rc
# The waits end when what they wait for happens; their limits are safety
# nets for a loaded machine or an ASan build, never what a test measures.
#   expect_rc N               the last run exited N
#   expect_log NAME RE        the log matches the extended regexp RE
#   expect_calibration PREFIX the three files are there, 0644, and say "ok" for 640x480
: "${BUILD:=build}"
RECTCALD="$BUILD/rectcald"
SET=tests/data/rectcald-replay
# the tests set it where they test what rectcald says under systemd (a make
# check run from a unit would otherwise inherit it)
unset INVOCATION_ID
[ -x "$RECTCALD" ] || { echo "no $RECTCALD: run make first" >&2; exit 1; }
command -v jq >/dev/null || { echo "jq is missing: sh tools/deps.sh test" >&2; exit 1; }
T=$(mktemp -d "${TMPDIR:-/tmp}/rectcald-test.XXXXXX")
pid=""
cleanup() {
    [ -n "$pid" ] && kill -KILL "$pid" 2>/dev/null
    rm -rf "$T"
}
trap cleanup EXIT INT TERM
tests=0
last=""

fail() {
    echo "FAIL: $*" >&2
    if [ -n "$last" ] && [ -f "$T/$last.log" ]; then
        echo "--- $last.log:" >&2
        cat "$T/$last.log" >&2
    fi
    exit 1
}

rcd() {
    last=$1
    shift
    rc=0
    "$RECTCALD" "$@" >"$T/$last.log" 2>&1 || rc=$?
    tests=$((tests + 1))
}

rcd_bg() {
    last=$1
    shift
    "$RECTCALD" "$@" >"$T/$last.log" 2>&1 &
    pid=$!
    tests=$((tests + 1))
}

wait_log() {
    n=$(( ${3:-60} * 10 ))
    while [ $n -gt 0 ]; do
        grep -Eq -- "$2" "$T/$1.log" 2>/dev/null && return 0
        sleep 0.1
        n=$((n - 1))
    done
    last=$1
    fail "no line matching /$2/ in $1.log within ${3:-60} s"
}

wait_count() {
    n=$(( ${4:-60} * 10 ))
    while [ $n -gt 0 ]; do
        [ "$(grep -Ec -- "$2" "$T/$1.log" 2>/dev/null)" -ge "$3" ] && return 0
        sleep 0.1
        n=$((n - 1))
    done
    last=$1
    fail "fewer than $3 lines matching /$2/ in $1.log within ${4:-60} s"
}

wait_exit() {
    n=$(( ${1:-60} * 10 ))
    while [ $n -gt 0 ] && kill -0 "$pid" 2>/dev/null; do
        sleep 0.1
        n=$((n - 1))
    done
    kill -0 "$pid" 2>/dev/null && fail "the daemon did not exit within ${1:-60} s"
    rc=0
    wait "$pid" || rc=$?
    pid=""
}

expect_rc() {
    [ "$rc" = "$1" ] || fail "$last: expected exit status $1, got $rc"
}

expect_log() {
    grep -Eq -- "$2" "$T/$1.log" || { last=$1; fail "no line matching /$2/ in $1.log"; }
}

expect_calibration() {
    for ext in yaml ros.yaml json; do
        [ -f "$1.$ext" ] || fail "$1.$ext was not written"
        [ "$(stat -c %a "$1.$ext")" = 644 ] || fail "$1.$ext has mode $(stat -c %a "$1.$ext")"
    done
    jq -e '.status == "ok" and .image == [640, 480] and (.fx > 0)' "$1.json" >/dev/null ||
        fail "$1.json is not an ok 640x480 calibration"
    grep -q '^image_width: 640$' "$1.ros.yaml" || fail "$1.ros.yaml lacks image_width: 640"
    grep -q 'camera_matrix: !!opencv-matrix' "$1.yaml" || fail "$1.yaml lacks camera_matrix"
}
