#!/bin/sh
# rectcal calibrate: rendered frames to a calibration (f within 0.3% and the
# principal point within 2 px of the scene's camera, issue 3's end-to-end
# tolerance), the calibration files with -o; the real BoofCV photos (the
# frames without the whole sheet skipped with their reason, the sheet's
# aspect within 1% of 11/8.5); frames it cannot use named, too few of them
# an error, and bad usage a JSON error with exit 2.
set -eu
. tests/cli/lib/common.sh
S=tests/data/scenes/issue3-sheet.json
R=tests/data/boofcv-sony-hx5v-chess

"$RECTCAL" render $S -o "$T/r" >/dev/null 2>&1 || fail "render $S"

# ---- rendered: the scene's camera is fx = fy = 600, (u0, v0) = (322, 237), k1 = 0.1
run calibrate "$T/r/01.png" "$T/r/02.png" "$T/r/03.png" "$T/r/04.png" -o "$T/cam"
expect_exit 0
expect_json '.format == "rectcal-result 1" and .status == "ok" and .image == [640, 480]'
expect_json '(.fx - 600 | fabs) <= 1.8 and (.fy - 600 | fabs) <= 1.8'
expect_json '((.u0 - 322) * (.u0 - 322) + (.v0 - 237) * (.v0 - 237)) <= 4'
expect_json '(.k[0] - 0.1 | fabs) <= 0.01'
# the sheet is 21 x 29.7: either labelling
expect_json '([(.aspect - 29.7 / 21 | fabs) / (29.7 / 21), (.aspect - 21 / 29.7 | fabs) / (21 / 29.7)] | min) <= 0.003'
expect_json '(.frames | length == 4) and all(.frames[]; .fate == "used" and .status == "ok")'
expect_json '[.views[].name] == ["01", "02", "03", "04"]'
for e in yaml ros.yaml json; do [ -s "$T/cam.$e" ] || fail "no $T/cam.$e"; done
grep -q "rectcal calibrate" "$T/cam.yaml" || fail "cam.yaml does not say where it came from"
grep -q 'found, ' "$T/err" || fail "no per-frame progress on stderr"

# ---- --holdout (the option rectcal solve has, through tools/solve_cli): frame 04
# is left out of the fit and checked against the calibration of the other three;
# the same camera, so its residual is about the fit's noise (0.024 px here; within
# 2x, as tests/cli/refine.sh holds solve's)
run calibrate "$T/r/01.png" "$T/r/02.png" "$T/r/03.png" "$T/r/04.png" --holdout 04 -o "$T/held"
expect_exit 0
expect_json '.status == "ok" and [.views[].name] == ["01", "02", "03"]'
expect_json '(.holdout | length) == 1 and .holdout[0].name == "04" and .holdout[0].status == "ok"
    and .holdout[0].rms < 2 * .noise_px and .holdout[0].n_points > 200'
expect_json '[.frames[].fate] == ["used", "used", "used", "held_out"]'
jq -e '.holdout[0].name == "04"' "$T/held.json" >/dev/null || fail "held.json lacks the holdout"
grep -q 'held out 04 ' "$T/err" || fail "the summary does not show the held-out frame"
run calibrate "$T/r/01.png" "$T/r/02.png" "$T/r/03.png" --holdout 05
expect_exit 2
expect_json '.status == "usage" and (.message | test("05"))'
run calibrate "$T/r/01.png" "$T/r/02.png" --holdout 02
expect_exit 2
expect_json '.status == "too_few_views" and (.message | test("1 of them held out"))'

# ---- a frame it cannot use among them: named, the rest still calibrate
printf 'P5\n64 48\n255\n' > "$T/small.pgm"
head -c 3072 /dev/zero >> "$T/small.pgm"
run calibrate "$T/r/01.png" "$T/small.pgm" "$T/r/02.png" "$T/r/03.png" "$T/none.png"
expect_exit 0
expect_json '.status == "ok" and (.frames | length == 5)'
expect_json '.frames[1].fate == "skipped" and .frames[1].status == "size_mismatch"'
expect_json '.frames[4].fate == "skipped" and .frames[4].status == "unreadable_file"'
expect_json '[.frames[] | select(.fate == "used") | .name] == ["01", "02", "03"]'

