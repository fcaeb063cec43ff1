#!/bin/sh
# coverage.sh BUILD_DIR: the coverage report of `make coverage`, from the
# gcov data a --coverage build (BUILD_DIR, e.g. build/cov) left after the
# suite ran. Three parts:
#   1. line coverage of every file of lib/, tools/common/, tools/ and
#      daemon/ (gcov's own count of executable lines);
#   2. every status code of RECTCAL_STATUS_LIST (include/rectcal/core.h)
#      with the lines of lib/ that return it (every mention of the name
#      that is not a comparison, a case label or a comment: a return, an
#      assignment, an argument of a fail helper) and whether the suite ran
#      each; a code none of whose lines ran is "NOT REACHED";
#   3. the error paths of the daemon (daemon/*.c) that no test ran: every
#      line that returns a negative code (return -E..., return -1, return
#      -errno or a negated variable), returns NULL, jumps to a cleanup
#      label (goto), sets an error code (x = -E...), writes an error
#      message (errf, snprintf into err) or logs at error or warning level.
# A line gcov finds not executable (a continuation of a statement) takes
# the count of the statement's first line above it.
# Builds of a source under $B/nolibcamera/obj too (the daemon without
# libcamera, beside the one with it) are merged into its counts.
# Exits 1 when a status code is not reached, when a daemon error path is
# not run (or gcov is missing), else 0.
set -u
B=${1:-build/cov}
root=$(pwd)
command -v gcov >/dev/null || { echo "coverage: gcov is missing (it comes with gcc)" >&2; exit 1; }
[ -d "$B/obj" ] || { echo "coverage: no $B/obj: run make coverage" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# counts: gcov -t's text on stdin -> "line count" per source line; "-" for
# not executable, 0 for never run
counts() {
    awk -F: '{
        c = $1; gsub(/ /, "", c); l = $2; gsub(/ /, "", l)
        if (l == 0) next
        if (c == "#####" || c == "=====") c = 0
        sub(/\*$/, "", c)
        print l, c
    }'
}

# ---- gcov, one source at a time -> $tmp/cov/<path with / as #>.counts ------
# (gcov -t writes to stdout: the source's own section is kept, the
# sections of headers with inline code are dropped). A source built
# twice has its builds merged: daemon/libcamera.c with libcamera under
# $B/obj and without it under $B/nolibcamera/obj (the Makefile's
# NOLC_DIR); a line's count is the sum over the builds that compiled it,
# "-" where none did.
OBJ_DIRS="$B/obj $B/nolibcamera/obj"
mkdir -p "$tmp/cov"
for src in lib/*.c tools/common/*.c tools/*.c daemon/*.c; do
    [ -f "$src" ] || continue
    key=$(echo "$src" | tr / '#')
    built=0
    : > "$tmp/cov/$key.all"
    for dir in $OBJ_DIRS; do
        obj="$dir/${src%.c}"
        if [ -f "$obj.gcda" ]; then
            gcov -t -o "$(dirname "$obj")" "$src" 2>/dev/null |
                awk -v want="$src" '/^ *-: *0:Source:/ { s = $0; sub(/^ *-: *0:Source:/, "", s); keep = (s == want) }
                    keep' | counts >> "$tmp/cov/$key.all"
        elif [ -f "$obj.gcno" ]; then
            built=1
        fi
    done
    if [ -s "$tmp/cov/$key.all" ]; then
        awk '{ if (!($1 in c)) c[$1] = "-"
               if ($2 != "-") c[$1] = (c[$1] == "-" ? 0 : c[$1]) + $2 }
             END { for (l in c) print l, c[l] }' "$tmp/cov/$key.all" | sort -n > "$tmp/cov/$key.counts"
    elif [ $built = 1 ]; then
        echo "none" > "$tmp/cov/$key.never" # compiled, never run
    fi
done

echo "== line coverage (gcov; $B)"
total_l=0 total_x=0
for src in lib/*.c tools/common/*.c tools/*.c daemon/*.c; do
    [ -f "$src" ] || continue
    key=$(echo "$src" | tr / '#')
    if [ -f "$tmp/cov/$key.counts" ]; then
        set -- $(awk '$2 != "-" { n++; if ($2 > 0) x++ }
            END { print n + 0, x + 0 }' "$tmp/cov/$key.counts") 0 0
        total_l=$((total_l + $1)); total_x=$((total_x + $2))
        awk -v f="$src" -v n="$1" -v x="$2" \
            'BEGIN { printf "  %-32s %5.1f%% of %d lines\n", f, n ? 100 * x / n : 0, n }'
    elif [ -f "$tmp/cov/$key.never" ]; then
        printf '  %-32s   0.0%% (never run)\n' "$src"
    else
        printf '  %-32s   (not built with coverage)\n' "$src"
    fi
done
awk -v n="$total_l" -v x="$total_x" \
    'BEGIN { printf "  %-32s %5.1f%% of %d lines\n", "total", n ? 100 * x / n : 0, n }'

# executed FILE LINE -> count of the line, or of the statement above it
executed() {
    key=$(echo "$1" | tr / '#')
    [ -f "$tmp/cov/$key.counts" ] || { echo 0; return; }
    awk -v want="$2" '
        { c[$1] = $2 }
        END { for (l = want; l > 0 && l > want - 8; l--) if (l in c && c[l] != "-") { print c[l]; exit }
              print 0 }' "$tmp/cov/$key.counts"
}

# ---- status codes ---------------------------------------------------------
echo
echo "== status codes of RECTCAL_STATUS_LIST returned in lib/"
sed -n 's/^[[:space:]]*X(\(RECTCAL_[A-Z_]*\), "\([a-z_]*\)".*/\1 \2/p' include/rectcal/core.h \
    > "$tmp/codes"
