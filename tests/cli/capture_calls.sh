#!/bin/sh
# The capture code stays within the calls the fake camera interposes
# (issue 5; build/fakecam.so, tests/fakecam/fakecam.c): every C library
# function that the V4L2 backend (daemon/v4l2.c), the frame conversion
# (daemon/convert.c) and the event loop that waits on the device
# (daemon/loop.c) import is either one of those calls
#   open, open64, openat, openat64, __open_2 (and the other fortified
#   forms), close, ioctl, mmap, mmap64, munmap, poll, ppoll, select, read,
#   fstat, realpath, readlink
# or a function that touches no descriptor and no path (memory, strings,
# formatting, clocks, sorting). A new import fails here until it is either
# added to the fake (and this list) or shown to be harmless: a capture
# path the fake cannot see (epoll, dup, fcntl, stat of the node, ...)
# would make the end-to-end tests pass against a device the real code
# treats differently.
set -eu
: "${BUILD:=build}"
command -v nm >/dev/null || { echo "needs nm (binutils)"; exit 77; }
OBJ="$BUILD/obj/daemon"
for o in v4l2 convert loop; do
    [ -f "$OBJ/$o.o" ] || { echo "FAIL: no $OBJ/$o.o: run make" >&2; exit 1; }
done

# The fake's calls (fakecam.c's interposers, glibc's 64-bit and fortified names).
FAKE='open open64 openat openat64 __open_2 __open64_2 __openat_2 __openat64_2 close ioctl
mmap mmap64 munmap poll ppoll select read __read_chk fstat fstat64 realpath __realpath_chk readlink'
# Calls that touch no descriptor and no path.
PURE='__errno_location calloc malloc realloc free memcpy memmove memset memcmp strlen strnlen
strcmp strncmp strchr strrchr strdup strerror snprintf vsnprintf __snprintf_chk __vsnprintf_chk
__memcpy_chk __memset_chk __memmove_chk __stack_chk_fail sysconf clock_gettime qsort ceil floor
fmin fmax fabs sqrt'

# The symbols rectcal's own archives define: calls between its files.
for a in "$BUILD"/librectcald.a "$BUILD"/librectcal-common.a "$BUILD"/librectcal.a; do
    [ -f "$a" ] && nm -g --defined-only "$a" 2>/dev/null | awk 'NF == 3 { print $3 }'
done | sort -u > "${TMPDIR:-/tmp}/capture_calls.$$"
trap 'rm -f "${TMPDIR:-/tmp}/capture_calls.$$"' EXIT

# outside LIST_OF_IMPORTS: the imports that are neither the fake's nor pure
outside() {
    echo "$1" | tr ' ' '\n' | grep -v '^$' |
        grep -vxF -f "${TMPDIR:-/tmp}/capture_calls.$$" |
        grep -v -E '^__(gcov|asan|ubsan|lsan|sanitizer|tsan)_' |
        grep -vx -F "$(printf '%s\n' $FAKE $PURE)" || true
}

# build/fakecam.so defines every one of the fake's calls (the list).
if [ -f "$BUILD/fakecam.so" ]; then
    defined=$(nm -D --defined-only "$BUILD/fakecam.so" | awk '{ print $NF }')
    for f in $FAKE; do
        echo "$defined" | grep -qx "$f" ||
            { echo "FAIL: $BUILD/fakecam.so does not interpose $f" >&2; exit 1; }
    done
    echo "fakecam.so interposes: $(echo $FAKE)"
else
    echo "FAIL: no $BUILD/fakecam.so: run make tests" >&2
    exit 1
fi

# The check can fail: an epoll and a dup are outside.
bad=$(outside "poll epoll_wait ioctl dup")
[ "$(echo $bad)" = "epoll_wait dup" ] || { echo "FAIL: self-check: got '$(echo $bad)'" >&2; exit 1; }

fails=0
for o in v4l2 convert loop; do
    imports=$(nm -u "$OBJ/$o.o" | awk '{ print $NF }' | sed 's/@.*//' | sort -u | tr '\n' ' ')
    bad=$(outside "$imports")
    if [ -n "$bad" ]; then
        echo "FAIL: daemon/$o.c imports $(echo $bad): not interposed by build/fakecam.so" \
            "(tests/fakecam/fakecam.c); interpose it there or avoid it" >&2
        fails=$((fails + 1))
    else
        fakes=$(echo "$imports" | tr ' ' '\n' | grep -x -F "$(printf '%s\n' $FAKE)" | tr '\n' ' ' || true)
        echo "daemon/$o.c: device calls: ${fakes:-none}"
    fi
done
[ $fails -eq 0 ] || exit 1
echo "capture_calls: passed"
