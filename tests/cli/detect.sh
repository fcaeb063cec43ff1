#!/bin/sh
# rectcal detect: finds the sheet in rendered frames (vertices within 0.1 px
# of the truth file's) and in a real photo, writes the overlay and the
# observation file, says cut_by_border / not_found with exit 4 and writes no
# observation file then, and bad usage or an unreadable image is a JSON
# error with exit 2.
set -eu
. tests/cli/lib/common.sh
S=tests/data/scenes/issue3-sheet.json
R=tests/data/boofcv-sony-hx5v-chess

"$RECTCAL" render $S -o "$T/r" >/dev/null 2>&1 || fail "render $S"

# ---- the issue's rendered frames -----------------------------------------------------
for v in 01 02 03 04; do
    run detect "$T/r/$v.png" --overlay "$T/ov$v.png" --obs "$T/$v.obs"
    expect_exit 0
    expect_json '.status == "ok" and (.quad | length == 4) and (.points | length == 4) and
                 all(.points[]; . >= 50) and all(.sides[]; .coverage >= 0.7) and
                 .image == [640, 480] and .score.total > 0.5 and .bright_inside == true'
    # every true vertex has a detected one within 0.1 px (the labels are the detector's)
    jq -e --slurpfile t "$T/r/truth.json" --arg v "$v" '
        ($t[0].truth.views[] | select(.name == $v) | .vertices) as $truth
        | .quad as $q
        | all($truth[]; . as $p | any($q[]; (.[0] - $p[0]) * (.[0] - $p[0]) +
                                          (.[1] - $p[1]) * (.[1] - $p[1]) < 0.01))' \
        "$T/out.json" >/dev/null || fail "view $v: a vertex is more than 0.1 px from the truth"
    [ "$(head -c 8 "$T/ov$v.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] ||
        fail "the overlay $T/ov$v.png is not a PNG"
    head -n 2 "$T/$v.obs" | grep -q '^rectcal-obs 1$' || fail "$v.obs: no header"
    grep -q '^image 640 480$' "$T/$v.obs" || fail "$v.obs: no image line"
    grep -q "^view $v\$" "$T/$v.obs" || fail "$v.obs: no view $v"
    [ "$(grep -c '^side ' "$T/$v.obs")" = 4 ] || fail "$v.obs: not four sides"
    # the side counts in the file are the JSON's
    [ "$(grep '^side ' "$T/$v.obs" | awk '{printf "%s,", $3}')" = \
      "$(jqv '.points | map(tostring) | join(",")')," ] || fail "$v.obs: counts differ from the JSON"
done
# the same frame gives the same answer (nothing depends on time or memory)
run detect "$T/r/01.png" --points 60
expect_exit 0
expect_json 'all(.points[]; . <= 60)'
cp "$T/out.json" "$T/a.json"
run detect "$T/r/01.png" --points 60
cmp -s "$T/out.json" "$T/a.json" || fail "two runs on the same frame differ"

# ---- a real photo; a cut one; an empty one --------------------------------------------
run detect $R/frame13.jpg --overlay "$T/real.png"
expect_exit 0
expect_json '.status == "ok" and all(.points[]; . >= 50)'
run detect $R/frame04.jpg --obs "$T/cut.obs" --overlay "$T/cut.png"
expect_exit 4
expect_json '.status == "cut_by_border" and (has("quad") | not) and (.message | length > 0)'
[ -e "$T/cut.obs" ] && fail "an observation file was written for a cut frame"
[ -s "$T/cut.png" ] || fail "no overlay for the cut frame (it shows why)"
printf 'P5\n64 48\n255\n' > "$T/flat.pgm"
head -c 3072 /dev/zero | tr '\0' '\200' >> "$T/flat.pgm"
run detect "$T/flat.pgm"
expect_exit 4
expect_json '.status == "not_found"'

# ---- options --------------------------------------------------------------------------
run detect "$T/r/01.png" --roi 0,0,200,480
expect_exit 4
expect_json '.status == "cut_by_border" or .status == "not_found"'
run detect "$T/r/01.png" --polarity dark
expect_exit 4
run detect "$T/r/01.png" --polarity dark-on-bright
expect_exit 4
run detect "$T/r/01.png" --polarity bright-on-dark
expect_exit 0
run detect "$T/r/01.png" --polarity bright --min-area 0.05 --aspect-range 1,3 --min-contrast 30 \
    --max-blur 2
expect_exit 0
# --min-area and --aspect-range decide: frame 01's sheet covers 0.258 of the image and
# its image sides' ratio (mean of the longer pair / mean of the shorter) is 1.40, so
# bounds on either side of those find it or refuse it (an ignored bound would find it).
run detect "$T/r/01.png" --min-area 0.2
expect_exit 0
run detect "$T/r/01.png" --min-area 0.3
expect_exit 4
expect_json '.status == "not_found"'
run detect "$T/r/01.png" --aspect-range 1.25,1.55
expect_exit 0
for range in 1.6,6 1,1.2; do
    run detect "$T/r/01.png" --aspect-range $range
    expect_exit 4
    # the detail names the side ratio as the reason, not the area
    expect_json '.status == "not_found" and
                 (.detail | test("found, but their side ratio is outside"))'
done
# and the area bound's refusal still names the area
run detect "$T/r/01.png" --min-area 0.3
expect_exit 4
expect_json '.detail == "no quad-shaped region of the minimum area"'

# ---- errors ---------------------------------------------------------------------------
run detect
expect_exit 2
expect_json '.status == "usage"'
run detect "$T/nothing.png"
expect_exit 2
expect_json '.status == "unreadable_file" and .file == "'"$T"'/nothing.png"'
run detect "$T/r/01.png" --polarity sideways
expect_exit 2
expect_json '.status == "usage" and (.message | test("--polarity"))'
run detect "$T/r/01.png" --roi 1,2,3
expect_exit 2
expect_json '.status == "usage" and (.message | test("--roi"))'
run detect "$T/r/01.png" --overlay "$T/ov.gif"
expect_exit 2
run detect "$T/r/01.png" "$T/r/02.png"
expect_exit 2
expect_json '.message | test("one image")'
run detect "$T/r/01.png" --points 2
expect_exit 2
echo "detect: $tests runs passed"
