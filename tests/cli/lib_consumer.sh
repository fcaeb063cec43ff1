#!/bin/sh
# librectcal as a program outside the tree uses it: make install into a
# staging DESTDIR, then everything through the installed files and
# pkg-config (PKG_CONFIG_SYSROOT_DIR, PKG_CONFIG_LIBDIR into the stage):
#   - every installed header compiles on its own as C99 and C11 and as
#     C++98 and C++11, each with -Wall -Wextra -pedantic -Werror, and each
#     wraps its declarations in extern "C" for C++;
#   - a C99 and a C++11 program (workspace sized at compile time by
#     RECTCAL_*_SIZE_BOUND, the size queries, init, a solve and a
#     detection that fail with their named status) build with
#     pkg-config --cflags --libs rectcal, link shared and static, and run;
#     the C one also compiles with -Wconversion -Wsign-conversion -Wshadow
#     -Wcast-qual -Wstrict-prototypes -Wmissing-prototypes;
#   - the library defines no global symbol outside the rectcal_ prefix
#     (an archive linked into firmware must not clash with its names);
#   - librectcal.so exports exactly the functions and objects the
#     installed headers declare (tools/api_symbols.sh), each in a version
#     node of lib/librectcal.map, and that map's list is the same set: the
#     internals declared in lib/*.h are local to it.
# Installing and uninstalling every file is daemon_install.sh's.
set -eu
: "${BUILD:=build}"
T=$(mktemp -d "${TMPDIR:-/tmp}/rectcal-consumer.XXXXXX")
trap 'rm -rf "$T"' EXIT INT TERM
fail() { echo "FAIL: $*" >&2; [ ! -f "$T/log" ] || { echo "--- output:" >&2; cat "$T/log" >&2; }; exit 1; }
CC=${CC:-cc}
CXX=${CXX:-c++}
# the SANITIZE=1 build's library needs its runtime in the consumer too, and
# make coverage's (build/cov, gcc --coverage) its libgcov
san=""
case "$BUILD" in
*/san) san="-fsanitize=address,undefined" ;;
*/cov) san="--coverage" ;;
esac
mk() { env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make --no-print-directory "$@" BUILD="$BUILD"; }

S="$T/stage"
mk install DESTDIR="$S" PREFIX=/usr >"$T/log" 2>&1 || fail "make install DESTDIR=$S PREFIX=/usr failed"
export PKG_CONFIG_SYSROOT_DIR="$S" PKG_CONFIG_LIBDIR="$S/usr/lib/pkgconfig"
unset PKG_CONFIG_PATH
cflags=$(pkg-config --cflags rectcal) || fail "pkg-config --cflags rectcal failed in the stage"
libs=$(pkg-config --libs rectcal) || fail "pkg-config --libs rectcal failed in the stage"
[ "$(echo $cflags)" = "-I$S/usr/include" ] || fail "pkg-config --cflags rectcal: '$cflags'"
echo "pkg-config: $cflags $libs"

# ---- each header alone, C and C++ --------------------------------------------------
n=0
for h in "$S/usr/include/rectcal.h" "$S/usr/include/rectcal/"*.h; do
    rel=${h#"$S/usr/include/"}
    for lang in "$CC -x c -std=c99" "$CC -x c -std=c11" "$CXX -x c++ -std=c++98" "$CXX -x c++ -std=c++11"; do
        printf '#include <%s>\nint rectcal_consumer_dummy;\n' "$rel" |
            $lang $cflags -Wall -Wextra -pedantic -Werror -fsyntax-only - >"$T/log" 2>&1 ||
            fail "<$rel> does not compile alone with $lang -Wall -Wextra -pedantic -Werror"
        n=$((n + 1))
    done
    # C linkage for C++: the guard opens before the first declaration
    case "$rel" in
    rectcal.h) ;; # includes the others only
    *) grep -q '^extern "C" {' "$h" && grep -q '^#ifdef __cplusplus' "$h" ||
        fail "<$rel> has no extern \"C\" guard" ;;
    esac
done
rm -f "$T/log"
echo "headers: $n compilations clean"

