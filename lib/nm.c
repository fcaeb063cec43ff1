/*
 * nm.c: the Nelder-Mead simplex method (Nelder and Mead 1965) as specified
 * by Lagarias, Reeds, Wright and Wright (1998, §2), in caller scratch.
 *
 * One iteration, with the n+1 vertices ordered f_1 <= f_2 <= ... <= f_{n+1}
 * and xbar = (1/n) sum_{i<=n} x_i the centroid of all but the worst:
 *
 *   reflect   x_r = xbar + rho (xbar - x_{n+1})
 *             f_1 <= f_r < f_n              accept x_r
 *   expand    f_r < f_1:  x_e = xbar + chi (x_r - xbar)
 *             accept x_e if f_e < f_r, else x_r   ("greedy minimisation")
 *   contract  f_n <= f_r < f_{n+1} (outside):  x_c = xbar + gamma (x_r - xbar)
 *             accept x_c if f_c <= f_r, else shrink
 *             f_r >= f_{n+1} (inside):  x_cc = xbar - gamma (xbar - x_{n+1})
 *             accept x_cc if f_cc < f_{n+1}, else shrink
 *   shrink    x_i <- x_1 + sigma (x_i - x_1), i = 2..n+1 (n evaluations)
 *
 * Ordering and ties (Lagarias et al. §2): an accepted point replaces
 * x_{n+1} and is inserted after every vertex whose value is <= its own
 * (the new point loses ties); after a shrink the vertices are re-sorted
 * stably with x_1 first, so x_1 stays best when a new value ties with it.
 * Non-finite values count as +inf, which every rule above handles: such a
 * point is never accepted over a finite one and sorts last.
 *
 * The scratch holds the vertices and everything else; the stack frame is
 * a few scalars. Compare nlopt's nldrmd.c, which this follows in spirit
 * (caller scratch, named coefficients, a stop reason) but not in code.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "rectcal/nm.h"

/* Coefficients of Nelder & Mead (1965) in the standard choice that
 * Lagarias et al. (1998, eq. 2.1) state: reflection rho, expansion chi,
 * contraction gamma, shrink sigma, with rho > 0, chi > 1, chi > rho,
 * 0 < gamma < 1, 0 < sigma < 1. */
#define NM_RHO 1.0   /* reflection */
#define NM_CHI 2.0   /* expansion */
#define NM_GAMMA 0.5 /* contraction (outside and inside) */
#define NM_SIGMA 0.5 /* shrink */

/* METHOD.md §7: simplex step 0.05 per coefficient, diameter 1e-12, spread
 * 1e-15 of the best value; a warm start needs a few hundred evaluations,
 * so 2000 only stops a run that has gone wrong. */
#define NM_DEFAULT_STEP 0.05
#define NM_DEFAULT_XTOL 1e-12
#define NM_DEFAULT_FTOL_REL 1e-15
#define NM_DEFAULT_MAX_EVALS 2000

#define NM_ALIGN sizeof(double)

rectcal_nm_params_t rectcal_nm_params_default(void)
{
    rectcal_nm_params_t p;
    p.step = NM_DEFAULT_STEP;
    p.xtol_abs = NM_DEFAULT_XTOL;
    p.ftol_rel = NM_DEFAULT_FTOL_REL;
    p.ftol_abs = 0.0;
    p.max_evals = NM_DEFAULT_MAX_EVALS;
    return p;
}

const char *rectcal_nm_stop_name(rectcal_nm_stop_t s)
{
    switch (s) {
    case RECTCAL_NM_STOP_XTOL:
        return "xtol";
    case RECTCAL_NM_STOP_FTOL:
        return "ftol";
    case RECTCAL_NM_STOP_MAX_EVALS:
        return "max_evals";
    case RECTCAL_NM_STOP_NONFINITE:
        return "nonfinite";
    }
    return "unknown";
}

/* Doubles in the scratch: (n+1) vertices of n, their n+1 values, the
 * centroid, two trial points and the best point seen. */
static size_t scratch_doubles(int n)
{
    return (size_t)(n + 1) * (size_t)(n + 1) + 4u * (size_t)n;
}

size_t rectcal_nm_scratch_size(int n)
{
    if (n < 1 || n > RECTCAL_NM_MAX_N)
        return 0;
    return NM_ALIGN + scratch_doubles(n) * sizeof(double) + (size_t)(n + 1) * sizeof(int);
}

