#!/bin/sh
# rectcald on the bundled recording (--replay), the real binary: oneshot
# judges every view once with its reason, calibrates and writes the three
# files; continuous mode recalibrates on SIGHUP and on the control socket
# and stops cleanly on SIGTERM; the command line and the config file are
# checked, with file:line in every error; --send says what to check when
# nobody answers (no socket, a dead daemon's, a stopped one); oneshot says
# why it gives up (timeout 5, the recording ending 7) and refuses frames of
# another size, with advice for a recording.
set -eu
. tests/cli/lib/daemon.sh

# ---- oneshot: the views, their reasons, the files -------------------------------
mkdir "$T/out"
rcd oneshot --replay "$SET" --oneshot --output "$T/out/camera" --control none
expect_rc 0
expect_log oneshot '^rectcald: view 1 of 3 accepted: tilt [0-9]+ deg \(blur [0-9.]+ px, 0003\.jpg\)$'
expect_log oneshot 'view rejected: tilt 6 deg < 15: tilt the rectangle more.*\(0008\.jpg\)$'
expect_log oneshot 'view rejected: tilt [0-9]+ deg, but only [0-9.]+ deg from accepted view 1 .*\(0018\.jpg\)$'
expect_log oneshot '^rectcald: view 3 of 3 accepted: .*calibrated: f [0-9.]+ px'
expect_log oneshot "^rectcald: wrote $T/out/camera.yaml, $T/out/camera.ros.yaml, $T/out/camera.json$"
[ "$(grep -c 'view .*accepted\|view rejected' "$T/oneshot.log")" = 5 ] ||
    fail "expected one line for each of the 5 still views"
expect_calibration "$T/out/camera"
# The recording's truth is fx = fy = 600, (322, 237), k1 = 0.1; three noisy
# rendered views: within 1% and 3 px (the solver's own tests bound its
# accuracy; this checks that the daemon hands it the right views).
jq -e '(.fx - 600 | fabs) < 6 and (.u0 - 322 | fabs) < 3 and (.v0 - 237 | fabs) < 3 and
       .capture.backend == "replay" and ([.views[].name] == ["0003.jpg", "0013.jpg", "0023.jpg"])' \
    "$T/out/camera.json" >/dev/null || fail "camera.json: $(jq -c '{fx, u0, v0, capture, views: [.views[].name]}' "$T/out/camera.json")"

# ---- continuous: SIGHUP, the control socket, SIGTERM ----------------------------
CTL="$T/ctl.sock"
rcd_bg cont --replay "$SET" --output "$T/out/cont" --control "$CTL"
wait_log cont '^rectcald: wrote '
[ "$(stat -c %a "$CTL")" = 600 ] || fail "control socket mode $(stat -c %a "$CTL"), expected 600"
out=$("$RECTCALD" --control "$CTL" --send status) || fail "--send status failed: $out"
echo "$out" | grep -Eq '^ok state=stopped views=3/3 .*source=replay size=640x480 written=yes fx=[0-9.]+ ' ||
    fail "status: $out"
kill -HUP "$pid"
wait_log cont '^rectcald: SIGHUP: collecting 3 views$'
wait_count cont '^rectcald: wrote ' 2
[ "$(grep -c '^rectcald: wrote ' "$T/cont.log")" = 2 ] || { last=cont; fail "more than a second calibration after SIGHUP"; }
out=$("$RECTCALD" --control "$CTL" --send help) || fail "--send help: $out"
[ "$out" = "ok commands: status recalibrate help" ] || fail "help: $out"
out=$("$RECTCALD" --control "$CTL" --send recalibrate) || fail "--send recalibrate: $out"
[ "$out" = "ok recalibrating" ] || fail "recalibrate: $out"
wait_count cont '^rectcald: wrote ' 3
[ "$(grep -c '^rectcald: wrote ' "$T/cont.log")" = 3 ] || { last=cont; fail "more than a third calibration after recalibrate"; }
rc=0
"$RECTCALD" --control "$CTL" --send frobnicate >"$T/bad-cmd" || rc=$?
[ "$rc" = 2 ] && grep -q "^error unknown command 'frobnicate'" "$T/bad-cmd" || fail "unknown command: $(cat "$T/bad-cmd")"
# a second daemon on the same socket is refused, and the first is left alone
rcd second --replay "$SET" --output "$T/out/second" --control "$CTL"
expect_rc 1
expect_log second "cannot create the control socket $CTL: another rectcald answers on it"
"$RECTCALD" --control "$CTL" --send status >/dev/null || fail "the first daemon stopped answering"
kill -TERM "$pid"
wait_exit
expect_rc 0
expect_log cont '^rectcald: stopping on SIGTERM$'
[ ! -e "$CTL" ] || fail "the control socket was left behind"
expect_calibration "$T/out/cont"