# ---- a program, in C and in C++ ------------------------------------------------------
cat > "$T/use.c" <<'EOF'
#include <stdio.h>
#include <string.h>
#include <rectcal.h>

#define W 64
#define H 48
static unsigned char arena[RECTCAL_DETECTOR_SIZE_BOUND(W, H) + RECTCAL_CALIB_SIZE_BOUND(3)];
static unsigned char frame[W * H];
static rectcal_result_t res;

/* the bounds of run-time sizes too, clean under -Wconversion -Wsign-conversion */
size_t bound_for(int w, int h, int views);
size_t bound_for(int w, int h, int views)
{
    return RECTCAL_DETECTOR_SIZE_BOUND(w, h) + RECTCAL_CALIB_SIZE_BOUND(views);
}

int main(void)
{
    size_t dn = rectcal_detector_size(W, H), cn = rectcal_calib_size(3, 100);
    rectcal_detector_t *det;
    rectcal_calib_t *cal;
    rectcal_calib_params_t cp = rectcal_calib_params_default();
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    rectcal_detection_t d;
    rectcal_image_t img;
    rectcal_status_t st;

    if (dn == 0 || cn == 0 || dn + cn > sizeof(arena) || bound_for(W, H, 3) != sizeof(arena))
        return 10;
    det = rectcal_detector_init(arena, dn, W, H);
    cal = rectcal_calib_init(arena + dn, cn, 3, 100);
    if (!det || !cal)
        return 11;
    st = rectcal_calib_solve(cal, &res, NULL, 3, 640, 480, &cp); /* no views: named */
    if (st != RECTCAL_ERR_ARGUMENT || strcmp(rectcal_status_name(res.status), "bad_argument") != 0)
        return 12;
    img.width = W;
    img.height = H;
    img.stride = W;
    img.step = 1;
    img.data = frame;
    memset(frame, 128, sizeof(frame));
    if (rectcal_detect(det, &d, &img, &dp) != RECTCAL_ERR_NOT_FOUND)
        return 13;
    printf("%s: calib %lu bytes, detector %lu bytes, arena %lu bytes\n", RECTCAL_VERSION_STRING,
           (unsigned long)cn, (unsigned long)dn, (unsigned long)sizeof(arena));
    return 0;
}
EOF
cp "$T/use.c" "$T/use.cpp"
W="-Wall -Wextra -pedantic -Werror"
# firmware code is often built stricter: the headers and macros as used here too
$CC -std=c99 $W -Wconversion -Wsign-conversion -Wshadow -Wcast-qual -Wstrict-prototypes \
    -Wmissing-prototypes $san -c "$T/use.c" $cflags -o "$T/use_strict.o" >"$T/log" 2>&1 ||
    fail "C99 program with -Wconversion -Wsign-conversion -Wshadow -Wcast-qual -Wstrict-prototypes"
$CC -std=c99 $W $san "$T/use.c" $cflags $libs -o "$T/use_c" >"$T/log" 2>&1 ||
    fail "C99 program: $CC -std=c99 $W use.c \$(pkg-config --cflags --libs rectcal)"
$CXX -std=c++11 $W $san "$T/use.cpp" $cflags $libs -o "$T/use_cxx" >"$T/log" 2>&1 ||
    fail "C++11 program: $CXX -std=c++11 $W use.cpp \$(pkg-config --cflags --libs rectcal)"
# static: the archive, with pkg-config --static for its private libm
slibs=$(pkg-config --static --libs rectcal | sed 's/-lrectcal/-Wl,-Bstatic -lrectcal -Wl,-Bdynamic/')
$CC -std=c99 $W $san "$T/use.c" $cflags $slibs -o "$T/use_static" >"$T/log" 2>&1 ||
    fail "C99 program against librectcal.a: \$(pkg-config --static --libs rectcal)"
for p in use_c use_cxx use_static; do
    LD_LIBRARY_PATH="$S/usr/lib" "$T/$p" >"$T/log" 2>&1 || fail "$p exited $?"
    echo "$p: $(cat "$T/log")"
