#!/bin/sh
# rectcal solve end to end: simulated scenes (simulate -> solve) recover
# the camera; every exit code (0, 2, 3, 4) with its status and a message
# naming the file and line or the view; options honoured; -o writes the
# files atomically; never a NaN in the JSON.
set -eu
. tests/cli/lib/common.sh
S=tests/data/scenes

# |got - want| <= tol, printed either way.
near() { # what got want tol
    awk -v w="$1" -v g="$2" -v e="$3" -v t="$4" 'BEGIN {
        d = g - e; if (d < 0) d = -d
        printf "  %-10s got %.10g expected %.10g |diff| %.3g tol %.3g\n", w, g, e, d, t
        exit !(d <= t) }' || fail "$1 out of tolerance"
}

# ---- exit 3: the paper's scene, two views, is ambiguous ----------------------
# Two views and no aspect: both labellings are candidates (METHOD.md §5), so
# the solver must not choose; the truth is among the candidates. 15 rounds of
# the paper's alternation land within 2e-3 px of u0, v0 and 3e-4 px of f
# (METHOD.md §9); here the pipeline (simulate's %.17g file -> reader ->
# solver -> JSON) must not lose that precision.
"$RECTCAL" simulate $S/paper.json -o "$T/paper" >/dev/null 2>&1
run solve --method paper --iterations 15 "$T/paper.obs"
expect_exit 3
expect_json '.status == "ambiguous" and (.candidates | length) >= 2 and (has("fx") | not)'
expect_json '.message | test("add a third view")'
echo "paper scene, --method paper --iterations 15, the candidate nearest the truth:"
best='.candidates | min_by((.fx - 600) | fabs)'
near fx "$(jqv "$best | .fx")" 600 3e-4
near u0 "$(jqv "$best | .u0")" 450 2e-3
near v0 "$(jqv "$best | .v0")" 320 2e-3
near k1 "$(jqv "$best | .k[0]")" 0.25 1e-5
near k2 "$(jqv "$best | .k[1]")" 0.04 3e-5
near aspect "$(jqv "$best | .aspect")" 0.75 1e-6
[ ! -e "$T/amb.json" ] || fail "stale file"
run solve --method paper --iterations 15 -o "$T/amb" "$T/paper.obs"
expect_exit 3
[ ! -e "$T/amb.json" ] && [ ! -e "$T/amb.yaml" ] || fail "an ambiguous result wrote files"

# ---- exit 0: the same scene with its aspect given -------------------------------
run solve --method paper --iterations 15 --aspect 6:8 "$T/paper.obs"
expect_exit 0
expect_json '.format == "rectcal-result 1" and .status == "ok" and .method == "paper"'
expect_json '.image == [800, 600] and .iterations == 15 and .stop_reason == "iterations"'
expect_json '(.views | map(.name)) == ["1", "2"] and (.k | length) == 2 and .lambda_estimated == false'
echo "paper scene, --aspect 6:8:"
near fx "$(jqv .fx)" 600 3e-4
near fy "$(jqv .fy)" 600 3e-4
near u0 "$(jqv .u0)" 450 2e-3
near v0 "$(jqv .v0)" 320 2e-3
near k1 "$(jqv '.k[0]')" 0.25 1e-5
near k2 "$(jqv '.k[1]')" 0.04 3e-5
near aspect "$(jqv .aspect)" 0.75 1e-12
grep -q "focal length" "$T/err" || fail "no readable summary on stderr"

# ---- exit 0: three views, pixel ratio unknown, noise-free ------------------------
# Noise-free, 15 rounds: the solver recovers the scene to ~1e-11 px here; 1e-6 px
# still catches any loss of precision on the way (a %.6g writer would cost 1e-4).
sed 's/"type": "uniform"/"type": "none"/' $S/noisy3.json > "$T/clean3.json"
"$RECTCAL" simulate "$T/clean3.json" -o "$T/clean3" >/dev/null 2>&1
run solve --pixel-ratio unknown --method paper --iterations 15 "$T/clean3.obs"
expect_exit 0
expect_json '.lambda_estimated == true and (.views | length) == 3'
echo "clean3 (noise-free), pixel ratio unknown, 15 rounds:"
near fx "$(jqv .fx)" 700 1e-6
near fy "$(jqv .fy)" 700 1e-6
near u0 "$(jqv .u0)" 330 1e-6
near v0 "$(jqv .v0)" 235 1e-6
near lambda "$(jqv .lambda)" 1 1e-9
near k1 "$(jqv '.k[0]')" 0.08 1e-9
near k2 "$(jqv '.k[1]')" 0.01 1e-8
near aspect "$(jqv .aspect)" 1.4142857142857144 1e-9

