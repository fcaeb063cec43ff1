#!/bin/sh
# mkseeds.sh: (re)writes the seed corpora tests/fuzz/corpus/<harness>/ and
# the config dictionary, deterministically, from tests/data and the
# project's own renderer, encoders and tools. Run from the repository root
# after `make`; commit what changed. Regenerate only when a harness's
# input layout changes: fuzz-merge adds the inputs fuzzing found.
set -eu
: "${BUILD:=build}"
: "${CC:=cc}"
out=tests/fuzz/corpus
for h in fuzz_obs fuzz_solver fuzz_config fuzz_convert fuzz_json fuzz_image fuzz_detect; do
    mkdir -p "$out/$h"
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Binary seeds (solver, frames, images) and the config file.
$CC -std=c99 -D_POSIX_C_SOURCE=200809L -Iinclude -Itools/common -Idaemon -o "$tmp/mkseeds" \
    tests/fuzz/mkseeds.c "$BUILD/librectcald.a" "$BUILD/librectcal-common.a" "$BUILD/librectcal.a" \
    -lpng -ljpeg -lm
"$tmp/mkseeds" "$out"
mv "$out/fuzz_config.dict" tests/fuzz/fuzz_config.dict

# fuzz_obs: one split byte (0: one file), then an observation file.
obs() { { printf '\000'; cat "$2"; } > "$out/fuzz_obs/$1"; }
obs real-opencv-left-2 tests/data/opencv-left/opencv-left-2.obs
obs real-boofcv-3 tests/data/boofcv-sony-hx5v-chess/boofcv-sony-hx5v-chess-3.obs
printf '\000# comments and blanks\r\n\n  rectcal-obs 1\nimage 10 10\nview a.b-c_1\nside AB 2\n0 0\n1.5e0 -2\nside BC 2\n1 1\n+2 .5\nside CD 2\n3 3\n4E-1 5\nside DA 2\n5 5\n6 7\n' \
    > "$out/fuzz_obs/grammar"
# two files: the split byte 0x80 cuts the rest in the middle
{ printf '\200'; cat tests/data/opencv-left/opencv-left-2.obs tests/data/opencv-left/opencv-left-2.obs; } \
    > "$out/fuzz_obs/two-files"
"$BUILD/rectcal" simulate -o "$tmp/noisy3" tests/data/scenes/noisy3.json > /dev/null
head -c 3000 "$tmp/noisy3.obs" > "$tmp/cut.obs"
obs truncated "$tmp/cut.obs"

# fuzz_json: the scenes, and a calibration result for calfile_read_json.
for f in tests/data/scenes/*.json; do cp "$f" "$out/fuzz_json/scene-$(basename "$f")"; done
"$BUILD/rectcal" solve -o "$tmp/cal" tests/data/opencv-left/opencv-left-3.obs > "$tmp/result.json" || true
cp "$tmp/cal.json" "$out/fuzz_json/calibration.json"
printf '{"a": [1, -2.5e+3, true, false, null, "\\u00e9\\ud83d\\ude00\\n"], "b": {"c": {}}}' \
    > "$out/fuzz_json/grammar.json"

# fuzz_config: mode byte 0 (a file) or 1 (key NUL value NUL ... as --key value).
printf '\000# rectcald.conf\nsource = replay\nreplay = /var/lib/frames # recorded\nviews = 4\nmax_views = 6\npixel_ratio = unknown\ntarget_sigma_f = 0.005\nformat = MJPG\nlog_level = debug\noneshot = yes\n' \
    > "$out/fuzz_config/small"
printf '\000views = 9\nmax_views = 3\n' > "$out/fuzz_config/check-fails"
printf '\000views = 5\njackknife_min_views = 0\ndrop_view_ratio = 2.5\n' \
    > "$out/fuzz_config/solver-checks"
printf '\001views\0003\000pixel_ratio\000unknown\000device\000/dev/v4l/by-id/usb-cam-index0\000' \
    > "$out/fuzz_config/command-line"
ls -R "$out" | head -n 100
