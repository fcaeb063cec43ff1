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
#include "fw_synth.h"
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

/* Integers (evaluation counts, status codes, hashes) must agree exactly. */
static void emit_int(const char *name, int64_t v)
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

#if !FW_HAVE_CALIB || !FW_HAVE_DETECT
static void skip(const char *name, const char *reason)
{
    out_str("skip ");
    out_str(name);
    out_str(" ");
    out_str(reason);
    out_end();
}
#endif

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
    emit_int("nm.rosenbrock.stop", (int64_t)rep.stop);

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

/* Workspaces for the solver and the detector (8 MiB of the boards' PSRAM). */
#if FW_HAVE_CALIB || FW_HAVE_DETECT
static unsigned char arena[8u << 20] BOARD_PSRAM;
#endif

#if FW_HAVE_CALIB

#define PAPER_POINTS 501
static double paper_pts[2][4 * PAPER_POINTS * 2]; /* (4 n, 2) pixels per view */
static rectcal_result_t result;

/* Samples the scene's views (noise-free) into pts, views. */
static int sample_scene(rectcal_view_t *views, double *pts, size_t per_view, const scene_t *s)
{
    scene_rng_t rng;
    int i;
    scene_rng_seed(&rng, s->seed);
    for (i = 0; i < s->n_views; i++)
        if (scene_sample_view(&views[i], pts + (size_t)i * per_view, s, i, &rng) != RECTCAL_OK)
            return -1;
    return 0;
}

/* Runs one calibration, measured; NULL when the engine cannot be placed. */
static rectcal_status_t calibrate(const char *what, const rectcal_view_t *views, int n_views,
                                  int max_points, int width, int height,
                                  const rectcal_calib_params_t *p)
{
    size_t need = rectcal_calib_size(n_views, max_points);
    rectcal_calib_t *c;
    rectcal_status_t st;
    memset(&result, 0, sizeof(result));
    if (need == 0 || need > sizeof(arena)) {
        check(what, 0, "workspace-larger-than-the-test-arena");
        return RECTCAL_ERR_MEMORY;
    }
    c = rectcal_calib_init(arena, need, n_views, max_points);
    if (!c) {
        check(what, 0, "rectcal_calib_init-failed");
        return RECTCAL_ERR_MEMORY;
    }
    MEASURE_BEGIN();
    st = rectcal_calib_solve(c, &result, views, n_views, width, height, p);
    measure_end(what);
    return st;
}

/*
 * The calibration as values the host must share, all within tol_px pixels:
 * the intrinsics directly; k_i through what it moves: the correction
 * shifts a point at normalised radius r by k_i r^(2i+1) f pixels, largest
 * at the image corner farthest from the principal point (r_max), so
 *   |dk_i| <= tol_px / (f r_max^(2i+1)).
 * (A tolerance on k itself would not do: along a direction the
 * straightness cost barely sees, Nelder-Mead's spread rule stops anywhere
 * within sqrt(1e-15 f / curvature), and an ulp of libm moves where.) The
 * aspect within tol_rel relative; 0 for tol_px demands the same bits.
 */
static void emit_result(const char *prefix, double tol_px, double tol_rel, int width, int height)
{
    static char nm[64];
    size_t n = strlen(prefix);
    double du = fabs(result.cam.u0) > fabs(width - 1 - result.cam.u0) ? result.cam.u0
                                                                        : width - 1 - result.cam.u0;
    double dv = fabs(result.cam.v0) > fabs(height - 1 - result.cam.v0) ? result.cam.v0
                                                                         : height - 1 - result.cam.v0;
    double f = result.cam.fx > 0.0 ? result.cam.fx : 1.0;
    double r_max = sqrt(du * du + dv * dv) / f, rp = r_max;
    int i;
    static const char *const keys[] = {".fx", ".fy", ".u0", ".v0"};
    const double vals[4] = {result.cam.fx, result.cam.fy, result.cam.u0, result.cam.v0};
    if (n + 8 > sizeof(nm))
        return;
    for (i = 0; i < 4; i++) {
        memcpy(nm, prefix, n);
        strcpy(nm + n, keys[i]);
        emit(nm, vals[i], tol_px);
    }
    memcpy(nm, prefix, n);
    strcpy(nm + n, ".aspect");
    emit_rel(nm, result.aspect, tol_rel);
    for (i = 0; i < result.dist.n && i < RECTCAL_MAX_RADIAL; i++) {
        rp *= r_max * r_max; /* r_max^(2i+3) for k_(i+1): r^3, r^5 */
        memcpy(nm, prefix, n);
        strcpy(nm + n, ".k");
        emit(name1(nm, i + 1), result.dist.k[i], tol_px / (f * (rp > 0.0 ? rp : 1.0)));
    }
    memcpy(nm, prefix, n);
    strcpy(nm + n, ".status");
    emit_int(nm, (int64_t)result.status);
    memcpy(nm, prefix, n);
    strcpy(nm + n, ".iterations");
    emit_int(nm, result.iterations);
}