# ---- exit 0: the same views with +-0.5 px uniform noise ------------------------------
# Over seeds 1..8 the paper's method gave fx 694.7..707.6 (mean 703, sd 4), so 3%
# (21 px) is 5 sd; the residual rms must match the noise (uniform +-0.5 px has rms
# 0.289 px; seeds 1..8 gave 0.275..0.293).
"$RECTCAL" simulate $S/noisy3.json -o "$T/noisy3" >/dev/null 2>&1
run solve "$T/noisy3.obs"
expect_exit 0
echo "noisy3 (+-0.5 px uniform noise, 60 points per side):"
near fx "$(jqv .fx)" 700 21
near u0 "$(jqv .u0)" 330 15
near v0 "$(jqv .v0)" 235 15
near rms "$(jqv .rms)" 0.289 0.03
run solve --pixel-ratio unknown "$T/noisy3.obs"
expect_exit 0
expect_json '.lambda_estimated == true'
near fx "$(jqv .fx)" 700 21
near fy "$(jqv .fy)" 700 21

# ---- options are honoured -------------------------------------------------------
run solve --aspect a4 "$T/noisy3.obs"
expect_exit 0
near "aspect a4" "$(jqv .aspect)" 1.4142135623730951 1e-12
run solve --aspect a4-portrait "$T/noisy3.obs"
expect_exit 0
near "aspect a4-portrait" "$(jqv .aspect)" 0.70710678118654746 1e-12
run solve --aspect 297:210 --fix principal-point "$T/noisy3.obs"
expect_exit 0
near u0 "$(jqv .u0)" 319.5 1e-12
near v0 "$(jqv .v0)" 239.5 1e-12
run solve --principal-point 330,235 "$T/noisy3.obs"
expect_exit 0
near u0 "$(jqv .u0)" 330 1e-12
near v0 "$(jqv .v0)" 235 1e-12
run solve --k 0.08,0.01 "$T/noisy3.obs"
expect_exit 0
near k1 "$(jqv '.k[0]')" 0.08 0
near k2 "$(jqv '.k[1]')" 0.01 0
run solve --fix k "$T/noisy3.obs"
expect_exit 0
expect_json '.k == [0, 0]'
run solve --distortion 0 "$T/noisy3.obs"
expect_exit 0
expect_json '.k == [] and .stop_reason == "no_distortion"'
run solve --distortion 1 --method paper --iterations 3 "$T/noisy3.obs"
expect_exit 0
expect_json '(.k | length) == 1 and .iterations == 3 and .stop_reason == "iterations"'
run solve --pixel-ratio 1.25 "$T/noisy3.obs"
expect_exit 0
near lambda "$(jqv .lambda)" 1.25 1e-12
run solve -v --method paper "$T/noisy3.obs"
expect_exit 0
grep -q "round  0:" "$T/err" || fail "-v printed no rounds"
run solve -q "$T/noisy3.obs"
expect_exit 0
[ ! -s "$T/err" ] || fail "-q still printed on stderr"
# Views from several files, and from stdin.
mkdir "$T/per"
"$RECTCAL" simulate $S/noisy3.json -o "$T/per/" >/dev/null 2>&1
run solve "$T/per/tilt-left.obs" "$T/per/tilt-down.obs" "$T/per/tilt-right.obs"
expect_exit 0
expect_json '(.views | map(.name)) == ["tilt-left", "tilt-down", "tilt-right"]'
rc=0; "$RECTCAL" solve - < "$T/noisy3.obs" > "$T/out.json" 2>"$T/err" || rc=$?
expect_exit 0

