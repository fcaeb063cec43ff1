/*
 * fw_test.c: the library's checks as one program that runs the same on an
 * emulated Cortex-M (qemu, semihosting; tools/firmware/board_mps2.c) and
 * natively (tools/firmware/board_host.c).
 *
 * Each section checks its results against the truth on whatever it runs
 * on ("check" lines, pass or fail there), and reports the results that a
 * host and a target must share ("value" lines: the exact bits, and an
 * approximation to read; "int" lines). Run natively with FW_COMPARE=FILE
 * (a target's output), the host recomputes every value and compares it
 * with the target's within the tolerance stated at the emit call
 * ("compare" lines). On the target each entry point is also measured:
 * instructions (qemu -icount) and stack high-water mark ("instructions"
 * and "stack" lines), and the workspace each needs ("workspace" lines).
 *
 * Which sections run depends on what librectcal defines (fw_have.h, made
 * from the library's symbols by the Makefile), so the program grows with
 * the library without edits here; a section whose entry points have not
 * landed prints "skip".
 *
 * Output grammar, one record per line, fields separated by one space:
 *   board NAME POINTER_BITS
 *   value NAME HEX16 APPROX     (IEEE-754 double bits, big-endian hex)
 *   int NAME DECIMAL
 *   check NAME ok|FAIL [DETAIL]
 *   compare NAME ok|FAIL host=APPROX target=APPROX diff=APPROX tol=APPROX
 *   workspace NAME BYTES
 *   instructions NAME COUNT INTERRUPTS
 *   stack NAME BYTES
 *   skip NAME REASON
 *   done FAILURES
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "board.h"
#include "fw_have.h"
#include "rectcal.h"
#include "scene.h"

static int failures;

/* ---- output --------------------------------------------------------------- */

/* One line at a time, built without stdio (no printf on the target). */
static char out_buf[320];
static size_t out_len;

static void out_str(const char *s)
{
    while (*s && out_len + 2 < sizeof(out_buf))
        out_buf[out_len++] = *s++;
}

