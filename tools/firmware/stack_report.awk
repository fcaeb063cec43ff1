# stack_report.awk: worst-case stack of each function from GCC's call
# graphs (-fcallgraph-info=su: one .ci file per object, VCG text).
#
#   awk -v public="rectcal_a rectcal_b" -f stack_report.awk build/T/obj/lib/*.ci
#
# For each function named in `public` (default: every defined function
# without a file prefix, i.e. with external linkage) prints
#   FUNCTION BYTES FLAGS PATH
# BYTES is the largest sum of frame sizes along any call chain inside the
# library. FLAGS says what the sum leaves out, "-" when nothing:
#   libm      calls into libm (sqrt, atan2, ...): add its frames
#   libc      memcpy/memset/...
#   libgcc    compiler helpers (soft double on the M4: __aeabi_dadd, ...)
#   callback  an indirect call (a cost function, a progress callback):
#             add the callee's stack
#   dynamic   a frame of run-time size (VLA, alloca): no bound
#   recursive the chain loops: no bound
# PATH is the deepest chain, callers first, joined by ">".

function unquote(s) {
    sub(/^"/, "", s)
    sub(/"$/, "", s)
    return s
}

# The value of key: "..." in a VCG line.
function field(line, key,    i, rest) {
    i = index(line, key ": \"")
    if (i == 0)
        return ""
    rest = substr(line, i + length(key) + 3)
    i = index(rest, "\"")
    return substr(rest, 1, i - 1)
}

function ext_class(t) {
    if (t == "__indirect_call")
        return "callback"
    if (t ~ /^__aeabi_|^__[a-z]+[sd]f[23]$|^__[a-z]+di[23]$|^__gcc_|^__clz|^__ctz|^__popcount/)
        return "libgcc"
    if (t ~ /^(mem|str)[a-z]+$/)
        return "libc"
    return "libm"
}

function addflag(flags, f) {
    if (flags == "")
        return f
    if (index("," flags ",", "," f ",") > 0)
        return flags
    return flags "," f
}

# Worst stack from t down; sets wflags[t] and wpath[t].
function worst(t,    kids, parts, n, i, j, m, c, w, best, bestpath, fl) {
    if (t in memo)
        return memo[t]
    if (!(t in bytes)) {
        memo[t] = 0
        wflags[t] = ext_class(t)
        wpath[t] = ""
        return 0
    }
    onpath[t] = 1
    best = 0
    bestpath = ""
    fl = (kind[t] == "static") ? "" : "dynamic"
    n = split(calls[t], kids, SUBSEP)
    for (i = 1; i <= n; i++) {
        c = kids[i]
        if (c == "")
            continue
        if (onpath[c]) {
            fl = addflag(fl, "recursive")
            continue
        }
        w = worst(c)
        m = split(wflags[c], parts, ",")
        for (j = 1; j <= m; j++)
            fl = addflag(fl, parts[j])
        if ((c in bytes) && (w > best || bestpath == "")) {
            best = w
            bestpath = wpath[c]
        }
    }
    onpath[t] = 0
    memo[t] = bytes[t] + best
    wflags[t] = fl
    wpath[t] = display[t] (bestpath != "" ? ">" bestpath : "")
    return memo[t]
}

/^node:/ {
    t = field($0, "title")
    label = field($0, "label")
    nm = label
    sub(/\\n.*/, "", nm)
    if (match(label, /[0-9]+ bytes \([a-z]+\)/)) {
        spec = substr(label, RSTART, RLENGTH)
        split(spec, a, " ")
        bytes[t] = a[1] + 0
        k = a[3]
        gsub(/[()]/, "", k)
        kind[t] = k
        display[t] = nm
    }
    next
}

/^edge:/ {
    s = field($0, "sourcename")
    d = field($0, "targetname")
    if (!((s, d) in seen)) {
        seen[s, d] = 1
        calls[s] = calls[s] SUBSEP d
    }
    next
}

END {
    n = split(public, want, " ")
    if (n == 0) {
        for (t in bytes)
            if (index(t, ":") == 0)
                want[++n] = t
    }
    for (i = 1; i <= n; i++) {
        t = want[i]
        if (!(t in bytes))
            continue
        w = worst(t)
        printf "%s %d %s %s\n", t, w, (wflags[t] == "" ? "-" : wflags[t]), wpath[t]
    }
}
