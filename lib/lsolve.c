/*
 * lsolve.c: the linear solve for the intrinsics (lsolve.h; METHOD.md
 * §5-§6, paper §4.1, eqs. 29-51).
 *
 * Notation as in METHOD.md. Per view i (vanish.h): the sphere of diameter
 * F_i S_i through the camera centre, centre M_i, radius R_i; the line l_Ci
 * of the principal point, e_i . (c - M_i) = d_i(C).
 *
 * Known pixel ratio: everything in square pixels (v' = lambda v).
 *   - 2 views: l_C0, l_C1 and the radical axis l_01 meet in c, so
 *     det[l_C0; l_C1; l_01] = 0; times both denominators of d this is a
 *     quadratic in C (eq. 40), solved in closed form and polished by
 *     Newton on the determinant itself.
 *   - 3+ views (our generalisation): least squares over (C, c) of every
 *     normalised l_Ci and radical axis l_ij, started from the pairwise
 *     roots, finished by Gauss-Newton.
 * Unknown pixel ratio (Lam = lambda^2), raw pixels (§6): the radical axes
 * give u0 = A_U + B_U Lam and vL = Lam v0 = A_V + B_V Lam (eqs. 43-46);
 * each view's l_C then reads eta_C C + eta_L Lam + eta_CL C Lam + eta_0 = 0
 * (eqs. 47-48), solved linearly for (C, Lam, C Lam) and refined by
 * Gauss-Newton on (C, Lam) (eq. 50). Each eta row is scaled to unit
 * coefficient norm first (our choice: the paper leaves the rows' weights
 * unspecified and their raw sizes differ by orders of magnitude).
 *
 * The "consistency cost" that ranks labellings and solutions is the sum of
 * squared residuals of every l_Ci and l_ij in square pixels, each line with
 * a unit normal (METHOD.md §5: raw radical-axis coefficients are 1e3-1e4
 * times larger and would drown the l_C lines). With the pixel ratio
 * unknown the lines are written in raw pixels with Lam as a parameter:
 * in square pixels M' = (u_M, lambda v_M), t' = (a, lambda b) / kappa,
 * R' = kappa R, L' = kappa L, d' = kappa d, kappa = sqrt(a^2 + Lam b^2), so
 *   r_Ci = (e_u (u0 - u_M) + Lam e_v (v0 - v_M)) / kappa - kappa d(C)
 *   r_ij = [2 du u0 + 2 Lam dv v0 + u_Mi^2 - u_Mj^2 + Lam (v_Mi^2 - v_Mj^2)
 *           - R_i^2 (a_i^2 + Lam b_i^2) + R_j^2 (a_j^2 + Lam b_j^2)]
 *          / (2 sqrt(du^2 + Lam dv^2)),   du = u_Mj - u_Mi, dv = v_Mj - v_Mi,
 * which for Lam = 1 in square pixels are the plain normalised lines.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "gn.h"
#include "linalg.h"
#include "lsolve.h"

/* A view whose sphere centre is within this fraction of the radii of
 * another's constrains the camera the same way (no radical axis). */
#define IDENTICAL_TOL 1e-6
/* Largest |C| accepted as a solution: C = +-1 is a rectangle of zero
 * width (mu = 0 or infinity). */
#define C_MAX (1.0 - 1e-12)
/* Newton steps polishing a root of the two-view quadratic (each roughly
 * squares the error; sampled or closed-form roots start near 1e-9). */
#define ROOT_POLISH_STEPS 4
/* Labellings are enumerated when at most this many views are free to
 * flip (2^4 = 16 solves), searched greedily beyond. */
#define ENUM_MAX_FREE 4

/* Parameters of the consistency least squares, by position in x. */
enum { P_C = 1, P_PP = 2, P_LAM = 4 };

typedef struct {
    int n;
    const rectcal_vanish_t *geo; /* [2 n]: labelling l of view i at l * n + i */
    unsigned mask;
    int square;     /* geometry in square pixels: Lam is 1 and fixed */
    unsigned free;  /* P_C | P_PP | P_LAM */
    double C, u0, v0, Lam; /* values of the fixed parameters (geometry frame) */
} ctx_t;

static const rectcal_vanish_t *view_geo(const ctx_t *c, int i)
{
    return &c->geo[(size_t)((c->mask >> i) & 1u) * (size_t)c->n + (size_t)i];
}

size_t rectcal_lsolve_work_size(int n)
{
    if (n < 1 || n > RECTCAL_MAX_VIEWS)
        return 0;
    return 2 * (size_t)n * sizeof(rectcal_vanish_t) + sizeof(double);
}

int rectcal_lsolve_min_views(const rectcal_lprob_t *pb)
{
    if (!pb->lambda_known)
        return 3;
    return pb->pp_known ? 1 : 2;
}

/* ---- the consistency residuals -------------------------------------- */

static int npar(unsigned free)
{
    return ((free & P_C) ? 1 : 0) + ((free & P_PP) ? 2 : 0) + ((free & P_LAM) ? 1 : 0);
}

static void unpack(const ctx_t *c, const double *x, double *C, double *u0, double *v0,
                   double *Lam)
{
    int k = 0;
    *C = (c->free & P_C) ? x[k++] : c->C;
    if (c->free & P_PP) {
        *u0 = x[k++];
        *v0 = x[k++];
    } else {
        *u0 = c->u0;
        *v0 = c->v0;
    }
    *Lam = (c->free & P_LAM) ? x[k++] : c->Lam;
}

