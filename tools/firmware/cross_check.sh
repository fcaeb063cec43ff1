#!/bin/sh
# cross_check.sh: proves the firmware builds (make cross-check runs it after
# make cross; see README "Linking into firmware").
#
#  1. imports: no library object (any target, and the host's) imports an
#     allocator, stdio, exit/abort or assert symbol; the full import list of
#     each target is printed.
#  2. globals: no library object has .data or .bss (no mutable state).
#  3. size: text/data/bss per object (SIZE(1), Berkeley format) against
#     tools/firmware/size-budget.txt; an object more than 10% over its
#     budget fails. New objects are listed (no budget yet), not failed.
#  4. stack: the worst-case stack of every public function from the call
#     graphs (-fstack-usage, -fcallgraph-info; stack_report.awk).
#  5. the firmware test (tests/firmware/fw_test.c) under qemu on each
#     Cortex-M board: its own checks pass there, and every value it reports
#     agrees with the host's run of the same program within the tolerance
#     the test states.
# Everything goes to stdout and to $BUILD/firmware/report.txt; the markdown
# tables for the README go to $BUILD/firmware/tables.md.
#
#   cross_check.sh                 all of the above; exit 1 on any failure
#   cross_check.sh --write-budget  rewrite size-budget.txt from this build
#
# Environment (set by the Makefile): BUILD, CROSS_PREFIX_ARM,
# CROSS_PREFIX_RV64, QEMU_ARM, CROSS_TARGETS; QEMU_TIMEOUT (s, default 900);
# CROSS_CHECK_STEPS (default "imports globals size stack qemu") and
# CROSS_BUDGET (default tools/firmware/size-budget.txt), which
# tests/cli/firmware_faults.sh uses to show that each check can fail.
: "${BUILD:=build}" "${CROSS_PREFIX_ARM:=arm-none-eabi-}" "${CROSS_PREFIX_RV64:=riscv64-unknown-elf-}"
: "${QEMU_ARM:=qemu-system-arm}" "${CROSS_TARGETS:=cortex-m7 cortex-m4}" "${QEMU_TIMEOUT:=900}"
BUDGET=${CROSS_BUDGET:-tools/firmware/size-budget.txt}
STEPS=" ${CROSS_CHECK_STEPS:-imports globals size stack qemu} "
step() { case "$STEPS" in *" $1 "*) return 0 ;; esac; return 1; }
GROWTH_PERCENT=10
# The time estimate in the tables: an assumed cycles per instruction of a
# Cortex-M7 on this code, and its clock (README "Linking into firmware").
FW_CPI=${FW_CPI:-1.0}
FW_MHZ=${FW_MHZ:-400}
FW="$BUILD/firmware"
mkdir -p "$FW"
REPORT="$FW/report.txt"
TABLES="$FW/tables.md"
fails=0

say() { echo "$*" | tee -a "$REPORT"; }
fail() { say "FAIL: $*"; fails=$((fails + 1)); }

prefix_of() {
    case "$1" in
    riscv64) echo "$CROSS_PREFIX_RV64" ;;
    host) echo "" ;;
    *) echo "$CROSS_PREFIX_ARM" ;;
    esac
}
objdir_of() {
    case "$1" in
    host) echo "$BUILD/obj/lib" ;;
    *) echo "$BUILD/$1/obj/lib" ;;
    esac
}

# The objects of a target's librectcal.a (not whatever else lies in the
# directory: a stale object of a removed source is no part of the library).
objects_of() {
    case "$1" in
    host) a="$BUILD/librectcal.a" ;;
    *) a="$BUILD/$1/librectcal.a" ;;
    esac
    [ -f "$a" ] || return 0
    d=$(objdir_of "$1")
    "$(prefix_of "$1")ar" t "$a" | sed "s|^|$d/|"
}

# Berkeley size lines "object text data bss" for a target.
sizes() {
    p=$(prefix_of "$1")
    for o in $(objects_of "$1"); do
        "${p}size" -B "$o" | awk -v o="$(basename "$o")" 'NR == 2 { print o, $1, $2, $3 }'
    done
}

if [ "$1" = "--write-budget" ]; then
    {
        echo "# Size budget of librectcal, per object: text data bss in bytes, as"
        echo "# arm-none-eabi-size reports them (-O2 -g, see the Makefile's cross flags)."
        echo "# make cross-check fails when an object's text + data + bss grows more"
        echo "# than $GROWTH_PERCENT% over its line. After an intended growth:"
        echo "#   make size-budget && git add $BUDGET"
        echo "# and say why in the commit message."
        echo "# target object text data bss"
        for t in $CROSS_TARGETS; do
            sizes "$t" | sed "s/^/$t /"
        done
    } > "$BUDGET"
    echo "cross_check: wrote $BUDGET"
    exit 0
fi

