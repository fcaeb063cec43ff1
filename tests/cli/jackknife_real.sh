#!/bin/sh
# The views' jackknife (sigma_jackknife, warning views_disagree) on the
# real photo sets with all their views (tests/data/<set>/<set>-all.obs):
# a Markdown table of the Jacobian's sigma and the jackknife's for f, u0
# and v0, each set's error against its reference calibration
# (reference_calibration.json k1k2_fx_eq_fy, as the README's tables) in
# units of each, and the largest ratio of the two sigmas (the README's
# table comes from here).
# On the four sets of 5 views or more the views disagree beyond their
# noise: the jackknife's sigma of f, u0 or v0 is above the threshold for
# the views in the fit (lib/views.c jk_disagree: 3.75 with 5 views, as
# zhang-msr-1998; 2.5 with 8 or more, as the others) times the
# Jacobian's, and the warning says so. mrpt-stereo-left's 4 views are below
# the default minimum of 5 (no sigma_jackknife) and get one with
# --jackknife-min-views 3. --no-jackknife takes the key and the warning
# away and changes nothing else; a minimum of 1 or 2 is a usage error.
set -eu
. tests/cli/lib/common.sh
D=tests/data

echo "| set | views | f, sigma, jackknife (px) | u0, sigma, jackknife | v0, sigma, jackknife | error / sigma (f, u0, v0) | error / jackknife | largest ratio |"
echo "|---|---|---|---|---|---|---|---|"
for set in opencv-left zhang-msr-1998 boofcv-sony-hx5v-chess udacity-lane-camcal mrpt-stereo-left; do
    obs=$D/$set/$set-all.obs
    ref=$D/$set/reference_calibration.json
    run solve -q "$obs"
    expect_exit 0
    if [ "$set" = mrpt-stereo-left ]; then
        expect_json '(has("sigma_jackknife") | not) and ([.warnings[].code] | index("views_disagree") | not)'
        run solve -q --jackknife-min-views 3 "$obs"
        expect_exit 0
    fi
    expect_json '.sigma_jackknife.fx > 0 and .sigma_jackknife.u0 > 0 and .sigma_jackknife.v0 > 0'
    jq -r --slurpfile ref "$ref" '
        ($ref[0].calibrations.k1k2_fx_eq_fy) as $c
        | [.fx - $c.fx, .u0 - $c.cx, .v0 - $c.cy] as $e
        | [.sigma.fx, .sigma.u0, .sigma.v0] as $s
        | [.sigma_jackknife.fx, .sigma_jackknife.u0, .sigma_jackknife.v0] as $j
        | def f1: . * 10 | round / 10;
          def f2: . * 100 | round / 100;
        "| \(input_filename | split("/")[-1] | sub("-all.obs$"; "")) | \(.views | length) "
        + "| \(.fx | f1), \($s[0] | f2), \($j[0] | f2) | \(.u0 | f1), \($s[1] | f2), \($j[1] | f2) "
        + "| \(.v0 | f1), \($s[2] | f2), \($j[2] | f2) "
        + "| \([range(3) as $i | $e[$i] / $s[$i] | f1] | join(", ")) "
        + "| \([range(3) as $i | $e[$i] / $j[$i] | f1] | join(", ")) "
        + "| \([range(3) as $i | $j[$i] / $s[$i]] | max | f1) |"' "$T/out.json" |
        sed "s/^| out.json |/| $set |/"
    case "$set" in
    mrpt-stereo-left) ;;
    *)
        case "$set" in zhang-msr-1998) t=3.75 ;; *) t=2.5 ;; esac
        expect_json "[.sigma_jackknife.fx / .sigma.fx, .sigma_jackknife.u0 / .sigma.u0, .sigma_jackknife.v0 / .sigma.v0] | max > $t"
        expect_json '[.warnings[].code] | index("views_disagree") != null'
        ;;
    esac
done

# The summary on stderr says it too.
obs=$D/udacity-lane-camcal/udacity-lane-camcal-all.obs
run solve "$obs"
grep -q "over the views   fx .* (1-sigma, the views' jackknife: " "$T/err" ||
    fail "stderr has no jackknife line"
grep -q "warning: the views disagree more than their residual noise explains" "$T/err" ||
    fail "stderr has no views_disagree warning"
fx=$(jqv .fx)
run solve -q --no-jackknife "$obs"
expect_exit 0
expect_json "(has(\"sigma_jackknife\") | not) and ([.warnings[].code] | index(\"views_disagree\") | not) and .fx == $fx"
run solve -q --jackknife-min-views 0 "$obs"
expect_json 'has("sigma_jackknife") | not'
for bad in 1 2 -1 33 x; do
    run solve -q --jackknife-min-views "$bad" "$obs"
    expect_exit 2
    expect_json '.status == "usage" and (.message | startswith("--jackknife-min-views needs"))'
done

# The calibration files carry it (the OpenCV YAML and the JSON).
run solve -q -o "$T/cal" "$obs"
expect_exit 0
grep -q '^sigma_jackknife:' "$T/cal.yaml" || fail "no sigma_jackknife in $T/cal.yaml"
jq -e '.sigma_jackknife.fx > 0' "$T/cal.json" >/dev/null || fail "no sigma_jackknife in $T/cal.json"
echo "jackknife_real: $tests runs"