# ---- continuous, not calibrating at start: the status says there is no calibration ---
rcd_bg idle --replay "$SET" --output "$T/out/idle" --control "$CTL" --set calibrate_on_start=no
wait_log idle '^rectcald: control socket '
wait_log idle '^rectcald: replay opened '
out=$("$RECTCALD" --control "$CTL" --send status) || fail "--send status (idle) failed: $out"
echo "$out" | grep -Eq '^ok state=stopped views=0/3 .* written=no calibration=none status="idle, no calibration yet: waiting for SIGHUP or recalibrate"$' ||
    fail "idle status: $out"
echo "$out" | grep -q 'fx=' && fail "idle status has fx= before any calibration: $out"
kill -TERM "$pid"
wait_exit
expect_rc 0

# ---- the command line and the config file ------------------------------------------
rcd two-sources --replay "$SET" --device /dev/video0
expect_rc 2
expect_log two-sources 'choose one frame source'
rcd bad-option --frobnicate
expect_rc 2
rcd stray --oneshot extra
expect_rc 2
expect_log stray "unexpected argument 'extra'"
printf 'views = 3\ntimeout = soon\n' > "$T/bad.conf"
rcd bad-conf --config "$T/bad.conf" --replay "$SET"
expect_rc 2
expect_log bad-conf "^rectcald: $T/bad.conf:2: timeout: 'soon' is not a decimal number"
printf 'view = 3\n' > "$T/typo.conf"
rcd typo --config "$T/typo.conf"
expect_rc 2
expect_log typo "$T/typo.conf:1: unknown key 'view'"
rcd bad-flag --replay "$SET" --timeout -1
expect_rc 2
expect_log bad-flag "^rectcald: --timeout: timeout: '-1' is not a decimal number"
rcd output-dir --replay "$SET" --oneshot --output "$T/out/" --control none
expect_rc 2
expect_log output-dir "^rectcald: --output: the output prefix '$T/out/' names a directory; give a file prefix such as $T/out/camera"
rcd no-conf --config "$T/missing.conf"
expect_rc 2
expect_log no-conf "missing.conf: cannot read the config file: No such file or directory"
# a config file that opens but cannot be read (/proc/self/mem says EIO at offset 0)
rcd conf-eio --config /proc/self/mem --check-config
expect_rc 2
expect_log conf-eio '^rectcald: /proc/self/mem: read error: Input/output error$'
printf 'source = replay\nreplay = %s\nviews = 4\n' "$SET" > "$T/good.conf"
rcd print --config "$T/good.conf" --views 5 --print-config
expect_rc 0
expect_log print '^views = 5$'
expect_log print "^# \(set by --views; default 3\)$"
grep -v '^#' "$T/print.log" | grep -v '^$' > "$T/printed.conf"
rcd check --config "$T/printed.conf" --output "$T/out/x" --check-config
expect_rc 0
rcd check-bad --config "$T/good.conf" --set max_views=3 --check-config
expect_rc 2
expect_log check-bad 'max_views \(3\) is smaller than views \(4\)'
rcd set-no-eq --set views
expect_rc 2
expect_log set-no-eq '--set views: expected KEY=VALUE'
rcd many $(i=0; while [ $i -lt 70 ]; do printf -- '--stats '; i=$((i + 1)); done)
expect_rc 2
expect_log many 'too many options'
rcd send-away --control "$T/nobody.sock" --send status
expect_rc 1
expect_log send-away "^rectcald: --send: $T/nobody.sock: No such file or directory; is rectcald running \(systemctl status rectcald\), with its control socket at $T/nobody.sock \(--control PATH, control_socket\)\?$"
# a dead daemon's socket: nobody answers
rcd_bg killed --replay "$SET" --output "$T/out/killed" --control "$T/dead.sock"
wait_log killed '^rectcald: control socket '
kill -KILL "$pid"
wait "$pid" || true
pid=""
[ -S "$T/dead.sock" ] || fail "the killed daemon left no socket to test with"
rcd send-dead --control "$T/dead.sock" --send status
expect_rc 1
expect_log send-dead "^rectcald: --send: $T/dead.sock: Connection refused; is rectcald running \(systemctl status rectcald\), with its control socket at $T/dead.sock \(--control PATH, control_socket\)\?$"
# a stopped (or stuck) daemon: no fake server, the real one under SIGSTOP.
# The kernel queues a few connections for it (the listen backlog), whose
# clients wait 5 s for an answer that never comes (ETIMEDOUT); past the
# queue, connect itself gives up after 5 s (EAGAIN). Both say to look at
# the daemon. Eight clients at once, so both happen whatever the backlog.
rcd_bg stuck --replay "$SET" --output "$T/out/stuck" --control "$T/stuck.sock"
wait_log stuck '^rectcald: control socket '
kill -STOP "$pid"
start=$(date +%s)
clients=""
for i in 1 2 3 4 5 6 7 8; do
    "$RECTCALD" --control "$T/stuck.sock" --send status >"$T/send-stuck-$i.log" 2>&1 &
    clients="$clients $!"