static void pack(const ctx_t *c, double *x, double C, double u0, double v0, double Lam)
{
    int k = 0;
    if (c->free & P_C)
        x[k++] = C;
    if (c->free & P_PP) {
        x[k++] = u0;
        x[k++] = v0;
    }
    if (c->free & P_LAM)
        x[k++] = Lam;
}

/* Gradient over (C, u0, v0, Lam) reduced to the free parameters. */
static void add_row(rectcal_gn_acc_t *acc, const ctx_t *c, double r, const double g[4])
{
    double j[4];
    int k = 0;
    if (c->free & P_C)
        j[k++] = g[0];
    if (c->free & P_PP) {
        j[k++] = g[1];
        j[k++] = g[2];
    }
    if (c->free & P_LAM)
        j[k++] = g[3];
    rectcal_gn_acc_add(acc, r, j);
}

/*
 * The radical axis of views i and j with the pixel ratio free (eqs. 43-46):
 *   al u0 + Lam be v0 + ga + Lam de = 0,
 * raw coefficients (callers normalise by the (al, be) or (al, sqrt(Lam) be)
 * norm they need).
 */
typedef struct {
    double al, be, ga, de;
} radical_t;

static radical_t radical_axis(const rectcal_vanish_t *gi, const rectcal_vanish_t *gj)
{
    radical_t r;
    r.al = 2.0 * (gj->M[0] - gi->M[0]);
    r.be = 2.0 * (gj->M[1] - gi->M[1]);
    r.ga = gi->M[0] * gi->M[0] - gj->M[0] * gj->M[0] - gi->R * gi->R * gi->t[0] * gi->t[0] +
           gj->R * gj->R * gj->t[0] * gj->t[0];
    r.de = gi->M[1] * gi->M[1] - gj->M[1] * gj->M[1] - gi->R * gi->R * gi->t[1] * gi->t[1] +
           gj->R * gj->R * gj->t[1] * gj->t[1];
    return r;
}

static int consistency(rectcal_gn_acc_t *acc, const double *x, void *vctx)
{
    const ctx_t *c = vctx;
    double C, u0, v0, Lam;
    int i, j;

    unpack(c, x, &C, &u0, &v0, &Lam);
    if (!(fabs(C) <= C_MAX) || !(Lam > 0.0) || !isfinite(u0) || !isfinite(v0))
        return -1;
    for (i = 0; i < c->n; i++) {
        const rectcal_vanish_t *g = view_geo(c, i);
        double a = g->t[0], b = g->t[1], k2 = a * a + Lam * b * b, k = sqrt(k2);
        double dd, d = rectcal_vanish_d(g, C, &dd);
        double N = g->e[0] * (u0 - g->M[0]) + Lam * g->e[1] * (v0 - g->M[1]);
        double gr[4];
        gr[0] = -k * dd;
        gr[1] = g->e[0] / k;
        gr[2] = Lam * g->e[1] / k;
        gr[3] = g->e[1] * (v0 - g->M[1]) / k - N * b * b / (2.0 * k * k2) - b * b * d / (2.0 * k);
        add_row(acc, c, N / k - k * d, gr);
    }
    for (i = 0; i < c->n; i++)
        for (j = i + 1; j < c->n; j++) {
            radical_t ra = radical_axis(view_geo(c, i), view_geo(c, j));
            double al = ra.al, be = ra.be, ga = ra.ga, de = ra.de;
            double nu2 = al * al + Lam * be * be, nu = sqrt(nu2);
            double rad = al * u0 + Lam * be * v0 + ga + Lam * de, gr[4];
            if (!(nu > 0.0))
                return -1;
            gr[0] = 0.0;
            gr[1] = al / nu;
            gr[2] = Lam * be / nu;
            gr[3] = (be * v0 + de) / nu - rad * be * be / (2.0 * nu * nu2);
            add_row(acc, c, rad / nu, gr);
        }
    return 0;
}

static double cost_at(ctx_t *c, double C, double u0, double v0, double Lam)
{
    ctx_t fixed = *c;
    rectcal_gn_acc_t acc;
    fixed.free = 0;
    fixed.C = C;
    fixed.u0 = u0;
    fixed.v0 = v0;
    fixed.Lam = Lam;
    memset(&acc, 0, sizeof(acc));
    acc.p = 0;
    if (consistency(&acc, NULL, &fixed) != 0)
        return HUGE_VAL;
    return acc.cost;
}

/* Gauss-Newton over the free parameters from (C, u0, v0, Lam). */
static rectcal_status_t polish(ctx_t *c, double *C, double *u0, double *v0, double *Lam)
{
    double x[4], scale[4], cost;
    int p = npar(c->free), k = 0;
    rectcal_status_t st;
    if (p == 0)
        return RECTCAL_OK;
    c->C = *C;
    c->u0 = *u0;
    c->v0 = *v0;
    c->Lam = *Lam;
    pack(c, x, *C, *u0, *v0, *Lam);
    if (c->free & P_C)
        scale[k++] = 1.0;
    if (c->free & P_PP) {
        scale[k++] = 1000.0;
        scale[k++] = 1000.0;
    }
    if (c->free & P_LAM)
        scale[k++] = 1.0;
    st = rectcal_gn_solve(x, &cost, p, consistency, c, scale, NULL);
    if (st == RECTCAL_ERR_NO_SOLUTION)
        return st;
    /* NOT_CONVERGED still leaves the best point; the validity test and
     * the cost decide what it is worth. */
    unpack(c, x, C, u0, v0, Lam);
    return RECTCAL_OK;
}

