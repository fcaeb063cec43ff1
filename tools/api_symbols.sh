#!/bin/sh
# api_symbols.sh: the names of the functions and objects the public headers
# declare, one per line, sorted: the set librectcal.so must export
# (tests/cli/lib_consumer.sh compares it with the library and with
# lib/librectcal.map; README "Firmware engineers: linking librectcal").
#
#   sh tools/api_symbols.sh [INCLUDE_DIR]     (default include; uses $CC, default cc)
#
# Derived from the headers as the compiler sees them, not from their text:
# every INCLUDE_DIR/rectcal/*.h is preprocessed as C99 (comments and
# macros gone), then each declaration at file scope (outside any braces) is
# read: a function's name is the identifier before its parameter list, an
# object's (extern ...;) the last identifier of its declarator. Typedefs,
# static declarations and struct, union and enum bodies declare nothing
# the library defines, so they are skipped.
set -eu
dir=${1:-include}
CC=${CC:-cc}
ls "$dir"/rectcal/*.h >/dev/null 2>&1 || { echo "api_symbols: no $dir/rectcal/*.h" >&2; exit 2; }
for h in "$dir"/rectcal/*.h; do printf '#include <rectcal/%s>\n' "${h##*/}"; done |
    $CC -std=c99 -E -P -I"$dir" -x c - |
    awk '
        function decl(s,   name, rest) {
            gsub(/[ \t\n]+/, " ", s)
            sub(/^ /, "", s)
            if (s == "" || s ~ /^typedef / || s ~ /(^| )static /) return
            if (index(s, "(")) {
                rest = substr(s, index(s, "(") + 1)
                if (rest ~ /^ *\*/) {          # returns a function pointer: (*name(...))(...)
                    sub(/^ *\* */, "", rest)
                    match(rest, /^[A-Za-z_][A-Za-z0-9_]*/)
                    name = substr(rest, 1, RLENGTH)
                } else {
                    s = substr(s, 1, index(s, "(") - 1)
                    sub(/ +$/, "", s)
                    match(s, /[A-Za-z_][A-Za-z0-9_]*$/)
                    name = substr(s, RSTART, RLENGTH)
                }
            } else if (s ~ /^extern /) {
                sub(/ *=.*$/, "", s)            # an initialiser
                sub(/( *\[[^]]*\])+ *$/, "", s) # array dimensions
                match(s, /[A-Za-z_][A-Za-z0-9_]*$/)
                name = substr(s, RSTART, RLENGTH)
            } else return                     # a struct, union or enum tag alone
            if (name != "") print name
        }
        { text = text $0 "\n" }
        END {
            depth = 0; stmt = ""; body = 0
            n = length(text)
            for (i = 1; i <= n; i++) {
                c = substr(text, i, 1)
                if (c == "{") {
                    # a function defined in a header: its declarator is before the brace
                    if (depth == 0 && stmt ~ /\)[ \t\n]*$/) { decl(stmt); stmt = ""; body = 1 }
                    depth++
                } else if (c == "}") {
                    depth--
                    if (depth == 0 && body) { body = 0; stmt = "" }
                } else if (depth == 0) {
                    if (c == ";") { decl(stmt); stmt = "" } else stmt = stmt c
                }
            }
        }' | sort -u