done
i=0
for c in $clients; do
    i=$((i + 1))
    rc=0
    wait "$c" || rc=$?
    tests=$((tests + 1))
    last=send-stuck-$i
    expect_rc 1
done
secs=$(($(date +%s) - start))
STUCK="is it stopped or stuck (systemctl status rectcald, journalctl -u rectcald)?"
n_answer=$(grep -Flx "rectcald: --send: $T/stuck.sock: Connection timed out; rectcald did not answer within 5 s: $STUCK" "$T"/send-stuck-*.log | wc -l)
n_take=$(grep -Flx "rectcald: --send: $T/stuck.sock: Resource temporarily unavailable; rectcald did not take the connection within 5 s: $STUCK" "$T"/send-stuck-*.log | wc -l)
[ "$n_answer" -ge 1 ] && [ "$n_take" -ge 1 ] && [ $((n_answer + n_take)) = 8 ] ||
    { last=""; fail "--send to a stopped daemon: $n_answer timed out waiting, $n_take not taken, of 8: $(cat "$T"/send-stuck-*.log)"; }
[ "$secs" -ge 4 ] || fail "--send to a stopped daemon gave up after $secs s, not the 5 s it says"
echo "--send to a stopped daemon: $n_answer of 8 timed out waiting for the answer, $n_take connections not taken, after $secs s"
kill -CONT "$pid"
kill -TERM "$pid"
wait_exit
last=stuck
expect_rc 0
rcd send-long --control "$T/$(printf '%0120d' 0).sock" --send status
expect_rc 1
expect_log send-long "File name too long; a Unix socket's path holds at most 107 bytes$"
rcd send-none --control none --send status
expect_rc 2
expect_log send-none 'control_socket is none; give --control PATH, the socket rectcald was started with$'
touch "$T/not-a-socket"
rcd ctl-file --replay "$SET" --control "$T/not-a-socket" --oneshot --output "$T/out/cf"
expect_rc 1
expect_log ctl-file 'something that is not a socket is in the way'
rcd paper-target --replay "$SET" --set method=paper --set target_sigma_f=0.01 --check-config
expect_rc 2
expect_log paper-target 'target_sigma_f needs method = refined'
# the solver's checks: jackknife_min_views is 0 or 3..32, named with the file and line;
# --print-config shows what is in effect (the library's defaults, 5 and 5, unless set)
printf 'source = replay\nreplay = %s\njackknife_min_views = 2\n' "$SET" > "$T/jk2.conf"
rcd jk-bad --config "$T/jk2.conf" --check-config
expect_rc 2
expect_log jk-bad "^rectcald: $T/jk2.conf:3: jackknife_min_views: '2' is not a whole number from 3 to 32 or 0$"
rcd jk-default --config "$T/good.conf" --print-config
expect_rc 0
expect_log jk-default '^jackknife_min_views = 5$'
expect_log jk-default '^drop_view_ratio = 5$'
rcd jk-off --config "$T/good.conf" --set jackknife_min_views=0 --set drop_view_ratio=0 --print-config
expect_rc 0
expect_log jk-off '^jackknife_min_views = 0$'
expect_log jk-off '^drop_view_ratio = 0$'
# ---- what would fail only after the views, or at start, is refused first (exit 2) ------------
# At --check-config a directory that cannot take the files is a warning (exit
# 0): systemd makes StateDirectory and RuntimeDirectory only when the unit
# starts. At start it is refused, before anything is opened.
rcd out-nodir --replay "$SET" --output "$T/nodir/camera" --check-config
expect_rc 0
expect_log out-nodir "^rectcald: warning: --output: output: the calibration files cannot be created in $T/nodir: No such file or directory; rectcald will refuse to start \(exit 2\) unless the directory exists and takes new files by then \(the units' StateDirectory= makes /var/lib/rectcald when they start\); create the directory first, or check the path$"
expect_log out-nodir "^rectcald: the settings are good, but see the warnings$"
rcd out-nodir-run --replay "$SET" --oneshot --output "$T/nodir/camera" --control none
expect_rc 2
expect_log out-nodir-run "^rectcald: --output: output: the calibration files cannot be created in $T/nodir: No such file or directory; create the directory first, or check the path$"
grep -q 'opened' "$T/out-nodir-run.log" && fail "out-nodir-run: the recording was opened before the refusal"
touch "$T/plain"
rcd out-notdir --replay "$SET" --output "$T/plain/camera" --check-config
expect_rc 0
expect_log out-notdir "^rectcald: warning: .*cannot be created in $T/plain: Not a directory; rectcald will refuse to start"
rcd out-notdir-run --replay "$SET" --output "$T/plain/camera" --oneshot --control none
expect_rc 2
expect_log out-notdir-run "cannot be created in $T/plain: Not a directory; create the directory first, or check the path$"
long="$T/$(printf '%0120d' 0).sock"
rcd ctl-long --replay "$SET" --output "$T/out/x" --control "$long" --check-config
expect_rc 2
expect_log ctl-long "^rectcald: --control: control_socket: $long is [0-9]+ bytes, longer than the 107 a Unix socket's path can hold; give a shorter path \(e.g. /run/rectcald/control\) or none$"
rcd ctl-nodir --replay "$SET" --output "$T/out/x" --control "$T/nodir/ctl.sock" --oneshot
expect_rc 2
expect_log ctl-nodir "^rectcald: --control: control_socket: the socket cannot be created in $T/nodir: No such file or directory; create the directory first, or check the path$"
# both directories missing: two warnings, exit 0
rcd ctl-nodir-check --replay "$SET" --output "$T/nodir/camera" --control "$T/nodir/ctl.sock" --check-config
expect_rc 0
expect_log ctl-nodir-check "^rectcald: warning: --output: output: the calibration files cannot be created in $T/nodir: "
expect_log ctl-nodir-check "^rectcald: warning: --control: control_socket: the socket cannot be created in $T/nodir: No such file or directory; rectcald will refuse to start \(exit 2\) unless the directory exists and takes new files by then \(rectcald.service's RuntimeDirectory= makes /run/rectcald when it starts\); create the directory first, or check the path$"
[ "$(grep -c '^rectcald: warning:' "$T/ctl-nodir-check.log")" = 2 ] || fail "ctl-nodir-check: not two warnings"
# a device that is no video device never becomes one: a file is refused up
# front (2), /dev/null (a node, but no V4L2) at its first open (7), not
# retried until the timeout
rcd dev-file --device "$T/plain" --output "$T/out/x" --check-config
expect_rc 2
expect_log dev-file "^rectcald: --device: device: $T/plain is a regular file, not a device node: give the camera's /dev/video node or its /dev/v4l/by-id link"
rcd dev-null --device /dev/null --oneshot --timeout 60 --output "$T/out/x" --control none
expect_rc 7
expect_log dev-null "^rectcald: error: cannot open v4l2 /dev/null: /dev/null is no V4L2 device \(VIDIOC_QUERYCAP: .*\); this is not a video capture device: give --device"
[ "$(grep -c 'cannot open' "$T/dev-null.log")" = 1 ] || fail "dev-null: retried"
# replay = DIR does not choose the source (only source = replay or --replay
# DIR does): a file with a replay line and no source line keeps the camera,
# as it always did, with a warning at --check-config and at start naming the
# line; beside source = v4l2 in the same file the same; the command line may
# choose another source over a file's recording without one
printf 'replay = %s\n' "$SET" > "$T/replay-only.conf"
rcd replay-only --config "$T/replay-only.conf" --output "$T/out/x" --check-config
expect_rc 0
expect_log replay-only "^rectcald: warning: $T/replay-only.conf:1: replay = $SET ignored: source is v4l2 \(the default\); set source = replay to play the recording$"
expect_log replay-only "^rectcald: the settings are good, but see the warnings$"
rcd replay-only-run --config "$T/replay-only.conf" --set device=/dev/null --oneshot --timeout 60 --output "$T/out/x" --control none
expect_rc 7
expect_log replay-only-run "^rectcald: warning: $T/replay-only.conf:1: replay = $SET ignored: source is v4l2 \(the default\); set source = replay to play the recording$"
expect_log replay-only-run "^rectcald: error: cannot open v4l2 /dev/null: "
grep -q 'replay opened' "$T/replay-only-run.log" && fail "replay-only-run: the recording was played"
printf 'source = v4l2\nreplay = %s\n' "$SET" > "$T/replay-v4l2.conf"
rcd replay-v4l2 --config "$T/replay-v4l2.conf" --output "$T/out/x" --check-config
expect_rc 0
expect_log replay-v4l2 "^rectcald: warning: $T/replay-v4l2.conf:2: replay = $SET ignored: source is v4l2 \($T/replay-v4l2.conf:1\); set source = replay to play the recording$"
rcd replay-override --config "$T/good.conf" --device /dev/video9 --output "$T/out/x" --check-config
expect_rc 0
grep -q 'warning' "$T/replay-override.log" && fail "replay-override: warned though the command line chose the device"
# --print-config writes a recording that is not played commented out, so
# that the printed file means the same
rcd replay-print --config "$T/good.conf" --device /dev/video9 --print-config
expect_rc 0
expect_log replay-print "^# replay = $SET$"
grep -q '^replay = ' "$T/replay-print.log" && fail "replay-print: the ignored replay key printed uncommented"
rcd help --help
expect_rc 0
expect_log help '^  --libcamera\[=ID\]'
expect_log help '^  target_sigma_f '
rcd version --version
expect_rc 0
expect_log version '^rectcald 0\.2\.0$'

