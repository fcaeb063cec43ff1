/*
 * test_nm.c: the Nelder-Mead minimiser (lib/nm.c) against GSL's
 * gsl_multimin_fminimizer_nmsimplex2 as an independent oracle, one-step
 * traces of the Lagarias et al. (1998) rules worked by hand, every stop
 * reason, and the contract on bad input, scratch and non-finite costs.
 */
#include "testutil.h"

#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_multimin.h>

#include "rectcal.h"

#define MAXN RECTCAL_NM_MAX_N

/* ---- objectives --------------------------------------------------------- */

/* Every objective counts its calls and remembers the lowest value it gave,
 * so tests can check evals and "the best point seen". */
typedef struct {
    int n;
    int calls;
    double lowest;
    double c[MAXN], w[MAXN], f0; /* shifted quadratic */
    double domain_r2;            /* Rosenbrock: HUGE_VAL outside |x|^2 > this (0: none) */
} obj_t;

static void obj_init(obj_t *o, int n)
{
    memset(o, 0, sizeof(*o));
    o->n = n;
    o->lowest = HUGE_VAL;
}

static double obj_seen(obj_t *o, double v)
{
    o->calls++;
    if (v < o->lowest)
        o->lowest = v;
    return v;
}

/* Chained Rosenbrock: sum_i 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2; its
 * global minimum is f = 0 at x = (1, ..., 1). */
static double rosenbrock_raw(const double *x, int n)
{
    double s = 0.0;
    int i;
    for (i = 0; i + 1 < n; i++) {
        double a = x[i + 1] - x[i] * x[i], b = 1.0 - x[i];
        s += 100.0 * a * a + b * b;
    }
    return s;
}

static double rosenbrock(const double *x, void *ctx)
{
    obj_t *o = ctx;
    if (o->domain_r2 > 0.0) {
        double r2 = 0.0;
        int i;
        for (i = 0; i < o->n; i++)
            r2 += x[i] * x[i];
        if (r2 > o->domain_r2)
            return obj_seen(o, HUGE_VAL);
    }
    return obj_seen(o, rosenbrock_raw(x, o->n));
}

/* f0 + sum_i w_i (x_i - c_i)^2: minimum f0 at c. */
static double quadratic_raw(const double *x, const obj_t *o)
{
    double s = o->f0;
    int i;
    for (i = 0; i < o->n; i++)
        s += o->w[i] * (x[i] - o->c[i]) * (x[i] - o->c[i]);
    return s;
}

static double quadratic(const double *x, void *ctx)
{
    obj_t *o = ctx;
    return obj_seen(o, quadratic_raw(x, o));
}

/* x - log(x): minimum 1 at x = 1; NaN for x < 0 and +inf at 0, the way a
 * cost with a domain misbehaves outside it. */
static double log_barrier(const double *x, void *ctx)
{
    return obj_seen(ctx, x[0] - log(x[0]));
}

static double nan_cost(const double *x, void *ctx)
{
    (void)x;
    return obj_seen(ctx, NAN);
}

static double flat_cost(const double *x, void *ctx)
{
    (void)x;
    return obj_seen(ctx, 7.0);
}

/* ---- GSL's nmsimplex2 as the oracle ------------------------------------- */

typedef struct {
    double (*fn)(const double *, void *);
    obj_t *obj;
} gsl_ctx_t;

static double gsl_adapter(const gsl_vector *v, void *params)
{
    gsl_ctx_t *g = params;
    return g->fn(gsl_vector_const_ptr(v, 0), g->obj);
}

/* Runs nmsimplex2 from x (same start, same step) until its size (mean
 * vertex distance to the centroid) is below size_tol, which must happen
 * within 100000 iterations; x returns its best vertex. */
static void gsl_minimize(double *x, int n, double (*fn)(const double *, void *), obj_t *obj,
                         double step, double size_tol)
{
    gsl_ctx_t g = {fn, obj};
    gsl_multimin_function f;
    gsl_multimin_fminimizer *s;
    gsl_vector *x0 = gsl_vector_alloc((size_t)n), *st = gsl_vector_alloc((size_t)n);
    int i, iter;

    f.f = gsl_adapter;
    f.n = (size_t)n;
    f.params = &g;
    for (i = 0; i < n; i++)
        gsl_vector_set(x0, (size_t)i, x[i]);
    gsl_vector_set_all(st, step);
    s = gsl_multimin_fminimizer_alloc(gsl_multimin_fminimizer_nmsimplex2, (size_t)n);
    assert_int_equal(gsl_multimin_fminimizer_set(s, &f, x0, st), GSL_SUCCESS);
    for (iter = 0; iter < 100000; iter++) {
        if (gsl_multimin_fminimizer_iterate(s) != GSL_SUCCESS)
            break;
        if (gsl_multimin_test_size(gsl_multimin_fminimizer_size(s), size_tol) == GSL_SUCCESS)
            break;
    }
    if (gsl_multimin_test_size(gsl_multimin_fminimizer_size(s), size_tol) != GSL_SUCCESS)
        fail_msg("gsl nmsimplex2 did not reach size %.3g (size %.3g after %d iterations)",
                 size_tol, gsl_multimin_fminimizer_size(s), iter);
    for (i = 0; i < n; i++)
        x[i] = gsl_vector_get(s->x, (size_t)i);
    gsl_multimin_fminimizer_free(s);
    gsl_vector_free(x0);
    gsl_vector_free(st);
}

