/*
 * gn.c: damped Gauss-Newton on accumulated normal equations (gn.h).
 */
#include <math.h>
#include <string.h>

#include "gn.h"
#include "linalg.h"

#define GN_MU0 1e-10
#define GN_MU_MAX 1e12

rectcal_gn_params_t rectcal_gn_params_default(void)
{
    rectcal_gn_params_t p;
    p.max_iter = 100;
    p.xtol = 1e-14;
    return p;
}

void rectcal_gn_acc_add(rectcal_gn_acc_t *acc, double r, const double *j)
{
    int a, b, p = acc->p;
    for (a = 0; a < p; a++) {
        acc->jtr[a] += j[a] * r;
        for (b = 0; b <= a; b++)
            acc->jtj[a * p + b] += j[a] * j[b];
    }
    acc->cost += r * r;
    acc->m++;
}

static int evaluate(rectcal_gn_acc_t *acc, const double *x, int p, rectcal_gn_fn fn, void *ctx)
{
    int a, b;
    memset(acc, 0, sizeof(*acc));
    acc->p = p;
    if (fn(acc, x, ctx) != 0 || !isfinite(acc->cost))
        return -1;
    for (a = 0; a < p; a++)
        for (b = a + 1; b < p; b++)
            acc->jtj[a * p + b] = acc->jtj[b * p + a];
    return 0;
}

rectcal_status_t rectcal_gn_solve(double *x, double *cost, int p, rectcal_gn_fn fn, void *ctx,
                                  const double *scale, const rectcal_gn_params_t *params)
{
    rectcal_gn_params_t prm = params ? *params : rectcal_gn_params_default();
    rectcal_gn_acc_t cur, trial;
    double mu = GN_MU0, a[RECTCAL_GN_MAX_P * RECTCAL_GN_MAX_P], dx[RECTCAL_GN_MAX_P],
           xt[RECTCAL_GN_MAX_P];
    int it, i, j;

    if (p < 1 || p > RECTCAL_GN_MAX_P || !x || !fn)
        return RECTCAL_ERR_ARGUMENT;
    if (evaluate(&cur, x, p, fn, ctx) != 0)
        return RECTCAL_ERR_NO_SOLUTION;

    for (it = 0; it < prm.max_iter; it++) {
        int small = 1;
        if (cur.cost == 0.0)
            break;
        for (i = 0; i < p; i++) {
            for (j = 0; j < p; j++)
                a[i * p + j] = cur.jtj[i * p + j];
            /* Marquardt's scaling; a zero column (a parameter the residuals
             * do not see) gets a unit diagonal so the system stays SPD. */
            a[i * p + i] += mu * (cur.jtj[i * p + i] > 0.0 ? cur.jtj[i * p + i] : 1.0);
            dx[i] = -cur.jtr[i];
        }
        if (rectcal_la_cholesky(a, p) != 0) {
            mu *= 10.0;
            if (mu > GN_MU_MAX)
                break;
            continue;
        }
        rectcal_la_cholesky_solve(a, p, dx);
        for (i = 0; i < p; i++) {
            double s = scale ? scale[i] : 1.0;
            xt[i] = x[i] + dx[i];
            if (!(fabs(dx[i]) <= prm.xtol * (fabs(x[i]) + s)))
                small = 0;
        }
        if (evaluate(&trial, xt, p, fn, ctx) == 0 && trial.cost <= cur.cost) {
            memcpy(x, xt, sizeof(double) * (size_t)p);
            cur = trial;
            mu = mu / 10.0 > GN_MU0 ? mu / 10.0 : GN_MU0;
            if (small)
                goto done;
        } else {
            if (small) /* the step is already below the test: x is it */
                goto done;
            mu *= 10.0;
            if (mu > GN_MU_MAX)
                break;
        }
    }
    if (cur.cost != 0.0) {
        if (cost)
            *cost = cur.cost;
        return RECTCAL_ERR_NOT_CONVERGED;
    }
done:
    if (cost)
        *cost = cur.cost;
    return RECTCAL_OK;
}
