#!/bin/sh
# rectcald's calibration files under file-system faults, the real binary
# on the bundled recording: a full disk (ENOSPC) and a read-only one leave
# the previous files exactly as they were, oneshot exits 6 naming the file,
# the step and the reason, continuous mode keeps running; the three files
# are a set: when the second or the third fails (its temporary file's
# fsync says ENOSPC) after the first was written, none is replaced, never
# a new camera.yaml next to an old camera.json; SIGTERM during
# the write lets the write finish (files complete, exit 0); SIGKILL during
# it leaves the previous files intact.
#
# How the faults are made, unprivileged:
#   - build/fsfault.so (tests/fsfault/fsfault.c), LD_PRELOAD: fsync of the
#     temporary file fails with ENOSPC or EROFS, or takes its time (a slow
#     disk: the window for the signals). Always available.
#   - a real full (and a read-only) tmpfs in a user and mount namespace
#     (unshare -rm), where the kernel itself says ENOSPC from write/flush.
#     Skipped, with a note, where user namespaces are not allowed.
set -eu
. tests/cli/lib/daemon.sh
FSFAULT="$PWD/$BUILD/fsfault.so"
[ -f "$FSFAULT" ] || fail "no $FSFAULT: run make tests"
# An ASan rectcald (make SANITIZE=1) must let a preloaded library go first.
ASAN_OPTIONS="verify_asan_link_order=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export ASAN_OPTIONS

# The previous calibration: a good run's files, kept to compare with.
mkdir "$T/out" "$T/old"
rcd first --replay "$SET" --oneshot --output "$T/out/camera" --control none
expect_rc 0
cp -p "$T/out/camera.yaml" "$T/out/camera.ros.yaml" "$T/out/camera.json" "$T/old/"
# Make them recognisably old.
for f in camera.yaml camera.ros.yaml camera.json; do
    printf '# previous\n' >> "$T/out/$f"
    cp -p "$T/out/$f" "$T/old/$f"
done
same_as_old() {
    for f in camera.yaml camera.ros.yaml camera.json; do
        cmp -s "$T/out/$f" "$T/old/$f" || fail "$1: $f changed"
    done
    [ -z "$(ls -A "$T/out" | grep '^\.')" ] || fail "$1: temporary files left: $(ls -A "$T/out")"
}

# ---- a full disk (fsync says ENOSPC) ------------------------------------------------
rc=0
env LD_PRELOAD="$FSFAULT" FSFAULT_DIR="$T/out" FSFAULT_ERRNO=ENOSPC \
    "$RECTCALD" --replay "$SET" --oneshot --output "$T/out/camera" --control none \
    >"$T/enospc.log" 2>&1 || rc=$?
last=enospc
expect_rc 6
expect_log enospc "^rectcald: error: cannot write $T/out/camera.yaml: fsync the temporary file: No space left on device; none of the three files was replaced \(the previous ones are kept\); free some space, or write elsewhere$"
same_as_old enospc

# ---- the set: the second or the third file fails after the first was written ----------
# FSFAULT_MATCH picks one temporary file (".camera.json.XXXXXX"); the ones
# before it were written and fsynced, and are removed again.
for which in ros.yaml json; do
    rc=0
    env LD_PRELOAD="$FSFAULT" FSFAULT_DIR="$T/out" FSFAULT_ERRNO=ENOSPC FSFAULT_LOG=1 \
        FSFAULT_MATCH=".camera.$which." \
        "$RECTCALD" --replay "$SET" --oneshot --output "$T/out/camera" --control none \
        >"$T/set-$which.log" 2>&1 || rc=$?
    last=set-$which
    expect_rc 6
    # the fault hit that file, and only it
    expect_log "set-$which" "^fsfault: fsync .*/out/\.camera\.$which\.[A-Za-z0-9]{6}: No space left on device$"
    [ "$(grep -c '^fsfault: ' "$T/set-$which.log")" = 1 ] || fail "set-$which: more than one fault"
    expect_log "set-$which" "^rectcald: error: cannot write $T/out/camera\.$which: fsync the temporary file: No space left on device; none of the three files was replaced \(the previous ones are kept\); free some space, or write elsewhere$"
    same_as_old "set-$which"
done