/* ---- helpers ------------------------------------------------------------ */

static unsigned char scratch[8192];

static rectcal_status_t run(double *x, rectcal_nm_report_t *rep, int n, rectcal_nm_fn fn,
                            obj_t *o, const rectcal_nm_params_t *p)
{
    size_t need = rectcal_nm_scratch_size(n);
    assert_true(need > 0 && need <= sizeof(scratch));
    return rectcal_nm_minimize(x, rep, n, fn, o, p, scratch, need);
}

static void print_report(const char *what, const rectcal_nm_report_t *r)
{
    printf("%s: stop %s, %d evals, %d iterations, f %.3g, D %.3g, S %.3g\n", what,
           rectcal_nm_stop_name(r->stop), r->evals, r->iterations, r->f, r->diameter,
           r->spread);
}

/* ---- against GSL -------------------------------------------------------- */

/*
 * Rosenbrock, n = 2..4, from the classic start (-1.2, 1, -1.2, 1). The
 * minimum is (1, ..., 1) with f = 0. Both minimisers run to a simplex of
 * 1e-12 in x (ours: the default xtol; GSL: size 1e-12), which with f* = 0
 * (no cancellation against a large f) fixes x far below 1e-6, our
 * tolerance on the truth and on the gap between the two. (At n = 5 from
 * this start GSL ends in the chained form's local minimum, f = 3.93,
 * while ours finds the global one, so n = 5 is not a common reference.)
 */
static void rosenbrock_minimum_agrees_with_gsl(void **state)
{
    int n;
    (void)state;
    for (n = 2; n <= 4; n++) {
        double x[MAXN], xg[MAXN];
        rectcal_nm_report_t rep;
        rectcal_nm_params_t p = rectcal_nm_params_default();
        obj_t o;
        int i;
        char what[64];

        for (i = 0; i < n; i++)
            x[i] = xg[i] = (i % 2 == 0) ? -1.2 : 1.0;
        p.max_evals = 20000;
        obj_init(&o, n);
        assert_status(run(x, &rep, n, rosenbrock, &o, &p), RECTCAL_OK);
        snprintf(what, sizeof(what), "rosenbrock n=%d ours", n);
        print_report(what, &rep);
        assert_int_equal(rep.evals, o.calls);
        obj_init(&o, n);
        gsl_minimize(xg, n, rosenbrock, &o, p.step, 1e-12);
        printf("rosenbrock n=%d: gsl %d evals, f %.3g\n", n, o.calls, rosenbrock_raw(xg, n));
        for (i = 0; i < n; i++) {
            snprintf(what, sizeof(what), "rosenbrock n=%d x[%d] ours vs truth", n, i);
            assert_near(x[i], 1.0, 1e-6, what);
            snprintf(what, sizeof(what), "rosenbrock n=%d x[%d] gsl vs truth", n, i);
            assert_near(xg[i], 1.0, 1e-6, what);
            snprintf(what, sizeof(what), "rosenbrock n=%d x[%d] ours vs gsl", n, i);
            assert_near(x[i], xg[i], 1e-6, what);
        }
        assert_true(rep.f <= 1e-12);
    }
}

/*
 * Shifted, scaled quadratics f = 3 + sum w_i (x_i - c_i)^2, n = 1..8, with
 * weights spanning 1..64 and centres away from the start. The default stop
 * (spread <= 1e-15 * 3) leaves sum w_i dx_i^2 of order 1e-15, so each x_i
 * is within sqrt(3e-15 / w_i) < 1e-7 of c_i. GSL runs to a size of 1e-7
 * (rounding of f near 3 stalls it not far below sqrt(eps 3) = 2.6e-8).
 * Tolerance 1e-6 on truth and on each other; f to 1e-14 relative.
 */
