#!/bin/sh
# rectcal report: a calibration drawn as one SVG page (the numbers, the
# distortion field, the residual per view, the sigma table, the OpenCV
# forms), names escaped for XML, and every failure a JSON answer, exit 2.
set -eu
. tests/cli/lib/common.sh

cat > "$T/cal.json" <<'JSON'
{"format": "rectcal-result 1", "status": "ok", "image": [800, 600], "method": "refined",
 "fx": 600, "fy": 600, "u0": 450, "v0": 320, "lambda": 1, "k": [0.25, 0.04], "aspect": 0.75,
 "rms": 0.1, "sigma": {"fx": 0.3, "fy": 0.3, "u0": 0.2, "v0": 0.25, "k": [0.001, 0.002],
 "aspect": 0.0004, "lambda": 0}, "noise_px": 0.1,
 "opencv": {"status": "ok", "chosen": "rational_polynomial", "tolerance_px": 0.02,
  "meets_tolerance": true, "plumb_bob": {"max_px": 0.14, "rms_px": 0.098, "max_undistort_px": 0.25},
  "rational_polynomial": {"max_px": 2e-07, "rms_px": 1.6e-07, "max_undistort_px": 3.5e-07}},
 "views": [{"name": "left<01>&", "rms": 0.09, "relabelled": false},
           {"name": "left02", "rms": 0.12, "relabelled": true}, {"name": "left03", "rms": 0.31}],
 "source": "solve a.obs", "date": "2024-05-01T12:00:00Z"}
JSON

run report "$T/cal.json" -o "$T/r.svg"
expect_exit 0
expect_json '.status == "ok" and .output == "'"$T"'/r.svg"'
head -n 1 "$T/r.svg" | grep -q '^<?xml' || fail "r.svg does not start with an XML declaration"
tail -n 1 "$T/r.svg" | grep -q '^</svg>$' || fail "r.svg does not end with </svg>"
grep -q 'left&lt;01&gt;&amp;' "$T/r.svg" || fail "a view name was not escaped for XML"
grep -q 'left02 (relabelled)' "$T/r.svg" || fail "the relabelled view is not marked"
grep -q '1-sigma' "$T/r.svg" || fail "no sigma table"
grep -q 'rational_polynomial (in the files)' "$T/r.svg" || fail "no OpenCV table"
grep -q 'marker-end' "$T/r.svg" || fail "no distortion arrows"
grep -qi 'nan\|inf"' "$T/r.svg" && fail "NaN or Inf in the SVG"
# the worst view (more than twice the overall rms) is drawn in red
grep -q 'fill="#c00"/>' "$T/r.svg" || fail "the worst view is not red"
if command -v xmllint >/dev/null; then xmllint --noout "$T/r.svg" || fail "r.svg is not well-formed XML"; fi

# the views' jackknife: its column only when the JSON has sigma_jackknife,
# and the advice to trust it when the views disagree
grep -q 'over the views' "$T/r.svg" && fail "a jackknife column without sigma_jackknife"
jq '. + {"sigma_jackknife": {"fx": 1.75, "fy": 1.75, "u0": 0.2, "v0": 0.25, "k": [0.001, 0.0045],
         "aspect": 0.0004, "lambda": 0}, "warnings": [{"code": "views_disagree", "message": "m"}]}' \
    "$T/cal.json" > "$T/jk.json"
run report "$T/jk.json" -o "$T/jk.svg"
expect_exit 0
grep -q '>over the views<' "$T/jk.svg" || fail "no jackknife column"
grep -q '>1.75<' "$T/jk.svg" || fail "the jackknife's sigma of fx is not in the table"
grep -q '>0.0045<' "$T/jk.svg" || fail "the jackknife's sigma of k2 is not in the table"
grep -q 'trust this column' "$T/jk.svg" || fail "views_disagree is not said"
if command -v xmllint >/dev/null; then xmllint --noout "$T/jk.svg" || fail "jk.svg is not well-formed XML"; fi

# ---- failures ---------------------------------------------------------------
printf '{"format": "rectcal-result 1", "status": "no_valid_root"}\n' > "$T/bad.json"
run report "$T/bad.json" -o "$T/x.svg"
expect_exit 2
expect_json '.status == "parse_error" and (.message | test("no_valid_root"))'
[ ! -e "$T/x.svg" ] || fail "a report was written for a failed calibration"
run report "$T/missing.json" -o "$T/x.svg"
expect_exit 2
expect_json '.status == "io_error"'
run report "$T/cal.json"
expect_exit 2
expect_json '.status == "usage"'
run report "$T/cal.json" -o "$T/no-such-dir/r.svg"
expect_exit 2
expect_json '.status == "io_error" and (.message | test("no-such-dir"))'
echo "report: $tests runs passed"
