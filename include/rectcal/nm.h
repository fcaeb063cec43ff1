/*
 * rectcal/nm.h: a small Nelder-Mead simplex minimiser in caller memory.
 *
 * Nelder, J. A. and Mead, R., "A simplex method for function minimization",
 * The Computer Journal 7(4):308-313, 1965; with the coefficients and the
 * ordering and tie rules of Lagarias, Reeds, Wright and Wright, "Convergence
 * properties of the Nelder-Mead simplex method in low dimensions", SIAM J.
 * Optim. 9(1):112-147, 1998.
 *
 *   size_t bytes = rectcal_nm_scratch_size(n);      // e.g. a static buffer
 *   rectcal_nm_params_t p = rectcal_nm_params_default();
 *   rectcal_nm_report_t rep;
 *   st = rectcal_nm_minimize(x, &rep, n, cost, ctx, &p, scratch, bytes);
 *
 * Nothing is allocated; all state lives in the scratch (any alignment) and
 * on a small, fixed stack frame. Reentrant: the cost may itself run another
 * minimisation with its own scratch.
 *
 * Stopping rules, tested in this order before every iteration, with the
 * vertices x_1..x_{n+1} ordered so that f_1 <= ... <= f_{n+1}:
 *   XTOL       D = max_{i,j} |x_{i,j} - x_{1,j}| <= xtol_abs
 *              (D is the simplex's radius about its best vertex in the max
 *              norm; the diameter lies between D and 2D)
 *   FTOL       S = f_{n+1} - f_1 <= ftol_rel * |f_1|   or   S <= ftol_abs
 *              (S is +inf while any vertex has a non-finite value)
 *   MAX_EVALS  the next evaluation would be number max_evals + 1; this is
 *              also checked inside an iteration, so evals <= max_evals always
 * A limit of the FTOL rule: a simplex that straddles a minimum about which
 * the cost is symmetric can have equal values far from it (1-D: {1.95,
 * 2.05} around 2). With ftol_rel = ftol_abs = 0 FTOL fires only on values
 * that are exactly equal; a restart from the result also catches it.
 */
#ifndef RECTCAL_NM_H
#define RECTCAL_NM_H

#include "rectcal/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The largest dimension rectcal_nm_minimize takes. */
#define RECTCAL_NM_MAX_N 16

/* The objective: f(x), x of length n. A non-finite value counts as +inf
 * (the point is rejected), so a cost may return HUGE_VAL outside its domain. */
typedef double (*rectcal_nm_fn)(const double *x, void *ctx);

typedef enum {
    RECTCAL_NM_STOP_XTOL,      /* simplex diameter <= xtol_abs */
    RECTCAL_NM_STOP_FTOL,      /* f_worst - f_best <= ftol_rel * |f_best| (or <= ftol_abs) */
    RECTCAL_NM_STOP_MAX_EVALS, /* evaluation cap reached before either tolerance */
    RECTCAL_NM_STOP_NONFINITE  /* the start point's value is not finite */
} rectcal_nm_stop_t;

/* "xtol", "ftol", "max_evals", "nonfinite"; "unknown" out of range. */
const char *rectcal_nm_stop_name(rectcal_nm_stop_t s);

typedef struct {
    double step;      /* initial simplex edge along each axis, x units, != 0;
                       * METHOD.md §7: 0.05. Vertex i+1 is x0 + step e_i. */
    double xtol_abs;  /* stop when max_i |x_i - x_best| over vertices <= this,
                       * x units, >= 0; 1e-12 */
    double ftol_rel;  /* stop when f_worst - f_best <= ftol_rel |f_best|, >= 0;
                       * 1e-15 (a few ulps: stop when the values agree) */
    double ftol_abs;  /* ... or <= ftol_abs, f units, >= 0 (for minima at
                       * f = 0); 0 */
    int max_evals;    /* cap on objective evaluations, >= n + 1 (the start
                       * simplex); 2000 */
} rectcal_nm_params_t;

rectcal_nm_params_t rectcal_nm_params_default(void);

typedef struct {
    rectcal_nm_stop_t stop;
    int evals;      /* objective evaluations made, <= max_evals */
    int iterations; /* simplex transformations made (reflection, expansion,
                     * contraction or shrink: one each) */
    double f;       /* value at the returned x */
    double diameter; /* D of the last simplex tested (see above); HUGE_VAL if none */
    double spread;   /* S of the last simplex tested; HUGE_VAL while a value is +inf */
} rectcal_nm_report_t;

/* Bytes of scratch for dimension n: (n+1) vertices and their values, four
 * work vectors, the vertex order and slack to align them; 0 when n is
 * outside 1..RECTCAL_NM_MAX_N. 8 ((n+1)^2 + 4n + 1) + (n+1) sizeof(int):
 * 156 bytes at n = 2, 2900 at n = 16 (with a 4-byte int). */
size_t rectcal_nm_scratch_size(int n);

/*
 * Minimise fn from x (length n, 1 <= n <= RECTCAL_NM_MAX_N); x returns the
 * best point evaluated (always the best vertex when a tolerance stopped it).
 * params NULL means rectcal_nm_params_default(); report may be NULL.
 * Returns RECTCAL_OK when a tolerance was met, RECTCAL_ERR_NOT_CONVERGED at
 * the evaluation cap (x is still the best point seen), RECTCAL_ERR_NONFINITE
 * when x or f(x0) is not finite (x unchanged), RECTCAL_ERR_MEMORY when
 * scratch_size < rectcal_nm_scratch_size(n), RECTCAL_ERR_ARGUMENT on NULL
 * x/fn/scratch, n out of range, or a parameter outside the ranges above.
 * The cost is never called on an argument or memory error, and report
 * then says 0 evaluations (its other fields mean nothing).
 */
rectcal_status_t rectcal_nm_minimize(double *x, rectcal_nm_report_t *report, int n,
                                     rectcal_nm_fn fn, void *ctx,
                                     const rectcal_nm_params_t *params, void *scratch,
                                     size_t scratch_size);

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_NM_H */
