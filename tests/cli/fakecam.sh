#!/bin/sh
# The fake camera (build/fakecam.so, LD_PRELOAD) under the real V4L2
# backend (build/capstream streams through cap_v4l2_ops with real
# syscalls): opens by its /dev/v4l/by-id name, plays the recorded set
# exactly in every raw format, single- and multi-planar, with padded rows,
# as MJPEG within JPEG's error, and injects the faults the daemon must
# survive: error-flagged buffers, corrupt frames, EAGAIN bursts, unplug and
# replug, an unplug for good, the end of a non-looping set.
set -eu
. tests/cli/lib/common.sh

FAKECAM="$PWD/$BUILD/fakecam.so"
CAPSTREAM="$BUILD/capstream"
[ -f "$FAKECAM" ] && [ -x "$CAPSTREAM" ] || fail "no $FAKECAM or $CAPSTREAM: run make tests"
BYID=/dev/v4l/by-id/usb-rectcal_fakecam-video-index0
# capstream may be an ASan build (make SANITIZE=1); the preloaded fake is
# not, and must come first.
ASAN_OPTIONS="verify_asan_link_order=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export ASAN_OPTIONS

# The recorded set: 6 gray 160x120 frames, a bright patch moving right.
mkdir "$T/set"
for i in 0 1 2 3 4 5; do
    awk -v k="$i" 'BEGIN { print "P2"; print "160 120"; print "255";
        for (y = 0; y < 120; y++) for (x = 0; x < 160; x++) {
            v = 40 + int(x / 2) + int(y / 3)
            if (x > 20 + 15 * k && x < 70 + 15 * k && y > 30 && y < 90) v = 230 - int(x / 4)
            print v } }' > "$T/set/frame$i.pgm"
done

# stream NAME [VAR=VALUE...] -- [capstream options]: output in $T/NAME, status in $rc
stream() {
    name=$1; shift
    envs=""
    while [ "$1" != "--" ]; do envs="$envs $1"; shift; done
    shift
    rc=0
    env LD_PRELOAD="$FAKECAM" FAKECAM_FRAMES="$T/set" $envs \
        "$CAPSTREAM" --expect "$T/set" "$@" >"$T/$name" 2>"$T/$name.err" || rc=$?
    tests=$((tests + 1))
}
expect_rc() { [ "$rc" = "$1" ] || { cat "$T/$name" "$T/$name.err" >&2; fail "$name: exit $rc, expected $1"; }; }
has() { grep -q -- "$1" "$T/$name" || { cat "$T/$name" >&2; fail "$name: no line matching: $1"; }; }
summary() { has "^summary $1\$"; }
# the largest "diff=" of the good frames
worst() { sed -n 's/.* diff=\([0-9]*\)$/\1/p' "$T/$name" | sort -n | tail -n 1; }

# ---- formats -----------------------------------------------------------------
stream yuyv FAKECAM_FPS=0 -- --device "$BYID" --frames 8
expect_rc 0
has "^open $BYID -> /dev/video0 driver=fakedev 160x120 YUYV bpl=320 buffers=4 mplane=0$"
[ "$(worst)" = 0 ] || fail "yuyv: frames differ from the set (worst $(worst))"
# every frame in the set's order, from the first, then around again
[ "$(sed -n 's/.* match=\([0-9]*\) .*/\1/p' "$T/yuyv" | tr '\n' ' ')" = "0 1 2 3 4 5 0 1 " ] ||
    fail "yuyv: frames out of order: $(sed -n 's/.* match=\([0-9]*\) .*/\1/p' "$T/yuyv" | tr '\n' ' ')"
has "^frame seq=7 bytes=38400 match=1 diff=0$"

stream grey_mplane FAKECAM_FPS=0 FAKECAM_FORMATS=GREY FAKECAM_MPLANE=1 FAKECAM_PAD=12 -- --frames 4
expect_rc 0
has "160x120 GREY bpl=172 buffers=4 mplane=1$"
[ "$(worst)" = 0 ] || fail "grey_mplane: frames differ from the set"

stream nv12_padded FAKECAM_FPS=0 FAKECAM_FORMATS=YUYV,NV12 FAKECAM_PAD=3 -- --format NV12 --frames 4
expect_rc 0
has "160x120 NV12 bpl=163 buffers=4 mplane=0$"
[ "$(worst)" = 0 ] || fail "nv12_padded: frames differ from the set"

# At quality 90 the sharp patch edges differ by 9-14 levels (measured);
# 24 catches a wrong frame or a broken decode (the frames differ by 190).
stream mjpeg FAKECAM_FPS=0 FAKECAM_FORMATS=MJPG -- --frames 6
expect_rc 0
has " MJPG bpl=0 "
[ "$(worst)" -le 24 ] || fail "mjpeg: worst difference $(worst) > 24"