# ---- continuous mode keeps running, and says so -----------------------------------------
CTL="$T/ctl.sock"
LD_PRELOAD="$FSFAULT" FSFAULT_DIR="$T/out" FSFAULT_ERRNO=ENOSPC \
    "$RECTCALD" --replay "$SET" --output "$T/out/camera" --control "$CTL" >"$T/cont.log" 2>&1 &
pid=$!
wait_log cont 'No space left on device; none of the three files was replaced \(the previous ones are kept\); free some space, or write elsewhere; still running'
out=$("$RECTCALD" --control "$CTL" --send status) || fail "--send status: $out"
echo "$out" | grep -q 'written=no .*status="not written: cannot write' || fail "status: $out"
kill -TERM "$pid"
wait_exit
expect_rc 0
same_as_old continuous

# ---- a read-only file system (EROFS) --------------------------------------------------------
rc=0
env LD_PRELOAD="$FSFAULT" FSFAULT_DIR="$T/out" FSFAULT_ERRNO=EROFS \
    "$RECTCALD" --replay "$SET" --oneshot --output "$T/out/camera" --control none \
    >"$T/erofs.log" 2>&1 || rc=$?
last=erofs
expect_rc 6
expect_log erofs 'cannot write .*camera.yaml: fsync the temporary file: Read-only file system; .*; the file system is read-only: write elsewhere$'
same_as_old erofs

# ---- SIGTERM during the write: the write finishes, then the daemon stops -------------
LD_PRELOAD="$FSFAULT" FSFAULT_DIR="$T/out" FSFAULT_DELAY_MS=700 FSFAULT_LOG=1 \
    "$RECTCALD" --replay "$SET" --output "$T/out/camera" --control none >"$T/term.log" 2>&1 &
pid=$!
wait_log term '^fsfault: fsync .*/out/\.camera\.yaml'
kill -TERM "$pid"
wait_exit
expect_rc 0
expect_log term '^rectcald: wrote '
expect_log term '^rectcald: stopping on SIGTERM$'
expect_calibration "$T/out/camera"
[ -z "$(ls -A "$T/out" | grep '^\.')" ] || fail "SIGTERM: temporary files left: $(ls -A "$T/out")"
cmp -s "$T/out/camera.json" "$T/old/camera.json" && fail "SIGTERM: camera.json is still the old one"
# the same in oneshot: the files were written, so exit 0. (Each fsync
# takes 2 s here: the signal must come before the daemon is done and gone,
# and wait_log's polling on a loaded machine may take a while to see the
# line; with 0.7 s a late kill could find no process.)
cp -p "$T/old/"* "$T/out/"
LD_PRELOAD="$FSFAULT" FSFAULT_DIR="$T/out" FSFAULT_DELAY_MS=2000 FSFAULT_LOG=1 \
    "$RECTCALD" --replay "$SET" --oneshot --output "$T/out/camera" --control none \
    >"$T/term1.log" 2>&1 &
pid=$!
wait_log term1 '^fsfault: fsync .*/out/\.camera\.ros\.yaml'
kill -TERM "$pid"
wait_exit
expect_rc 0
expect_calibration "$T/out/camera"

# ---- SIGKILL during the write: the previous files are intact ----------------------------
cp -p "$T/old/"* "$T/out/"
LD_PRELOAD="$FSFAULT" FSFAULT_DIR="$T/out" FSFAULT_DELAY_MS=5000 FSFAULT_LOG=1 \
    "$RECTCALD" --replay "$SET" --oneshot --output "$T/out/camera" --control none \
    >"$T/kill.log" 2>&1 &
pid=$!
wait_log kill '^fsfault: fsync .*/out/\.camera\.yaml'
kill -KILL "$pid"
wait_exit
for f in camera.yaml camera.ros.yaml camera.json; do
    cmp -s "$T/out/$f" "$T/old/$f" || fail "SIGKILL: $f changed"
done
# (the killed process's hidden temporary file stays behind: nothing can
# remove it after SIGKILL; the next write makes its own)
rm -f "$T/out"/.camera*

# ---- a real full and a real read-only tmpfs, where namespaces allow ---------------------
if unshare -rm true 2>/dev/null; then
    cat > "$T/ns.sh" <<'NS'
set -eu
T=$1 RECTCALD=$2 SET=$3
mkdir -p "$T/small"
mount -t tmpfs -o size=64k tmpfs "$T/small"
cp -p "$T/old/"* "$T/small/"
# fill what is left
dd if=/dev/zero of="$T/small/filler" bs=1k count=1000 2>/dev/null || true
rc=0
"$RECTCALD" --replay "$SET" --oneshot --output "$T/small/camera" --control none \
    >"$T/tmpfs.log" 2>&1 || rc=$?
