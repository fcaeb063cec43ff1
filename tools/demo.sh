#!/bin/sh
# demo.sh BUILD: `make demo`. Calibrates from a bundled real observation set
# (three views of the OpenCV sample chessboard, tests/data/opencv-left) and
# prints the calibration readably (rectcal's stderr summary), the JSON
# answer, and the reference calibration to compare with. Writes
# out/opencv-left.{yaml,ros.yaml,json}. Needs only the build (no jq).
set -eu
BUILD=${1:-build}
set_dir=tests/data/opencv-left
obs=$set_dir/opencv-left-3.obs
mkdir -p out

echo "== rectcal solve $obs -o out/opencv-left"
echo "   (3 views of a 9x6 chessboard; its outer inner-corner rectangle is the target)"
rc=0
"$BUILD/rectcal" solve "$obs" -o out/opencv-left > out/opencv-left.answer.json || rc=$?
echo
echo "== the JSON answer (stdout)"
cat out/opencv-left.answer.json
echo
# The reference: OpenCV calibrateCameraExtended on all corners of all 13 images
# (the first "k1k2" entry of reference_calibration.json).
awk -F'[:,]' '
    /"k1k2": \{/ { on = 1 }
    on && /"(fx|fy|cx|cy)":/ { gsub(/[ "]/, "", $1); v[$1] = $2 + 0; n++ }
    on && n == 4 { printf "== reference (OpenCV, 13 views, k1 k2 model): fx %.2f  fy %.2f  cx %.2f  cy %.2f\n", v["fx"], v["fy"], v["cx"], v["cy"]; exit }
' "$set_dir/reference_calibration.json"
echo "   the self-calibration above uses only the rectangle's sides in 3 of those images"
[ "$rc" = 0 ] || { echo "demo: rectcal solve exited $rc" >&2; exit "$rc"; }
ls -l out/opencv-left.yaml out/opencv-left.ros.yaml out/opencv-left.json