/* Validity (METHOD.md §5): |C| < 1, Lam > 0 and f^2 > 0, "inside every
 * circle", in both views of a two-view solve. With more views (our
 * generalisation) the mean f^2 of eq. 42 must be positive: a weakly
 * tilted view's own R_i^2 - |c - M_i|^2 can fall below zero through noise
 * alone without the least squares being wrong. Fills sol from
 * (C, u0, v0, Lam) in the geometry frame; returns 1 when valid. */
static int finish(rectcal_lsol_t *sol, ctx_t *c, double C, double u0, double v0, double Lam,
                  double lambda_known)
{
    double sum = 0.0;
    int i;
    if (!(fabs(C) <= C_MAX) || !(Lam > 0.0) || !isfinite(u0) || !isfinite(v0))
        return 0;
    for (i = 0; i < c->n; i++) {
        const rectcal_vanish_t *g = view_geo(c, i);
        double k2 = g->t[0] * g->t[0] + Lam * g->t[1] * g->t[1];
        double du = u0 - g->M[0], dv = v0 - g->M[1];
        double f2 = k2 * g->R * g->R - du * du - Lam * dv * dv;
        if (!(f2 > 0.0) && c->n <= 2)
            return 0;
        sum += f2;
    }
    if (!(sum > 0.0))
        return 0;
    sol->C = C;
    sol->u0 = u0;
    sol->f = sqrt(sum / c->n);
    if (c->square) {
        sol->v0 = v0 / lambda_known;
        sol->Lam = lambda_known * lambda_known;
    } else {
        sol->v0 = v0;
        sol->Lam = Lam;
    }
    sol->mask = c->mask;
    sol->cost = cost_at(c, C, u0, v0, Lam);
    return isfinite(sol->f) && isfinite(sol->cost);
}

/* ---- two views, known pixel ratio: the quadratic in C (eq. 40) --------- */

typedef struct {
    double a0, a1, a2;      /* det = a0 + a1 d_i + a2 d_j */
    double rad[3];          /* normalised radical axis */
    const rectcal_vanish_t *gi, *gj;
} pair_t;

static int pair_setup(pair_t *p, const rectcal_vanish_t *gi, const rectcal_vanish_t *gj)
{
    double pi = gi->e[0], qi = gi->e[1], pj = gj->e[0], qj = gj->e[1];
    double wi = -(gi->e[0] * gi->M[0] + gi->e[1] * gi->M[1]);
    double wj = -(gj->e[0] * gj->M[0] + gj->e[1] * gj->M[1]);
    double ax = 2.0 * (gj->M[0] - gi->M[0]), ay = 2.0 * (gj->M[1] - gi->M[1]);
    double az = gi->M[0] * gi->M[0] + gi->M[1] * gi->M[1] - gj->M[0] * gj->M[0] -
                gj->M[1] * gj->M[1] - gi->R * gi->R + gj->R * gj->R;
    double nrm = hypot(ax, ay), ki, kj, k0;
    if (!(nrm > 0.0))
        return 0;
    ax /= nrm;
    ay /= nrm;
    az /= nrm;
    /* Row i (p_i, q_i, w_i - d_i), row j likewise, row 3 the radical axis:
     * det = (w_i - d_i) k_i - (w_j - d_j) k_j + k_0 (cofactors of column 3). */
    ki = pj * ay - qj * ax;
    kj = pi * ay - qi * ax;
    k0 = az * (pi * qj - qi * pj);
    p->a0 = wi * ki - wj * kj + k0;
    p->a1 = -ki;
    p->a2 = kj;
    p->rad[0] = ax;
    p->rad[1] = ay;
    p->rad[2] = az;
    p->gi = gi;
    p->gj = gj;
    return 1;
}

static double pair_det(const pair_t *p, double C, double *deriv)
{
    double ddi, ddj;
    double di = rectcal_vanish_d(p->gi, C, &ddi), dj = rectcal_vanish_d(p->gj, C, &ddj);
    if (deriv)
        *deriv = p->a1 * ddi + p->a2 * ddj;
    return p->a0 + p->a1 * di + p->a2 * dj;
}

/* Real roots with |C| <= C_MAX, polished; returns their count (0..2). */
static int pair_roots(double roots[2], const pair_t *p)
{
    const rectcal_vanish_t *gi = p->gi, *gj = p->gj;
    /* d = (Pc C + Q) / (Dc C + E) with Pc = s P, Dc = s D. */
    double Pi = gi->s * gi->P, Di = gi->s * gi->D, Pj = gj->s * gj->P, Dj = gj->s * gj->D;
    double c2 = p->a0 * Di * Dj + p->a1 * Pi * Dj + p->a2 * Pj * Di;
    double c1 = p->a0 * (Di * gj->E + gi->E * Dj) + p->a1 * (Pi * gj->E + gi->Q * Dj) +
                p->a2 * (Pj * gi->E + gj->Q * Di);
    double c0 = p->a0 * gi->E * gj->E + p->a1 * gi->Q * gj->E + p->a2 * gj->Q * gi->E;
    double cand[2];
    int nc = 0, nr = 0, k, it;

    if (fabs(c2) <= 1e-14 * (fabs(c1) + fabs(c0))) {
        if (c1 != 0.0)
            cand[nc++] = -c0 / c1;
    } else {
        double disc = c1 * c1 - 4.0 * c2 * c0;
        if (disc < 0.0 && disc > -1e-12 * c1 * c1)
            disc = 0.0; /* a double root blurred by rounding */
        if (disc >= 0.0) {
            double sq = sqrt(disc), q = -0.5 * (c1 + (c1 >= 0.0 ? sq : -sq));
            if (q != 0.0) {
                cand[nc++] = q / c2;
                cand[nc++] = c0 / q;
            } else {
                cand[nc++] = 0.0; /* c1 = c0 = 0 */
            }
        }
    }
    for (k = 0; k < nc; k++) {
        double C = cand[k];
        int ok = 1;
        if (!isfinite(C) || fabs(C) > 1.5)
            continue;
        for (it = 0; it < ROOT_POLISH_STEPS; it++) {
            double dv, v;
            if (!(fabs(C) < 1.0)) {
                ok = 0;
                break;
            }
            v = pair_det(p, C, &dv);
            if (dv == 0.0 || !isfinite(v))
                break;
            C -= v / dv;
        }
        if (!ok || !(fabs(C) <= C_MAX))
            continue;
        if (nr == 1 && fabs(C - roots[0]) <= 1e-12)
            continue; /* a double root */
        roots[nr++] = C;
    }
    return nr;
}