echo "$rc" > "$T/tmpfs.rc"
for f in camera.yaml camera.ros.yaml camera.json; do
    cmp -s "$T/small/$f" "$T/old/$f" || echo "changed $f" >> "$T/tmpfs.changed"
done
ls -A "$T/small" | grep '^\.' >> "$T/tmpfs.changed" || true
rm -f "$T/small/filler"
# read-only once the daemon runs (paced: 24 frames at 8 fps), so the write
# meets it (as under systemd: the hint names the ReadWritePaths= drop-in); a
# directory read-only already at start is refused then (exit 2)
INVOCATION_ID=0123456789abcdef "$RECTCALD" --replay "$SET" --oneshot --output "$T/small/camera" \
    --control none --set fps=8 >"$T/rofs.log" 2>&1 &
p=$!
n=0
until grep -q 'the recording has' "$T/rofs.log" 2>/dev/null || [ $n -ge 300 ]; do
    sleep 0.1; n=$((n + 1))
done
mount -o remount,ro "$T/small"
rc=0
wait $p || rc=$?
echo "$rc" > "$T/rofs.rc"
rc=0
"$RECTCALD" --replay "$SET" --oneshot --output "$T/small/camera" --control none \
    >"$T/rofs-start.log" 2>&1 || rc=$?
echo "$rc" > "$T/rofs-start.rc"
# under systemd (INVOCATION_ID set) EROFS is ProtectSystem=strict: the hint
# names the drop-in to add
rc=0
INVOCATION_ID=0123456789abcdef "$RECTCALD" --replay "$SET" --oneshot --output "$T/small/camera" \
    --control none >"$T/rofs-unit.log" 2>&1 || rc=$?
echo "$rc" > "$T/rofs-unit.rc"
for f in camera.yaml camera.ros.yaml camera.json; do
    cmp -s "$T/small/$f" "$T/old/$f" || echo "changed $f" >> "$T/rofs.changed"
done
NS
    unshare -rm sh "$T/ns.sh" "$T" "$PWD/$RECTCALD" "$PWD/$SET" || fail "the namespace script failed"
    last=tmpfs
    [ "$(cat "$T/tmpfs.rc")" = 6 ] || fail "full tmpfs: exit $(cat "$T/tmpfs.rc"), expected 6"
    expect_log tmpfs 'cannot write .*/small/camera\.(yaml|ros\.yaml|json): .*: No space left on device; none of the three files was replaced'
    [ ! -s "$T/tmpfs.changed" ] || fail "full tmpfs: $(cat "$T/tmpfs.changed")"
    last=rofs
    [ "$(cat "$T/rofs.rc")" = 6 ] || fail "read-only tmpfs: exit $(cat "$T/rofs.rc"), expected 6"
    expect_log rofs 'cannot write .*/small/camera.yaml: create the temporary file: Read-only file system; .*; the file system is read-only: write elsewhere \(under systemd: systemctl edit rectcald and add ReadWritePaths=.*/small\)$'
    [ ! -s "$T/rofs.changed" ] || fail "read-only tmpfs: $(cat "$T/rofs.changed")"
    last=rofs-start
    [ "$(cat "$T/rofs-start.rc")" = 2 ] || fail "read-only tmpfs at start: exit $(cat "$T/rofs-start.rc"), expected 2"
    expect_log rofs-start "^rectcald: --output: output: the calibration files cannot be created in .*/small: Read-only file system; the file system is read-only: write elsewhere$"
    last=rofs-unit
    [ "$(cat "$T/rofs-unit.rc")" = 2 ] || fail "read-only tmpfs at start under systemd: exit $(cat "$T/rofs-unit.rc"), expected 2"
    expect_log rofs-unit "^rectcald: --output: output: the calibration files cannot be created in (.*)/small: Read-only file system; the file system is read-only: write elsewhere \(under systemd: systemctl edit rectcald and add ReadWritePaths=.*/small\)$"
    echo "daemon_files: real tmpfs checks ran (unshare -rm)"
else
    echo "daemon_files: note: no user namespaces here; the real tmpfs checks were skipped (fsfault.so covered ENOSPC and EROFS)"
fi
echo "daemon_files: passed"
