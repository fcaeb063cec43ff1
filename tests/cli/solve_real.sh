#!/bin/sh
# rectcal solve on real photos: the chessboard rectangles of the bundled
# sets (tests/data/<set>/<set>-N.obs, the N views reference_calibration.json
# suggests, made by tools/corners2obs.sh). For opencv-left and
# boofcv-sony-hx5v-chess with 3 views (issue 2) the focal length must lie
# within 3% of the set's reference, OpenCV's calibrateCameraExtended on every corner of every
# image with fx = fy (reference_calibration.json "k1k2_fx_eq_fy"; the sets'
# README puts the agreement of independent calibrations at ~1%); mrpt's two views
# to 1% (solved from the alternation's best round) and udacity's two refused
# (not_converged). opencv-left's 3 views drop left02 (the leave-one-view-out
# check: named in dropped_views and dropped, the warning, stderr) unless
# --no-drop or --drop-ratio 0. Every set's
# result is printed as a Markdown table row (the README's table comes from
# here), and every answer must be valid JSON whose exit code matches its
# status.
set -eu
. tests/cli/lib/common.sh
D=tests/data

echo "| set | views | status | f (px) | reference f (px) | f error | u0, v0 (px) | reference cx, cy (px) |"
echo "|---|---|---|---|---|---|---|---|"
for set in opencv-left boofcv-sony-hx5v-chess zhang-msr-1998 udacity-lane-camcal mrpt-stereo-left; do
    ref=$D/$set/reference_calibration.json
    fref=$(jq -r .calibrations.k1k2_fx_eq_fy.fx "$ref")
    cref=$(jq -r '.calibrations.k1k2_fx_eq_fy | "\(.cx) \(.cy)"' "$ref" | awk '{ printf "%.1f, %.1f", $1, $2 }')
    for n in 2 3; do
        run solve -q "$D/$set/$set-$n.obs"
        status=$(jqv .status)
        case "$status" in
        ok) want=0 ;;
        ambiguous) want=3 ;;
        *) want=4 ;;
        esac
        [ "$rc" = "$want" ] || fail "$set-$n: status $status but exit $rc"
        if [ "$status" = ok ]; then
            f=$(jqv .fx)
            err=$(awk -v f="$f" -v r="$fref" 'BEGIN { printf "%+.2f%%", 100 * (f - r) / r }')
            row="| $set | $n | ok | $(printf %.1f "$f") | $(printf %.1f "$fref") | $err | $(jqv '"\(.u0) \(.v0)"' | awk '{ printf "%.1f, %.1f", $1, $2 }') | $cref |"
        else
            row="| $set | $n | $status$(jqv 'if .view then " (view \(.view))" else "" end') | | $(printf %.1f "$fref") | | | $cref |"
        fi
        echo "$row"
        case "$set-$n" in
        opencv-left-3 | boofcv-sony-hx5v-chess-3)
            [ "$status" = ok ] || fail "$set, $n views: $status: $(jqv .message)"
            awk -v f="$f" -v r="$fref" 'BEGIN { d = (f - r) / r; if (d < 0) d = -d; exit !(d <= 0.03) }' ||
                fail "$set, $n views: f $f is more than 3% from the reference $fref"
            ;;
        esac
        case "$set-$n" in
        opencv-left-3)
            # left02 disagrees with the other two: dropped, named, with its reason
            # (lib/views.c's leave-one-view-out check); --no-drop keeps it
            expect_json '.dropped_views == ["left02"] and .dropped[0].reason == "disagrees_with_others" and .dropped[0].left_out_ratio > 5 and any(.warnings[]; .code == "dropped_view") and (.views[0].dropped == true) and (.message | startswith("calibrated from 2 of 3 views; dropped left02"))'
            run solve "$D/$set/$set-$n.obs"
            grep -q "view left02 .*DROPPED" "$T/err" || fail "$set-$n: stderr does not say left02 was dropped"
            run solve -q --no-drop "$D/$set/$set-$n.obs"
            expect_json '.status == "ok" and .dropped_views == [] and .left_out_checked == false and .fx < 530'
            run solve -q --drop-ratio 0 "$D/$set/$set-$n.obs"
            expect_json '.dropped_views == [] and .fx < 530'
            run solve -q --drop-ratio -1 "$D/$set/$set-$n.obs"
            [ "$rc" = 2 ] || fail "--drop-ratio -1: exit $rc, expected 2"
            ;;
        *)
            [ "$status" != ok ] || expect_json '.dropped_views == []'
            ;;
        mrpt-stereo-left-2)
            # the paper's alternation loses its root; the refinement from its best
            # round meets the all-views tolerance (test_refine_real)
            [ "$status" = ok ] || fail "$set, $n views: $status: $(jqv .message)"
            awk -v f="$f" -v r="$fref" 'BEGIN { d = (f - r) / r; if (d < 0) d = -d; exit !(d <= 0.01) }' ||
                fail "$set, $n views: f $f is more than 1% from the reference $fref"
            expect_json '.stop_reason == "fallback" and any(.warnings[]; .code == "paper_fallback")'
            ;;
        udacity-lane-camcal-2)
            [ "$status" = not_converged ] || fail "$set, $n views: $status, expected not_converged"
            # the limit to raise is named as the option that raises it
            expect_json '.message | test("give --iterations N to run N rounds without the stop rule")'
            ;;
        esac
    done
done
echo "solve_real: $tests runs checked"
