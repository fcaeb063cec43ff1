#!/bin/sh
# rectcal render: frames and a truth file from a scene file; the same bytes
# on every run, the truth reads back as the scene and re-renders the same
# frames, every target kind and format renders, and bad settings, bad
# scenes and bad outputs are JSON errors with exit 2 that name the file.
set -eu
. tests/cli/lib/common.sh
S=tests/data/scenes/issue3-sheet.json

run render $S -o "$T/a"
expect_exit 0
expect_json '.status == "ok" and (.files | length == 4) and .truth == "'"$T"'/a/truth.json"'
expect_json '.image == [640, 480] and .seed == 3 and all(.views[]; .in_view)'
for v in 01 02 03 04; do
    [ -s "$T/a/$v.png" ] || fail "no $T/a/$v.png"
done
jq -e '.truth.format == "rectcal-truth 1" and (.truth.views | length == 4) and
       (.truth.views[0].vertices | length == 4) and .truth.views[0].file == "01.png" and
       .render.blur_px == 0.8 and .render.noise == 2' "$T/a/truth.json" >/dev/null ||
    fail "truth.json lacks its keys"

# ---- deterministic; the truth is a scene that renders the same frames ----------
run render $S -o "$T/b/"
expect_exit 0
for v in 01 02 03 04; do cmp "$T/a/$v.png" "$T/b/$v.png" || fail "view $v differs between runs"; done
run render "$T/a/truth.json" -o "$T/c"
expect_exit 0
for v in 01 02 03 04; do cmp "$T/a/$v.png" "$T/c/$v.png" || fail "view $v differs from the truth's"; done
run render $S -o "$T/d" --seed 11
expect_exit 0
expect_json '.seed == 11'
cmp -s "$T/a/01.png" "$T/d/01.png" && fail "--seed 11 gave the same noise as seed 3"
# The truth also feeds simulate (it is a scene file).
run simulate "$T/a/truth.json" -o "$T/sim"
expect_exit 0

# ---- every target, background and format ------------------------------------------
for r in '{"target": "screen", "corner_radius": 0.5, "background": {"type": "gradient"}}' \
         '{"target": "frame", "level": 230, "contrast": 170, "format": "jpeg", "jpeg_quality": 80}' \
         '{"target": "sheet", "clutter": 10, "vignetting": 0.3, "background": {"type": "texture"}, "format": "pgm"}'; do
    jq --argjson r "$r" '.render = $r' $S > "$T/s.json"
    run render "$T/s.json" -o "$T/t"
    expect_exit 0
    ext=$(jq -r '.render.format // "png" | if . == "jpeg" then "jpg" else . end' "$T/s.json")
    [ -s "$T/t/01.$ext" ] || fail "no 01.$ext for $r"
done

# ---- errors ------------------------------------------------------------------------
jq '.render.blur_px = -1' $S > "$T/bad.json"
run render "$T/bad.json" -o "$T/e"
expect_exit 2
expect_json '.status == "parse_error" and (.message | test("render.blur_px")) and .line > 0'
jq '.render.colour = 1' $S > "$T/bad.json"
run render "$T/bad.json" -o "$T/e"
expect_exit 2
expect_json '.status == "parse_error" and (.message | test("unknown key .colour."))'
jq '.views[0].T = [0, 0, 5]' $S > "$T/behind.json"
run render "$T/behind.json" -o "$T/e"
expect_exit 2
expect_json '.status == "bad_scene" and (.message | test("behind the camera"))'
run render "$T/missing.json"
expect_exit 2
expect_json '.status == "io_error"'
touch "$T/file"
run render $S -o "$T/file"
expect_exit 2
expect_json '.status == "io_error" and (.message | test("not a directory"))'
run render $S -o "$T/no/such/dir"
expect_exit 2
expect_json '.status == "io_error"'
run render
expect_exit 2
expect_json '.status == "usage"'
run render $S --bogus
expect_exit 2
"$RECTCAL" render --help | grep -q "usage: rectcal render" || fail "--help"
echo "render: $tests runs passed"
