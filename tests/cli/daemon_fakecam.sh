#!/bin/sh
# rectcald over V4L2 against the fake camera (build/fakecam.so, LD_PRELOAD
# over the real, unmodified binary) playing the bundled recording at 30 fps:
# it calibrates from YUYV and from MJPEG, opened by its /dev/v4l/by-id name;
# survives an unplug and replug mid-stream, EAGAIN bursts, frames the
# driver flags and corrupt MJPEG frames (each logged); gives up at the
# timeout when the camera is gone for good or was never there; with the
# output directory full (ENOSPC) keeps the previous files and exits 6; lets
# a write SIGTERM interrupts finish (exit 0); and stops on SIGTERM while
# waiting for a device.
set -eu
. tests/cli/lib/daemon.sh
FAKECAM="$PWD/$BUILD/fakecam.so"
[ -f "$FAKECAM" ] || fail "no $FAKECAM: run make tests"
ASAN_OPTIONS="verify_asan_link_order=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export ASAN_OPTIONS
BYID=/dev/v4l/by-id/usb-rectcal_fakecam-video-index0
mkdir "$T/out"

# cam NAME [VAR=VALUE...] -- [rectcald options]: oneshot on the fake camera
# (--timeout 120 is a safety net: a run ends when it has calibrated; the
# tests of the timeout itself pass their own)
cam() {
    last=$1; shift
    envs=""
    while [ "$1" != "--" ]; do envs="$envs $1"; shift; done
    shift
    rc=0
    env LD_PRELOAD="$FAKECAM" FAKECAM_FRAMES="$PWD/$SET" $envs \
        "$RECTCALD" --oneshot --control none --timeout 120 "$@" >"$T/$last.log" 2>&1 || rc=$?
    tests=$((tests + 1))
}

# ---- YUYV, by its stable name ---------------------------------------------------------
cam yuyv FAKECAM_FORMATS=YUYV -- --device "$BYID" --output "$T/out/yuyv"
expect_rc 0
expect_log yuyv "^rectcald: v4l2 opened /dev/video0: 640x480 YUYV"
expect_log yuyv '^rectcald: view 3 of 3 accepted: .*calibrated'
expect_calibration "$T/out/yuyv"
jq -e '.capture.backend == "v4l2" and .capture.pixel_format == "YUYV" and .capture.driver == "fakedev"
       and (.fx - 600 | fabs) < 6' "$T/out/yuyv.json" >/dev/null ||
    fail "yuyv.json: $(jq -c '{fx, capture}' "$T/out/yuyv.json")"

# ---- MJPEG, decoded by the daemon ---------------------------------------------------------
cam mjpeg FAKECAM_FORMATS=MJPG -- --device /dev/video0 --output "$T/out/mjpeg"
expect_rc 0
expect_log mjpeg "640x480 MJPG"
expect_calibration "$T/out/mjpeg"
jq -e '.capture.pixel_format == "MJPG" and (.fx - 600 | fabs) < 6' "$T/out/mjpeg.json" >/dev/null ||
    fail "mjpeg.json: $(jq -c '{fx, capture}' "$T/out/mjpeg.json")"

# ---- unplugged and plugged back in mid-stream ----------------------------------------------
cam replug FAKECAM_FORMATS=YUYV FAKECAM_UNPLUG_AFTER=8 FAKECAM_REPLUG_MS=700 -- \
    --device "$BYID" --output "$T/out/replug"
expect_rc 0
expect_log replug 'warning: v4l2 .* lost: '
expect_log replug '^rectcald: v4l2 reopened /dev/video0: 640x480 YUYV'
expect_calibration "$T/out/replug"

# ---- EAGAIN bursts, flagged and corrupt frames ---------------------------------------------
cam faults FAKECAM_FORMATS=MJPG FAKECAM_EAGAIN_EVERY=5 FAKECAM_EAGAIN_BURST=4 \
    FAKECAM_ERROR_EVERY=11 FAKECAM_CORRUPT_EVERY=13 -- --device /dev/video0 --output "$T/out/faults"
expect_rc 0
expect_log faults 'warning: frame [0-9]+ flagged as damaged by the driver, skipped \(1 so far\)'
expect_log faults 'warning: frame [0-9]+ skipped: corrupt or truncated MJPEG data \(1 so far\)'
grep -q 'lost' "$T/faults.log" && fail "faults: EAGAIN or a bad frame was taken for a lost device"
expect_calibration "$T/out/faults"