/* c from the three normalised lines of a pair at C (eq. 41). */
static int pair_pp(double *u0, double *v0, const pair_t *p, double C)
{
    double a[6], b[3], x[2];
    const rectcal_vanish_t *g[2];
    int k;
    g[0] = p->gi;
    g[1] = p->gj;
    for (k = 0; k < 2; k++) {
        a[2 * k] = g[k]->e[0];
        a[2 * k + 1] = g[k]->e[1];
        b[k] = g[k]->e[0] * g[k]->M[0] + g[k]->e[1] * g[k]->M[1] + rectcal_vanish_d(g[k], C, NULL);
    }
    a[4] = p->rad[0];
    a[5] = p->rad[1];
    b[2] = -p->rad[2];
    if (rectcal_la_lstsq(x, NULL, a, b, 3, 2) != 0)
        return 0;
    *u0 = x[0];
    *v0 = x[1];
    return 1;
}

/* ---- unknown pixel ratio (§6) ----------------------------------------- */

/* u0 = A_U + B_U Lam, vL = A_V + B_V Lam from every radical axis
 * (eqs. 43-46), rows scaled to unit (alpha, beta). */
static int radical_affine(double *AU, double *BU, double *AV, double *BV, const ctx_t *c)
{
    double n11 = 0, n12 = 0, n22 = 0, rg1 = 0, rg2 = 0, rd1 = 0, rd2 = 0, det;
    int i, j;
    for (i = 0; i < c->n; i++)
        for (j = i + 1; j < c->n; j++) {
            radical_t ra = radical_axis(view_geo(c, i), view_geo(c, j));
            double al = ra.al, be = ra.be, ga = ra.ga, de = ra.de;
            double w = hypot(al, be);
            if (!(w > 0.0))
                return 0;
            al /= w;
            be /= w;
            ga /= w;
            de /= w;
            /* al u0 + be vL = -(ga + Lam de) */
            n11 += al * al;
            n12 += al * be;
            n22 += be * be;
            rg1 -= al * ga;
            rg2 -= be * ga;
            rd1 -= al * de;
            rd2 -= be * de;
        }
    det = n11 * n22 - n12 * n12;
    if (!(det > 1e-12 * (n11 + n22) * (n11 + n22)))
        return 0; /* sphere centres collinear: the radical axes are parallel */
    *AU = (n22 * rg1 - n12 * rg2) / det;
    *AV = (n11 * rg2 - n12 * rg1) / det;
    *BU = (n22 * rd1 - n12 * rd2) / det;
    *BV = (n11 * rd2 - n12 * rd1) / det;
    return 1;
}

typedef struct {
    int n;
    double row[RECTCAL_MAX_VIEWS][4]; /* eta_C, eta_L, eta_CL, eta_0, unit norm */
} eta_t;

static void eta_rows(eta_t *et, const ctx_t *c, double AU, double BU, double AV, double BV)
{
    int i;
    et->n = c->n;
    for (i = 0; i < c->n; i++) {
        const rectcal_vanish_t *g = view_geo(c, i);
        double a = g->e[0], b = g->e[1];
        double al = a * (AU - g->M[0]) + b * AV, be = a * BU + b * BV - b * g->M[1];
        double Pc = g->s * g->P, Dc = g->s * g->D, *r = et->row[i], nrm;
        r[0] = al * Dc - a * a * Pc;
        r[1] = be * g->E - b * b * g->Q;
        r[2] = be * Dc - b * b * Pc;
        r[3] = al * g->E - a * a * g->Q;
        nrm = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
        if (nrm > 0.0) {
            r[0] /= nrm;
            r[1] /= nrm;
            r[2] /= nrm;
            r[3] /= nrm;
        }
    }
}

static int eta_fn(rectcal_gn_acc_t *acc, const double *x, void *vctx)
{
    const eta_t *et = vctx;
    double C = x[0], Lam = x[1];
    int i;
    if (!(fabs(C) <= C_MAX) || !(Lam > 0.0))
        return -1;
    for (i = 0; i < et->n; i++) {
        const double *r = et->row[i];
        double j[2];
        j[0] = r[0] + r[2] * Lam;
        j[1] = r[1] + r[2] * C;
        rectcal_gn_acc_add(acc, r[0] * C + r[1] * Lam + r[2] * C * Lam + r[3], j);
    }
    return 0;
}

/* §6 for one labelling: returns RECTCAL_OK with sol filled, NO_SOLUTION
 * (Lam <= 0 or |C| >= 1), NO_ROOT (f^2 <= 0 somewhere). */