/* The cost, its evaluation budget and the best point seen so far. */
typedef struct {
    rectcal_nm_fn fn;
    void *ctx;
    int n;
    int evals, max_evals;
    double *x_best; /* (n) */
    double f_best;
} nm_cost_t;

/* Evaluates f at x into *f (non-finite as +inf) and keeps the best point.
 * Returns 0, evaluating nothing, when the budget is spent. */
static int cost_eval(nm_cost_t *c, double *f, const double *x)
{
    double v;
    if (c->evals >= c->max_evals)
        return 0;
    v = c->fn(x, c->ctx);
    c->evals++;
    if (!isfinite(v))
        v = HUGE_VAL;
    if (v < c->f_best) {
        c->f_best = v;
        memcpy(c->x_best, x, (size_t)c->n * sizeof(*x));
    }
    *f = v;
    return 1;
}

/* out = a + t (a - b), componentwise: every trial point is of this form. */
static void affine(double *out, const double *a, double t, const double *b, int n)
{
    int j;
    for (j = 0; j < n; j++)
        out[j] = a[j] + t * (a[j] - b[j]);
}

/* ord holds the vertex indices by increasing value. Moves the vertex at
 * position `from` towards the front past every vertex of strictly higher
 * value: it lands after all of equal value (the newer point loses ties). */
static void sift_down(int *ord, const double *fv, int from)
{
    int k = from, v = ord[from];
    while (k > 0 && fv[ord[k - 1]] > fv[v]) {
        ord[k] = ord[k - 1];
        k--;
    }
    ord[k] = v;
}

static int params_valid(const rectcal_nm_params_t *p, int n)
{
    return isfinite(p->step) && p->step != 0.0 && p->xtol_abs >= 0.0 && p->ftol_rel >= 0.0 &&
           p->ftol_abs >= 0.0 && p->max_evals >= n + 1;
}

