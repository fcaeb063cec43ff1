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
#error "write the calibration section"
#else
static void section_calib(void)
{
    skip("calib", "rectcal_calib_solve-not-in-librectcal");
}
#endif

/* ---- the detector (detect.h) -------------------------------------------------- */

#if FW_HAVE_DETECT
/*
 * A 192x144 frame drawn here (no renderer on the target): a tilted quad at
 * grey 180 on 70, each pixel's coverage from 8x8 point samples, then a
 * [1 2 1]/4 blur each way. The detector must find it with every vertex
 * within 0.15 px of the drawn one (the 8x8 samples quantise an edge's
 * position to 1/8 px along a row; the blur makes the edges a little over
 * a pixel wide). Its results are emitted for the host comparison: the
 * vertices within 1e-6 px (libm's exp differs in the last bit between
 * newlib and glibc, and the fits iterate), the point counts exactly.
 */
#define DW 192
#define DH 144
static const double QUAD[4][2] = {{40.3, 30.7}, {150.2, 22.9}, {160.8, 118.4}, {32.5, 110.1}};
static uint8_t dframe[DW * DH];
static double dtmp[DW * DH];
static unsigned char dmem[512u << 10]
#if defined(__arm__)
    __attribute__((section(".psram")))
#endif
    ;

static int in_quad(double x, double y)
{
    int k;
    for (k = 0; k < 4; k++) {
        const double *a = QUAD[k], *b = QUAD[(k + 1) & 3];
        if ((x - a[0]) * (b[1] - a[1]) - (y - a[1]) * (b[0] - a[0]) > 0.0)
            return 0;
    }
    return 1;
}

/* [1 2 1] / 4 along a line of n samples (stride apart), borders replicated. */
static void blur121(double *v, int n, int stride)
{
    double line[DW > DH ? DW : DH];
    int i;
    for (i = 0; i < n; i++)
        line[i] = v[i * stride];
    for (i = 0; i < n; i++) {
        double l = line[i > 0 ? i - 1 : 0], r = line[i < n - 1 ? i + 1 : n - 1];
        v[i * stride] = 0.25 * (l + 2.0 * line[i] + r);
    }
}

static void draw_frame(void)
{
    int x, y, i, j;
    for (y = 0; y < DH; y++)
        for (x = 0; x < DW; x++) {
            int c = 0;
            for (j = 0; j < 8; j++)
                for (i = 0; i < 8; i++)
                    c += in_quad(x - 0.4375 + 0.125 * i, y - 0.4375 + 0.125 * j);
            dtmp[y * DW + x] = 70.0 + 110.0 * c / 64.0;
        }
    for (y = 0; y < DH; y++)
        blur121(dtmp + y * DW, DW, 1);
    for (x = 0; x < DW; x++)
        blur121(dtmp + x, DH, DW);
    for (y = 0; y < DH * DW; y++)
        dframe[y] = (uint8_t)floor(dtmp[y] + 0.5);
}

static void section_detect(void)
{
    size_t n = rectcal_detector_size(DW, DH);
    rectcal_detector_t *det;
    rectcal_detect_params_t p = rectcal_detect_params_default();
    rectcal_image_t img = {DW, DH, DW, 1, dframe};
    rectcal_detection_t d;
    rectcal_status_t st;
    int k, j;

    workspace("rectcal_detector_size.192x144", n);
    workspace("rectcal_detector_size.640x480", rectcal_detector_size(640, 480));
    workspace("rectcal_detector_size.1280x720", rectcal_detector_size(1280, 720));
    check("detect.workspace_fits", n > 0 && n <= sizeof(dmem), NULL);
    if (n == 0 || n > sizeof(dmem))
        return;
    det = rectcal_detector_init(dmem, n, DW, DH);
    check("detect.init", det != NULL, NULL);
    if (!det)
        return;
    draw_frame();
    MEASURE_BEGIN();
    st = rectcal_detect(det, &d, &img, &p);
    measure_end("rectcal_detect.192x144");
    check("detect.status", st == RECTCAL_OK, rectcal_status_name(st));
    if (st != RECTCAL_OK)
        return;
    for (k = 0; k < 4; k++) {
        /* the detector labels A at the top-left, clockwise: the drawn order */
        double best = 1e30;
        for (j = 0; j < 4; j++) {
            double dx = d.quad[k][0] - QUAD[j][0], dy = d.quad[k][1] - QUAD[j][1];
            double e = sqrt(dx * dx + dy * dy);
            best = e < best ? e : best;
        }
        check_near(name1("detect.vertex_error", k), best, 0.0, 0.15);
        emit(name2("detect.quad", k, ".u", -1), d.quad[k][0], 1e-6);
        emit(name2("detect.quad", k, ".v", -1), d.quad[k][1], 1e-6);
        emit_int(name1("detect.points", k), d.view.n[k]);
        check(name1("detect.points_enough", k), d.view.n[k] >= 20, NULL);
    }
}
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
