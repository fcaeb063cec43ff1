#!/bin/sh
# The firmware checks can fail: tools/firmware/cross_check.sh on objects
# made to break each rule (an allocator and printf imported, a libc
# function outside the list README promises (qsort), mutable
# globals, growth past the size budget) reports each one and exits 1, and
# passes on a clean object within budget; stack_report.awk flags recursion,
# callbacks and libm calls and sums frames along the deepest chain.
# Skips (77) without arm-none-eabi-gcc, like tests/cli/firmware.sh.
set -u
command -v arm-none-eabi-gcc >/dev/null || {
    [ "${RECTCAL_REQUIRE_CROSS:-0}" = 1 ] && { echo "firmware_faults: no arm-none-eabi-gcc"; exit 1; }
    echo "needs gcc-arm-none-eabi (sh tools/deps.sh all)"; exit 77; }
T=$(mktemp -d "${TMPDIR:-/tmp}/rectcal-fw.XXXXXX")
trap 'rm -rf "$T"' EXIT INT TERM
CC="arm-none-eabi-gcc -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -O2 -fstack-usage -fcallgraph-info=su"
fail() { echo "FAIL: $*"; [ -f "$T/log" ] && sed 's/^/    /' "$T/log"; exit 1; }

mkdir -p "$T/bad/cortex-m7/obj/lib" "$T/good/cortex-m7/obj/lib"
cat > "$T/bad.c" <<'SRC'
#include <stdio.h>
#include <stdlib.h>
int counter;              /* mutable, .bss: 4 bytes */
int table[4] = {1, 2, 3, 4}; /* mutable, .data: 16 bytes */
void *bad_alloc(int n) { counter++; printf("%d", table[n & 3]); return malloc((size_t)n); }
static int cmp(const void *a, const void *b) { return *(const int *)a - *(const int *)b; }
void bad_sort(void) { qsort(table, 4, sizeof(table[0]), cmp); } /* libc beyond the promise */
SRC
cat > "$T/good.c" <<'SRC'
static const double w[4] = {1, 2, 3, 4};
double good_sum(const double *x) { return w[0] * x[0] + w[1] * x[1] + w[2] * x[2] + w[3] * x[3]; }
SRC
$CC -c "$T/bad.c" -o "$T/bad/cortex-m7/obj/lib/bad.o" || fail "compile bad.c"
$CC -c "$T/good.c" -o "$T/good/cortex-m7/obj/lib/good.o" || fail "compile good.c"
good_text=$(arm-none-eabi-size -B "$T/good/cortex-m7/obj/lib/good.o" | awk 'NR == 2 { print $1 }')

# A budget 20% below the clean object's size, and one at its size.
small=$((good_text * 80 / 100))
printf 'cortex-m7 good.o %d 0 0\ncortex-m7 bad.o 1 0 0\n' "$small" > "$T/budget-small"
printf 'cortex-m7 good.o %d 0 0\n' "$good_text" > "$T/budget-ok"
cp "$T/good/cortex-m7/obj/lib/good.o" "$T/bad/cortex-m7/obj/lib/good.o"
# The checks read the objects of librectcal.a: the good build's directory
# also holds a stale bad object (as a removed source would leave), which
# is no part of its library and must not be reported.
cp "$T/bad/cortex-m7/obj/lib/bad.o" "$T/good/cortex-m7/obj/lib/stale.o"
(cd "$T/bad/cortex-m7" && arm-none-eabi-ar rcs librectcal.a obj/lib/bad.o obj/lib/good.o) ||
    fail "ar bad"
(cd "$T/good/cortex-m7" && arm-none-eabi-ar rcs librectcal.a obj/lib/good.o) || fail "ar good"

run() { # run BUILD BUDGET: cross_check.sh's first three checks
    BUILD="$1" CROSS_BUDGET="$2" CROSS_TARGETS=cortex-m7 CROSS_CHECK_STEPS="imports globals size" \
        sh tools/firmware/cross_check.sh > "$T/log" 2>&1
}