done
# the shared ones use the stage's library, the static one none
LD_LIBRARY_PATH="$S/usr/lib" ldd "$T/use_c" | grep -q "$S/usr/lib/librectcal.so.1" ||
    fail "use_c is not linked against the staged librectcal.so.1"
ldd "$T/use_static" | grep -q librectcal && fail "use_static needs a shared librectcal"
rm -f "$T/log"

# ---- one namespace -------------------------------------------------------------------------
# (the version nodes of lib/librectcal.map are absolute symbols of the .so)
# The map read as ld reads it: comments out, then "NODE { global: names; local: *; };",
# a later node naming its parent after the brace; prints "node NAME" and "global NAME".
MAP=lib/librectcal.map
awk '{ text = text " " $0 }
     END {
         while ((i = index(text, "/*")) > 0) {
             rest = substr(text, i + 2); j = index(rest, "*/")
             text = substr(text, 1, i - 1) " " (j ? substr(rest, j + 2) : "")
         }
         gsub(/[{};]/, " & ", text); gsub(/:/, ": ", text)
         n = split(text, w, /[ \t]+/); g = 0
         for (i = 1; i <= n; i++) {
             if (w[i] == "") continue
             if (w[i] == "{") { print "node", prev; g = 0 }
             else if (w[i] == "}") g = 0
             else if (w[i] == "global:") g = 1
             else if (w[i] == "local:") g = 0
             else if (g && w[i] != ";") print "global", w[i]
             prev = w[i]
         }
     }' "$MAP" > "$T/map-parsed"
nodes=$(awk '$1 == "node" { print $2 }' "$T/map-parsed")
[ -n "$nodes" ] || fail "$MAP has no version node"
nm -D --defined-only "$S/usr/lib/librectcal.so" | awk 'NF == 3 { print $3 }' |
    grep -vxF "$nodes" > "$T/so-defined" || true
bad=$( { nm -g --defined-only "$S/usr/lib/librectcal.a" | awk 'NF == 3 { print $3 }'
         sed 's/@.*//' "$T/so-defined"; } | grep -v '^rectcal_' | sort -u)
# (make coverage's library carries libgcov's own: not ours)
[ "$san" != --coverage ] || bad=$(echo "$bad" | grep -v -e '^__gcov_' -e '^mangle_path$' || true)
[ -z "$bad" ] || fail "librectcal defines global symbols outside rectcal_: $(echo $bad)"

# ---- the shared library exports the public API, nothing else ----------------------------
# What the headers declare, what the .so exports, what the map lists: one set.
CC="$CC" sh tools/api_symbols.sh "$S/usr/include" > "$T/api" 2>"$T/log" ||
    fail "tools/api_symbols.sh $S/usr/include failed"
rm -f "$T/log"
[ -s "$T/api" ] || fail "tools/api_symbols.sh found no declaration in the installed headers"
sed 's/@.*//' "$T/so-defined" | sort -u > "$T/exported"
awk '$1 == "global" { print $2 }' "$T/map-parsed" | sort -u > "$T/map"
only() { comm -23 "$1" "$2" | tr '\n' ' '; }
x=$(only "$T/exported" "$T/api")
[ -z "$x" ] || fail "librectcal.so exports what no public header declares (internal: make it static, or keep it out of $MAP): $x"
x=$(only "$T/api" "$T/exported")
[ -z "$x" ] || fail "librectcal.so does not export what the public headers declare (add it to $MAP, or define it): $x"
x=$(only "$T/map" "$T/api")
[ -z "$x" ] || fail "$MAP lists what no public header declares: $x"
x=$(only "$T/api" "$T/map")
[ -z "$x" ] || fail "$MAP does not list what the public headers declare: $x"
x=$(grep -v '@@' "$T/so-defined" | tr '\n' ' ')
[ -z "$x" ] || fail "librectcal.so exports symbols without a version ($MAP not applied?): $x"
echo "exports: $(wc -l < "$T/exported") symbols, the public headers' $(wc -l < "$T/api") declarations, versioned $(echo $nodes)"
echo "lib_consumer: passed"
