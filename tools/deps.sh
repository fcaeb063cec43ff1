#!/bin/sh
# deps.sh build|test|reliability|all: makes sure the Debian packages a make target needs
# are installed. Missing ones are installed with apt-get when running as
# root with apt-get available (set RECTCAL_NO_INSTALL=1 to only report);
# otherwise the exact apt-get command is printed and the script fails.
#
# One list, by purpose, so .ci/run, `make demo` and `make check` agree.
BUILD_PKGS="gcc g++ make pkg-config libpng-dev libjpeg-dev"
TEST_PKGS="libcmocka-dev libgsl-dev libopencv-dev libyaml-dev libapriltag-dev jq"
# make fuzz (clang with libFuzzer and the sanitizer runtimes), make
# check-valgrind, make lint; make coverage needs only gcc's gcov.
RELIABILITY_PKGS="clang libclang-rt-14-dev valgrind cppcheck"
EXTRA_PKGS="libcamera-dev gcc-arm-none-eabi libnewlib-arm-none-eabi libnewlib-dev qemu-system-arm gcc-riscv64-unknown-elf"

case "${1:-build}" in
build) want="$BUILD_PKGS" ;;
test) want="$BUILD_PKGS $TEST_PKGS" ;;
reliability) want="$BUILD_PKGS $TEST_PKGS $RELIABILITY_PKGS" ;;
all) want="$BUILD_PKGS $TEST_PKGS $RELIABILITY_PKGS $EXTRA_PKGS" ;;
*) echo "usage: $0 build|test|reliability|all" >&2; exit 2 ;;
esac

missing=""
for p in $want; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
        missing="$missing $p"
done
[ -z "$missing" ] && exit 0

if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null && [ -z "$RECTCAL_NO_INSTALL" ]; then
    echo "deps: installing$missing" >&2
    if [ -z "$RECTCAL_APT_UPDATED" ]; then
        apt-get update -q >&2 || exit 1
    fi
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $missing >&2 ||
        exit 1
    exit 0
fi
echo "deps: missing Debian packages:$missing" >&2
echo "deps: install them with: sudo apt-get install$missing" >&2
exit 1