# ---- the real photos: the sheet is whole in frames 01, 02, 06, 13 (sheet.txt);
# 01 is too frontal (its long sides are parallel in the image). BoofCV's
# calibration of this camera: fx 701.0. Issue 3 asks for f within 2% and the
# sheet's aspect within 1% of 11/8.5. Measured: 700.95 (-0.01%) and 1.2932 with
# the default method, the paper's stage on all three frames (no frame dropped
# or joined); 703.40 (+0.34%) and 1.2964 with --method paper. (Before the
# distortion-first start and the input-label preference the paper's t = 0 solve
# found no valid root with the three: method paper failed, calibrate dropped
# frame 06 and got 685.6, -2.2%.)
run calibrate $R/frame*.jpg
expect_exit 0
expect_json '.status == "ok" and (.frames | length == 13)'
expect_json '(.fx - 701.0 | fabs) / 701.0 <= 0.02'
expect_json '([(.aspect - 11 / 8.5 | fabs) / (11 / 8.5), (.aspect - 8.5 / 11 | fabs) / (8.5 / 11)] | min) <= 0.01'
expect_json '[.frames[] | select(.status == "cut_by_border") | .name] ==
             ["frame03", "frame04", "frame05", "frame07", "frame08", "frame09", "frame10",
              "frame11", "frame12"]'
expect_json '.frames[0].status == "too_frontal" and (.frames[0].reason | test("parallel"))'
expect_json '[.frames[] | select(.fate == "used") | .name] == ["frame02", "frame06", "frame13"]'
expect_json '(.joined_views // [] | length) == 0 and .stop_reason == "stop_rule"'
run calibrate $R/frame*.jpg --no-drop --method paper
expect_exit 0
expect_json '.status == "ok" and .method == "paper" and (.fx - 701.0 | fabs) / 701.0 <= 0.02'
expect_json '([(.aspect - 11 / 8.5 | fabs) / (11 / 8.5), (.aspect - 8.5 / 11 | fabs) / (8.5 / 11)] | min) <= 0.01'

# ---- a frame from another camera among them: with --pixel-ratio unknown the
# paper's linear solve on all four finds no valid pixel or aspect ratio
# (no_solution); calibrate solves without each frame in turn and keeps the
# smallest residual, which leaves out the stranger ("dropped", with the
# reason) and calibrates the other three to the scene's camera (f 0.3%, 2 px).
# --no-drop answers the failure instead.
"$RECTCAL" render tests/data/scenes/other-camera.json -o "$T/o" >/dev/null 2>&1 ||
    fail "render other-camera.json"
run calibrate "$T/r/01.png" "$T/r/02.png" "$T/r/03.png" "$T/o/other.png" --pixel-ratio unknown --method paper
expect_exit 0
expect_json '.status == "ok" and (.fx - 600 | fabs) <= 1.8 and (.fy - 600 | fabs) <= 1.8'
expect_json '((.u0 - 322) * (.u0 - 322) + (.v0 - 237) * (.v0 - 237)) <= 4'
expect_json '[.frames[] | select(.fate == "used") | .name] == ["01", "02", "03"]'
expect_json '.frames[3].fate == "dropped" and .frames[3].status == "ok" and
             (.frames[3].reason | test("^with it the solver found no solution \\(no_solution\\); without it"))'
expect_json '[.views[].name] == ["01", "02", "03"]'
grep -q 'no_solution with all 4; trying without each frame' "$T/err" || fail "no line on leaving frames out"
grep -q "dropped $T/o/other.png" "$T/err" || fail "the dropped frame is not named on stderr"
run calibrate "$T/r/01.png" "$T/r/02.png" "$T/r/03.png" "$T/o/other.png" --pixel-ratio unknown --method paper --no-drop
expect_exit 4
expect_json '.status == "no_solution" and ([.frames[] | select(.fate == "dropped")] | length == 0)'

