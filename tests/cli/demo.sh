#!/bin/sh
# make demo (tools/demo.sh, what the target runs after make all), in a
# scratch directory so that ./out is not the repository's: rectcald in
# replay mode on the bundled recording writes out/camera.{yaml,ros.yaml,json}
# and says so, the calibration is the recording's (f within 1% of 600 px),
# then rectcal solve on the bundled real set writes out/opencv-left.*; exit 0.
set -eu
. tests/cli/lib/daemon.sh
root=$PWD
case "$BUILD" in /*) build=$BUILD ;; *) build=$root/$BUILD ;; esac
mkdir "$T/demo"
ln -s "$root/tests" "$T/demo/tests"
last=demo
rc=0
(cd "$T/demo" && sh "$root/tools/demo.sh" "$build") >"$T/demo.log" 2>&1 || rc=$?
expect_rc 0
expect_log demo '^rectcald: wrote out/camera\.yaml, out/camera\.ros\.yaml, out/camera\.json$'
expect_log demo '^== what it wrote$'
expect_calibration "$T/demo/out/camera"
jq -e '(.fx - 600 | fabs) < 6 and .capture.backend == "replay"' "$T/demo/out/camera.json" >/dev/null ||
    fail "demo: out/camera.json: $(jq -c '{fx, capture}' "$T/demo/out/camera.json")"
for f in opencv-left.yaml opencv-left.ros.yaml opencv-left.json; do
    [ -s "$T/demo/out/$f" ] || fail "demo: out/$f was not written"
done
jq -e '.status == "ok"' "$T/demo/out/opencv-left.json" >/dev/null || fail "demo: opencv-left.json is not ok"
echo "demo: passed"
