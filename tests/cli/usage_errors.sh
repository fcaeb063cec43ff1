#!/bin/sh
# Every rectcal subcommand answers bad usage and bad input the way DESIGN.md
# says: exactly one JSON object on stdout (common.sh's run checks it parses,
# is one value and holds no NaN), with a "status" and a "message" that says
# what is wrong, and exit status 2. The commands come from rectcal's own
# list (the JSON bare `rectcal` answers with), so a new subcommand is
# covered by the generic cases below from the day it is added; the cases
# after them reach each command's own error paths (bad values, unreadable
# or malformed inputs, outputs that cannot be written).
set -eu
. tests/cli/lib/common.sh

# bad: the last run exited 2 with one JSON object whose status is not "ok"
# and whose message is not empty.
bad() {
    run "$@"
    [ "$rc" = 2 ] || fail "rectcal $*: exit $rc, expected 2"
    jq -e '(.status | type == "string" and . != "ok") and (.message | type == "string" and length > 0)' \
        "$T/out.json" >/dev/null || fail "rectcal $*: no status and message"
}

# ---- rectcal itself --------------------------------------------------------------
bad
expect_json '.status == "usage" and (.commands | length) >= 8'
[ -s "$T/err" ] || fail "bare rectcal: no usage on stderr"
commands=$(jqv '.commands[]')
bad frobnicate
expect_json '.status == "usage" and (.message | test("unknown command .frobnicate."))'

# ---- every command: an unknown option, an option without its value, a missing input
for c in $commands; do
    bad "$c" --frobnicate
    expect_json '.status == "usage"'
    bad "$c" /nonexistent/input --frobnicate
    case $c in
    version) bad "$c" extra ;;
    *)
        bad "$c"
        bad "$c" /nonexistent/input
        bad "$c" /nonexistent/input -o
        ;;
    esac
done

# ---- inputs for the commands' own error paths -------------------------------------
"$RECTCAL" simulate tests/data/scenes/paper.json -o "$T/paper" >/dev/null 2>&1
"$RECTCAL" solve "$T/paper.obs" --aspect 0.75 -o "$T/cal" >/dev/null 2>&1
printf 'P5\n64 48\n255\n' > "$T/gray.pgm"
head -c 3072 /dev/zero >> "$T/gray.pgm"
printf '{"camera": ' > "$T/broken.json"
printf 'not an image\n' > "$T/text.png"
printf 'rectcal-obs 1\nimage 640 480\nview a\nside AB 2\n1 2\n' > "$T/short.obs"
[ -s "$T/cal.json" ] || fail "no calibration to test with"

# solve: malformed input, bad values, files that cannot be written
bad solve "$T/short.obs"
expect_json '.status == "parse_error" and .line > 0'
bad solve "$T/paper.obs" --iterations -1
bad solve "$T/paper.obs" --aspect a4-sideways
bad solve "$T/paper.obs" --distortion 3
bad solve "$T/paper.obs" --k 0.1,0.2,0.3
bad solve "$T/paper.obs" --holdout ""
bad solve "$T/paper.obs" --aspect 0.75 -o /nonexistent/dir/cal
expect_json '.status == "io_error"'
# -o PREFIX that names a directory would write the hidden DIR/.yaml: refused
mkdir "$T/outdir"
for o in "$T/outdir/" "$T/outdir/." ""; do
    bad solve "$T/paper.obs" --aspect 0.75 -o "$o"
    expect_json '.status == "usage"'
