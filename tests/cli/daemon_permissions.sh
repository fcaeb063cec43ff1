#!/bin/sh
# What rectcald says when permissions refuse it, the real binary. As root
# they never do (access() lets root through, and root connects to any
# socket), so as root the cases run rectcald as nobody (setpriv, from
# util-linux) against root's files; as another user, the cases that user
# can meet with its own files (a directory it made read-only), and the
# rest is reported as skipped (exit 77). An output directory, or a control
# socket's directory, that rectcald's user cannot write is refused at start
# (exit 2, before the recording is opened), named, with whose it is, who
# rectcald runs as, and what to do; --send to a socket of another user
# says whose it is and as whom to run, and past a directory closed to this
# user says so.
set -eu
. tests/cli/lib/daemon.sh

# the modes below are undone before the directory goes (a user's own 0555
# directory would refuse rm -rf)
cleanup() {
    [ -z "$pid" ] || kill -KILL "$pid" 2>/dev/null || true
    chmod -R u+rwX "$T" 2>/dev/null || true
    rm -rf "$T"
}

skipped=""
if [ "$(id -u)" = 0 ]; then
    command -v setpriv >/dev/null ||
        { echo "SKIP: as root these cases run rectcald as nobody, with setpriv (util-linux), which is missing"; exit 77; }
    AS="setpriv --reuid=65534 --regid=65534 --clear-groups"
    ME=$(getent passwd 65534 | cut -d: -f1) || true
    [ -n "$ME" ] || ME="uid 65534"
    OWNER=root
    RO=0755 # root's directory, open to read, closed to nobody's writes
    # nobody reaches T, the binary (the checkout may be in a home directory
    # nobody cannot enter) and the recording, and meets only what each case closes
    chmod 0755 "$T"
    cp "$RECTCALD" "$T/rectcald"
    RUN="$T/rectcald"
else
    AS=""
    ME=$(id -un)
    OWNER=$ME
    RO=0555 # this user's own directory, made read-only
    RUN="$RECTCALD"
fi
mkdir "$T/rec"
cp "$SET"/* "$T/rec/"
chmod -R a+rX "$T/rec"

# as $ME: rectcald ARGS, log in $T/NAME.log, status in $rc
as_me() {
    last=$1
    shift
    rc=0
    $AS "$RUN" "$@" >"$T/$last.log" 2>&1 || rc=$?
    tests=$((tests + 1))
}

# ---- an output directory rectcald's user cannot write: exit 2 at start ----------
mkdir "$T/out"
chmod "$RO" "$T/out"
HINT="Permission denied; the directory is $OWNER's, mode $RO, and rectcald runs as $ME: let $ME write there \\(chown or chmod the directory\\), or write elsewhere\$"
as_me out-ro --replay "$T/rec" --oneshot --output "$T/out/camera" --control none
expect_rc 2
expect_log out-ro "^rectcald: --output: output: the calibration files cannot be created in $T/out: $HINT"
grep -q 'opened' "$T/out-ro.log" && fail "out-ro: the recording was opened before the refusal"
[ -z "$(ls -A "$T/out")" ] || fail "out-ro: files in the directory: $(ls -A "$T/out")"
# --check-config warns (the unit's StateDirectory= may fix it by the start) with the same advice
as_me out-ro-check --replay "$T/rec" --output "$T/out/camera" --control none --check-config
expect_rc 0
expect_log out-ro-check "^rectcald: warning: --output: output: the calibration files cannot be created in $T/out: Permission denied; rectcald will refuse to start \\(exit 2\\) .*; the directory is $OWNER's, mode $RO, and rectcald runs as $ME: "
# the control socket's directory: the same
mkdir "$T/own-out"
[ -z "$AS" ] || chown 65534:65534 "$T/own-out"
as_me ctl-ro --replay "$T/rec" --oneshot --output "$T/own-out/camera" --control "$T/out/ctl.sock"
expect_rc 2
expect_log ctl-ro "^rectcald: --control: control_socket: the socket cannot be created in $T/out: $HINT"
[ ! -e "$T/own-out/camera.json" ] || fail "ctl-ro: a calibration was written"

# ---- --send: another user's socket (0600) --------------------------------------------
if [ -n "$AS" ]; then
    rcd_bg daemon --replay "$T/rec" --output "$T/own-out/root" --control "$T/ctl.sock"
    wait_log daemon '^rectcald: control socket '
    as_me send-other --control "$T/ctl.sock" --send status
    expect_rc 1
    expect_log send-other "^rectcald: --send: $T/ctl.sock: Permission denied; the socket is root's, mode 0600, so only its owner may connect: run --send as root, the user rectcald runs as\$"
    "$RECTCALD" --control "$T/ctl.sock" --send status >/dev/null ||
        fail "the daemon does not answer its own user"
    kill -TERM "$pid"
    wait_exit
    expect_rc 0
else
    skipped="$skipped --send to another user's socket (needs root, to run as nobody);"
fi

# ---- --send: a directory on the way is closed to this user ------------------------------
# (the socket need not be there: the directory refuses first)
mkdir "$T/closed"
chmod "$([ -n "$AS" ] && echo 0700 || echo 0000)" "$T/closed"
as_me send-closed --control "$T/closed/ctl.sock" --send status
expect_rc 1
expect_log send-closed "^rectcald: --send: $T/closed/ctl.sock: Permission denied; a directory on the way to the socket is closed to this user \\(the units make /run/rectcald mode 0750\\): run --send as the user rectcald runs as \\(rectcald under the units\\), or as root\$"

if [ -n "$skipped" ]; then
    echo "daemon_permissions: $tests runs passed as $ME"
    echo "SKIP: not run:$skipped"
    exit 77
fi
echo "daemon_permissions: $tests runs passed (rectcald as $ME)"
