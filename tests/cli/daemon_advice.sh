#!/bin/sh
# rectcald passes on the library's advice: two views tilted about the same
# axis leave f underdetermined (tests/data/scenes/one-axis-frames.json,
# rendered here), so the daemon collects on, and the log line of the view,
# the oneshot failure, and the control socket's status (the same line as
# systemd's STATUS=) say which parameter is weak and what view would help.
set -eu
. tests/cli/lib/daemon.sh
RECTCAL="$BUILD/rectcal"

# Each rendered view held for three frames (stable_frames), as a person
# would hold the sheet still.
"$RECTCAL" render tests/data/scenes/one-axis-frames.json -o "$T/render" >"$T/render.json" 2>&1 ||
    fail "render: $(cat "$T/render.json")"
mkdir "$T/replay" "$T/out"
for i in 1 2 3; do cp "$T/render/down.png" "$T/replay/000$i.png"; done
for i in 4 5 6; do cp "$T/render/up.png" "$T/replay/000$i.png"; done
# the pair's sides leave the image plane by only ~1.7 degrees: let them in
OPTS="--views 2 --set min_side_tilt_deg=1"
ADVICE='calibration underdetermined: f uncertain by [0-9.]+% \(weakest: fx\); every view is tilted about the same, nearly horizontal axis: add a view tilted about the vertical axis'

# ---- oneshot: the view's line says it; the run ends without a calibration --------
rcd oneshot --replay "$T/replay" --oneshot $OPTS --output "$T/out/camera" --control none
expect_rc 7
expect_log oneshot "^rectcald: view 2 of 2 accepted: tilt [0-9]+ deg .*\\(blur [0-9.]+ px, 0006\\.png\\); $ADVICE .*: collecting more, up to 8\$"
expect_log oneshot "the recording ended with 2 of 2 views accepted \\(last: .*$ADVICE"
[ ! -e "$T/out/camera.json" ] || fail "an underdetermined calibration was written"

# ---- continuous: the status says it, for people and (advice=) for programs ------
CTL="$T/ctl.sock"
rcd_bg cont --replay "$T/replay" $OPTS --output "$T/out/cont" --control "$CTL"
wait_log cont 'SIGHUP or recalibrate plays the recording again'
out=$("$RECTCALD" --control "$CTL" --send status) || fail "--send status failed: $out"
echo "status: $out"
echo "$out" | grep -Eq '^ok state=collecting views=2/2 .* weakest=fx advice=tilt_about_vertical status="collecting: 2 of 2 views accepted \(the recording ended\); '"$ADVICE" ||
    fail "status: $out"
kill -TERM "$pid"
wait_exit
expect_rc 0
echo "daemon_advice: $tests runs passed"
