/*
 * rectcal/nm.h: a small Nelder-Mead simplex minimiser in caller memory.
 *
 * Nelder, J. A. and Mead, R., "A simplex method for function minimization",
 * The Computer Journal 7(4):308-313, 1965; with the coefficients and the
 * ordering and tie rules of Lagarias, Reeds, Wright and Wright, "Convergence
 * properties of the Nelder-Mead simplex method in low dimensions", SIAM J.
 * Optim. 9(1):112-147, 1998.
 */
#ifndef RECTCAL_NM_H
#define RECTCAL_NM_H

#include "rectcal/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The objective: f(x), x of length n. A non-finite value counts as +inf
 * (the point is rejected), so a cost may return HUGE_VAL outside its domain. */
typedef double (*rectcal_nm_fn)(const double *x, void *ctx);

typedef enum {
    RECTCAL_NM_STOP_XTOL,      /* simplex diameter <= xtol_abs */
    RECTCAL_NM_STOP_FTOL,      /* f_worst - f_best <= ftol_rel * |f_best| (or <= ftol_abs) */
    RECTCAL_NM_STOP_MAX_EVALS, /* evaluation cap reached before either tolerance */
    RECTCAL_NM_STOP_NONFINITE  /* the start point's value is not finite */
} rectcal_nm_stop_t;

const char *rectcal_nm_stop_name(rectcal_nm_stop_t s);

typedef struct {
    double step;      /* initial simplex edge along each axis; METHOD.md §7: 0.05 */
    double xtol_abs;  /* stop when max_i |x_i - x_best| over vertices <= this; 1e-12 */
    double ftol_rel;  /* stop when f_worst - f_best <= ftol_rel |f_best|; 1e-15 */
    double ftol_abs;  /* ... or <= ftol_abs (for minima at f = 0); 0 */
    int max_evals;    /* cap on objective evaluations; 2000 */
} rectcal_nm_params_t;

rectcal_nm_params_t rectcal_nm_params_default(void);

typedef struct {
    rectcal_nm_stop_t stop;
    int evals;      /* objective evaluations made */
    int iterations; /* simplex transformations made */
    double f;       /* value at the returned x */
} rectcal_nm_report_t;

/* Bytes of scratch for dimension n: (n+1) vertices plus work vectors. */
size_t rectcal_nm_scratch_size(int n);

/*
 * Minimise fn from x (length n, 1 <= n <= 16); x returns the best vertex.
 * Returns RECTCAL_OK when a tolerance was met, RECTCAL_ERR_NOT_CONVERGED at
 * the evaluation cap (x is still the best point seen), RECTCAL_ERR_NONFINITE
 * when f(x0) is not finite, RECTCAL_ERR_MEMORY / _ARGUMENT on bad input.
 */
rectcal_status_t rectcal_nm_minimize(double *x, rectcal_nm_report_t *report, int n,
                                     rectcal_nm_fn fn, void *ctx,
                                     const rectcal_nm_params_t *params, void *scratch,
                                     size_t scratch_size);

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_NM_H */
