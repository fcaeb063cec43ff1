#!/bin/sh
# The firmware proof (README "Linking into firmware"), in make check:
# make cross-check builds lib/ for Cortex-M7, Cortex-M4F, Cortex-M33 (and RV64 when its
# compiler is installed), checks imports, mutable globals, the size budget
# and the stack report, and runs the firmware test under qemu on both
# Cortex-M boards, comparing every value with the host's.
# Skips (77) when the cross compiler or qemu is missing, unless
# RECTCAL_REQUIRE_CROSS=1 (CI sets it: there a skip would hide a failure).
: "${BUILD:=build}"
need=""
command -v arm-none-eabi-gcc >/dev/null || need="$need gcc-arm-none-eabi libnewlib-arm-none-eabi"
command -v qemu-system-arm >/dev/null || need="$need qemu-system-arm"
if [ -n "$need" ]; then
    if [ "${RECTCAL_REQUIRE_CROSS:-0}" = 1 ]; then
        echo "firmware: missing$need (sh tools/deps.sh all installs them)"
        exit 1
    fi
    echo "needs$need (sh tools/deps.sh all)"
    exit 77
fi
# A make of our own (the parent's jobserver is not passed down to scripts),
# on the same build directory; build/san holds the SANITIZE=1 build.
san=""
case "$BUILD" in */san) san="SANITIZE=1" ;; esac
log="$BUILD/firmware-make.log"
mkdir -p "$BUILD"
MAKEFLAGS= MFLAGS= ${MAKE:-make} --no-print-directory -j2 BUILD="$BUILD" $san cross-check > "$log" 2>&1
rc=$?
cat "$log"
if [ $rc -ne 0 ] && grep -q 'error:' "$log"; then
    echo "firmware: lib/ must compile warning-free for Cortex-M (-Werror), see above."
    grep -q 'type-limits' "$log" && echo "firmware: arm-none-eabi makes enums one byte (AAPCS" \
        "short enums), so 'e >= 0' is always true and warns: test '(unsigned)e < COUNT' instead."
fi
exit $rc