static rectcal_status_t solve_unknown_ratio(rectcal_lsol_t *sol, ctx_t *c,
                                            const rectcal_lprob_t *pb)
{
    double AU, BU, AV, BV, C, Lam, u0, v0;
    eta_t et;
    int i;

    if (!radical_affine(&AU, &BU, &AV, &BV, c))
        return RECTCAL_ERR_NO_SOLUTION;
    eta_rows(&et, c, AU, BU, AV, BV);

    if (pb->C_known) {
        /* (eta_L + eta_CL C) Lam = -(eta_0 + eta_C C): least squares in Lam. */
        double num = 0.0, den = 0.0;
        C = pb->C;
        for (i = 0; i < et.n; i++) {
            double a = et.row[i][1] + et.row[i][2] * C, b = -(et.row[i][3] + et.row[i][0] * C);
            num += a * b;
            den += a * a;
        }
        if (!(den > 0.0))
            return RECTCAL_ERR_NO_SOLUTION;
        Lam = num / den;
    } else {
        /* Linear in (C, Lam, C Lam), then Gauss-Newton on (C, Lam). */
        double a[RECTCAL_MAX_VIEWS * 3], b[RECTCAL_MAX_VIEWS], x[3], y[2];
        for (i = 0; i < et.n; i++) {
            a[3 * i] = et.row[i][0];
            a[3 * i + 1] = et.row[i][1];
            a[3 * i + 2] = et.row[i][2];
            b[i] = -et.row[i][3];
        }
        if (rectcal_la_lstsq(x, NULL, a, b, et.n, 3) != 0)
            return RECTCAL_ERR_NO_SOLUTION;
        y[0] = x[0];
        y[1] = x[1];
        if (!(fabs(y[0]) <= C_MAX) || !(y[1] > 0.0))
            return RECTCAL_ERR_NO_SOLUTION;
        if (rectcal_gn_solve(y, NULL, 2, eta_fn, &et, NULL, NULL) == RECTCAL_ERR_NO_SOLUTION)
            return RECTCAL_ERR_NO_SOLUTION;
        C = y[0];
        Lam = y[1];
    }
    if (!(Lam > 0.0) || !(fabs(C) <= C_MAX))
        return RECTCAL_ERR_NO_SOLUTION;
    u0 = AU + BU * Lam;
    v0 = AV / Lam + BV; /* eq. 51 */
    if (pb->C_known) {
        c->free = P_PP | P_LAM;
        if (polish(c, &C, &u0, &v0, &Lam) != RECTCAL_OK)
            return RECTCAL_ERR_NO_SOLUTION;
    }
    if (!(Lam > 0.0))
        return RECTCAL_ERR_NO_SOLUTION;
    return finish(sol, c, C, u0, v0, Lam, 1.0) ? RECTCAL_OK : RECTCAL_ERR_NO_ROOT;
}

/* ---- one labelling, every kind of problem ------------------------------ */

/* C start from each view's own line through a known principal point:
 * the mean of the per-view inverses of d that fall inside (-1, 1). */
static double start_C_from_pp(const ctx_t *c, double u0, double v0, double Lam)
{
    double sum = 0.0;
    int i, cnt = 0;
    for (i = 0; i < c->n; i++) {
        const rectcal_vanish_t *g = view_geo(c, i);
        double k2 = g->t[0] * g->t[0] + Lam * g->t[1] * g->t[1], C;
        double dstar = (g->e[0] * (u0 - g->M[0]) + Lam * g->e[1] * (v0 - g->M[1])) / k2;
        if (rectcal_vanish_d_inverse(&C, g, dstar) && fabs(C) < 1.0) {
            sum += C;
            cnt++;
        }
    }
    return cnt ? sum / cnt : 0.0;
}

/* Lam from the radical axes through a known principal point. */
static int lam_from_pp(double *Lam, const ctx_t *c, double u0, double v0)
{
    double num = 0.0, den = 0.0;
    int i, j;
    for (i = 0; i < c->n; i++)
        for (j = i + 1; j < c->n; j++) {
            radical_t ra = radical_axis(view_geo(c, i), view_geo(c, j));
            double al = ra.al, be = ra.be, ga = ra.ga, de = ra.de;
            double w = hypot(al, be), a, b;
            if (!(w > 0.0))
                continue;
            a = (be * v0 + de) / w;
            b = -(al * u0 + ga) / w;
            num += a * b;
            den += a * a;
        }
    if (!(den > 0.0))
        return 0;
    *Lam = num / den;
    return *Lam > 0.0;
}

typedef struct {
    const rectcal_lprob_t *pb;
    ctx_t c;
    double lambda;    /* known lambda, or 1 */
} prob_t;

/*
 * Solves with the labelling in p->c.mask. start: NULL for the search
 * (multi-start), else the previous solution (tracking). Appends valid
 * solutions to sols (at most room); returns their count, and the reason
 * for none in *why.
 */