# ---- -o PREFIX writes the files atomically --------------------------------------
mkdir "$T/o"
run solve -o "$T/o/cam" "$T/noisy3.obs"
expect_exit 0
for f in cam.yaml cam.ros.yaml cam.json; do
    [ -f "$T/o/$f" ] || fail "-o wrote no $f"
    [ "$(stat -c %a "$T/o/$f")" = 644 ] || fail "$f has mode $(stat -c %a "$T/o/$f"), not 644"
done
jq -e '.status == "ok" and .format == "rectcal-result 1"' "$T/o/cam.json" >/dev/null || fail "cam.json is not the result"
[ "$(jq .fx "$T/o/cam.json")" = "$(jqv .fx)" ] || fail "cam.json and stdout disagree on fx"
[ "$(ls -A "$T/o" | wc -l)" = 3 ] || fail "temporary files left in the output directory"
run solve -o "$T/no/such/dir/cam" "$T/noisy3.obs"
expect_exit 2
expect_json '.status == "io_error" and (.message | test("cannot write .*cam.yaml: create the temporary file: No such file or directory"))'
expect_json 'has("fx") | not'
# The three files are a set (calfile.h): a full disk when the last one's
# temporary file is fsynced, after cam.yaml and cam.ros.yaml were written,
# replaces none of them (build/fsfault.so fails the fsync of .cam.json.*).
FSFAULT="$PWD/$BUILD/fsfault.so"
[ -f "$FSFAULT" ] || fail "no $FSFAULT: run make tests"
for f in cam.yaml cam.ros.yaml cam.json; do
    printf '# previous\n' >> "$T/o/$f"
    cp -p "$T/o/$f" "$T/o-$f"
done
ASAN_OPTIONS="verify_asan_link_order=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export ASAN_OPTIONS LD_PRELOAD="$FSFAULT" FSFAULT_DIR="$T/o" FSFAULT_ERRNO=ENOSPC \
    FSFAULT_MATCH=.cam.json.
run solve -o "$T/o/cam" "$T/noisy3.obs"
unset LD_PRELOAD FSFAULT_DIR FSFAULT_ERRNO FSFAULT_MATCH
expect_exit 2
expect_json '.status == "io_error" and (.message | test("cannot write .*/o/cam.json: fsync the temporary file: No space left on device; none of the three files was replaced"))'
expect_json '.file == "'"$T"'/o/cam.json"' # the file that failed, not the prefix
for f in cam.yaml cam.ros.yaml cam.json; do
    cmp -s "$T/o/$f" "$T/o-$f" || fail "a failed set write replaced $f"
done
[ "$(ls -A "$T/o" | wc -l)" = 3 ] || fail "temporary files left: $(ls -A "$T/o")"

# A distortion that folds over inside the frame (k1 = -1.3: the correction
# turns back at radius 0.506, the frame's corner is at 0.587) is a valid
# result of the solve, but no OpenCV or ROS file can hold it. Without -o it
# is printed (opencv.status says so); with -o it is refused as what it is,
# never as an I/O error: status distortion_domain, exit 4, the file named,
# what to do said, and the previous files kept.
jq '.k = [-1.3, 0] | .noise = {"type": "none", "amplitude": 0}' $S/noisy3.json >"$T/fold.json"
"$RECTCAL" simulate "$T/fold.json" -o "$T/fold" >/dev/null 2>&1
run solve -q "$T/fold.obs"
expect_exit 0
expect_json '.status == "ok" and .opencv.status == "distortion_domain"'
mkdir -p "$T/fo"
for f in cam.yaml cam.ros.yaml cam.json; do printf 'previous\n' >"$T/fo/$f"; done
run solve -q -o "$T/fo/cam" "$T/fold.obs"
expect_exit 4
expect_json '.status == "distortion_domain" and .file == "'"$T"'/fo/cam.yaml" and (has("fx") | not)'
expect_json '.message | test("folds over inside the 640x480 frame \\(its correction turns back at normalised radius 0.506, 354 px from the principal point; the frame.s corner is at 0.587\\), so no OpenCV or ROS file can hold it")'
expect_json '.message | test("any previous ones are kept") and test("--k K1") and test("without -o")'
for f in cam.yaml cam.ros.yaml cam.json; do
    [ "$(cat "$T/fo/$f")" = previous ] || fail "a refused calibration replaced $f"
done
[ "$(ls -A "$T/fo" | wc -l)" = 3 ] || fail "files left: $(ls -A "$T/fo")"