# At 30 fps (the default) in real time: contiguous sequence numbers. With
# 30 buffers a frame is dropped (a gap) only if this stalls for a second
# (4 buffers: 0.13 s, which a loaded machine can reach).
stream realtime FAKECAM_FORMATS=YUYV -- --frames 5 --buffers 30
expect_rc 0
has "^frame seq=4 "

# ---- faults ------------------------------------------------------------------
# 14 frames delivered: 4, 8, 12 flagged; 3, 6, 9 corrupt (12 is flagged
# first); 2 EAGAINs after frames 5 and 10. Good: 14 - 3 - 3 = 8.
stream faults FAKECAM_FPS=0 FAKECAM_FORMATS=MJPG FAKECAM_ERROR_EVERY=4 FAKECAM_CORRUPT_EVERY=3 \
    FAKECAM_EAGAIN_EVERY=5 FAKECAM_EAGAIN_BURST=2 -- --frames 8
expect_rc 0
summary "good=8 flagged=3 bad=3 eagain=4 reopens=0"
has "^skip seq=2 convert=EBADMSG$"
has "^skip seq=3 flagged$"
[ "$(worst)" -le 24 ] || fail "faults: a good frame is wrong (worst $(worst))"

stream raw_corrupt FAKECAM_FPS=0 FAKECAM_CORRUPT_EVERY=2 -- --frames 3
expect_rc 0
summary "good=3 flagged=0 bad=2 eagain=0 reopens=0"
has "^skip seq=1 convert=EINVAL$"

# Unplugged after 3 and after 7 frames, back 1 s later each time: the
# backend says ENODEV, reopening by the by-id name fails (ENOENT) until the
# node is back, and streaming resumes. (The first reopen is tried 20 ms
# after the loss; the second leaves a loaded machine a second to get there
# before the node is back, where 200 ms was not always enough.)
stream unplug FAKECAM_FPS=0 FAKECAM_UNPLUG_AFTER=3,7 FAKECAM_REPLUG_MS=1000 FAKECAM_LOG=1 -- \
    --device "$BYID" --frames 10
expect_rc 0
summary "good=10 flagged=0 bad=0 eagain=0 reopens=2"
has "^enodev: poll on /dev/video0: POLLERR POLLHUP (device unplugged?)$"
has "^reopen failed: $BYID: No such file or directory$"
has "^reopened after "
grep -q "^fakecam: /dev/video0 unplugged after frame 7, back in 1000 ms$" "$T/unplug.err" ||
    fail "unplug: no log line for the second unplug"
grep -q "^fakecam: /dev/video0 replugged$" "$T/unplug.err" || fail "unplug: no replug log line"

# The same through a caller's own poll, ppoll and select on the device
# descriptor (as the daemon's loop waits): select cannot see POLLERR, so
# there the backend's DQBUF says ENODEV.
for w in poll ppoll select; do
    stream "unplug_$w" FAKECAM_UNPLUG_AFTER=4 FAKECAM_REPLUG_MS=100 -- --wait "$w" --frames 8
    expect_rc 0
    summary "good=8 flagged=0 bad=0 eagain=0 reopens=1"
    [ "$(worst)" = 0 ] || fail "unplug_$w: frames differ from the set"
done
has "^enodev: VIDIOC_DQBUF on /dev/video0: No such device$"
name=unplug_ppoll
has "^enodev: own wait: POLLERR/POLLHUP$"

# The by-id name is a relative link to the node, as udev makes it.
[ "$(env LD_PRELOAD="$FAKECAM" FAKECAM_FRAMES="$T/set" readlink "$BYID")" = "../../video0" ] ||
    fail "readlink $BYID under the fake is not ../../video0"
tests=$((tests + 1))

stream gone FAKECAM_FPS=0 FAKECAM_UNPLUG_AFTER=2 FAKECAM_REPLUG_MS=-1 -- --frames 10 --reopen-for-ms 300
expect_rc 4
summary "good=2 flagged=0 bad=0 eagain=0 reopens=0"

# A set that does not loop: 6 frames, then silence (poll times out).
stream silent FAKECAM_FPS=0 FAKECAM_LOOP=0 -- --frames 10 --timeout-ms 200
expect_rc 3
summary "good=6 flagged=0 bad=0 eagain=0 reopens=0"

# ---- the harness itself -------------------------------------------------------
stream badenv FAKECAM_FPS=fast -- --frames 1
expect_rc 2
grep -q "fakecam: FAKECAM_FPS=fast: expected an integer in 0..240" "$T/badenv.err" ||
    fail "badenv: no message naming the variable"

# Without FAKECAM_FRAMES the interposer is inert: other paths pass through.
rc=0
env LD_PRELOAD="$FAKECAM" "$CAPSTREAM" --device /dev/rectcal-no-such-video >"$T/inert" 2>&1 || rc=$?
[ "$rc" = 5 ] && grep -q "No such file or directory" "$T/inert" || fail "inert: $(cat "$T/inert")"

echo "fakecam: $tests runs passed"
