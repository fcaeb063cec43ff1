#!/bin/sh
# The joint refinement through rectcal solve: the default method, its
# sigmas and diagnostics in the JSON; an underdetermined calibration
# refused (exit 4, the weak parameter and the advice named) unless
# --force; --holdout; --loss; the options' usage errors.
set -eu
. tests/cli/lib/common.sh
S=tests/data/scenes

# ---- the default is refined, with sigmas ------------------------------------------
"$RECTCAL" simulate $S/noisy3.json -o "$T/n3" >/dev/null 2>&1
run solve "$T/n3.obs"
expect_exit 0
expect_json '.method == "refined" and .refine_stop_reason == "converged"
    and .sigma.fx > 0 and .sigma.u0 > 0 and .noise_px > 0 and .condition > 1
    and (.rel_sigma | has("fx") and has("k2")) and (.weakest | has("parameter") and has("advice"))
    and (.warnings | type == "array") and (.redundant_views | type == "array")
    and (.views | length == 3) and (.views[0] | has("sigma_gain") and has("excess"))'
# uniform +-0.5 px noise has sigma 0.5/sqrt(3) = 0.289 px
expect_json '.noise_px > 0.25 and .noise_px < 0.33'
grep -q '1-sigma' "$T/err" || fail "the summary does not show the sigmas"
run solve "$T/n3.obs" --method paper
expect_exit 0
expect_json '.method == "paper" and (has("sigma") | not) and (has("rel_sigma") | not)'

# ---- underdetermined: refused, then forced -------------------------------------------
"$RECTCAL" simulate $S/one-axis.json -o "$T/oa" >/dev/null 2>&1
run solve "$T/oa.obs" -o "$T/oa-cal"
expect_exit 4
expect_json '.status == "underdetermined" and .weakest.parameter == "fx"
    and .weakest.advice == "tilt_about_vertical" and .rel_sigma.fx > 0.05
    and (.message | test("tilted about the vertical axis")) and (has("fx") | not)'
[ -e "$T/oa-cal.json" ] && fail "an underdetermined calibration was written"
run solve "$T/oa.obs" --force -o "$T/oa-cal"
expect_exit 0
expect_json '.status == "ok" and ([.warnings[].code] | index("forced") != null) and .fx > 0'
[ -s "$T/oa-cal.json" ] || fail "--force wrote no files"
jq -e '.sigma.fx > 0 and ([.warnings[].code] | index("forced") != null)' "$T/oa-cal.json" >/dev/null ||
    fail "the written JSON lacks the sigma or the warning"
grep -q '^sigma:' "$T/oa-cal.yaml" || fail "the OpenCV YAML lacks the sigmas"
run solve "$T/oa.obs" --max-rel-sigma-f 0.2
expect_exit 0

# ---- held-out views ---------------------------------------------------------------------
run solve "$T/n3.obs" --holdout tilt-right,tilt-down
expect_exit 2
expect_json '.status == "too_few_views"'
cat "$T/n3.obs" > "$T/four.obs"
sed -n '/^view tilt-right/,$p' "$T/n3.obs" | sed 's/^view tilt-right/view tilt-right-again/' >> "$T/four.obs"
run solve "$T/four.obs" --holdout tilt-right-again
expect_exit 0
expect_json '(.views | length == 3) and (.holdout | length == 1)
    and .holdout[0].name == "tilt-right-again" and .holdout[0].status == "ok"
    and .holdout[0].rms < 2 * .noise_px and .holdout[0].n_points == 240'
grep -q 'held out tilt-right-again' "$T/err" || fail "the summary does not show the held-out view"
run solve "$T/four.obs" --holdout nosuchview
expect_exit 2
expect_json '.status == "usage" and (.message | test("nosuchview"))'

# ---- the robust loss ----------------------------------------------------------------------
run solve "$T/n3.obs" --loss cauchy --loss-px 0.8
expect_exit 0
expect_json '.status == "ok" and .method == "refined" and .loss == "cauchy" and .loss_px == 0.8'
# the automatic robust stage: noise without outliers leaves least squares alone;
# opencv-left's corners 2 px off (tests/data, test_refine_real) set it off, and
# --loss none or --outlier-sigmas 0 turn it off
run solve "$T/n3.obs"
expect_json '.loss == "none" and .n_downweighted == 0 and all(.warnings[]; .code != "outliers")'
OL=tests/data/opencv-left/opencv-left-all.obs
run solve "$OL"
expect_exit 0
expect_json '.loss == "cauchy" and .loss_px > 0 and .n_downweighted > 0 and .robust_noise_px > 0 and any(.warnings[]; .code == "outliers") and .refine_stop_reason == "converged"'
run solve "$OL" --loss none
expect_json '.loss == "none" and all(.warnings[]; .code != "outliers")'
run solve "$OL" --outlier-sigmas 0
expect_json '.loss == "none" and all(.warnings[]; .code != "outliers")'
run solve "$T/n3.obs" --outlier-sigmas -1
expect_exit 2
expect_json '.status == "usage" and (.message | test("--outlier-sigmas"))'
run solve "$T/n3.obs" --loss-px 0.8
expect_exit 2
expect_json '.status == "usage" and (.message | test("--loss"))'
run solve "$T/n3.obs" --loss tukey
expect_exit 2
run solve "$T/n3.obs" --loss huber --loss-px -1
expect_exit 2
run solve "$T/n3.obs" --max-rel-sigma-f 0
expect_exit 2
echo "refine: $tests runs passed"