static void shifted_quadratic_minimum_agrees_with_gsl(void **state)
{
    static const int dims[] = {1, 2, 3, 5, 8};
    size_t d;
    (void)state;
    for (d = 0; d < sizeof(dims) / sizeof(dims[0]); d++) {
        int n = dims[d], i;
        double x[MAXN], xg[MAXN];
        rectcal_nm_report_t rep;
        obj_t o, og;
        char what[64];

        obj_init(&o, n);
        o.f0 = 3.0;
        for (i = 0; i < n; i++) {
            o.c[i] = 0.7 * i - 1.3 + 0.01 * n;
            o.w[i] = (double)(1 << (i % 7));
            x[i] = xg[i] = 0.25 * (i % 3);
        }
        og = o;
        assert_status(run(x, &rep, n, quadratic, &o, NULL), RECTCAL_OK);
        snprintf(what, sizeof(what), "quadratic n=%d ours", n);
        print_report(what, &rep);
        gsl_minimize(xg, n, quadratic, &og, 0.05, 1e-7);
        printf("quadratic n=%d: gsl %d evals\n", n, og.calls);
        for (i = 0; i < n; i++) {
            snprintf(what, sizeof(what), "quadratic n=%d x[%d] ours vs truth", n, i);
            assert_near(x[i], o.c[i], 1e-6, what);
            snprintf(what, sizeof(what), "quadratic n=%d x[%d] gsl vs truth", n, i);
            assert_near(xg[i], o.c[i], 1e-6, what);
            snprintf(what, sizeof(what), "quadratic n=%d x[%d] ours vs gsl", n, i);
            assert_near(x[i], xg[i], 1e-6, what);
        }
        assert_rel(rep.f, 3.0, 1e-14, "quadratic minimum value");
        assert_near(rep.f, quadratic_raw(x, &o), 0.0, "report.f is f(x)");
    }
}

/* ---- the rules, one step at a time (1-D, worked by hand) ---------------- */

/* Values from a table, for traces with chosen values at chosen points;
 * a call anywhere else fails the test (so a wrong rule is caught). */
typedef struct {
    obj_t o;
    int m;
    double at[8][2], val[8];
} table_t;

static double table_cost(const double *x, void *ctx)
{
    table_t *t = ctx;
    int i;
    for (i = 0; i < t->m; i++)
        if (x[0] == t->at[i][0] && (t->o.n == 1 || x[1] == t->at[i][1]))
            return obj_seen(&t->o, t->val[i]);
    fail_msg("table cost called at unexpected x = (%.17g, %.17g)", x[0],
             t->o.n > 1 ? x[1] : 0.0);
    return 0.0;
}

/* A 1-D table: points a[], values v[]. */
static void table1(table_t *t, int m, const double *a, const double *v)
{
    int i;
    memset(t, 0, sizeof(*t));
    t->m = m;
    for (i = 0; i < m; i++) {
        t->at[i][0] = a[i];
        t->val[i] = v[i];
    }
}

/* Start x0 = 0, step 0.5: the simplex {0, 0.5}. One iteration, then the
 * cap (n + 1 + evals of one step) stops it and x is the best point. */
static void one_step(double *x, rectcal_nm_report_t *rep, table_t *t, int evals)
{
    rectcal_nm_params_t p = rectcal_nm_params_default();
    p.step = 0.5;
    p.max_evals = evals;
    x[0] = 0.0;
    t->o.n = 1;
    t->o.lowest = HUGE_VAL;
    assert_status(rectcal_nm_minimize(x, rep, 1, table_cost, t, &p, scratch,
                                      rectcal_nm_scratch_size(1)),
                  RECTCAL_ERR_NOT_CONVERGED);
    print_report("one step", rep);
    assert_int_equal(rep->evals, evals);
    assert_int_equal(rep->stop, RECTCAL_NM_STOP_MAX_EVALS);
}

/* f(0) = 1, f(0.5) = 0.25: x_1 = 0.5, xbar = 0.5, x_r = 1 with f_r = 0 <
 * f_1: expand to x_e = 1.5; f_e = 0.25 >= f_r, so x_r is kept (Lagarias'
 * greedy minimisation, not greedy expansion). */
static void expansion_keeps_reflection_when_not_better(void **state)
{
    table_t t;
    static const double a[] = {0.0, 0.5, 1.0, 1.5}, v[] = {1.0, 0.25, 0.0, 0.25};
    double x[1];
    rectcal_nm_report_t rep;
    (void)state;
    table1(&t, 4, a, v);
    one_step(x, &rep, &t, 4);
    assert_int_equal(rep.iterations, 1);
    assert_near(x[0], 1.0, 0.0, "x after reflection");
    /* The next simplex is {1, 0.5}: D = 0.5 was measured before the cap. */
    assert_near(rep.diameter, 0.5, 0.0, "D of {1, 0.5}");
}

/* f(0) = 9, f(0.5) = 6.25, f(1) = 4, f(1.5) = 2.25: the expansion wins. */
static void expansion_accepted_when_better(void **state)
{
    table_t t;
    static const double a[] = {0.0, 0.5, 1.0, 1.5}, v[] = {9.0, 6.25, 4.0, 2.25};
    double x[1];
    rectcal_nm_report_t rep;
    (void)state;
    table1(&t, 4, a, v);
    one_step(x, &rep, &t, 4);
    assert_int_equal(rep.iterations, 1);
    assert_near(x[0], 1.5, 0.0, "x after expansion");
    assert_near(rep.diameter, 1.0, 0.0, "D of {1.5, 0.5}");
}