# ---- oneshot gives up, saying why -----------------------------------------------------
rcd timeout --replay "$SET" --oneshot --output "$T/out/t" --set fps=1 --timeout 1 --control none
expect_rc 5
expect_log timeout '^rectcald: error: timeout after 1 s: 0 of 3 views accepted \(last: '
rcd ended --replay "$SET" --oneshot --output "$T/out/e" --views 4 --control none
expect_rc 7
expect_log ended '^rectcald: error: the recording ended with 3 of 4 views accepted'
# one frame per pose (what rectcal render writes): never still for stable_frames
# frames, so no view is judged; the failure says so and what to set
mkdir "$T/one"
for i in 03 13 23; do cp "$SET/00$i.jpg" "$T/one/"; done
rcd one-per-pose --replay "$T/one" --oneshot --output "$T/out/one" --control none
expect_rc 7
expect_log one-per-pose '^rectcald: error: the recording ended with 0 of 3 views accepted \(last: no view judged: the rectangle was found in 3 frames but never held still for stable_frames = 3 frames in a row \(corners within stable_px = 1\.5 px\); hold each pose still for 3 frames, or for a recording of one frame per pose \(rectcal render\) use --set stable_frames=1\)$'
rcd one-per-pose-1 --replay "$T/one" --oneshot --output "$T/out/one" --control none --set stable_frames=1
expect_rc 0
expect_calibration "$T/out/one"
rcd nodir --replay "$T/nowhere" --oneshot --control none --output "$T/out/nd"
expect_rc 7
expect_log nodir "cannot open the recording $T/nowhere"
# libcamera: this machine has no camera (a container); oneshot waits, then
# says so. A build without libcamera refuses at once with status 7.
rcd libcamera --libcamera --oneshot --timeout 1 --control none --output "$T/out/lc"
case $rc in
5) expect_log libcamera 'timeout after 1 s: libcamera first camera never opened' ;;
7) expect_log libcamera 'built without libcamera' ;;
*) fail "libcamera: exit $rc, expected 5 (no camera) or 7 (not built)" ;;
esac
# the build without libcamera that make check has beside this one (the
# Makefile's NOLC_DIR), whether or not this one has it: refused at once,
# status 7, with what to do
[ -x "$BUILD/nolibcamera/rectcald" ] || fail "no $BUILD/nolibcamera/rectcald: run make tests"
last=nolc
rc=0
"$BUILD/nolibcamera/rectcald" --libcamera --oneshot --timeout 30 --control none \
    --output "$T/out/nolc" >"$T/nolc.log" 2>&1 || rc=$?