/*
 * The paper's simulation (METHOD.md §9: two views, 501 points per side,
 * f = 600, (u0, v0) = (450, 320), k = (0.25, 0.04), |AB|/|BC| = 6/8, the
 * aspect given as the paper does: two views alone leave the labelling
 * ambiguous, METHOD.md §5).
 *  - linear: the same scene without distortion, n_radial 0, the paper's
 *    method: one linear solve (METHOD.md §5), recovered to 1e-9 relative
 *    as on the host (issue 2); host and target to 1e-12 relative.
 *  - paper15: with distortion, 15 rounds of the alternation (§7): the
 *    paper's accuracy (eq. 68: |du0|, |dv0| <= 2e-3 px, |df| <= 3e-4 px,
 *    |dk1| <= 1e-5, |dk2| <= 3e-5, |dmu| <= 1e-6); host and target within
 *    the optimiser's tolerance, 1e-6 px in every parameter (emit_result):
 *    Nelder-Mead stops at a simplex of 1e-12 in k or at values equal to
 *    1e-15, and an ulp of difference in a libm result (the solver calls
 *    hypot and acos) may move where it stops each round, which the
 *    alternation carries into the intrinsics.
 *  - default: the default method (the paper's under its stop rule, then
 *    the joint refinement, lib/refine.c): 1e-6 px in u0, v0, f and 1e-8
 *    in k within 10 refinement steps (the brief, as on the host); host
 *    and target as for paper15 (the refinement converges to the same
 *    point to rounding).
 */