: > "$REPORT"
: > "$TABLES"
say "== rectcal cross-check: targets $CROSS_TARGETS"

# ---- 1. imports ------------------------------------------------------------------
FORBIDDEN='^(malloc|free|calloc|realloc|reallocarray|memalign|posix_memalign|aligned_alloc|valloc|_malloc_r|_free_r|_calloc_r|_realloc_r|sbrk|_sbrk|_sbrk_r|printf|fprintf|sprintf|snprintf|vprintf|vfprintf|vsprintf|vsnprintf|iprintf|puts|fputs|putchar|fputc|putc|fwrite|fread|fopen|fclose|fflush|fseek|ftell|getc|fgetc|fgets|getchar|scanf|fscanf|sscanf|perror|stdin|stdout|stderr|_impure_ptr|_global_impure_ptr|__sF|exit|_exit|_Exit|abort|atexit|__assert_func|__assert|__assert_fail|__errno|__errno_location|__stack_chk_fail|__[a-z]*printf_chk|__fprintf_chk|__printf_chk|__sprintf_chk|__snprintf_chk|__vfprintf_chk|__memcpy_chk|__memset_chk|rand|srand|time|clock|getenv|system|signal|raise)$'
# What the library may import on a target: the string functions and libm
# functions README "Linking into firmware" lists (all in newlib and
# picolibc), and libgcc's arithmetic helpers (soft double on the M4F).
ALLOWED='^(memcpy|memmove|memset|acos|atan2|ceil|cos|exp|floor|fmod|hypot|log1p|sin|sqrt|__aeabi_[a-z0-9]+|__[a-z]+[sdt][fi][0-9]?)$'
check_imports() {
    say ""
    say "== 1. imported symbols of the library objects (none may be an allocator, stdio, exit/abort or assert; on a target, only the string, libm and libgcc functions of ALLOWED)"
    for t in $CROSS_TARGETS host; do
        objs=$(objects_of "$t")
        [ -n "$objs" ] || { [ "$t" = host ] && continue; fail "$t: no librectcal.a (run make cross)"; continue; }
        p=$(prefix_of "$t")
        # Imports of the library as a whole: undefined in one object and
        # defined in none (calls between lib/ files are not imports).
        "${p}nm" -g --defined-only $objs | awk 'NF == 3 { print $3 }' | sort -u > "$FW/defined-$t.txt"
        all=$(for o in $objs; do "${p}nm" -u "$o" | awk '{ print $NF }'; done | sort -u |
            grep -vxF -f "$FW/defined-$t.txt")
        say "$t: $(echo $all)"
        for o in $objs; do
            bad=$("${p}nm" -u "$o" | awk '{ print $NF }' | grep -E "$FORBIDDEN")
            [ -z "$bad" ] || fail "$t: $(basename "$o") imports $(echo $bad): lib/ must not allocate, print, exit or assert"
        done
        # On the targets, nothing but what README promises a firmware
        # needs (the host's libm may differ: glibc's sincos)
        [ "$t" = host ] && continue
        other=$(echo "$all" | grep -vE "$ALLOWED" || true)
        [ -z "$other" ] || fail "$t: librectcal imports $(echo $other), not in the list README \"Linking into firmware\" promises (ALLOWED in tools/firmware/cross_check.sh): a libm function must be one newlib and picolibc have; then add it to both"
    done
}

# ---- 2. mutable globals ------------------------------------------------------------
check_globals() {
    say ""
    say "== 2. mutable state: every library object has data = bss = 0"
    for t in $CROSS_TARGETS; do
        awk -v t="$t" '$3 != 0 || $4 != 0 { print t ": " $1 " has data " $3 ", bss " $4 " bytes" }' \
            "$FW/sizes-$t.txt" > "$FW/globals-$t.txt"
        if [ -s "$FW/globals-$t.txt" ]; then
            while read -r line; do fail "$line: lib/ may have const tables only (make them const)"; done < "$FW/globals-$t.txt"
        else
            say "$t: ok ($(wc -l < "$FW/sizes-$t.txt") objects)"
        fi
    done
}