static int solve_mask(rectcal_lsol_t *sols, int room, rectcal_status_t *why, prob_t *p,
                      const rectcal_lsol_t *start)
{
    const rectcal_lprob_t *pb = p->pb;
    ctx_t *c = &p->c;
    double lam = p->lambda;
    int n = c->n, ns = 0;

    *why = RECTCAL_ERR_NO_ROOT;
    c->C = pb->C;
    c->Lam = 1.0;
    if (pb->pp_known) {
        c->u0 = pb->u0;
        c->v0 = c->square ? pb->v0 * lam : pb->v0;
    }

    if (!c->square) {
        /* Pixel ratio unknown (raw pixels). */
        if (!pb->pp_known) {
            rectcal_status_t st = solve_unknown_ratio(&sols[0], c, pb);
            *why = st;
            return st == RECTCAL_OK ? 1 : 0;
        } else {
            double Lam, C = pb->C_known ? pb->C : 0.0, u0 = c->u0, v0 = c->v0;
            if (start && start->Lam > 0.0) {
                Lam = start->Lam;
                if (!pb->C_known)
                    C = start->C;
            } else {
                if (!lam_from_pp(&Lam, c, u0, v0)) {
                    *why = RECTCAL_ERR_NO_SOLUTION;
                    return 0;
                }
                if (!pb->C_known)
                    C = start_C_from_pp(c, u0, v0, Lam);
            }
            c->free = P_LAM | (pb->C_known ? 0u : (unsigned)P_C);
            if (polish(c, &C, &u0, &v0, &Lam) != RECTCAL_OK || !(Lam > 0.0)) {
                *why = RECTCAL_ERR_NO_SOLUTION;
                return 0;
            }
            return finish(&sols[0], c, C, u0, v0, Lam, 1.0) ? 1 : 0;
        }
    }

    /* Known pixel ratio (square pixels). */
    if (!pb->C_known && !pb->pp_known) {
        if (n == 2) {
            pair_t pr;
            double roots[2], u0, v0;
            int nr, k;
            if (!pair_setup(&pr, view_geo(c, 0), view_geo(c, 1)))
                return 0;
            nr = pair_roots(roots, &pr);
            if (start) { /* tracking: the root nearest the previous C */
                if (nr == 2 && fabs(roots[1] - start->C) < fabs(roots[0] - start->C))
                    roots[0] = roots[1];
                nr = nr > 0 ? 1 : 0;
            }
            for (k = 0; k < nr && ns < room; k++) {
                if (!pair_pp(&u0, &v0, &pr, roots[k]))
                    continue;
                if (finish(&sols[ns], c, roots[k], u0, v0, 1.0, lam))
                    ns++;
            }
            return ns;
        } else {
            /* 3+ views: Gauss-Newton on (C, c) from the previous solution,
             * or from every root of the pairs (0, j) and (j, j+1). */
            rectcal_lsol_t best, s;
            int have = 0, i, j, k;
            c->free = P_C | P_PP;
            if (start) {
                double C = start->C, u0 = start->u0, v0 = start->v0 * lam, L1 = 1.0;
                if (polish(c, &C, &u0, &v0, &L1) == RECTCAL_OK && finish(&s, c, C, u0, v0, 1.0, lam)) {
                    best = s;
                    have = 1;
                }
            }
            for (i = 0; i < n && !have; i++)
                for (j = i + 1; j < n; j++) {
                    pair_t pr;
                    double roots[2];
                    int nr;
                    if (!(i == 0 || j == i + 1))
                        continue;
                    if (!pair_setup(&pr, view_geo(c, i), view_geo(c, j)))
                        continue;
                    nr = pair_roots(roots, &pr);
                    for (k = 0; k < nr; k++) {
                        double C = roots[k], u0, v0, L1 = 1.0;
                        if (!pair_pp(&u0, &v0, &pr, C))
                            continue;
                        if (polish(c, &C, &u0, &v0, &L1) != RECTCAL_OK)
                            continue;
                        if (!finish(&s, c, C, u0, v0, 1.0, lam))
                            continue;
                        if (!have || s.cost < best.cost) {
                            best = s;
                            have = 1;
                        }
                    }
                }
            if (!have)
                return 0;
            sols[0] = best;
            return 1;
        }
    } else {
        /* The user fixed C, the principal point, or both: least squares in
         * what is left (linear in c for a known C). */
        double C, u0, v0, L1 = 1.0;
        c->free = (pb->C_known ? 0u : (unsigned)P_C) | (pb->pp_known ? 0u : (unsigned)P_PP);
        if (pb->pp_known) {
            u0 = c->u0;
            v0 = c->v0;
        } else if (start) {
            u0 = start->u0;
            v0 = start->v0 * lam;
        } else {
            int i;
            u0 = v0 = 0.0;
            for (i = 0; i < n; i++) {
                u0 += view_geo(c, i)->M[0] / n;
                v0 += view_geo(c, i)->M[1] / n;
            }
        }
        if (pb->C_known)
            C = pb->C;
        else if (start)
            C = start->C;
        else
            C = start_C_from_pp(c, u0, v0, 1.0);
        if (polish(c, &C, &u0, &v0, &L1) != RECTCAL_OK)
            return 0;
        return finish(&sols[0], c, C, u0, v0, 1.0, lam) ? 1 : 0;
    }
}

/* ---- geometry of every view, both labellings --------------------------- */