/* f(0) = 0.04 < f(0.5) = 0.49; x_r = -0.5 with f_r = 0.09, between f_n =
 * f_1 and f_{n+1}: outside contraction to -0.25 (f = 0.0025 <= f_r). */
static void outside_contraction(void **state)
{
    table_t t;
    static const double a[] = {0.0, 0.5, -0.5, -0.25}, v[] = {0.04, 0.49, 0.09, 0.0025};
    double x[1];
    rectcal_nm_report_t rep;
    (void)state;
    table1(&t, 4, a, v);
    one_step(x, &rep, &t, 4);
    assert_near(x[0], -0.25, 0.0, "x after outside contraction");
    assert_near(rep.diameter, 0.25, 0.0, "D of {-0.25, 0}");
}

/* f(0) = 0.04, f(0.5) = 0.09, x_r = -0.5 with f_r = 0.49 >= f_{n+1}: inside
 * contraction to 0.25 (f = 0.0025 < f_{n+1}). */
static void inside_contraction(void **state)
{
    table_t t;
    static const double a[] = {0.0, 0.5, -0.5, 0.25}, v[] = {0.04, 0.09, 0.49, 0.0025};
    double x[1];
    rectcal_nm_report_t rep;
    (void)state;
    table1(&t, 4, a, v);
    one_step(x, &rep, &t, 4);
    assert_near(x[0], 0.25, 0.0, "x after inside contraction");
    assert_near(rep.diameter, 0.25, 0.0, "D of {0.25, 0}");
}

/* f(0) = 0, f(0.5) = 1, f(-0.5) = 2, f(0.25) = 5: the inside contraction
 * fails (5 >= 1), so the simplex shrinks to {0, 0.25}, evaluating 0.25
 * again: 5 evaluations, one iteration, D = 0.25. */
static void failed_contraction_shrinks(void **state)
{
    table_t t;
    static const double a[] = {0.0, 0.5, -0.5, 0.25}, v[] = {0.0, 1.0, 2.0, 5.0};
    double x[1];
    rectcal_nm_report_t rep;
    (void)state;
    table1(&t, 4, a, v);
    one_step(x, &rep, &t, 5);
    assert_int_equal(rep.iterations, 1);
    assert_near(x[0], 0.0, 0.0, "x_1 kept by the shrink");
    assert_near(rep.diameter, 0.25, 0.0, "D after the shrink");
    assert_near(rep.spread, 5.0, 0.0, "S after the shrink");
}

/* 2-D, step 0.5: f(0,0) = f(0.5,0) = 1, f(0,0.5) = 3. The tie keeps the
 * older vertex (0,0) first. x_r = (0.5,-0.5) (f 5 >= f_3) and x_cc =
 * (0.125,0.25) (f 4 >= f_3) fail, so the simplex shrinks towards x_1: to
 * (0.25,0) and (0,0.25), both f 2. Had the tie gone the other way, the
 * shrink would go towards (0.5,0) and evaluate (0.25,0.25), which the
 * table refuses. */
static void ties_keep_the_older_vertex_first(void **state)
{
    static const double pts[7][2] = {{0, 0},       {0.5, 0},  {0, 0.5}, {0.5, -0.5},
                                     {0.125, 0.25}, {0.25, 0}, {0, 0.25}};
    static const double val[7] = {1, 1, 3, 5, 4, 2, 2};
    rectcal_nm_params_t p = rectcal_nm_params_default();
    rectcal_nm_report_t rep;
    double x[2] = {0.0, 0.0};
    table_t t;
    int i;
    (void)state;
    memset(&t, 0, sizeof(t));
    t.m = 7;
    t.o.n = 2;
    for (i = 0; i < 7; i++) {
        t.at[i][0] = pts[i][0];
        t.at[i][1] = pts[i][1];
        t.val[i] = val[i];
    }
    p.step = 0.5;
    p.max_evals = 7;
    assert_status(rectcal_nm_minimize(x, &rep, 2, table_cost, &t, &p, scratch,
                                      rectcal_nm_scratch_size(2)),
                  RECTCAL_ERR_NOT_CONVERGED);
    print_report("ties", &rep);
    assert_int_equal(rep.iterations, 1);
    assert_int_equal(rep.evals, 7);
    assert_near(x[0], 0.0, 0.0, "x_1 after the shrink, u");
    assert_near(x[1], 0.0, 0.0, "x_1 after the shrink, v");
    assert_near(rep.diameter, 0.25, 0.0, "D after the shrink");
    assert_near(rep.spread, 1.0, 0.0, "S after the shrink");
}

/* ---- stop reasons --------------------------------------------------------- */