# ---- 3. size table and budget -------------------------------------------------------
check_size() {
    say ""
    say "== 3. size per object (bytes; text includes read-only data), budget $BUDGET, +$GROWTH_PERCENT% allowed"
    for t in $CROSS_TARGETS; do
        say "-- $t"
        awk -v t="$t" -v g="$GROWTH_PERCENT" -v budget="$BUDGET" '
            BEGIN {
                while ((getline line < budget) > 0) {
                    if (line ~ /^#/ || line == "") continue
                    split(line, f, " ")
                    if (f[1] == t) b[f[2]] = f[3] + f[4] + f[5]
                }
            }
            {
                tot = $2 + $3 + $4; sum_t += $2; sum_d += $3; sum_b += $4
                if ($1 in b) {
                    lim = b[$1] * (100 + g) / 100
                    pct = (b[$1] > 0) ? sprintf("%+.1f%%", 100 * (tot - b[$1]) / b[$1]) : "new"
                    st = (tot > lim) ? "OVER" : "ok"
                } else { pct = "no budget"; st = "new" }
                printf "%-20s text %7d data %5d bss %5d  budget %7s  %s %s\n", $1, $2, $3, $4, \
                    ($1 in b) ? b[$1] : "-", pct, st
            }
            END { printf "%-20s text %7d data %5d bss %5d\n", "total", sum_t, sum_d, sum_b }
        ' "$FW/sizes-$t.txt" > "$FW/size-table-$t.txt"
        tee -a "$REPORT" < "$FW/size-table-$t.txt"
        if grep -q ' OVER$' "$FW/size-table-$t.txt"; then
            fail "$t: $(grep ' OVER$' "$FW/size-table-$t.txt" | awk '{ printf "%s ", $1 }')grew more than $GROWTH_PERCENT% over $BUDGET; if intended: make size-budget, commit $BUDGET, say why"
        fi
    done
}

# ---- 4. stack ------------------------------------------------------------------------
# the public functions: what include/rectcal/*.h declares (tools/api_symbols.sh)
PUBLIC=$(sh tools/api_symbols.sh | tr '\n' ' ')
check_stack() {
    say ""
    say "== 4. worst-case stack of each public function (bytes, static call graph; flags: what the sum leaves out)"
    for t in $CROSS_TARGETS; do
        say "-- $t"
        awk -v public="$PUBLIC" -f tools/firmware/stack_report.awk \
            $(objects_of "$t" | sed 's/\.o$/.ci/') > "$FW/stack-$t.txt"
        awk '{ printf "%-34s %6d  %-24s %s\n", $1, $2, $3, $4 }' "$FW/stack-$t.txt" | tee -a "$REPORT"
    done
}

# ---- 5. the firmware test under qemu ---------------------------------------------------
board_of() {
    case "$1" in
    cortex-m7) echo mps2-an500 ;;
    cortex-m4) echo mps2-an386 ;;
    esac
}
check_qemu() {
    say ""
    say "== 5. firmware test on qemu ($($QEMU_ARM --version | head -n 1)), -icount shift=0, compared with the host"
    ran=""
    for t in $CROSS_TARGETS; do
        b=$(board_of "$t")
        [ -n "$b" ] || continue
        elf="$BUILD/$t/fw_test.elf"
        out="$BUILD/$t/fw_test.out"
        [ -f "$elf" ] || { fail "$t: $elf missing (make cross)"; continue; }
        rm -f "$out"
        start=$(date +%s)
        timeout "$QEMU_TIMEOUT" "$QEMU_ARM" -M "$b" -display none -serial null -monitor none \
            -chardev file,id=semi,path="$out" -semihosting-config enable=on,target=native,chardev=semi \
            -icount shift=0 -kernel "$elf" < /dev/null
        rc=$?
        secs=$(( $(date +%s) - start ))
        nchk=$(grep -c '^check ' "$out" 2>/dev/null)
        nbad=$(grep -c '^check .* FAIL' "$out" 2>/dev/null)
        if [ $rc -ne 0 ] || ! tail -n 1 "$out" 2>/dev/null | grep -qx 'done 0'; then
            fail "$t on $b: exit $rc after ${secs}s, $nbad of $nchk checks failed; last lines of $out:"
            tail -n 15 "$out" 2>/dev/null | sed 's/^/      /' | tee -a "$REPORT"
            continue
        fi
        cmp="$BUILD/$t/fw_compare.txt"
        FW_COMPARE="$out" "$FW/fw_test_host" > "$cmp"
        crc=$?
        ncmp=$(grep -c '^compare ' "$cmp")
        nsame=$(grep -c '^compare .* ok.* diff=0\.000000000e0\|^compare [^ ]* ok$' "$cmp")
        if [ $crc -ne 0 ]; then
            fail "$t: host comparison failed ($cmp):"
            grep '^compare .*FAIL\|^check .*FAIL' "$cmp" | head -n 20 | sed 's/^/      /' | tee -a "$REPORT"
        fi
        say "$t on $b: ${secs}s, $nchk checks passed on target; $ncmp values compared with the host, $nsame bit-identical, $(grep -c '^compare .* FAIL' "$cmp") outside tolerance"
        grep '^skip ' "$out" | sed "s/^/$t: /" | tee -a "$REPORT"
        ran="$ran $t"
        # The example firmware, once it links: three synthetic frames in,
        # a calibration out ("ok" on the console, exit 0).
        ex="$BUILD/$t/example.elf"
        if [ -f "$ex" ]; then
            exout="$BUILD/$t/example.out"
            rm -f "$exout"
            timeout "$QEMU_TIMEOUT" "$QEMU_ARM" -M "$b" -display none -serial null -monitor none \
                -chardev file,id=semi,path="$exout" \
                -semihosting-config enable=on,target=native,chardev=semi -kernel "$ex" < /dev/null
            rc=$?
            if [ $rc -eq 0 ] && grep -qx ok "$exout"; then
                say "$t: example firmware calibrated from three frames (exit 0, \"ok\")"
            else
                fail "$t: example firmware exit $rc, console: $(cat "$exout" 2>/dev/null)"
            fi
        else
            say "$t: example firmware not linked yet (the detector or the solver is missing)"
        fi
    done
}

