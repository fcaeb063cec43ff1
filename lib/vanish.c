/*
 * vanish.c: per-view vanishing geometry and d(C) (vanish.h, METHOD.md §3-§4).
 */
#include <math.h>

#include "geom.h"
#include "vanish.h"

static int line_of(double l[3], const double p[2], const double q[2])
{
    return rectcal_geom_line_through(l, p[0], p[1], q[0], q[1]);
}

/* Position along t (origin M) of the meet of the vanishing line with the
 * diagonal line dl; HUGE_VAL when they are parallel (meet at infinity). */
static double diag_position(const rectcal_vanish_t *g, const double vl[3], const double dl[3])
{
    double u, v;
    if (!rectcal_geom_meet(&u, &v, vl, dl))
        return HUGE_VAL;
    return (u - g->M[0]) * g->t[0] + (v - g->M[1]) * g->t[1];
}

rectcal_status_t rectcal_vanish_from_quad(rectcal_vanish_t *g, int *bad_pair,
                                          const double q[4][2])
{
    double ab[3], bc[3], cd[3], da[3], ac[3], bd[3], vl[3], x, gp, hp;
    int i;

    *bad_pair = -1;
    for (i = 0; i < 4; i++)
        if (!isfinite(q[i][0]) || !isfinite(q[i][1]))
            return RECTCAL_ERR_NONFINITE;
    if (!line_of(ab, q[0], q[1]) || !line_of(bc, q[1], q[2]) || !line_of(cd, q[2], q[3]) ||
        !line_of(da, q[3], q[0]) || !line_of(ac, q[0], q[2]) || !line_of(bd, q[1], q[3]))
        return RECTCAL_ERR_DEGENERATE_QUAD;

    if (!rectcal_geom_meet(&g->F[0], &g->F[1], ab, cd)) {
        *bad_pair = 0;
        return RECTCAL_ERR_PARALLEL_SIDES;
    }
    if (!rectcal_geom_meet(&g->S[0], &g->S[1], da, bc)) {
        *bad_pair = 1;
        return RECTCAL_ERR_PARALLEL_SIDES;
    }
    g->M[0] = 0.5 * (g->F[0] + g->S[0]);
    g->M[1] = 0.5 * (g->F[1] + g->S[1]);
    g->R = 0.5 * hypot(g->F[0] - g->S[0], g->F[1] - g->S[1]);
    if (!(g->R > 0.0) || !isfinite(g->R))
        return RECTCAL_ERR_DEGENERATE_QUAD;
    g->t[0] = (g->F[0] - g->S[0]) / (2.0 * g->R);
    g->t[1] = (g->F[1] - g->S[1]) / (2.0 * g->R);
    if (!line_of(vl, g->F, g->S))
        return RECTCAL_ERR_DEGENERATE_QUAD;

    /* G and H are harmonic conjugates of F and S (g h = R^2): take the one
     * inside the circle; when a diagonal is parallel to the vanishing line
     * its point is at infinity and the other sits at M. */
    gp = diag_position(g, vl, ac);
    hp = diag_position(g, vl, bd);
    if (fabs(gp) <= fabs(hp))
        x = gp;
    else
        x = hp;
    if (!isfinite(x) || !(fabs(x) < g->R))
        return RECTCAL_ERR_DEGENERATE_QUAD;
    g->L = fabs(x);
    g->s = (x < 0.0) ? -1 : 1;
    g->e[0] = g->s * g->t[0];
    g->e[1] = g->s * g->t[1];

    g->P = g->L * g->L + g->R * g->R;
    g->Q = 2.0 * g->R * g->L;
    g->D = 2.0 * g->L;
    g->E = g->R + g->L * g->L / g->R;
    return RECTCAL_OK;
}

double rectcal_vanish_d(const rectcal_vanish_t *g, double C, double *dd_dC)
{
    double cb = g->s * C, den = g->D * cb + g->E;
    if (dd_dC)
        *dd_dC = g->s * (g->P * g->E - g->Q * g->D) / (den * den);
    return (g->P * cb + g->Q) / den;
}

int rectcal_vanish_d_inverse(double *C, const rectcal_vanish_t *g, double d)
{
    /* d (D cb + E) = P cb + Q  =>  cb = (E d - Q) / (P - D d) */
    double den = g->P - g->D * d;
    if (den == 0.0)
        return 0;
    *C = g->s * (g->E * d - g->Q) / den;
    return isfinite(*C);
}