static void out_u64(uint64_t v)
{
    char d[24];
    int i = 0;
    do {
        d[i++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v);
    while (i > 0) {
        char c[2] = {d[--i], 0};
        out_str(c);
    }
}

static void out_i64(int64_t v)
{
    if (v < 0) {
        out_str("-");
        out_u64((uint64_t)(-(v + 1)) + 1u);
    } else {
        out_u64((uint64_t)v);
    }
}

static uint64_t double_bits(double v)
{
    uint64_t b;
    memcpy(&b, &v, sizeof(b));
    return b;
}

static double bits_double(uint64_t b)
{
    double v;
    memcpy(&v, &b, sizeof(v));
    return v;
}

static void out_hex64(uint64_t v)
{
    static const char hex[] = "0123456789abcdef";
    char s[17];
    int i;
    for (i = 15; i >= 0; i--) {
        s[i] = hex[v & 15u];
        v >>= 4;
    }
    s[16] = 0;
    out_str(s);
}

/* About 10 significant digits, d.ddddddddde[-]X, for reading only: the
 * comparisons use the exact bits. */
static void out_double(double v)
{
    int e = 0, i;
    if (v != v) {
        out_str("nan");
        return;
    }
    if (v < 0) {
        out_str("-");
        v = -v;
    }
    if (v == HUGE_VAL) {
        out_str("inf");
        return;
    }
    if (v != 0.0) {
        while (v >= 10.0) {
            v /= 10.0;
            e++;
        }
        while (v < 1.0) {
            v *= 10.0;
            e--;
        }
    }
    v += 5e-10; /* round the last digit printed */
    if (v >= 10.0) {
        v /= 10.0;
        e++;
    }
    for (i = 0; i < 10; i++) {
        int d = (int)v;
        char c[2] = {(char)('0' + d), 0};
        out_str(c);
        if (i == 0)
            out_str(".");
        v = (v - d) * 10.0;
    }
    out_str("e");
    out_i64(e);
}

static void out_end(void)
{
    out_buf[out_len++] = '\n';
    out_buf[out_len] = 0;
    board_write(out_buf);
    out_len = 0;
}

/* Names of values: a prefix and up to two indices, "calib.view[1].u0". */
static char name_buf[96];

static const char *name2(const char *a, int i, const char *b, int j)
{
    size_t n = 0;
    const char *parts[2] = {a, b};
    int idx[2] = {i, j}, k;
    for (k = 0; k < 2; k++) {
        const char *p = parts[k];
        if (!p)
            break;
        while (*p && n + 16 < sizeof(name_buf))
            name_buf[n++] = *p++;
        if (idx[k] >= 0) {
            int v = idx[k], m = 0;
            char d[12];
            do {
                d[m++] = (char)('0' + v % 10);
                v /= 10;
            } while (v);
            name_buf[n++] = '[';
            while (m > 0)
                name_buf[n++] = d[--m];
            name_buf[n++] = ']';
        }
    }
    name_buf[n] = 0;
    return name_buf;
}

static const char *name1(const char *a, int i)
{
    return name2(a, i, NULL, -1);
}

/* ---- records ---------------------------------------------------------------- */

static void check(const char *name, int ok, const char *detail)
{
    out_str("check ");
    out_str(name);
    out_str(ok ? " ok" : " FAIL");
    if (detail) {
        out_str(" ");
        out_str(detail);
    }
    out_end();
    if (!ok)
        failures++;
}

/* |got - truth| <= tol on this machine. */
static void check_near(const char *name, double got, double truth, double tol)
{
    int ok = fabs(got - truth) <= tol;
    out_str("check ");
    out_str(name);
    out_str(ok ? " ok" : " FAIL");
    out_str(" got=");
    out_double(got);
    out_str(" truth=");
    out_double(truth);
    out_str(" tol=");
    out_double(tol);
    out_end();
    if (!ok)
        failures++;
}

/* Reports v; in compare mode checks |host - target| <= tol (absolute, in
 * v's units; 0 demands the same bits). */
static void emit(const char *name, double v, double tol)
{
    uint64_t tb;
    int have;

    out_str("value ");
    out_str(name);
    out_str(" ");
    out_hex64(double_bits(v));
    out_str(" ");
    out_double(v);
    out_end();

    have = board_expected(name, &tb);
    if (have < 0)
        return;
    out_str("compare ");
    out_str(name);
    if (have == 0) {
        out_str(" FAIL missing-on-target");
        failures++;
    } else {
        double t = bits_double(tb), d = fabs(v - t);
        int ok = (tol == 0.0) ? double_bits(v) == tb : d <= tol;
        out_str(ok ? " ok" : " FAIL");
        out_str(" host=");
        out_double(v);
        out_str(" target=");
        out_double(t);
        out_str(" diff=");
        out_double(d);
        out_str(" tol=");
        out_double(tol);
        if (!ok)
            failures++;
    }
    out_end();
}

/* Relative: tol * max(|v|, 1). */
static void emit_rel(const char *name, double v, double rel)
{
    emit(name, v, rel * (fabs(v) > 1.0 ? fabs(v) : 1.0));
}

/* Integers (evaluation counts, status codes) must agree exactly. */
static void emit_int(const char *name, long v)
{
    uint64_t tb;
    int have;
    out_str("int ");
    out_str(name);
    out_str(" ");
    out_i64(v);
    out_end();
    have = board_expected(name, &tb);
    if (have < 0)
        return;
    out_str("compare ");
    out_str(name);
    if (have == 0 || (int64_t)tb != (int64_t)v) {
        out_str(" FAIL host=");
        out_i64(v);
        failures++;
    } else {
        out_str(" ok");
    }
    out_end();
}

static void workspace(const char *name, size_t bytes)
{
    out_str("workspace ");
    out_str(name);
    out_str(" ");
    out_u64(bytes);
    out_end();
}

static void skip(const char *name, const char *reason)
{
    out_str("skip ");
    out_str(name);
    out_str(" ");
    out_str(reason);
    out_end();
}

/* Measuring one call of an entry point: paint the stack, start the
 * counter, call, read both. Only the target has the counters. A macro,
 * not a function, so the stack is painted from the caller's own frame
 * (board_stack_used() counts the bytes below it). */
#define MEASURE_BEGIN() (board_stack_paint(), board_count_start())

static void measure_end(const char *name)
{
    uint64_t insns = board_count_instructions();
    uint32_t irqs = board_count_interrupts();
    size_t stack = board_stack_used();
    if (insns == 0)
        return; /* the host */
    out_str("instructions ");
    out_str(name);
    out_str(" ");
    out_u64(insns);
    out_str(" ");
    out_u64(irqs);
    out_end();
    out_str("stack ");
    out_str(name);
    out_str(" ");
    out_u64(stack);
    out_end();
}

/* ---- the correction model (lib/model.c, METHOD.md §2) -------------------- */

/*
 * The paper's camera and distortion over a grid of ideal points: distort
 * by Newton, correct back. The round trip closes to 1e-9 px (as in
 * test_model.c). Host and target run the same IEEE-754 operations in the
 * same order (-ffp-contract=off) and sqrt is correctly rounded on both, so
 * the distorted points should agree to the bit; 1e-12 relative is stated.
 */
static void section_model(void)
{
    static const rectcal_camera_t cam = {600.0, 600.0, 450.0, 320.0};
    static const rectcal_distortion_t dist = {2, {0.25, 0.04}};
    int i, j, k = 0;

    MEASURE_BEGIN();
    {
        double ud, vd;
        rectcal_distort(&ud, &vd, &cam, &dist, 790.0, 590.0, RECTCAL_INVERSE_NEWTON);
    }
    measure_end("rectcal_distort");

    for (i = 0; i < 4; i++)
        for (j = 0; j < 3; j++, k++) {
            double u = 60.0 + 240.0 * i, v = 40.0 + 250.0 * j, ud = 0, vd = 0, uc, vc;
            rectcal_status_t st =
                rectcal_distort(&ud, &vd, &cam, &dist, u, v, RECTCAL_INVERSE_NEWTON);
            check(name1("model.distort_status", k), st == RECTCAL_OK, rectcal_status_name(st));
            rectcal_correct(&uc, &vc, &cam, &dist, ud, vd);
            check_near(name1("model.roundtrip_u", k), uc, u, 1e-9);
            check_near(name1("model.roundtrip_v", k), vc, v, 1e-9);
            emit_rel(name1("model.ud", k), ud, 1e-12);
            emit_rel(name1("model.vd", k), vd, 1e-12);
        }
}

/* ---- Nelder-Mead (lib/nm.c) ------------------------------------------------- */

static int rosen_calls;

static double rosenbrock(const double *x, void *ctx)
{
    double a = x[1] - x[0] * x[0], b = 1.0 - x[0];
    (void)ctx;
    rosen_calls++;
    return 100.0 * a * a + b * b;
}

/* 3 + sum_i 2^(i mod 7) (x_i - c_i)^2, c_i = 0.7 i - 1.3 + 0.01 n. */
static double quadratic8(const double *x, void *ctx)
{
    double s = 3.0;
    int i;
    (void)ctx;
    for (i = 0; i < 8; i++) {
        double d = x[i] - (0.7 * i - 1.3 + 0.08);
        s += (double)(1 << (i % 7)) * d * d;
    }
    return s;
}

/*
 * Rosenbrock from (-1.2, 1) and the 8-D quadratic of test_nm.c. The
 * minimum is found to 1e-6 as on the host (test_nm.c's tolerances); the
 * whole path (evaluation and iteration counts, every bit of x) should be
 * the host's, since every operation is IEEE-754 and no libm function is
 * called; the stated tolerance on x is the optimiser's own, 1e-12.
 */
static void section_nm(void)
{
    static unsigned char scratch[4096];
    rectcal_nm_params_t p = rectcal_nm_params_default();
    rectcal_nm_report_t rep;
    double x[8] = {-1.2, 1.0};
    rectcal_status_t st;
    int i;

    workspace("rectcal_nm_minimize.n=1", rectcal_nm_scratch_size(1));
    workspace("rectcal_nm_minimize.n=2", rectcal_nm_scratch_size(2));
    workspace("rectcal_nm_minimize.n=16", rectcal_nm_scratch_size(RECTCAL_NM_MAX_N));

    p.max_evals = 5000;
    rosen_calls = 0;
    MEASURE_BEGIN();
    st = rectcal_nm_minimize(x, &rep, 2, rosenbrock, NULL, &p, scratch,
                             rectcal_nm_scratch_size(2));
    measure_end("rectcal_nm_minimize.rosenbrock2");
    check("nm.rosenbrock.status", st == RECTCAL_OK, rectcal_status_name(st));
    check("nm.rosenbrock.evals_counted", rep.evals == rosen_calls, NULL);
    check_near("nm.rosenbrock.x0", x[0], 1.0, 1e-6);
    check_near("nm.rosenbrock.x1", x[1], 1.0, 1e-6);
    emit("nm.rosenbrock.x0", x[0], 1e-12);
    emit("nm.rosenbrock.x1", x[1], 1e-12);
    emit("nm.rosenbrock.f", rep.f, 1e-20);
    emit_int("nm.rosenbrock.evals", rep.evals);
    emit_int("nm.rosenbrock.iterations", rep.iterations);
    emit_int("nm.rosenbrock.stop", (long)rep.stop);

    for (i = 0; i < 8; i++)
        x[i] = 0.25 * (i % 3);
    MEASURE_BEGIN();
    st = rectcal_nm_minimize(x, &rep, 8, quadratic8, NULL, NULL, scratch,
                             rectcal_nm_scratch_size(8));
    measure_end("rectcal_nm_minimize.quadratic8");
    check("nm.quadratic8.status", st == RECTCAL_OK, rectcal_status_name(st));
    for (i = 0; i < 8; i++) {
        check_near(name1("nm.quadratic8.x", i), x[i], 0.7 * i - 1.3 + 0.08, 1e-6);
        emit(name1("nm.quadratic8.x", i), x[i], 1e-12);
    }
    emit_int("nm.quadratic8.evals", rep.evals);
}

/* ---- the calibration (calib.h) ------------------------------------------------ */

#if FW_HAVE_CALIB
/*
 * The paper's simulation (METHOD.md §9, scene_paper): 2 views x 501 points
 * per side, k = (0.25, 0.04), with the known aspect 6:8 (so the answer is
 * unique) and 15 rounds of the alternation. On the board: the tolerances
 * of tests/unit/test_calib_paper.c. Host and target: the same operations
 * in the same order, but sin/cos (the scene) and hypot/acos (the solver)
 * come from different libms, whose last bits may differ; through 15
 * rounds of Nelder-Mead that can grow to ~1e-10 relative, so 1e-8 relative
 * (k: 1e-9 absolute) is stated.
 */
#define CALIB_PTS 501
static double calib_pts[2][4 * CALIB_PTS * 2];
static unsigned char calib_mem[8192];

static void section_calib(void)
{
    scene_t s;
    scene_rng_t rng;
    rectcal_view_t views[2];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    rectcal_calib_t *c;
    rectcal_status_t st;
    size_t need = rectcal_calib_size(2, CALIB_PTS);
    int v;

    workspace("rectcal_calib_size(2,501)", need);
    check("calib.workspace_fits", need > 0 && need <= sizeof(calib_mem), NULL);
    c = rectcal_calib_init(calib_mem, sizeof(calib_mem), 2, CALIB_PTS);
    check("calib.init", c != NULL, NULL);
    if (!c)
        return;
    scene_paper(&s);
    scene_rng_seed(&rng, 1);
    for (v = 0; v < 2; v++)
        check(name1("calib.sample", v),
              scene_sample_view(&views[v], calib_pts[v], &s, v, &rng) == RECTCAL_OK, NULL);
    p.iterations = 15;
    p.aspect = 0.75;

    MEASURE_BEGIN();
    st = rectcal_calib_solve(c, &r, views, 2, s.width, s.height, &p);
    measure_end("rectcal_calib_solve.paper15");

    check("calib.status", st == RECTCAL_OK, rectcal_status_name(st));
    check("calib.iterations", r.iterations == 15, NULL);
    check_near("calib.u0", r.cam.u0, 450.0, 2e-3);
    check_near("calib.v0", r.cam.v0, 320.0, 2e-3);
    check_near("calib.fx", r.cam.fx, 600.0, 3e-4);
    check_near("calib.k1", r.dist.k[0], 0.25, 1e-5);
    check_near("calib.k2", r.dist.k[1], 0.04, 3e-5);
    check_near("calib.aspect", r.aspect, 0.75, 1e-6);
    emit_rel("calib.u0", r.cam.u0, 1e-8);
    emit_rel("calib.v0", r.cam.v0, 1e-8);
    emit_rel("calib.fx", r.cam.fx, 1e-8);
    emit_rel("calib.fy", r.cam.fy, 1e-8);
    emit("calib.k1", r.dist.k[0], 1e-9);
    emit("calib.k2", r.dist.k[1], 1e-9);
    emit_int("calib.status", (long)st);
    emit_int("calib.iterations", r.iterations);
}
#else
static void section_calib(void)
{
    skip("calib", "rectcal_calib_solve-not-in-librectcal");
}
#endif

/* ---- the detector (detect.h) -------------------------------------------------- */

#if FW_HAVE_DETECT
#error "write the detection section"
#else
static void section_detect(void)
{
    skip("detect", "rectcal_detect-not-in-librectcal");
}
#endif

int main(void)
{
    char cmd[128];
    board_cmdline(cmd, sizeof(cmd));
    out_str("board ");
    out_str(board_name());
    out_str(" ");
    out_u64(8u * sizeof(void *));
    out_end();

    section_model();
    section_nm();
    section_calib();
    section_detect();

    failures += board_expected_unused();
    out_str("done ");
    out_u64((uint64_t)failures);
    out_end();
    return failures ? 1 : 0;
}