static rectcal_status_t setup(prob_t *p, int *bad_view, int *bad_pair, const rectcal_lprob_t *pb,
                              void *work, size_t work_size)
{
    rectcal_vanish_t *geo;
    int i, j, l;

    *bad_view = -1;
    *bad_pair = -1;
    if (!pb || pb->n < 1 || pb->n > RECTCAL_MAX_VIEWS || !pb->quad)
        return RECTCAL_ERR_ARGUMENT;
    if (!work || work_size < rectcal_lsolve_work_size(pb->n))
        return RECTCAL_ERR_MEMORY;
    if (pb->n < rectcal_lsolve_min_views(pb))
        return RECTCAL_ERR_TOO_FEW_VIEWS;
    /* Align the work memory for doubles. */
    {
        uintptr_t a = (uintptr_t)work, r = a % sizeof(double);
        geo = (rectcal_vanish_t *)(void *)((char *)work + (r ? sizeof(double) - r : 0));
    }

    memset(p, 0, sizeof(*p));
    p->pb = pb;
    p->lambda = pb->lambda_known ? pb->lambda : 1.0;
    p->c.n = pb->n;
    p->c.geo = geo;
    p->c.square = pb->lambda_known;

    for (i = 0; i < pb->n; i++)
        for (l = 0; l < 2; l++) {
            double q[4][2];
            int k, bp;
            rectcal_status_t st;
            for (k = 0; k < 4; k++) {
                /* Labelling 1 reads A, B, C, D as B, C, D, A. */
                q[k][0] = pb->quad[i][(k + l) & 3][0];
                q[k][1] = pb->quad[i][(k + l) & 3][1] * p->lambda;
            }
            st = rectcal_vanish_from_quad(&geo[l * pb->n + i], &bp, (const double(*)[2])q);
            if (st != RECTCAL_OK) {
                *bad_view = i;
                *bad_pair = bp < 0 ? -1 : (l ? 1 - bp : bp);
                return st;
            }
        }

    for (i = 0; i < pb->n; i++)
        for (j = i + 1; j < pb->n; j++) {
            const rectcal_vanish_t *gi = &geo[i], *gj = &geo[j];
            if (hypot(gi->M[0] - gj->M[0], gi->M[1] - gj->M[1]) <=
                IDENTICAL_TOL * (gi->R + gj->R)) {
                *bad_view = j;
                return RECTCAL_ERR_IDENTICAL_VIEWS;
            }
        }
    return RECTCAL_OK;
}

static rectcal_status_t worse(rectcal_status_t a, rectcal_status_t b)
{
    /* NO_SOLUTION (the unknown-ratio solve had no valid Lam or C) names
     * the failure more precisely than NO_ROOT. */
    return (a == RECTCAL_ERR_NO_SOLUTION || b == RECTCAL_ERR_NO_SOLUTION) ? RECTCAL_ERR_NO_SOLUTION
                                                                          : RECTCAL_ERR_NO_ROOT;
}

/* Every labelling of the nfree views from first_free on; the valid
 * solution of least cost in sols[0]. */
static void enumerate_masks(rectcal_lsol_t *sols, int *nsol, rectcal_status_t *fail, prob_t *p,
                            int first_free, int nfree)
{
    unsigned m, count = 1u << nfree;
    rectcal_status_t why;
    for (m = 0; m < count; m++) {
        rectcal_lsol_t s;
        p->c.mask = m << first_free;
        if (solve_mask(&s, 1, &why, p, NULL) == 1) {
            if (*nsol == 0 || s.cost < sols[0].cost)
                sols[0] = s;
            *nsol = 1;
        } else {
            *fail = worse(*fail, why);
        }
    }
}

/*
 * The labelling as given, unless the data decide otherwise (our addition:
 * METHOD.md §5 keeps the labelling of least cost). The input's labels are
 * meant to be consistent (DESIGN.md); they are kept when either test says
 * the data have not decided:
 *
 *   - |C| <= LABEL_C_SQUARE, a rectangle within about 10% of a square
 *     (|C| = 0.1 is an aspect of 1.106 or 1/1.106), and a least cost c*
 *     no more than LABEL_SQUARE_RATIO times below the given labels' c0.
 *     A labelling decides the sign of each view's C (METHOD.md §1); near
 *     0, relabelling a view turns its C into -C, which barely moves its
 *     constraint, and the least cost goes to the labelling whose signs fit
 *     the views' errors in C. At t = 0 these are not only noise: the bent
 *     sides move every view's C by a few hundredths with a sign of its own
 *     (three views of a square, moderate distortion, 0.2 px noise: the
 *     least cost up to 140 times below the given labels', the views' C
 *     agreeing at |C| = 0.01-0.04 with the signs flipped: 14 of the 150
 *     views relabelled; LABEL_SQUARE_RATIO = 1000 leaves a margin of 7
 *     over the 140, and noise-free views labelled inconsistently, whose right
 *     labelling costs a million times less, are still relabelled). A
 *     square relabelled so is then fitted as a rectangle whose views
 *     disagree slightly about its aspect, which pulls f by percents
 *     (zhang-msr-1998's three views, relabelled so at the distortion-first
 *     start: +2.3% in f after the refinement, +0.16% with the given
 *     labels). Where a
 *     near-square's given labels are truly inconsistent, the refinement's
 *     labelling check (candidates.c rectcal_cand_check_labels) sees it in the poses.
 *   - A cost c0 within an F-test of the least cost c*:
 *         (c0 - c*) / (c* / dof) <= LABEL_F,
 *     dof the residual lines (n l_C and n (n - 1) / 2 radical axes) less
 *     the unknowns. The residuals are not independent (the radical axes
 *     share views), so the test is a scale, not a probability; LABEL_F =
 *     10, the 95th percentile of F(1, 3), the three-view case.
 * On the real sets a wrong labelling costs 100 to 10^4 times more than
 * the right one, at |C| of 0.25 to 0.5.
 */
#define LABEL_C_SQUARE 0.1
#define LABEL_SQUARE_RATIO 1e3
#define LABEL_F 10.0

static void prefer_input_labels(rectcal_lsol_t sols[RECTCAL_LSOLVE_MAX_SOLS], prob_t *p)
{
    const rectcal_lprob_t *pb = p->pb;
    rectcal_lsol_t s;
    rectcal_status_t why;
    int n = pb->n, unknowns = (pb->C_known ? 0 : 1) + (pb->pp_known ? 0 : 2) +
                              (pb->lambda_known ? 0 : 1);
    double dof = n + 0.5 * n * (n - 1) - unknowns;
    p->c.mask = 0u;
    if (solve_mask(&s, 1, &why, p, NULL) != 1)
        return;
    if ((fabs(sols[0].C) <= LABEL_C_SQUARE && s.cost <= LABEL_SQUARE_RATIO * sols[0].cost) ||
        (dof > 0.0 && s.cost - sols[0].cost <= LABEL_F * sols[0].cost / dof))
        sols[0] = s;
}