static void section_calib(void)
{
    rectcal_view_t views[RECTCAL_MAX_VIEWS];
    rectcal_calib_params_t p;
    rectcal_status_t st;
    scene_t s;
    double mu;

    workspace("rectcal_calib_solve.views=2,points=501", rectcal_calib_size(2, PAPER_POINTS));
    workspace("rectcal_calib_solve.views=3,points=100", rectcal_calib_size(3, 100));
    workspace("rectcal_calib_solve.views=3,points=1024", rectcal_calib_size(3, 1024));
    workspace("rectcal_calib_solve.views=32,points=1024",
              rectcal_calib_size(RECTCAL_MAX_VIEWS, 1024));

    scene_paper(&s);
    mu = s.ab / s.bc;
    s.dist.n = 0;
    s.dist.k[0] = s.dist.k[1] = 0.0;
    if (sample_scene(views, &paper_pts[0][0], 4 * PAPER_POINTS * 2, &s) != 0) {
        check("calib.scene", 0, "scene_sample_view-failed");
        return;
    }
    p = rectcal_calib_params_default();
    p.method = RECTCAL_METHOD_PAPER;
    p.n_radial = 0;
    p.aspect = mu;
    st = calibrate("rectcal_calib_solve.linear(2x501)", views, 2, PAPER_POINTS, s.width,
                   s.height, &p);
    check("calib.linear.status", st == RECTCAL_OK, rectcal_status_name(st));
    check_near("calib.linear.fx", result.cam.fx, s.cam.fx, 1e-9 * s.cam.fx);
    check_near("calib.linear.u0", result.cam.u0, s.cam.u0, 1e-9 * s.cam.u0);
    check_near("calib.linear.v0", result.cam.v0, s.cam.v0, 1e-9 * s.cam.v0);
    check_near("calib.linear.aspect", result.aspect, mu, 1e-9 * mu);
    emit_result("calib.linear", 1e-12 * s.cam.fx, 1e-12, s.width, s.height);

    scene_paper(&s);
    if (sample_scene(views, &paper_pts[0][0], 4 * PAPER_POINTS * 2, &s) != 0) {
        check("calib.scene", 0, "scene_sample_view-failed");
        return;
    }
    /* The inputs themselves: the scene uses sin/cos (scene_rotation) and
     * Newton's inverse of the distortion, so its points may differ from
     * the host's in the last bits; a few of them show by how much. */
    {
        int v, i;
        for (v = 0; v < 2; v++)
            for (i = 0; i < 4; i++) {
                const double *q = views[v].pts[i] + 2 * (PAPER_POINTS / 2);
                emit_rel(name2("calib.scene.view", v, "mid_u", i), q[0], 1e-12);
                emit_rel(name2("calib.scene.view", v, "mid_v", i), q[1], 1e-12);
            }
    }
    p = rectcal_calib_params_default();
    p.method = RECTCAL_METHOD_PAPER;
    p.iterations = 15;
    p.aspect = mu;
    st = calibrate("rectcal_calib_solve.paper15(2x501)", views, 2, PAPER_POINTS, s.width,
                   s.height, &p);
    check("calib.paper15.status", st == RECTCAL_OK, rectcal_status_name(st));
    check_near("calib.paper15.u0", result.cam.u0, s.cam.u0, 2e-3);
    check_near("calib.paper15.v0", result.cam.v0, s.cam.v0, 2e-3);
    check_near("calib.paper15.fx", result.cam.fx, s.cam.fx, 3e-4);
    check_near("calib.paper15.k1", result.dist.k[0], s.dist.k[0], 1e-5);
    check_near("calib.paper15.k2", result.dist.k[1], s.dist.k[1], 3e-5);
    check_near("calib.paper15.aspect", result.aspect, mu, 1e-6);
    emit_result("calib.paper15", 1e-6, 1e-9, s.width, s.height);

    p = rectcal_calib_params_default();
    p.aspect = mu;
    st = calibrate("rectcal_calib_solve.default(2x501)", views, 2, PAPER_POINTS, s.width,
                   s.height, &p);
    check("calib.default.status", st == RECTCAL_OK, rectcal_status_name(st));
    emit_int("calib.default.method", (int64_t)result.method);
    if (result.method == RECTCAL_METHOD_REFINED) {
        /* The joint refinement: the brief's 1e-6 px and 1e-8 in k within
         * 10 steps, as on the host (tests/unit/test_refine.c). */
        check_near("calib.default.u0", result.cam.u0, s.cam.u0, 1e-6);
        check_near("calib.default.v0", result.cam.v0, s.cam.v0, 1e-6);
        check_near("calib.default.fx", result.cam.fx, s.cam.fx, 1e-6);
        check_near("calib.default.k1", result.dist.k[0], s.dist.k[0], 1e-8);
        check_near("calib.default.k2", result.dist.k[1], s.dist.k[1], 1e-8);
        check("calib.default.refine_steps", result.refine_iterations <= 10, NULL);
        emit_int("calib.default.refine_steps", result.refine_iterations);
    } else {
        /* No refinement in the library yet: the paper's method under its
         * stop rule (eq. 55), a few rounds: f within 0.1 px
         * (test_calib_paper.c). */
        check_near("calib.default.fx", result.cam.fx, s.cam.fx, 0.1);
    }
    emit_result("calib.default", 1e-6, 1e-9, s.width, s.height);
}

#else
static void section_calib(void)
{
    skip("calib", "rectcal_calib_solve-not-in-librectcal");
}
#endif

/* ---- the detector (detect.h) -------------------------------------------------- */

#if FW_HAVE_DETECT

static uint8_t frame[640 * 480] BOARD_PSRAM;
static uint16_t frame_work[640 * 480] BOARD_PSRAM;
static double det_pts[3][4][2 * RECTCAL_DETECT_MAX_POINTS_PER_SIDE];