static void quad2(obj_t *o, double f0)
{
    obj_init(o, 2);
    o->f0 = f0;
    o->c[0] = 0.3;
    o->c[1] = -0.2;
    o->w[0] = 1.0;
    o->w[1] = 4.0;
}

/* ftol off: only the diameter can stop it, and D <= xtol_abs then holds. */
static void stops_on_xtol_with_diameter_below_it(void **state)
{
    rectcal_nm_params_t p = rectcal_nm_params_default();
    rectcal_nm_report_t rep;
    double x[2] = {1.0, 1.0};
    obj_t o;
    (void)state;
    quad2(&o, 1.0);
    p.xtol_abs = 1e-6;
    p.ftol_rel = 0.0;
    assert_status(run(x, &rep, 2, quadratic, &o, &p), RECTCAL_OK);
    print_report("xtol", &rep);
    assert_int_equal(rep.stop, RECTCAL_NM_STOP_XTOL);
    assert_true(rep.diameter <= 1e-6);
    assert_true(rep.spread > 0.0);
    /* The best vertex is within D (max norm) of every vertex, and the
     * minimiser lies inside a simplex this small only approximately:
     * 10 D is a loose, safe bound for a quadratic this well conditioned. */
    assert_near(x[0], 0.3, 1e-5, "x0 at xtol");
    assert_near(x[1], -0.2, 1e-5, "x1 at xtol");
}

/* xtol off: the relative spread stops it; S <= ftol_rel |f_1| then holds. */
static void stops_on_ftol_with_spread_below_it(void **state)
{
    rectcal_nm_params_t p = rectcal_nm_params_default();
    rectcal_nm_report_t rep;
    double x[2] = {1.0, 1.0};
    obj_t o;
    (void)state;
    quad2(&o, 2.0);
    p.xtol_abs = 0.0;
    p.ftol_rel = 1e-10;
    assert_status(run(x, &rep, 2, quadratic, &o, &p), RECTCAL_OK);
    print_report("ftol_rel", &rep);
    assert_int_equal(rep.stop, RECTCAL_NM_STOP_FTOL);
    assert_true(rep.spread <= 1e-10 * fabs(rep.f));
    assert_true(rep.diameter > 0.0);
    /* S ~ w dx^2 <= 2e-10: x within about sqrt(2e-10) = 1.4e-5. */
    assert_near(x[0], 0.3, 1e-4, "x0 at ftol");
    assert_near(rep.f, 2.0, 2e-10, "f at ftol");
}

/* A minimum at f = 0 defeats a relative tolerance; ftol_abs catches it. */
static void stops_on_ftol_abs_at_a_zero_minimum(void **state)
{
    rectcal_nm_params_t p = rectcal_nm_params_default();
    rectcal_nm_report_t rep;
    double x[2] = {1.0, 1.0};
    obj_t o;
    (void)state;
    quad2(&o, 0.0);
    p.xtol_abs = 0.0;
    p.ftol_rel = 0.0;
    p.ftol_abs = 1e-20;
    assert_status(run(x, &rep, 2, quadratic, &o, &p), RECTCAL_OK);
    print_report("ftol_abs", &rep);
    assert_int_equal(rep.stop, RECTCAL_NM_STOP_FTOL);
    assert_true(rep.spread <= 1e-20);
    assert_near(x[1], -0.2, 1e-9, "x1 at ftol_abs"); /* 4 dx^2 <= 1e-20 */
}

/* Equal values everywhere: S = 0 at the start simplex. */
static void flat_cost_stops_on_ftol_at_once(void **state)
{
    rectcal_nm_report_t rep;
    double x[3] = {1.0, 2.0, 3.0};
    obj_t o;
    (void)state;
    obj_init(&o, 3);
    assert_status(run(x, &rep, 3, flat_cost, &o, NULL), RECTCAL_OK);
    assert_int_equal(rep.stop, RECTCAL_NM_STOP_FTOL);
    assert_int_equal(rep.iterations, 0);
    assert_int_equal(rep.evals, 4);
    assert_near(x[0], 1.0, 0.0, "x kept on a flat cost");
}

/* The cap stops it mid-run: NOT_CONVERGED, exactly max_evals calls, and x
 * is the best point the cost ever returned (also mid-iteration). */
static void stops_at_max_evals_with_the_best_point_seen(void **state)
{
    int cap;
    (void)state;
    for (cap = 3; cap <= 80; cap++) {
        rectcal_nm_params_t p = rectcal_nm_params_default();
        rectcal_nm_report_t rep;
        double x[2] = {-1.2, 1.0};
        obj_t o;
        obj_init(&o, 2);
        p.max_evals = cap;
        assert_status(run(x, &rep, 2, rosenbrock, &o, &p), RECTCAL_ERR_NOT_CONVERGED);
        assert_int_equal(rep.stop, RECTCAL_NM_STOP_MAX_EVALS);
        assert_int_equal(rep.evals, cap);
        assert_int_equal(o.calls, cap);
        assert_near(rep.f, o.lowest, 0.0, "report.f is the lowest value seen");
        assert_near(rosenbrock_raw(x, 2), o.lowest, 0.0, "x is the best point seen");
    }
}

