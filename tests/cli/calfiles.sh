#!/bin/sh
# The calibration files end to end through the tools: rectcal solve -o
# writes PREFIX.yaml, .ros.yaml and .json carrying the same OpenCV form
# (rational_polynomial for the paper's strong lens, plumb_bob for the
# narrow real set of make demo), the source and the frame size; rectcal
# undistort and rectcal report read the .json back, and a frame of another
# size is refused.
set -eu
. tests/cli/lib/common.sh
S=tests/data/scenes

# ---- the paper's scene: a strong lens -----------------------------------------
"$RECTCAL" simulate $S/paper.json -o "$T/paper" >/dev/null 2>&1
run solve "$T/paper.obs" --aspect 0.75 -o "$T/p"
expect_exit 0
for f in p.yaml p.ros.yaml p.json; do [ -s "$T/$f" ] || fail "solve -o wrote no $f"; done
jq -e '.status == "ok" and .image == [800, 600] and .opencv.chosen == "rational_polynomial"
       and .opencv.meets_tolerance and .opencv.plumb_bob.max_px > 0.1
       and .opencv.rational_polynomial.max_px < 1e-3
       and (.source | test("paper.obs")) and (.date | test("^[0-9]{4}-[0-9]{2}-[0-9]{2}T"))' \
    "$T/p.json" >/dev/null || fail "p.json lacks the opencv forms or the metadata"
# the stdout answer carries the same opencv key as the file
[ "$(jq -c .opencv "$T/out.json")" = "$(jq -c .opencv "$T/p.json")" ] ||
    fail "the printed and the written opencv keys differ"
grep -q '^distortion_model: "rational_polynomial"$' "$T/p.yaml" || fail "p.yaml: not rational_polynomial"
grep -q '^   cols: 8$' "$T/p.yaml" || fail "p.yaml: not 8 coefficients"
grep -q '^image_width: 800$' "$T/p.yaml" || fail "p.yaml: no image_width"
grep -q '^distortion_model: rational_polynomial$' "$T/p.ros.yaml" || fail "p.ros.yaml: not the .yaml's form"
grep -q 'plumb_bob would be .* px off: a strong lens' "$T/err" || fail "stderr does not say why not plumb_bob"
grep -qi 'nan\|inf\b' "$T/p.yaml" "$T/p.ros.yaml" && fail "NaN or Inf in a YAML file"

# ---- the files are read back ---------------------------------------------------
"$RECTCAL" render $S/paper.json -o "$T/frames" >/dev/null 2>&1
run undistort "$T/p.json" "$T/frames/1.png" -o "$T/straight.png"
expect_exit 0
expect_json '.image == [800, 600]'
run report "$T/p.json" -o "$T/p.svg"
expect_exit 0
grep -q 'rational_polynomial (in the files)' "$T/p.svg" || fail "the report does not mark the form in the files"

# ---- another frame size is refused ------------------------------------------------
"$RECTCAL" render $S/noisy3.json -o "$T/small" >/dev/null 2>&1
small=$(ls "$T/small"/*.png | head -n 1)
run undistort "$T/p.json" "$small" -o "$T/x.png"
expect_exit 2
expect_json '.status == "size_mismatch" and (.message | test("800x600") and test("640x480"))'

# ---- a narrow real lens: plumb_bob --------------------------------------------------
set_dir=tests/data/boofcv-sony-hx5v-chess
# One radial term: three views of its 4x6-corner board pin k2 down poorly
# (the refinement's sigma of k2 is 0.28), and the k2 they allow bends the
# model like a strong lens's; with k1 alone the fit is plumb_bob's.
run solve $set_dir/boofcv-sony-hx5v-chess-3.obs --distortion 1 -o "$T/b"
expect_exit 0
expect_json '.opencv.chosen == "plumb_bob" and .opencv.plumb_bob.max_px < 0.02'
grep -q '^distortion_model: "plumb_bob"$' "$T/b.yaml" || fail "b.yaml: not plumb_bob"
grep -q '^distortion_model: plumb_bob$' "$T/b.ros.yaml" || fail "b.ros.yaml: not plumb_bob"
grep -q '^   cols: 5$' "$T/b.yaml" || fail "b.yaml: not 5 coefficients"

# ---- a rename refused halfway: the file already renamed is put back --------------------
# PREFIX.ros.yaml is a directory, so the second of the three renames fails
# after PREFIX.yaml was replaced: PREFIX.yaml must be the previous one again.
mkdir -p "$T/half/cam.ros.yaml"
: > "$T/half/cam.ros.yaml/keep"
echo previous > "$T/half/cam.yaml"
echo previous > "$T/half/cam.json"
run solve $set_dir/boofcv-sony-hx5v-chess-3.obs -o "$T/half/cam"
expect_exit 2
expect_json '.status == "io_error" and (.message | test("cam.ros.yaml: rename the temporary file over the target: Is a directory; none of the three files was replaced \\(the previous ones are kept: 1 put back\\)"))'
[ "$(cat "$T/half/cam.yaml")" = previous ] || fail "half: cam.yaml was not put back"
[ "$(cat "$T/half/cam.json")" = previous ] || fail "half: cam.json was replaced"
[ "$(ls -A "$T/half" | wc -l)" = 3 ] || fail "half: temporary files or links left: $(ls -A "$T/half")"
echo "calfiles: $tests runs passed"