# ---- exit 2: usage ------------------------------------------------------------------
for args in "" "--bogus x.obs" "--pixel-ratio 0 x.obs" "--pixel-ratio nan x.obs" \
    "--method best x.obs" "--iterations -1 x.obs" "--iterations 1.5 x.obs" \
    "--distortion 3 x.obs" "--aspect -2 x.obs" "--aspect 16:0 x.obs" "--aspect a7 x.obs" \
    "--fix everything x.obs" "--principal-point 1 x.obs" "--k 1,2,3 x.obs" \
    "--distortion 1 --k 0.1,0.2 x.obs" "-o"; do
    # shellcheck disable=SC2086
    run solve $args
    expect_exit 2
    expect_json '.status == "usage" and .format == "rectcal-result 1" and (.message | length) > 0'
done
"$RECTCAL" solve --help > "$T/help" || fail "--help exited non-zero"
grep -q "^usage: rectcal solve" "$T/help" || fail "--help printed no usage"

# ---- exit 2: unreadable and malformed files name the file and line --------------------
run solve "$T/missing.obs"
expect_exit 2
expect_json '.status == "io_error" and .file == "'"$T"'/missing.obs" and (.message | test("cannot open"))'
head -n 20 "$T/noisy3.obs" > "$T/truncated.obs"
run solve "$T/truncated.obs"
expect_exit 2
expect_json '.status == "parse_error" and .file == "'"$T"'/truncated.obs" and .line == 20'
expect_json '.message | test("truncated.obs:20: the file ends inside view .tilt-left.: side AB has 15 of the 60 points")'
# NaN in a file: refused by the reader, with its line.
awk 'NR == 9 { $1 = "nan" } { print }' "$T/noisy3.obs" > "$T/nan.obs"
run solve "$T/nan.obs"
expect_exit 2
expect_json '.status == "parse_error" and .line == 9 and (.message | test("nan. is not a finite C-locale decimal"))'
sed 's/^image 640 480$/image 800 600/' "$T/per/tilt-down.obs" > "$T/other-size.obs"
run solve "$T/per/tilt-left.obs" "$T/other-size.obs"
expect_exit 2
expect_json '.status == "parse_error" and .file == "'"$T"'/other-size.obs" and (.message | test("image 800x600 differs from 640x480 in .*tilt-left.obs:3"))'
run solve "$T/per/tilt-left.obs" "$T/per/tilt-left.obs"
expect_exit 2
expect_json '.status == "parse_error" and (.message | test("view name .tilt-left. is already used"))'

# ---- exit 2: one view is too few ---------------------------------------------------------
run solve "$T/per/tilt-left.obs"
expect_exit 2
expect_json '.status == "too_few_views" and (has("fx") | not)'
run solve --pixel-ratio unknown "$T/per/tilt-left.obs" "$T/per/tilt-down.obs"
expect_exit 2
expect_json '.status == "too_few_views"'

# ---- exit 4: a fronto-parallel view, named (the paper's method; the default
# joins it in the refinement when the other views solve without it) -------------------------
"$RECTCAL" simulate $S/fronto.json -o "$T/fronto" >/dev/null 2>&1
run solve "$T/fronto.obs"
expect_exit 0
expect_json '.joined_views == ["front"] and ([.warnings[].code] | index("joined_views") != null)'
run solve "$T/fronto.obs" --method paper
expect_exit 4
expect_json '.status == "parallel_sides" and .view == "front" and (has("fx") | not)'
expect_json '.message | test("^view front: sides (AB and CD|BC and DA) are parallel in the image .*tilt the rectangle")'

# ---- exit 4: the same view twice ---------------------------------------------------------
sed 's/^view tilt-left$/view copy/' "$T/per/tilt-left.obs" > "$T/copy.obs"
run solve "$T/per/tilt-left.obs" "$T/copy.obs"
expect_exit 4
expect_json '.status == "identical_views" and (.message | test("^view (tilt-left|copy): "))'

[ ! -e "$T/fr.json" ] || fail "stale file"
run solve -o "$T/fr" --method paper "$T/fronto.obs"
expect_exit 4
[ ! -e "$T/fr.json" ] && [ ! -e "$T/fr.yaml" ] || fail "a failed solve wrote files"