static void nonfinite_start_is_reported(void **state)
{
    rectcal_nm_report_t rep;
    double x[2] = {0.5, -0.5};
    obj_t o;
    (void)state;
    obj_init(&o, 2);
    assert_status(run(x, &rep, 2, nan_cost, &o, NULL), RECTCAL_ERR_NONFINITE);
    assert_int_equal(rep.stop, RECTCAL_NM_STOP_NONFINITE);
    assert_int_equal(rep.evals, 1);
    assert_int_equal(o.calls, 1);
    assert_near(x[0], 0.5, 0.0, "x unchanged");
    assert_true(rep.f == HUGE_VAL);

    /* A start outside the domain of x - log x (log of a negative: NaN). */
    x[0] = -1.0;
    obj_init(&o, 1);
    assert_status(run(x, &rep, 1, log_barrier, &o, NULL), RECTCAL_ERR_NONFINITE);
    assert_int_equal(rep.stop, RECTCAL_NM_STOP_NONFINITE);

    /* A non-finite coordinate: refused before the cost is called. */
    x[0] = NAN;
    obj_init(&o, 2);
    assert_status(run(x, &rep, 2, quadratic, &o, NULL), RECTCAL_ERR_NONFINITE);
    assert_int_equal(o.calls, 0);
    assert_int_equal(rep.stop, RECTCAL_NM_STOP_NONFINITE);
}

/* ---- costs with a domain ---------------------------------------------------- */

/* x - log x from 0.03 with step -0.05: the second vertex, -0.02, has a NaN
 * cost; it is rejected as +inf and the minimiser still finds x = 1 (f = 1:
 * to 1e-6 as in the quadratic tests, curvature 1 at the minimum). */
static void nan_outside_the_domain_is_rejected(void **state)
{
    rectcal_nm_params_t p = rectcal_nm_params_default();
    rectcal_nm_report_t rep;
    double x[1] = {0.03};
    obj_t o;
    (void)state;
    obj_init(&o, 1);
    p.step = -0.05;
    assert_status(run(x, &rep, 1, log_barrier, &o, &p), RECTCAL_OK);
    print_report("log barrier", &rep);
    assert_near(x[0], 1.0, 1e-6, "argmin of x - log x");
    assert_near(rep.f, 1.0, 1e-14, "min of x - log x");
}

/* Rosenbrock returning HUGE_VAL outside the disc |x|^2 <= 2.5: the
 * minimum (1, 1) is inside (|x|^2 = 2) and so is the start (-1.2, 1)
 * (2.44), but the banana valley between them leaves the disc, so the
 * simplex keeps meeting +inf. Same answer as unconstrained, to 1e-6. */
static void huge_val_outside_the_domain_is_rejected(void **state)
{
    rectcal_nm_params_t p = rectcal_nm_params_default();
    rectcal_nm_report_t rep;
    double x[2] = {-1.2, 1.0};
    obj_t o;
    (void)state;
    obj_init(&o, 2);
    o.domain_r2 = 2.5;
    p.max_evals = 20000;
    assert_status(run(x, &rep, 2, rosenbrock, &o, &p), RECTCAL_OK);
    print_report("rosenbrock in a disc", &rep);
    assert_near(x[0], 1.0, 1e-6, "x0");
    assert_near(x[1], 1.0, 1e-6, "x1");
    assert_true(o.lowest < HUGE_VAL);
}

/* ---- the contract ------------------------------------------------------------ */

static void scratch_too_small_is_a_memory_error(void **state)
{
    int n;
    (void)state;
    for (n = 1; n <= MAXN; n++) {
        double x[MAXN] = {0};
        rectcal_nm_report_t rep;
        obj_t o;
        size_t need = rectcal_nm_scratch_size(n);
        obj_init(&o, n);
        assert_true(need > 0);
        assert_status(rectcal_nm_minimize(x, &rep, n, quadratic, &o, NULL, scratch, need - 1),
                      RECTCAL_ERR_MEMORY);
        assert_int_equal(o.calls, 0);
    }
}