missing=0 reached=0
while read -r code name; do
    [ "$code" = RECTCAL_OK ] && { reached=$((reached + 1)); printf '  %-22s reached (success)\n' "$name"; continue; }
    # sites: file:line of every mention that is not a comparison, case or comment
    grep -n -w "$code" lib/*.c 2>/dev/null | grep -v '^lib/status\.c:' |
        awk -F: -v code="$code" '{
            file = $1; line = $2; text = $0
            sub(/^[^:]*:[^:]*:/, "", text)
            t = text; sub(/\/\*.*$/, "", t); sub(/^[[:space:]]*\*.*/, "", t)
            # drop the comparisons and case labels, keep the other uses
            n = split(t, parts, code); use = 0
            for (i = 1; i < n; i++) {
                before = parts[i]; sub(/[[:space:]]+$/, "", before)
                if (before ~ /(==|!=)$/ || before ~ /case$/) continue
                after = parts[i + 1]
                if (after ~ /^[[:space:]]*(==|!=)/) continue
                use = 1
            }
            if (use) print file, line
        }' > "$tmp/sites"
    if [ ! -s "$tmp/sites" ]; then
        printf '  %-22s NOT REACHED: no line of lib/ returns it yet\n' "$name"
        missing=$((missing + 1))
        continue
    fi
    ran="" notrun=""
    while read -r f l; do
        c=$(executed "$f" "$l")
        if [ "$c" != 0 ]; then ran="$ran $f:$l($c)"; else notrun="$notrun $f:$l"; fi
    done < "$tmp/sites"
    if [ -n "$ran" ]; then
        reached=$((reached + 1))
        printf '  %-22s reached at%s\n' "$name" "$ran"
        [ -z "$notrun" ] || printf '  %-22s   not run:%s\n' "" "$notrun"
    else
        missing=$((missing + 1))
        printf '  %-22s NOT REACHED: no test runs%s\n' "$name" "$notrun"
    fi
done < "$tmp/codes"
echo "  $reached of $(wc -l < "$tmp/codes") status codes reached by a test, $missing not"

# ---- daemon error paths ---------------------------------------------------
echo
echo "== error paths of daemon/ that no test runs"
paths=0 unrun=0
for src in daemon/*.c; do
    [ -f "$src" ] || continue
    grep -n -E 'return -[A-Za-z1(]|return NULL;|goto [a-z_]+;|= -E[A-Z]+;|errf\(|snprintf\(err|DLOG_(ERROR|WARNING)' \
        "$src" | grep -v -E '^[0-9]+:[[:space:]]*(/?\*|//)' > "$tmp/paths" || true
    while IFS=: read -r l text; do
        paths=$((paths + 1))
        c=$(executed "$src" "$l")
        if [ "$c" = 0 ]; then
            unrun=$((unrun + 1))
            printf '  %s:%s: %s\n' "$src" "$l" "$(echo "$text" | sed 's/^[[:space:]]*//' | cut -c1-90)"
        fi
    done < "$tmp/paths"
done
echo "  $((paths - unrun)) of $paths error paths of daemon/ run by a test, $unrun not"
bad=0
[ $missing -eq 0 ] || { echo "coverage: $missing status code(s) not reached by any test"; bad=1; }
[ $unrun -eq 0 ] || { echo "coverage: $unrun error path(s) of daemon/ not run by any test (listed above)"; bad=1; }
exit $bad