rectcal_status_t rectcal_nm_minimize(double *x, rectcal_nm_report_t *report, int n,
                                     rectcal_nm_fn fn, void *ctx,
                                     const rectcal_nm_params_t *params, void *scratch,
                                     size_t scratch_size)
{
    rectcal_nm_params_t p = params ? *params : rectcal_nm_params_default();
    rectcal_nm_report_t rep;
    rectcal_nm_stop_t stop = RECTCAL_NM_STOP_MAX_EVALS;
    nm_cost_t cost;
    double *vert, *fv, *cen, *xr, *xt, f0;
    int *ord, i, j;
    uintptr_t base;

    rep.stop = RECTCAL_NM_STOP_NONFINITE;
    rep.evals = rep.iterations = 0;
    rep.f = rep.diameter = rep.spread = HUGE_VAL;
    if (report)
        *report = rep;
    if (!x || !fn || !scratch || n < 1 || n > RECTCAL_NM_MAX_N || !params_valid(&p, n))
        return RECTCAL_ERR_ARGUMENT;
    if (scratch_size < rectcal_nm_scratch_size(n))
        return RECTCAL_ERR_MEMORY;
    for (j = 0; j < n; j++)
        if (!isfinite(x[j]))
            return RECTCAL_ERR_NONFINITE;

    /* Carve the scratch: doubles first (aligned up), then the order. */
    base = ((uintptr_t)scratch + NM_ALIGN - 1) & ~(uintptr_t)(NM_ALIGN - 1);
    vert = (double *)base;                 /* (n+1, n) vertex i at vert + i n */
    fv = vert + (size_t)(n + 1) * n;       /* (n+1) */
    cen = fv + (n + 1);                    /* (n) centroid of the best n */
    xr = cen + n;                          /* (n) reflected point */
    xt = xr + n;                           /* (n) expanded or contracted point */
    cost.x_best = xt + n;                  /* (n) */
    ord = (int *)(void *)(cost.x_best + n); /* (n+1) vertex indices, best first */

    cost.fn = fn;
    cost.ctx = ctx;
    cost.n = n;
    cost.evals = 0;
    cost.max_evals = p.max_evals;
    cost.f_best = HUGE_VAL;

    /* The start simplex: x0 and x0 + step e_i. */
    memcpy(vert, x, (size_t)n * sizeof(*x));
    cost_eval(&cost, &f0, vert);
    rep.evals = cost.evals;
    if (f0 == HUGE_VAL) {
        if (report)
            *report = rep;
        return RECTCAL_ERR_NONFINITE;
    }
    fv[0] = f0;
    ord[0] = 0;
    for (i = 1; i <= n; i++) {
        double *v = vert + (size_t)i * n;
        memcpy(v, x, (size_t)n * sizeof(*x));
        v[i - 1] += p.step;
        cost_eval(&cost, &fv[i], v); /* within budget: max_evals >= n + 1 */
        ord[i] = i;
        sift_down(ord, fv, i);
    }

    for (;;) {
        const double *best = vert + (size_t)ord[0] * n;
        double *worst = vert + (size_t)ord[n] * n;
        double f1 = fv[ord[0]], f_n = fv[ord[n - 1]], fw = fv[ord[n]], fr, ft;
        double diam = 0.0;
        int accept_t = 0; /* 1: accept xt, 0: accept xr, -1: shrink */

        /* The stopping rules of nm.h, in their documented order. */
        for (i = 1; i <= n; i++) {
            const double *v = vert + (size_t)ord[i] * n;
            for (j = 0; j < n; j++) {
                double d = fabs(v[j] - best[j]);
                if (d > diam)
                    diam = d;
            }
        }
        rep.diameter = diam;
        rep.spread = fw - f1; /* +inf when fw is; f1 is finite */
        if (diam <= p.xtol_abs) {
            stop = RECTCAL_NM_STOP_XTOL;
            break;
        }
        if (rep.spread <= p.ftol_rel * fabs(f1) || rep.spread <= p.ftol_abs) {
            stop = RECTCAL_NM_STOP_FTOL;
            break;
        }

        for (j = 0; j < n; j++)
            cen[j] = 0.0;
        for (i = 0; i < n; i++) {
            const double *v = vert + (size_t)ord[i] * n;
            for (j = 0; j < n; j++)
                cen[j] += v[j];
        }
        for (j = 0; j < n; j++)
            cen[j] /= n;

        affine(xr, cen, NM_RHO, worst, n);
        if (!cost_eval(&cost, &fr, xr))
            break;
        if (fr < f1) {
            /* x_e = xbar + chi (x_r - xbar) = xbar + rho chi (xbar - x_{n+1}). */
            affine(xt, cen, NM_RHO * NM_CHI, worst, n);
            if (!cost_eval(&cost, &ft, xt))
                break; /* x_r is already kept as the best point seen */
            accept_t = ft < fr;
        } else if (fr < f_n) {
            accept_t = 0;
        } else if (fr < fw) {
            /* Outside: x_c = xbar + gamma (x_r - xbar) = xbar + rho gamma (xbar - x_{n+1}). */
            affine(xt, cen, NM_RHO * NM_GAMMA, worst, n);
            if (!cost_eval(&cost, &ft, xt))
                break;
            accept_t = ft <= fr ? 1 : -1;
        } else {
            /* Inside: x_cc = xbar - gamma (xbar - x_{n+1}). */
            affine(xt, cen, -NM_GAMMA, worst, n);
            if (!cost_eval(&cost, &ft, xt))
                break;
            accept_t = ft < fw ? 1 : -1;
        }

        if (accept_t >= 0) {
            memcpy(worst, accept_t ? xt : xr, (size_t)n * sizeof(*x));
            fv[ord[n]] = accept_t ? ft : fr;
            sift_down(ord, fv, n);
        } else {
            /* Shrink towards x_1, then re-sort stably (insertion sort):
             * a vertex passes x_1 only with a strictly lower value, so
             * x_1 stays first when a new value ties with it. */
            int done = 1;
            for (i = 1; i <= n && done; i++) {
                double *v = vert + (size_t)ord[i] * n;
                for (j = 0; j < n; j++)
                    v[j] = best[j] + NM_SIGMA * (v[j] - best[j]);
                done = cost_eval(&cost, &fv[ord[i]], v);
            }
            if (!done)
                break;
            for (i = 1; i <= n; i++)
                sift_down(ord, fv, i);
        }
        rep.iterations++;
    }

    memcpy(x, cost.x_best, (size_t)n * sizeof(*x));
    rep.stop = stop;
    rep.evals = cost.evals;
    rep.f = cost.f_best;
    if (report)
        *report = rep;
    return stop == RECTCAL_NM_STOP_MAX_EVALS ? RECTCAL_ERR_NOT_CONVERGED : RECTCAL_OK;
}