# ---- the output directory full, then SIGTERM during the write ----------------------------
# build/fsfault.so (tests/fsfault/fsfault.c) after the fake camera: fsync
# of the temporary files in $T/full fails with ENOSPC, or takes 700 ms.
FSFAULT="$PWD/$BUILD/fsfault.so"
[ -f "$FSFAULT" ] || fail "no $FSFAULT: run make tests"
mkdir "$T/full" "$T/old"
for ext in yaml ros.yaml json; do
    { cat "$T/out/yuyv.$ext"; printf '# previous\n'; } > "$T/full/camera.$ext"
    chmod 0644 "$T/full/camera.$ext"
    cp -p "$T/full/camera.$ext" "$T/old/camera.$ext"
done
cam enospc FAKECAM_FORMATS=YUYV LD_PRELOAD="$FAKECAM:$FSFAULT" FSFAULT_DIR="$T/full" \
    FSFAULT_ERRNO=ENOSPC -- --device "$BYID" --output "$T/full/camera"
expect_rc 6
expect_log enospc "^rectcald: error: cannot write $T/full/camera.yaml: fsync the temporary file: No space left on device; none of the three files was replaced \(the previous ones are kept\); free some space, or write elsewhere$"
for ext in yaml ros.yaml json; do
    cmp -s "$T/full/camera.$ext" "$T/old/camera.$ext" || fail "enospc: camera.$ext changed"
done
[ -z "$(ls -A "$T/full" | grep '^\.')" ] || fail "enospc: temporary files left: $(ls -A "$T/full")"

env LD_PRELOAD="$FAKECAM:$FSFAULT" FAKECAM_FRAMES="$PWD/$SET" FAKECAM_FORMATS=MJPG \
    FSFAULT_DIR="$T/full" FSFAULT_DELAY_MS=700 FSFAULT_LOG=1 \
    "$RECTCALD" --oneshot --control none --timeout 30 --device "$BYID" --output "$T/full/camera" \
    >"$T/termwrite.log" 2>&1 &
pid=$!
tests=$((tests + 1))
wait_log termwrite '^fsfault: fsync .*/full/\.camera\.yaml' 40
kill -TERM "$pid"
wait_exit
last=termwrite
expect_rc 0
expect_log termwrite "^rectcald: wrote $T/full/camera.yaml, $T/full/camera.ros.yaml, $T/full/camera.json$"
expect_calibration "$T/full/camera"
cmp -s "$T/full/camera.json" "$T/old/camera.json" && fail "termwrite: camera.json is still the old one"
jq -e '.capture.pixel_format == "MJPG"' "$T/full/camera.json" >/dev/null || fail "termwrite: not this run's file"
[ -z "$(ls -A "$T/full" | grep '^\.')" ] || fail "termwrite: temporary files left: $(ls -A "$T/full")"

# ---- gone for good: oneshot gives up at its timeout ----------------------------------------
cam gone FAKECAM_FORMATS=YUYV FAKECAM_UNPLUG_AFTER=5 FAKECAM_REPLUG_MS=-1 -- \
    --device "$BYID" --output "$T/out/gone" --timeout 3
expect_rc 5
expect_log gone 'lost: '
expect_log gone 'cannot open v4l2 /dev/v4l/by-id/usb-rectcal_fakecam-video-index0: .*; retrying in'
expect_log gone '^rectcald: error: timeout after 3 s: [0-2] of 3 views accepted'
[ ! -e "$T/out/gone.json" ] || fail "gone: a calibration was written"

# ---- never there ---------------------------------------------------------------------------------
cam absent FAKECAM_FORMATS=YUYV -- --device /dev/video9 --output "$T/out/absent" --timeout 1
expect_rc 5
expect_log absent 'timeout after 1 s: v4l2 /dev/video9 never opened \(.*No such file or directory'

# ---- SIGTERM while waiting for the device: oneshot exits 8 ---------------------------------
env LD_PRELOAD="$FAKECAM" FAKECAM_FRAMES="$PWD/$SET" \
    "$RECTCALD" --oneshot --control none --device /dev/video9 --output "$T/out/term" \
    >"$T/term.log" 2>&1 &
pid=$!
wait_log term 'cannot open v4l2 /dev/video9'
kill -TERM "$pid"
wait_exit
expect_rc 8
expect_log term '^rectcald: stopping on SIGTERM$'
echo "daemon_fakecam: $tests runs passed"
