#!/bin/sh
# rectcal simulate: observation files from scene files, deterministic from
# the seed, the same points whether written to one file or one per view,
# noise within its stated amplitude, and every failure a JSON answer with
# exit 2 that names the file (and line).
set -eu
. tests/cli/lib/common.sh
S=tests/data/scenes

# ---- one file with every view ---------------------------------------------
run simulate $S/noisy3.json -o "$T/all"
expect_exit 0
expect_json '.status == "ok" and .files == ["'"$T"'/all.obs"] and .views == ["tilt-left", "tilt-down", "tilt-right"]'
expect_json '.image == [640, 480] and .points_per_side == 60 and .seed == 2014'
[ "$(grep -c '^view ' "$T/all.obs")" = 3 ] || fail "all.obs should hold 3 views"
[ "$(grep -c '^side ' "$T/all.obs")" = 12 ] || fail "all.obs should hold 12 sides"
[ "$(grep -c '^side .. 60$' "$T/all.obs")" = 12 ] || fail "every side should have 60 points"

# -o with .obs already at the end is used as it is.
run simulate $S/noisy3.json -o "$T/again.obs"
expect_exit 0
expect_json '.files == ["'"$T"'/again.obs"]'

# ---- deterministic: the same bytes on every run ------------------------------
cmp "$T/all.obs" "$T/again.obs" || fail "two runs with the same seed differ"

# ---- one file per view: the same points as the single file ---------------------
mkdir "$T/dir"
run simulate $S/noisy3.json -o "$T/dir/"
expect_exit 0
expect_json '.files | length == 3'
for v in tilt-left tilt-down tilt-right; do
    [ -f "$T/dir/$v.obs" ] || fail "no $T/dir/$v.obs"
    # The view's block in the single file equals the per-view file's.
    awk -v v="$v" '/^view /{on = ($2 == v)} on' "$T/all.obs" > "$T/block-all"
    awk '/^view /{on = 1} on' "$T/dir/$v.obs" > "$T/block-one"
    cmp "$T/block-all" "$T/block-one" || fail "view $v differs between one file and one per view"
done
# An existing directory without the slash also means one file per view.
run simulate $S/noisy3.json -o "$T/dir"
expect_exit 0
expect_json '.files | length == 3'

# ---- the seed -------------------------------------------------------------------
run simulate $S/noisy3.json -o "$T/seed7" --seed 7
expect_exit 0
expect_json '.seed == 7'
cmp -s "$T/all.obs" "$T/seed7.obs" && fail "--seed 7 gave the same points as seed 2014"
run simulate $S/noisy3.json -o "$T/seed7b" --seed 7
cmp "$T/seed7.obs" "$T/seed7b.obs" || fail "the same --seed gave different points"

# ---- the noise stays within +-0.5 px of the noise-free points --------------------
sed 's/"type": "uniform"/"type": "none"/' $S/noisy3.json > "$T/clean.json"
run simulate "$T/clean.json" -o "$T/clean"
expect_exit 0
paste -d' ' "$T/all.obs" "$T/clean.obs" | awk '
    NF == 4 && $1 ~ /^[-0-9.]/ {
        n++; for (i = 1; i <= 2; i++) { d = $i - $(i + 2); if (d < 0) d = -d; if (d > m) m = d; s += d * d }
    }
    END {
        rms = sqrt(s / (2 * n))
        # Uniform on [-a, a]: rms a/sqrt(3) = 0.289 for a = 0.5, within 5% over
        # 1440 coordinates; the largest of 1440 draws lies above 0.49.
        printf "noise: %d points, max |d| %.4f px, rms %.4f px (expected <= 0.5, 0.289)\n", n, m, rms
        if (n != 720 || m > 0.5 || m < 0.49 || rms < 0.275 || rms > 0.303) exit 1
    }' || fail "noise outside its stated amplitude"

# ---- the paper's scene: vertices included, 501 points per side --------------------
run simulate $S/paper.json -o "$T/paper"
expect_exit 0
expect_json '.views == ["1", "2"] and .image == [800, 600] and .points_per_side == 501'
# Side AB ends where side BC starts (the shared vertex B).
awk '/^side AB/{ab = 1; next} /^side BC/{ab = 0; bc = 1; next} ab {last = $0} bc {print (last == $0) ? "ok" : "differ"; exit}' \
    "$T/paper.obs" | grep -qx ok || fail "side BC does not start at the vertex where AB ends"

# ---- failures: one JSON object, exit 2, the file and line named ---------------------
run simulate
expect_exit 2
expect_json '.status == "usage" and (.message | test("no scene file"))'

run simulate $S/paper.json
expect_exit 2
expect_json '.status == "usage" and (.message | test("-o PREFIX"))'

run simulate $S/paper.json -o "$T/x" --bogus
expect_exit 2
expect_json '.status == "usage" and (.message | test("unknown option .--bogus."))'

run simulate $S/paper.json -o "$T/x" --seed -1
expect_exit 2
expect_json '.status == "usage" and (.message | test("--seed"))'

run simulate "$T/missing.json" -o "$T/x"
expect_exit 2
expect_json '.status == "io_error" and .file == "'"$T"'/missing.json" and (.message | test("cannot open"))'

printf '{\n  "camera": {"fx": 600, "fy": 600, "u0": 1, "v0": 1, "width": 8, "height": 8},\n  "rectangle": [1, -2],\n  "views": [], "points_per_side": 5}\n' > "$T/bad.json"
run simulate "$T/bad.json" -o "$T/x"
expect_exit 2
expect_json '.status == "parse_error" and .line == 3 and .file == "'"$T"'/bad.json"'
expect_json '.message == "'"$T"'/bad.json:3: rectangle is [|AB|, |BC|], two lengths > 0"'

printf '{"camera": {"fx": 600, "fy": 600, "u0": 1, "v0": 1, "width": 8, "height": 8},\n "rectangle": [1, 2], "views": [{"angles_deg": [0, 0, 0], "T": [0, 0, 1]}],\n "points_per_side": 5,\n "seed": 1.5}\n' > "$T/bad2.json"
run simulate "$T/bad2.json" -o "$T/x"
expect_exit 2
expect_json '.status == "parse_error" and .line == 4 and (.message | test("seed must be an integer"))'

# A view whose rectangle reaches behind the camera.
sed 's/"T": \[0, 0.25, 10\]/"T": [0, 0.25, 2]/' $S/paper.json > "$T/behind.json"
run simulate "$T/behind.json" -o "$T/x"
expect_exit 2
expect_json '.status == "bad_scene" and (.message | test("view 1: part of the rectangle is behind the camera"))'

# An output directory that does not exist: an io_error naming the step.
run simulate $S/paper.json -o "$T/no/such/dir/"
expect_exit 2
expect_json '.status == "io_error" and (.message | test("create the temporary file: No such file"))'
[ ! -e "$T/x.obs" ] || fail "a failed run left $T/x.obs"

echo "simulate: $tests runs checked"