static void bad_arguments_are_refused(void **state)
{
    rectcal_nm_params_t p;
    double x[MAXN + 1] = {0};
    obj_t o;
    (void)state;
    obj_init(&o, 2);
    assert_int_equal(rectcal_nm_scratch_size(0), 0);
    assert_int_equal(rectcal_nm_scratch_size(-1), 0);
    assert_int_equal(rectcal_nm_scratch_size(MAXN + 1), 0);
    assert_status(rectcal_nm_minimize(x, NULL, 0, quadratic, &o, NULL, scratch, sizeof(scratch)),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_nm_minimize(x, NULL, MAXN + 1, quadratic, &o, NULL, scratch,
                                      sizeof(scratch)),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_nm_minimize(NULL, NULL, 2, quadratic, &o, NULL, scratch,
                                      sizeof(scratch)),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_nm_minimize(x, NULL, 2, NULL, &o, NULL, scratch, sizeof(scratch)),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_nm_minimize(x, NULL, 2, quadratic, &o, NULL, NULL, sizeof(scratch)),
                  RECTCAL_ERR_ARGUMENT);

    p = rectcal_nm_params_default();
    p.step = 0.0;
    assert_status(run(x, NULL, 2, quadratic, &o, &p), RECTCAL_ERR_ARGUMENT);
    p.step = NAN;
    assert_status(run(x, NULL, 2, quadratic, &o, &p), RECTCAL_ERR_ARGUMENT);
    p = rectcal_nm_params_default();
    p.xtol_abs = -1.0;
    assert_status(run(x, NULL, 2, quadratic, &o, &p), RECTCAL_ERR_ARGUMENT);
    p = rectcal_nm_params_default();
    p.ftol_rel = NAN;
    assert_status(run(x, NULL, 2, quadratic, &o, &p), RECTCAL_ERR_ARGUMENT);
    p = rectcal_nm_params_default();
    p.ftol_abs = -1.0;
    assert_status(run(x, NULL, 2, quadratic, &o, &p), RECTCAL_ERR_ARGUMENT);
    p = rectcal_nm_params_default();
    p.max_evals = 2; /* the start simplex of n = 2 needs 3 */
    assert_status(run(x, NULL, 2, quadratic, &o, &p), RECTCAL_ERR_ARGUMENT);
    assert_int_equal(o.calls, 0);
}

static void defaults_are_method_md_section_7(void **state)
{
    rectcal_nm_params_t p = rectcal_nm_params_default();
    (void)state;
    assert_near(p.step, 0.05, 0.0, "step");
    assert_near(p.xtol_abs, 1e-12, 0.0, "xtol_abs");
    assert_near(p.ftol_rel, 1e-15, 0.0, "ftol_rel");
    assert_near(p.ftol_abs, 0.0, 0.0, "ftol_abs");
    assert_int_equal(p.max_evals, 2000);
    assert_string_equal(rectcal_nm_stop_name(RECTCAL_NM_STOP_XTOL), "xtol");
    assert_string_equal(rectcal_nm_stop_name(RECTCAL_NM_STOP_FTOL), "ftol");
    assert_string_equal(rectcal_nm_stop_name(RECTCAL_NM_STOP_MAX_EVALS), "max_evals");
    assert_string_equal(rectcal_nm_stop_name(RECTCAL_NM_STOP_NONFINITE), "nonfinite");
    assert_string_equal(rectcal_nm_stop_name((rectcal_nm_stop_t)99), "unknown");
}

/* Scratch at every misalignment gives bit-identical results, and not one
 * byte past the stated size is touched. */
static void scratch_of_any_alignment_and_exact_size(void **state)
{
    static unsigned char buf[4096];
    double ref[5] = {0};
    int off, n = 5;
    size_t need = rectcal_nm_scratch_size(n), k;
    (void)state;
    for (off = 0; off < 8; off++) {
        double x[5] = {0.1, 0.2, 0.3, 0.4, 0.5};
        rectcal_nm_report_t rep;
        obj_t o;
        obj_init(&o, n);
        o.f0 = 1.0;
        for (k = 0; k < 5; k++) {
            o.c[k] = -0.5 + 0.3 * (double)k;
            o.w[k] = 1.0 + (double)k;
        }
        memset(buf, 0xA5, sizeof(buf));
        assert_status(rectcal_nm_minimize(x, &rep, n, quadratic, &o, NULL, buf + off, need),
                      RECTCAL_OK);
        for (k = 0; k < (size_t)off; k++)
            assert_int_equal(buf[k], 0xA5);
        for (k = (size_t)off + need; k < sizeof(buf); k++)
            assert_int_equal(buf[k], 0xA5);
        if (off == 0)
            memcpy(ref, x, sizeof(ref));
        assert_memory_equal(x, ref, sizeof(ref));
    }
}

/* The cost itself runs a minimisation (its own scratch): no shared state.
 *   inner(y; x) = exp(y - x) - (y - x), minimum 1 at y = x;
 *   outer(x) = min_y inner(y; x) + (x - 2)^2 + 0.1 (x - 2)^3,
 * a local minimum 1 at x = 2 (curvature 2). Both are asymmetric about
 * their minima, so no simplex straddles one with equal values (see
 * spread_rule_stops_on_a_straddled_symmetric_minimum). */
typedef struct {
    double x;
} nest_t;

static double inner_cost(const double *y, void *ctx)
{
    const nest_t *s = ctx;
    return exp(y[0] - s->x) - (y[0] - s->x);
}

