#!/bin/sh
# demo.sh BUILD: `make demo`. Calibrates from a bundled real observation set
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