tests=$((tests + 1))
expect_rc 7
expect_log nolc '^rectcald: error: this rectcald was built without libcamera \(install libcamera-dev and rebuild\), use --device for a V4L2 camera$'
[ ! -e "$T/out/nolc.json" ] || fail "the build without libcamera wrote a calibration"

# ---- broken files and a frame of another size are named and skipped, the rest goes on ----
mkdir "$T/mixed"
cp "$SET"/*.jpg "$T/mixed/"
awk 'BEGIN { print "P2"; print "320 240"; print "255"; for (i = 0; i < 320 * 240; i++) print 90 }' \
    > "$T/mixed/0015a.pgm"
head -c 3000 "$SET/0005.jpg" > "$T/mixed/0004a.jpg" # truncated
: > "$T/mixed/0006a.jpg"                            # empty
echo 'not an image' > "$T/mixed/0007a.png"          # not an image
rcd mixed --replay "$T/mixed" --oneshot --output "$T/out/m" --control none
expect_rc 0
# named with the recording, and what to do about a recording: restarting
# would play the same files, and width and height do not resize them
expect_log mixed "^rectcald: warning: 0015a\.pgm refused: 320x240, but this calibration is for 640x480 frames, the size of the recording's first frame; the recording $T/mixed mixes frame sizes: take the 320x240 frames out of it \(or replay them on their own to calibrate that size\), or record again at one size$"
grep -Eq 'restart rectcald|set width and height' "$T/mixed.log" && fail "mixed: a camera's advice for a recording"
# each broken file by its name, with what is wrong (no driver in a recording)
expect_log mixed "^rectcald: warning: frame 0004a\.jpg skipped: $T/mixed/0004a\.jpg: JPEG: Premature end of JPEG file"
expect_log mixed "^rectcald: warning: frame 0006a\.jpg skipped: $T/mixed/0006a\.jpg: empty file"
expect_log mixed "^rectcald: warning: frame 0007a\.png skipped: $T/mixed/0007a\.png: not a PNG, JPEG or PGM/PPM file"
grep -q 'driver' "$T/mixed.log" && fail "mixed: a recording's file blamed on a driver"
expect_calibration "$T/out/m"
echo "daemon_replay: $tests runs passed"