done
expect_json '.message | test("needs a PREFIX")'
bad solve "$T/paper.obs" --aspect 0.75 -o "$T/outdir/"
expect_json '.message | test("names a directory; give a file prefix such as .*/outdir/camera")'
bad calibrate "$T/gray.pgm" "$T/gray.pgm" -o "$T/outdir/"
expect_json '.status == "usage" and (.message | test("names a directory"))'
[ -z "$(ls -A "$T/outdir")" ] || fail "-o DIR/ wrote $(ls -A "$T/outdir")"
# a directory where a file is wanted says so
bad solve "$T/outdir"
expect_json '.message | test("is a directory; name the observation file")'
bad report "$T/outdir" -o "$T/r.svg"
expect_json '.message | test("is a directory; give the path of a JSON file")'
# an output in a directory that does not exist says what to do
bad simulate tests/data/scenes/paper.json -o /nonexistent/dir/x
expect_json '.message | test("No such file or directory; create the directory first")'
bad render tests/data/scenes/paper.json -o /nonexistent/dir/out
expect_json '.message | test("its parent directory must exist")'
bad solve "$T/paper.obs" --aspect 0.75 -o /nonexistent/dir/cal
expect_json '.message | test("none of the three files was replaced .*; create the directory first")'
# a stdout that cannot be written turns success into exit 2, with a word on stderr
for args in "version" "solve $T/paper.obs --aspect 0.75"; do
    rc=0
    # shellcheck disable=SC2086
    "$RECTCAL" $args >/dev/full 2>"$T/err" || rc=$?
    [ "$rc" = 2 ] || fail "rectcal $args >/dev/full: exit $rc, expected 2"
    grep -q "cannot write to stdout" "$T/err" || fail "rectcal $args >/dev/full: $(cat "$T/err")"
done
# calibrate: bad values, an image that is not one, too few frames
bad calibrate "$T/gray.pgm" --points 3
bad calibrate "$T/gray.pgm" --roi 1,2
# a region of interest outside the frame is bad usage, said once with the real
# reason, before the frames are judged one by one (it was every frame skipped as
# "invalid argument (null pointer, size or option out of range)")
bad calibrate "$T/gray.pgm" "$T/gray.pgm" --roi 0,0,10000,10000
expect_json '.status == "usage" and (.message | test("--roi 0,0,10000,10000 reaches outside the 64x48 frame")) and (has("frames") | not)'
grep -q "found\|skipped" "$T/err" && fail "calibrate judged frames with a bad --roi: $(cat "$T/err")"
bad detect "$T/gray.pgm" --roi 60,0,10,10
expect_json '.status == "usage" and (.message | test("--roi 60,0,10,10 reaches outside the 64x48 frame \\(x \\+ w must be at most 64"))'
bad calibrate "$T/gray.pgm" --aspect 0
bad calibrate "$T/text.png" "$T/gray.pgm"
expect_json '.status == "too_few_views"'
# detect
bad detect "$T/text.png"
bad detect "$T/gray.pgm" --min-contrast 0
bad detect "$T/gray.pgm" "$T/gray.pgm"
# render and simulate: a broken scene, bad seeds, an output that cannot be made
for c in render simulate; do
    bad "$c" "$T/broken.json"
    bad "$c" tests/data/scenes/paper.json --seed -1
    bad "$c" tests/data/scenes/paper.json --seed x
    bad "$c" tests/data/scenes/paper.json -o /nonexistent/dir/out/
done
# report and undistort: a calibration that is not one, outputs that cannot be written
bad report "$T/cal.json"
bad report "$T/broken.json" -o "$T/r.svg"
bad report "$T/paper.obs" -o "$T/r.svg"
bad report "$T/cal.json" -o /nonexistent/dir/r.svg
bad undistort "$T/cal.json" "$T/gray.pgm"
bad undistort "$T/cal.json" "$T/text.png" -o "$T/u.png"
bad undistort "$T/cal.json" "$T/gray.pgm" -o "$T/u.png" --fill 300
bad undistort "$T/cal.json" "$T/gray.pgm" -o "$T/u.png" --quality 0
# outputs it cannot write as named: the report is SVG, the undistorted frame gray
bad report "$T/cal.json" -o "$T/r.png"
expect_json '.status == "usage" and (.message | test("the report is an SVG page; give an output ending in .svg"))'
[ ! -e "$T/r.png" ] || fail "report wrote SVG into r.png"
# (.pnm, Netpbm's generic name, takes the gray P5: tests/cli/undistort.sh)
bad undistort "$T/cal.json" "$T/gray.pgm" -o "$T/u.ppm"
expect_json '.status == "usage" and (.message | test("the output is gray and must end in .png, .jpg, .jpeg, .pgm or .pnm \\(.ppm is for colour\\)"))'
[ ! -e "$T/u.ppm" ] || fail "undistort wrote u.ppm"
bad undistort "$T/cal.json" "$T/gray.pgm" -o "$T/u.png"
expect_json '.message | test("800x600")' # the calibration is for another frame size
echo "usage_errors: $tests runs, each one JSON object and exit 2"
