#!/bin/sh
# demo.sh BUILD: `make demo`. First the daemon: rectcald in replay mode on
# the bundled recording (tests/data/rectcald-replay, 24 rendered frames of
# a sheet held in five poses), writing out/camera.{yaml,ros.yaml,json} and
# printing what it wrote. Then the tool: calibrates from a bundled real observation set
# (three views of the OpenCV sample chessboard, tests/data/opencv-left:
# left02, left08, left11) and
# prints the calibration readably (rectcal's stderr summary), the JSON
# answer, and the reference calibration to compare with. Writes
# out/opencv-left.{yaml,ros.yaml,json}. Needs only the build (no jq).
set -eu
BUILD=${1:-build}
set_dir=tests/data/opencv-left
obs=$set_dir/opencv-left-3.obs
mkdir -p out

echo "== rectcald --replay tests/data/rectcald-replay --oneshot --output out/camera"
echo "   (24 rendered frames of a sheet held still in five poses, one line per pose;"
echo "    the truth: f = 600 px, principal point (322, 237), k1 = 0.1)"
rc=0
"$BUILD/rectcald" --replay tests/data/rectcald-replay --oneshot --output out/camera \
    --control none || rc=$?
[ "$rc" = 0 ] || { echo "demo: rectcald exited $rc" >&2; exit "$rc"; }
echo
echo "== what it wrote"
ls -l out/camera.yaml out/camera.ros.yaml out/camera.json
echo
echo "== out/camera.ros.yaml"
cat out/camera.ros.yaml
echo

echo "== rectcal solve $obs -o out/opencv-left"
echo "   (3 photos of a hand-held chessboard; the rectangle through its extreme inner"
echo "    corners is the target: only the points along its four sides are used)"
rc=0
"$BUILD/rectcal" solve "$obs" -o out/opencv-left > out/opencv-left.answer.json || rc=$?
echo
echo "== the JSON answer (stdout)"
cat out/opencv-left.answer.json
echo
# The reference: OpenCV calibrateCameraExtended on every corner of all 13
# images, k1 k2 model with fx = fy ("k1k2_fx_eq_fy" in reference_calibration.json).
awk -F'[:,]' '
    /"k1k2_fx_eq_fy": \{/ { on = 1 }
    on && /"(fx|fy|cx|cy)":/ { gsub(/[ "]/, "", $1); v[$1] = $2 + 0; n++ }
    on && n == 4 { printf "== reference (OpenCV on all corners of 13 images, fx = fy): f %.2f  cx %.2f  cy %.2f\n", v["fx"], v["cx"], v["cy"]; exit }
' "$set_dir/reference_calibration.json"
echo "   the self-calibration above uses only the rectangle's sides in 3 of those images"
[ "$rc" = 0 ] || { echo "demo: rectcal solve exited $rc" >&2; exit "$rc"; }
ls -l out/opencv-left.yaml out/opencv-left.ros.yaml out/opencv-left.json