static double outer_cost(const double *x, void *ctx)
{
    unsigned char mem[256];
    nest_t s;
    double y[1] = {0.0}, d = x[0] - 2.0;
    rectcal_nm_report_t rep;
    (void)ctx;
    s.x = x[0];
    if (rectcal_nm_minimize(y, &rep, 1, inner_cost, &s, NULL, mem, sizeof(mem)) != RECTCAL_OK)
        return NAN;
    return rep.f + d * d + 0.1 * d * d * d;
}

static void nested_minimisation_is_reentrant(void **state)
{
    double x[1] = {0.0};
    rectcal_nm_report_t rep;
    (void)state;
    assert_true(rectcal_nm_scratch_size(1) <= 256);
    assert_status(rectcal_nm_minimize(x, &rep, 1, outer_cost, NULL, NULL, scratch,
                                      rectcal_nm_scratch_size(1)),
                  RECTCAL_OK);
    print_report("nested", &rep);
    /* The inner minimum is 1 to about 1e-15 (its own spread rule), so the
     * outer x is as in the quadratic tests: within 1e-6 of 2. */
    assert_near(x[0], 2.0, 1e-6, "outer argmin");
    assert_near(rep.f, 1.0, 1e-12, "outer minimum");
}

/*
 * A documented limit of the spread rule (nm.h): f = 1 + (x - 2)^2 from 0
 * with step 0.05 reaches the simplex {1.95, 2.05}, whose values agree to
 * one ulp (S = 2.2e-16 <= 1e-15 f), so FTOL stops 0.05 from the minimum.
 * With ftol_rel = ftol_abs = 0 the spread rule fires only on values that
 * are exactly equal, which here happens once (x - 2)^2 is below the
 * rounding of f = 1, a few 1e-9 from the minimum. Callers whose cost may
 * be symmetric about its minimum on the step lattice should set the
 * tolerances so, or restart from the result.
 */
static void spread_rule_stops_on_a_straddled_symmetric_minimum(void **state)
{
    rectcal_nm_params_t p = rectcal_nm_params_default();
    rectcal_nm_report_t rep;
    double x[1] = {0.0};
    obj_t o;
    (void)state;
    obj_init(&o, 1);
    o.f0 = 1.0;
    o.c[0] = 2.0;
    o.w[0] = 1.0;
    assert_status(run(x, &rep, 1, quadratic, &o, &p), RECTCAL_OK);
    print_report("straddled, spread rule on", &rep);
    assert_int_equal(rep.stop, RECTCAL_NM_STOP_FTOL);
    assert_true(rep.spread <= 1e-15 * rep.f);
    assert_near(rep.diameter, 0.1, 1e-12, "D of {1.95, 2.05}");
    assert_near(fabs(x[0] - 2.0), 0.05, 1e-12, "distance from the minimum");

    x[0] = 0.0;
    p.ftol_rel = 0.0;
    assert_status(run(x, &rep, 1, quadratic, &o, &p), RECTCAL_OK);
    print_report("straddled, spread rule at 0", &rep);
    assert_near(x[0], 2.0, 1e-6, "argmin with ftol 0");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(rosenbrock_minimum_agrees_with_gsl),
        cmocka_unit_test(shifted_quadratic_minimum_agrees_with_gsl),
        cmocka_unit_test(expansion_keeps_reflection_when_not_better),
        cmocka_unit_test(expansion_accepted_when_better),
        cmocka_unit_test(outside_contraction),
        cmocka_unit_test(inside_contraction),
        cmocka_unit_test(failed_contraction_shrinks),
        cmocka_unit_test(ties_keep_the_older_vertex_first),
        cmocka_unit_test(stops_on_xtol_with_diameter_below_it),
        cmocka_unit_test(stops_on_ftol_with_spread_below_it),
        cmocka_unit_test(stops_on_ftol_abs_at_a_zero_minimum),
        cmocka_unit_test(flat_cost_stops_on_ftol_at_once),
        cmocka_unit_test(stops_at_max_evals_with_the_best_point_seen),
        cmocka_unit_test(nonfinite_start_is_reported),
        cmocka_unit_test(nan_outside_the_domain_is_rejected),
        cmocka_unit_test(huge_val_outside_the_domain_is_rejected),
        cmocka_unit_test(scratch_too_small_is_a_memory_error),
        cmocka_unit_test(bad_arguments_are_refused),
        cmocka_unit_test(defaults_are_method_md_section_7),
        cmocka_unit_test(scratch_of_any_alignment_and_exact_size),
        cmocka_unit_test(nested_minimisation_is_reentrant),
        cmocka_unit_test(spread_rule_stops_on_a_straddled_symmetric_minimum),
    };
    gsl_set_error_handler_off();
    return cmocka_run_group_tests(tests, NULL, NULL);
}