# ---- exit 4: views that disagree beyond the limit ----------------------------------------
# Six views of a sheet through f 600 and two through f 1000 (another camera):
# the fit of all bends (f +5.7%, every view but one flagged) while the
# Jacobian's sigma of f says 0.42%; the views' jackknife measures 6.3% and
# the calibration is refused as one the views cannot pin down (5%,
# --max-rel-sigma-f), naming the flagged views; no file is written. --force
# reports it with the warning forced.
cat > "$T/six.json" <<'JSON'
{"camera": {"fx": 600, "fy": 600, "u0": 322, "v0": 237, "width": 640, "height": 480},
 "k": [0.05, 0.0], "rectangle": [21, 29.7],
 "views": [
  {"name": "a1", "angles_deg": [10, 30, -10], "T": [-10, -14, 60]},
  {"name": "a2", "angles_deg": [-20, -25, 15], "T": [-10, -14, 55]},
  {"name": "a3", "angles_deg": [40, 10, 30], "T": [-10, -14, 65]},
  {"name": "a4", "angles_deg": [-5, 35, 25], "T": [-10, -14, 60]},
  {"name": "a5", "angles_deg": [70, -30, -5], "T": [-10, -14, 62]},
  {"name": "a6", "angles_deg": [-60, 15, -30], "T": [-10, -14, 58]}
 ], "points_per_side": 60, "noise": {"type": "gaussian", "amplitude": 0.1}, "seed": 5}
JSON
cat > "$T/two.json" <<'JSON'
{"camera": {"fx": 1000, "fy": 1000, "u0": 322, "v0": 237, "width": 640, "height": 480},
 "k": [0.05, 0.0], "rectangle": [21, 29.7],
 "views": [
  {"name": "b1", "angles_deg": [10, 30, -10], "T": [-17, -23, 100]},
  {"name": "b2", "angles_deg": [-20, -25, 15], "T": [-17, -23, 100]}
 ], "points_per_side": 60, "noise": {"type": "gaussian", "amplitude": 0.1}, "seed": 5}
JSON
mkdir -p "$T/six" "$T/two"
"$RECTCAL" simulate "$T/six.json" -o "$T/six/" >/dev/null 2>&1 || fail "simulate six.json"
"$RECTCAL" simulate "$T/two.json" -o "$T/two/" >/dev/null 2>&1 || fail "simulate two.json"
run solve "$T"/six/*.obs
expect_exit 0
expect_json '.status == "ok" and (.fx - 600 | fabs) < 2 and (.inconsistent_views | length) == 0'
run solve -o "$T/disagree" "$T"/six/*.obs "$T"/two/*.obs
expect_exit 4
expect_json '.status == "underdetermined" and .weakest.advice == "check_views" and
             .jackknife_rel_sigma_f > 0.05 and .rel_sigma.fx < 0.05 and (has("fx") | not)'
expect_json '(.inconsistent_views | index("b1")) != null and (.inconsistent_views | index("b2")) != null'
expect_json '.message | test("^the views disagree: leaving each out in turn moves f by [0-9.]+% \\(1 sigma over the views, [0-9.]+ times the [0-9.]+% their residuals give\\), above the limit \\(max_rel_sigma_f\\); flagged: .*b1, b2; check that every view shows the same flat rectangle")'
grep -q "rectcal solve: underdetermined: the views disagree" "$T/err" || fail "no refusal on stderr"
[ ! -e "$T/disagree.json" ] && [ ! -e "$T/disagree.yaml" ] || fail "a refused calibration wrote files"
run solve --force "$T"/six/*.obs "$T"/two/*.obs
expect_exit 0
expect_json '.status == "ok" and (.fx - 600) > 20 and
             ([.warnings[].code] | index("forced") != null and index("views_disagree") != null)'

# ---- exit 2: more views than one call takes (RECTCAL_MAX_VIEWS = 32) --------------------
for i in $(seq 1 11); do
    sed "s/^view \(.*\)$/view \1-$i/" "$T/noisy3.obs" > "$T/many-$i.obs"
done
run solve "$T"/many-*.obs
expect_exit 2
expect_json '.status == "too_large" and .message == "33 views; rectcal takes at most 32 in one call"'

echo "solve: $tests runs checked"