/*
 * Three rendered 640 x 480 frames of fw_synth.h's scene (k1 = 0.1, tilts
 * of 35 degrees), made on the target: the frames must be the host's byte
 * for byte (their hashes). Each is detected; the vertices must be within
 * 0.1 px of the truth, the detector's accuracy on rendered frames (issue
 * 3), and at least 50 points per side. Host and target agree to 1e-9 px:
 * the same operations in the same order, where an ulp of a libm result
 * moves a sub-pixel fit by ~1e-13 px. Then the three detections are
 * calibrated (the default method): f within 0.3% and the principal point
 * within 2 px of the truth (issue 3's end-to-end accuracy).
 */
static void section_detect(void)
{
    rectcal_view_t views[3];
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    size_t need = rectcal_detector_size(640, 480);
    rectcal_detector_t *det;
    scene_t s;
    int v, k, side, found = 0;

    workspace("rectcal_detect.640x480", need);
    workspace("rectcal_detect.1280x720", rectcal_detector_size(1280, 720));
    workspace("rectcal_detect.1920x1080", rectcal_detector_size(1920, 1080));
    if (need == 0 || need > sizeof(arena)) {
        check("detect.workspace", 0, "larger-than-the-test-arena");
        return;
    }
    det = rectcal_detector_init(arena, need, 640, 480);
    check("detect.init", det != NULL, NULL);
    if (!det)
        return;

    fw_synth_scene(&s);
    for (v = 0; v < s.n_views; v++) {
        rectcal_image_t img;
        rectcal_detection_t d;
        rectcal_status_t st;
        double err = 0.0;

        if (fw_synth_render(frame, frame_work, &s, v) != 0) {
            check(name1("detect.render", v), 0, NULL);
            continue;
        }
        emit_int(name1("detect.frame_hash", v), (int64_t)fw_synth_hash(frame, 640L * 480));
        img.width = 640;
        img.height = 480;
        img.stride = 640;
        img.step = 1;
        img.data = frame;
        memset(&d, 0, sizeof(d));
        if (v == 0) {
            MEASURE_BEGIN();
            st = rectcal_detect(det, &d, &img, &dp);
            measure_end("rectcal_detect.640x480");
        } else {
            st = rectcal_detect(det, &d, &img, &dp);
        }
        check(name1("detect.status", v), st == RECTCAL_OK, rectcal_status_name(st));
        if (st != RECTCAL_OK)
            continue;
        /* Each true vertex against the nearest detected one (the detector
         * labels A..D its own way; the solver settles the labels). */
        for (k = 0; k < 4; k++) {
            double P[3], ud, vd, u, vv, best = HUGE_VAL;
            int j;
            scene_vertex(P, &s, k);
            scene_project(&ud, &vd, &u, &vv, &s, v, P);
            for (j = 0; j < 4; j++) {
                double dx = d.quad[j][0] - ud, dy = d.quad[j][1] - vd;
                double e = sqrt(dx * dx + dy * dy);
                if (e < best)
                    best = e;
            }
            if (best > err)
                err = best;
        }
        check_near(name1("detect.vertex_error_px", v), err, 0.0, 0.1);
        for (k = 0; k < 4; k++) {
            emit(name2("detect.quad", v, "u", k), d.quad[k][0], 1e-9);
            emit(name2("detect.quad", v, "v", k), d.quad[k][1], 1e-9);
        }
        for (side = 0; side < 4; side++) {
            int n = d.view.n[side];
            check(name2("detect.points", v, "side", side), n >= 50, NULL);
            emit_int(name2("detect.points", v, "side", side), n);
            if (n > RECTCAL_DETECT_MAX_POINTS_PER_SIDE)
                n = RECTCAL_DETECT_MAX_POINTS_PER_SIDE;
            memcpy(det_pts[found][side], d.view.pts[side], 2 * sizeof(double) * (size_t)n);
            views[found].pts[side] = det_pts[found][side];
            views[found].n[side] = n;
            if (n > 0) {
                emit(name2("detect.first_point_u", v, "side", side), d.view.pts[side][0], 1e-9);
                emit(name2("detect.first_point_v", v, "side", side), d.view.pts[side][1], 1e-9);
            }
        }
        found++;
    }

#if FW_HAVE_CALIB
    if (found == 3) {
        rectcal_calib_params_t p = rectcal_calib_params_default();
        rectcal_status_t st;
        st = calibrate("rectcal_calib_solve.detected(3x640x480)", views, 3,
                                        RECTCAL_DETECT_MAX_POINTS_PER_SIDE, 640, 480, &p);
        check("detect.calib.status", st == RECTCAL_OK, rectcal_status_name(st));
        check_near("detect.calib.fx", result.cam.fx, s.cam.fx, 3e-3 * s.cam.fx);
        check_near("detect.calib.u0", result.cam.u0, s.cam.u0, 2.0);
        check_near("detect.calib.v0", result.cam.v0, s.cam.v0, 2.0);
        emit_result("detect.calib", 1e-6, 1e-9, 640, 480);
        /* which stages ran: the robust one and the leave-one-view-out check
         * (run where it finds outliers) cost the most instructions */
        emit_int("detect.calib.n_downweighted", result.n_downweighted);
        emit_int("detect.calib.left_out_checked", result.left_out_checked);
        emit_int("detect.calib.dropped_views", result.dropped_views);
    }
#else
    (void)views;
    skip("detect.calib", "rectcal_calib_solve-not-in-librectcal");
#endif
}