# ---- tables for the README ----------------------------------------------------------------
write_tables() {
    {
        echo "Size per object (bytes: text includes read-only data; data = bss = 0 is checked):"
        echo ""
        printf "| object |"
        for t in $CROSS_TARGETS; do printf " %s text |" "$t"; done
        echo ""
        printf "|---|"
        for t in $CROSS_TARGETS; do printf -- "---:|"; done
        echo ""
        for o in $(awk '{ print $1 }' "$FW/sizes-$(echo $CROSS_TARGETS | cut -d' ' -f1).txt"); do
            printf "| %s |" "$o"
            for t in $CROSS_TARGETS; do
                printf " %s |" "$(awk -v o="$o" '$1 == o { print $2 }' "$FW/sizes-$t.txt")"
            done
            echo ""
        done
        printf "| **total** |"
        for t in $CROSS_TARGETS; do
            printf " %s |" "$(awk '{ s += $2 } END { print s }' "$FW/sizes-$t.txt")"
        done
        echo ""
        echo ""
        echo "Worst-case stack of the public functions (bytes, static call graph; flags: what the sum leaves out):"
        echo ""
        printf "| function |"
        for t in $CROSS_TARGETS; do printf " %s |" "$t"; done
        echo " leaves out (M4) |"
        printf "|---|"
        for t in $CROSS_TARGETS; do printf -- "---:|"; done
        echo "---|"
        for f in $(awk '{ print $1 }' "$FW/stack-cortex-m7.txt"); do
            printf "| %s |" "$f"
            for t in $CROSS_TARGETS; do
                printf " %s |" "$(awk -v f="$f" '$1 == f { print $2 }' "$FW/stack-$t.txt")"
            done
            echo " $(awk -v f="$f" '$1 == f { print $3 }' "$FW/stack-cortex-m4.txt") |"
        done
        echo ""
        echo "Measured on qemu (instructions with -icount shift=0; stack high-water mark by painting, including callbacks and libm);"
        echo "the time is M7 instructions x $FW_CPI cycles per instruction at $FW_MHZ MHz (an assumption, see the README):"
        echo ""
        echo "| run | M7 instructions | est. ms, $FW_MHZ MHz M7 | M4 instructions | M7 stack | M4 stack |"
        echo "|---|---:|---:|---:|---:|---:|"
        for r in $(awk '$1 == "instructions" { print $2 }' "$BUILD/cortex-m7/fw_test.out" 2>/dev/null); do
            i7=$(awk -v r="$r" '$1 == "instructions" && $2 == r { print $3 }' "$BUILD/cortex-m7/fw_test.out")
            i4=$(awk -v r="$r" '$1 == "instructions" && $2 == r { print $3 }' "$BUILD/cortex-m4/fw_test.out" 2>/dev/null)
            s7=$(awk -v r="$r" '$1 == "stack" && $2 == r { print $3 }' "$BUILD/cortex-m7/fw_test.out")
            s4=$(awk -v r="$r" '$1 == "stack" && $2 == r { print $3 }' "$BUILD/cortex-m4/fw_test.out" 2>/dev/null)
            ms=$(awk -v i="$i7" -v c="$FW_CPI" -v f="$FW_MHZ" 'BEGIN { printf "%.3g", i * c / (f * 1000) }')
            echo "| $r | $i7 | $ms | $i4 | $s7 | $s4 |"
        done
        echo ""
        echo "Workspace (bytes, 32-bit target, from the size queries):"
        echo ""
        echo "| entry point, maxima | bytes |"
        echo "|---|---:|"
        awk '$1 == "workspace" { print "| " $2 " | " $3 " |" }' "$BUILD/cortex-m7/fw_test.out" 2>/dev/null
    } > "$TABLES"
}

for t in $CROSS_TARGETS; do sizes "$t" > "$FW/sizes-$t.txt"; done
step imports && check_imports
step globals && check_globals
step size && check_size
step stack && check_stack
step qemu && { check_qemu; write_tables; }

say ""
if [ $fails -eq 0 ]; then
    say "cross-check: all passed (report $REPORT, README tables $TABLES)"
    exit 0
fi
say "cross-check: $fails failure(s) (report $REPORT)"
exit 1