# With the default method and the four frames of the scene, the stranger is
# calibrated with them, bends the fit of all until the target test flags
# every frame, and is then found as the one frame whose others alone are a
# clean calibration (lib/views.c, rectcal_views_drop_stranger): dropped,
# and the other four calibrate to the scene's camera.
run calibrate "$T/r/01.png" "$T/r/02.png" "$T/r/03.png" "$T/r/04.png" "$T/o/other.png"
expect_exit 0
expect_json '.status == "ok" and (.fx - 600 | fabs) <= 1.8 and (.fy - 600 | fabs) <= 1.8'
expect_json '((.u0 - 322) * (.u0 - 322) + (.v0 - 237) * (.v0 - 237)) <= 4'
expect_json '.frames[4].fate == "dropped" and (.frames[4].reason | test("misses it by"))'
expect_json '.dropped_views == ["other"] and ([.warnings[].code] | index("dropped_view") != null)'
expect_json '[.warnings[].code] | index("target_not_flat") == null'

# ---- frames from a video (rectcald's recording): each pose held for 4 identical
# frames. Two views that constrain the camera the same way are refused by the
# paper's linear solve (identical_views); the refinement's fallback leaves them
# out one by one, but on the 8 distinct views that remain the paper's method
# alone meets distortion_domain, so the whole call failed with identical_views
# while rectcald, which takes one view per still pose, calibrated. Now a frame
# whose corners are all within --same-view px (1.5) of a frame in use is
# skipped as "same_view", naming that frame, and the rest calibrate: truth
# (tests/data/rectcald-replay/SOURCE.txt) fx = fy = 600, (u0, v0) = (322, 237),
# k1 = 0.1; issue 3's tolerances (f 0.3%, 2 px).
V=tests/data/rectcald-replay
run calibrate $V/*.jpg -o "$T/video"
expect_exit 0
expect_json '.status == "ok" and (.fx - 600 | fabs) <= 1.8 and (.fy - 600 | fabs) <= 1.8'
expect_json '((.u0 - 322) * (.u0 - 322) + (.v0 - 237) * (.v0 - 237)) <= 4 and (.k[0] - 0.1 | fabs) <= 0.01'
echo "rectcald-replay, 24 frames: fx $(jqv .fx) u0 $(jqv .u0) v0 $(jqv .v0) k1 $(jqv '.k[0]')"
expect_json '[.frames[] | select(.fate == "used") | .name] == ["0001", "0005", "0006", "0010", "0011", "0016", "0020", "0021"]'
expect_json '[.frames[] | select(.status == "same_view")] | length == 15'
for g in 0001:0002,0003,0004 0006:0007,0008,0009 0011:0012,0013,0014 0016:0017,0018,0019 0021:0022,0023,0024; do
    first=${g%%:*}
    for n in $(echo "${g#*:}" | tr , ' '); do
        expect_json '.frames[] | select(.name == "'"$n"'") | .fate == "skipped" and
            (.reason | test("^the same view as '"$V/$first"'.jpg \\(every corner within 0.00 px of it; --same-view 1.5\\)"))'
    done
done
expect_json '.frames[] | select(.name == "0015") | .status == "too_frontal"'
grep -q 'solving with 8 of 24 frames; 15 repeat a view already in use (same_view)' "$T/err" ||
    fail "the summary does not say how many frames repeat a view"
grep -q 'skipped: same_view: the same view as' "$T/err" || fail "no same_view line per frame"
[ -s "$T/video.json" ] || fail "no $T/video.json"
# --same-view 0 still skips exact repeats; a negative one is bad usage
run calibrate $V/0001.jpg $V/0002.jpg $V/0011.jpg $V/0021.jpg --same-view 0
expect_exit 0
expect_json '[.frames[] | select(.status == "same_view") | .name] == ["0002"]'
run calibrate $V/0001.jpg --same-view -1
expect_exit 2
expect_json '.status == "usage" and (.message | test("--same-view"))'

# ---- too few frames; errors
run calibrate $R/frame03.jpg $R/frame04.jpg $R/frame01.jpg
expect_exit 2
expect_json '.status == "too_few_views" and (.message | test("0 usable frames of 3")) and
             (.frames | length == 3)'
run calibrate
expect_exit 2
expect_json '.status == "usage"'
run calibrate "$T/r/01.png" --method fast
expect_exit 2
expect_json '.status == "usage" and (.message | test("--method"))'
run calibrate "$T/r/01.png" --polarity sideways
expect_exit 2
run calibrate "$T/r/01.png" --min-tilt 95
expect_exit 2
run calibrate "$T/r/01.png" --frobnicate
expect_exit 2
expect_json '.message | test("unknown option")'
echo "calibrate: $tests runs passed"