#else
static void section_detect(void)
{
    skip("detect", "rectcal_detect-not-in-librectcal");
}
#endif

/* ---- workspace bounds at compile time -------------------------------------- */

/*
 * RECTCAL_CALIB_SIZE_BOUND and RECTCAL_DETECTOR_SIZE_BOUND (calib.h,
 * detect.h) on this target's ABI: never below the size query, and less
 * than BOUND_SLACK bytes above it, for every view count and a grid of
 * frame sizes (the small ones, those around the working side of 800 and
 * the point cap of 1024, up to 32767). The detail names the largest
 * excess seen, or the first size that breaks the bound.
 */
#if FW_HAVE_CALIB && FW_HAVE_DETECT
#define BOUND_SLACK 2048u

static int bound_ok(size_t bound, size_t exact, size_t *most)
{
    if (exact == 0 || bound < exact || bound - exact >= BOUND_SLACK)
        return 0;
    if (bound - exact > *most)
        *most = bound - exact;
    return 1;
}

static void section_bounds(void)
{
    static const int sides[] = {1,   2,   15,  16,  17,   100,  320,  480,  640,   720,
                                799, 800, 801, 1023, 1024, 1025, 1080, 1600, 1601, 1920,
                                2048, 4095, 8192, 32767};
    size_t most = 0, i, j;
    int v;
    for (v = 1; v <= RECTCAL_MAX_VIEWS; v++)
        if (!bound_ok(RECTCAL_CALIB_SIZE_BOUND(v), rectcal_calib_size(v, 2), &most)) {
            check(name1("bounds.calib.views", v), 0, "RECTCAL_CALIB_SIZE_BOUND-off");
            return;
        }
    check("bounds.calib", 1, name1("max-excess", (int)most));
    most = 0;
    for (i = 0; i < sizeof(sides) / sizeof(sides[0]); i++)
        for (j = 0; j < sizeof(sides) / sizeof(sides[0]); j++)
            if (!bound_ok(RECTCAL_DETECTOR_SIZE_BOUND(sides[i], sides[j]),
                          rectcal_detector_size(sides[i], sides[j]), &most)) {
                check(name2("bounds.detector.w", sides[i], ".h", sides[j]), 0,
                      "RECTCAL_DETECTOR_SIZE_BOUND-off");
                return;
            }
    check("bounds.detector", 1, name1("max-excess", (int)most));
    /* calib.h: the result is about 8.5 kB (keep it off a small stack) */
    check("bounds.result-8-9kB",
          sizeof(rectcal_result_t) >= 8000 && sizeof(rectcal_result_t) <= 9000,
          name1("sizeof", (int)sizeof(rectcal_result_t)));
}
#else
static void section_bounds(void)
{
    skip("bounds", "rectcal_calib_size-or-rectcal_detector_size-not-in-librectcal");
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
    section_bounds();

    failures += board_expected_unused();
    out_str("done ");
    out_u64((uint64_t)failures);
    out_end();
    return failures ? 1 : 0;
}