run "$T/bad" "$T/budget-small"
[ $? = 1 ] || fail "cross_check.sh passed objects that break the rules"
grep -q 'FAIL: cortex-m7: bad.o imports .*malloc' "$T/log" || fail "malloc import not reported"
grep -q 'FAIL: cortex-m7: bad.o imports .*printf' "$T/log" || fail "printf import not reported"
grep -q 'FAIL: cortex-m7: librectcal imports .*qsort.*, not in the list README' "$T/log" ||
    fail "an import outside the allowed list (qsort) not reported"
grep 'not in the list README' "$T/log" | grep -q 'memcpy\|sqrt\|__aeabi' &&
    fail "an allowed import reported as outside the list"
grep -q 'FAIL: cortex-m7: bad.o has data 16, bss 4 bytes' "$T/log" || fail "mutable globals not reported"
grep -q 'FAIL: cortex-m7: .*good.o .*grew more than 10%' "$T/log" || fail "growth over budget not reported"
grep -q '^good.o .* OVER$' "$T/log" || fail "size table should show good.o over budget"
echo "ok: imports (forbidden and unlisted), globals and growth are each reported and fail"

run "$T/good" "$T/budget-ok"
[ $? = 0 ] || fail "cross_check.sh failed a clean object within budget"
grep -q '^good.o .* +0.0% ok$' "$T/log" || fail "size table should show good.o at budget"
grep -q 'stale' "$T/log" && fail "a stale object outside librectcal.a was checked"
echo "ok: a clean object within budget passes; a stale object outside the library is ignored"

# Stack: f -> g -> h (recursive h, an indirect call, sqrt).
cat > "$T/calls.c" <<'SRC'
#include <math.h>
typedef double (*fn_t)(double);
__attribute__((noinline, noclone)) static double h(int n, double x)
{ volatile double buf[8]; buf[n & 7] = x; if (n > 0) buf[1] = h(n - 1, buf[n & 7]); else buf[1] = sqrt(x); return buf[1]; }
__attribute__((noinline, noclone)) static double g(fn_t cb, double x)
{ volatile double buf[32]; buf[(int)x & 31] = cb(x); return h(3, buf[1]); }
double f(fn_t cb, double x) { volatile double buf[4]; buf[0] = g(cb, x); return buf[0]; }
double leaf(double x) { return 2.0 * x; }
SRC
(cd "$T" && $CC -c calls.c -o calls.o) || fail "compile calls.c"
awk -v public="f leaf" -f tools/firmware/stack_report.awk "$T/calls.ci" > "$T/log"
fsu=$(awk -F'\t' '$1 ~ /:f$/ { print $2 }' "$T/calls.su")
gsu=$(awk -F'\t' '$1 ~ /:g$/ { print $2 }' "$T/calls.su")
hsu=$(awk -F'\t' '$1 ~ /:h$/ { print $2 }' "$T/calls.su")
want=$((fsu + gsu + hsu))
awk -v w="$want" '$1 == "f" && $2 == w { ok = 1 } END { exit !ok }' "$T/log" ||
    fail "f: expected $want bytes ($fsu + $gsu + $hsu along f>g>h)"
grep -q '^f [0-9]* .*recursive' "$T/log" || fail "f: recursion not flagged"
grep -q '^f [0-9]* .*callback' "$T/log" || fail "f: indirect call not flagged"
grep -q '^f [0-9]* .*libm' "$T/log" || fail "f: sqrt not flagged"
grep -q '^f [0-9]* [^ ]* f>g>h$' "$T/log" || fail "f: path should be f>g>h"
grep -q '^leaf 0 - leaf$' "$T/log" || fail "leaf: should be 0 bytes, nothing left out"
echo "ok: stack sums along f>g>h = $want bytes, flags recursion, callback, libm"
