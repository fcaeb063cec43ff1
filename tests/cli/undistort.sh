#!/bin/sh
# rectcal undistort: a frame remapped with a calibration file, refused for
# frames of another size, and every failure a JSON answer with exit 2.
set -eu
. tests/cli/lib/common.sh

# A 64x48 gray frame (PGM, ASCII) and calibrations written as rectcal
# solve -o writes them (only the keys the loader needs).
awk 'BEGIN { print "P2"; print "64 48"; print "255";
             for (y = 0; y < 48; y++) for (x = 0; x < 64; x++) print (x * 4 + y) % 256 }' \
    > "$T/frame.pgm"
calib() { # name width height k1
    printf '{"format": "rectcal-result 1", "status": "ok", "image": [%d, %d],\n' "$2" "$3" > "$T/$1"
    printf ' "fx": 80, "fy": 80, "u0": 31.5, "v0": 23.5, "lambda": 1, "k": [%s]}\n' "$4" >> "$T/$1"
}
calib cal.json 64 48 0.05
calib big.json 640 480 0.05
calib pin.json 64 48 -0.2

# ---- ok --------------------------------------------------------------------
run undistort "$T/cal.json" "$T/frame.pgm" -o "$T/out.png"
expect_exit 0
expect_json '.status == "ok" and .image == [64, 48] and .output == "'"$T"'/out.png"'
[ "$(head -c 4 "$T/out.png" | od -An -c | tr -d ' ')" = "211PNG" ] || fail "out.png is not a PNG"
# barrel: every output pixel has a source; pincushion: the corners do not
expect_json '.outside_px == 0'
run undistort "$T/pin.json" "$T/frame.pgm" -o "$T/pin.pgm" --fill 255
expect_exit 0
expect_json '.outside_px > 0'
# (a binary PGM: the pixels are its last 64 x 48 bytes)
[ "$(tail -c $((64 * 48)) "$T/pin.pgm" | head -c 1 | od -An -tu1 | tr -d ' ')" = 255 ] ||
    fail "the pincushion output's first pixel should be the fill (255)"

# .pnm is Netpbm's generic name: the gray output is written there as P5;
# .ppm names a colour file, which undistort does not write
run undistort "$T/cal.json" "$T/frame.pgm" -o "$T/out.pnm"
expect_exit 0
expect_json '.status == "ok" and .output == "'"$T"'/out.pnm"'
[ "$(head -c 2 "$T/out.pnm")" = P5 ] || fail "out.pnm is not a binary PGM (P5)"
[ "$(wc -c <"$T/out.pnm")" -gt $((64 * 48)) ] || fail "out.pnm is shorter than its 64x48 pixels"
run undistort "$T/cal.json" "$T/frame.pgm" -o "$T/out.pgm"
expect_exit 0
cmp -s "$T/out.pnm" "$T/out.pgm" || fail "out.pnm and out.pgm differ (both are P5 of the same frame)"
run undistort "$T/cal.json" "$T/frame.pgm" -o "$T/x.ppm"
expect_exit 2
expect_json '.status == "usage" and (.message | test("ppm is for colour"))'
[ ! -e "$T/x.ppm" ] || fail "a .ppm output was written"

# ---- another frame size is refused, naming both sizes -------------------------
run undistort "$T/big.json" "$T/frame.pgm" -o "$T/x.png"
expect_exit 2
expect_json '.status == "size_mismatch"'
expect_json '.message | test("640x480") and test("64x48")'
[ ! -e "$T/x.png" ] || fail "an output was written for a refused frame"

# ---- not a calibration, missing files, bad usage -------------------------------
printf '{"format": "rectcal-result 1", "status": "ambiguous", "image": [64, 48]}\n' > "$T/amb.json"
run undistort "$T/amb.json" "$T/frame.pgm" -o "$T/x.png"
expect_exit 2
expect_json '.status == "parse_error" and (.message | test("ambiguous"))'
run undistort "$T/none.json" "$T/frame.pgm" -o "$T/x.png"
expect_exit 2
expect_json '.status == "io_error"'
run undistort "$T/cal.json" "$T/none.pgm" -o "$T/x.png"
expect_exit 2
expect_json '.status == "unreadable_file"'
run undistort "$T/cal.json" "$T/frame.pgm" -o "$T/x.tiff"
expect_exit 2
expect_json '.status == "usage"'
run undistort "$T/cal.json" "$T/frame.pgm"
expect_exit 2
expect_json '.status == "usage"'
run undistort "$T/cal.json" "$T/frame.pgm" -o "$T/x.png" --fill 300
expect_exit 2
expect_json '.status == "usage"'
echo "undistort: $tests runs passed"
