/*
 * gn.h (internal to librectcal): a small damped Gauss-Newton
 * (Levenberg-Marquardt) least-squares driver for a handful of parameters.
 *
 * The residual function never stores its Jacobian: it hands each residual
 * row (r_k, dr_k/dx) to an accumulator that keeps J^T J, J^T r and
 * sum r_k^2, so the memory is O(p^2) whatever the number of residuals.
 * Normal equations square the condition number, which only slows the
 * steps' convergence: the fixed point J^T r = 0 is that of the residuals
 * as evaluated, so a consistent (noise-free) problem is still solved to
 * the precision of its residuals.
 *
 * Step: (J^T J + mu diag(J^T J)) dx = -J^T r (Marquardt 1963), mu divided
 * by 10 after an accepted step and multiplied by 10 after a rejected one,
 * starting at 1e-10 (nearly pure Gauss-Newton).
 */
#ifndef RECTCAL_GN_H
#define RECTCAL_GN_H

#include "rectcal/core.h"

#define RECTCAL_GN_MAX_P 6

typedef struct {
    int p;
    double jtj[RECTCAL_GN_MAX_P * RECTCAL_GN_MAX_P];
    double jtr[RECTCAL_GN_MAX_P];
    double cost; /* sum r_k^2 */
    int m;       /* residuals added */
} rectcal_gn_acc_t;

/* Adds one residual r with gradient j (p values). */
void rectcal_gn_acc_add(rectcal_gn_acc_t *acc, double r, const double *j);

/* Evaluates the residuals at x into acc (already cleared). Returns 0, or
 * -1 when x lies outside the function's domain (the step is rejected). */
typedef int (*rectcal_gn_fn)(rectcal_gn_acc_t *acc, const double *x, void *ctx);

typedef struct {
    int max_iter;  /* accepted-or-rejected steps; 100 */
    double xtol;   /* stop when |dx_i| <= xtol (|x_i| + scale_i) for all i; 1e-14 */
} rectcal_gn_params_t;

rectcal_gn_params_t rectcal_gn_params_default(void);

/*
 * Minimises sum r_k(x)^2 from x (p parameters, 1 <= p <= RECTCAL_GN_MAX_P).
 * scale (p values, may be NULL = all 1) is each parameter's typical size,
 * for the step test. *cost (may be NULL) gets the final sum of squares.
 * Returns RECTCAL_OK when the step test or an exact zero cost stopped it,
 * RECTCAL_ERR_NOT_CONVERGED at max_iter or when no damping makes progress
 * with a step still above the test (x is the best point found either way),
 * RECTCAL_ERR_NO_SOLUTION when the start lies outside the domain or has
 * a non-finite cost, RECTCAL_ERR_ARGUMENT for p out of range.
 */
rectcal_status_t rectcal_gn_solve(double *x, double *cost, int p, rectcal_gn_fn fn, void *ctx,
                                  const double *scale, const rectcal_gn_params_t *params);

#endif /* RECTCAL_GN_H */