rectcal_status_t rectcal_lsolve_search(rectcal_lsol_t sols[RECTCAL_LSOLVE_MAX_SOLS], int *nsol,
                                       int *bad_view, int *bad_pair, const rectcal_lprob_t *pb,
                                       void *work, size_t work_size)
{
    prob_t p;
    rectcal_status_t st = setup(&p, bad_view, bad_pair, pb, work, work_size), why,
                     fail = RECTCAL_ERR_NO_ROOT;
    int n = pb ? pb->n : 0, first_free, nfree;

    *nsol = 0;
    if (st != RECTCAL_OK)
        return st;

    /* View 0 fixes the labelling unless C is known (then every view can be
     * checked against it). */
    first_free = pb->C_known ? 0 : 1;
    nfree = n - first_free;

    if (pb->lambda_known && !pb->C_known && !pb->pp_known && n == 2) {
        /* Two views: both labellings of view 1 are candidate problems and
         * every valid root of either is a candidate (METHOD.md §5). */
        unsigned m;
        for (m = 0; m < 2; m++) {
            p.c.mask = m << 1;
            *nsol += solve_mask(sols + *nsol, RECTCAL_LSOLVE_MAX_SOLS - *nsol, &why, &p, NULL);
        }
        return *nsol > 0 ? RECTCAL_OK : RECTCAL_ERR_NO_ROOT;
    }

    if (nfree <= ENUM_MAX_FREE) {
        enumerate_masks(sols, nsol, &fail, &p, first_free, nfree);
    } else {
        /* Incremental: the first views enumerated, then each further view
         * joins with the labelling that fits the views before it best (a
         * decision made against a solved problem, never against a majority
         * of unknowns); then one greedy pass over all views (single flips,
         * and view 0 against all the others) polishes. */
        rectcal_lprob_t sub = *pb;
        prob_t q;
        rectcal_lsol_t s;
        unsigned all_free = ((n < 32 ? (1u << n) : 0u) - 1u) & ~((1u << first_free) - 1u);
        int nb = first_free + ENUM_MAX_FREE, j, bv, bp, improved = 1, pass, i;
        sub.n = nb;
        if (setup(&q, &bv, &bp, &sub, work, work_size) == RECTCAL_OK)
            enumerate_masks(sols, nsol, &fail, &q, first_free, ENUM_MAX_FREE);
        for (j = nb; j < n && *nsol; j++) {
            unsigned base = sols[0].mask, lab;
            int have = 0;
            sub.n = j + 1;
            if (setup(&q, &bv, &bp, &sub, work, work_size) != RECTCAL_OK)
                break;
            for (lab = 0; lab < 2; lab++) {
                rectcal_lsol_t start = sols[0];
                q.c.mask = base | (lab << j);
                start.mask = q.c.mask;
                /* Warm: from the solution without view j. */
                if (solve_mask(&s, 1, &why, &q, &start) == 1 && (!have || s.cost < sols[0].cost)) {
                    sols[0] = s;
                    have = 1;
                }
            }
            if (!have)
                *nsol = 0; /* fall back to the greedy search from scratch */
        }
        /* The full problem (setup() above reused the work memory). */
        setup(&p, bad_view, bad_pair, pb, work, work_size);
        if (*nsol == 0) {
            p.c.mask = 0;
            if (solve_mask(&s, 1, &why, &p, NULL) == 1) {
                sols[0] = s;
                *nsol = 1;
            } else {
                fail = worse(fail, why);
            }
        } else {
            /* The incremental solutions were of subsets: re-solve on all. */
            p.c.mask = sols[0].mask;
            if (solve_mask(&s, 1, &why, &p, &sols[0]) == 1)
                sols[0] = s;
            else
                *nsol = 0;
        }
        for (pass = 0; pass < 4 && improved; pass++) {
            improved = 0;
            for (i = 0; i < n; i++) {
                unsigned move = i < first_free ? all_free : (1u << i);
                rectcal_lsol_t start = sols[0];
                p.c.mask = (*nsol ? sols[0].mask : 0u) ^ move;
                start.mask = p.c.mask;
                if (solve_mask(&s, 1, &why, &p, *nsol ? &start : NULL) == 1 &&
                    (*nsol == 0 || s.cost < sols[0].cost)) {
                    sols[0] = s;
                    *nsol = 1;
                    improved = 1;
                }
            }
        }
    }
    if (*nsol > 0 && sols[0].mask != 0u)
        prefer_input_labels(sols, &p);
    return *nsol > 0 ? RECTCAL_OK : fail;
}

rectcal_status_t rectcal_lsolve_track(rectcal_lsol_t *sol, int *bad_view, int *bad_pair,
                                      const rectcal_lprob_t *pb, const rectcal_lsol_t *prev,
                                      void *work, size_t work_size)
{
    prob_t p;
    rectcal_status_t st = setup(&p, bad_view, bad_pair, pb, work, work_size), why;
    if (st != RECTCAL_OK)
        return st;
    p.c.mask = prev->mask;
    if (solve_mask(sol, 1, &why, &p, prev) == 1)
        return RECTCAL_OK;
    return why;
}
