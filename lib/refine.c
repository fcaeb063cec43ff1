/*
 * refine.c: the joint refinement (refine.h): every calibration parameter
 * and every view's pose at once, by Levenberg-Marquardt on the
 * maximum-likelihood cost, started from the paper's result; then the
 * uncertainty of each parameter, the views that add nothing, what view
 * would help, and whether the target behaves like a flat rectangle.
 *
 * ---- The model ------------------------------------------------------------
 * Parameters: the globals g = (fx, fy, u0, v0, k1, k2, h), h = |BC| / |AB|
 * = 1 / aspect (fy = fx / lambda when the pixel ratio is known; anything
 * the user fixed is held), and per view the pose (R, T) of the rectangle
 * frame of METHOD.md §8: origin A, x along A->B, y along A->D, |AB| = 1, so
 *     A = (0, 0, 0), B = (1, 0, 0), C = (1, h, 0), D = (0, h, 0),
 *     X_cam = R X_rect + T.
 * A side P->Q of the rectangle is seen through the plane spanned by the
 * camera centre and its two vertices, whose normal is
 *     m = X_P x X_Q,      X_P = R P + T,  X_Q = R Q + T.
 * In normalised ideal coordinates (x_i, y_i) = ((u - u0)/fx, (v - v0)/fy)
 * the side's image is the line m1 x_i + m2 y_i + m3 = 0 (the pinhole
 * projection of a plane through the centre).
 *
 * A measured point p_d = (ud, vd) lies in the distorted image. The
 * correction (METHOD.md §2) maps it to the ideal image:
 *     x = (ud - u0)/fx,  y = (vd - v0)/fy,  rho = x^2 + y^2,
 *     s = 1 + k1 rho + k2 rho^2,   (x_i, y_i) = s (x, y).
 * So the point's algebraic residual is
 *     e(p_d) = s (m1 x + m2 y) + m3 = s a + m3,     a = m1 x + m2 y,
 * zero exactly when the corrected point lies on the side's line.
 *
 * ---- The cost ---------------------------------------------------------------
 * The noise is in the measured points, isotropic and Gaussian with one
 * sigma in the distorted image (the detector's sub-pixel edge positions).
 * The maximum-likelihood estimate minimises the sum of squared distances,
 * in the distorted image, from each point to the side's distorted image
 * (a curve). To first order that distance is the algebraic residual over
 * its gradient with respect to the measured point (the smallest
 * displacement of p_d that makes e vanish, as in Sampson's distance):
 *     r = e / |grad_pd e|,
 *     grad_pd e = (G_u / fx, G_v / fy),
 *     G_u = s m1 + 2 s' a x,   G_v = s m2 + 2 s' a y,   s' = k1 + 2 k2 rho.
 * The neglected term is of order r^2 times the curvature of the distorted
 * side (below 1e-6 px for a 1 px residual in every lens rectcal accepts),
 * and r is exactly zero on the side, so noise-free data are fitted
 * exactly. r does not depend on the scale of m, nor on the direction in
 * which a side's points run. The cost is
 *     E = sum over points of rho_loss(r),
 * rho_loss(r) = r^2 (least squares), or Huber / Cauchy (rectcal/refine.h)
 * against outlying points, minimised by iteratively reweighted least
 * squares: each Gauss-Newton system weighs a residual by
 * w = rho_loss'(r) / (2 r) at the current estimate (1 for least squares,
 * min(1, c/|r|) for Huber, 1 / (1 + r^2/c^2) for Cauchy), and a step is
 * accepted only when it lowers E itself.
 *
 * ---- The Jacobian -----------------------------------------------------------
 * With g_n = |grad_pd e| and for any parameter q,
 *     dr/dq = (de/dq - r dg_n/dq) / g_n,
 *     dg_n/dq = (g_u dG_u/dq / fx + g_v dG_v/dq / fy) / g_n  (+ the explicit
 *               -g_u^2 / (fx g_n) for q = fx, -g_v^2 / (fy g_n) for q = fy),
 * g_u = G_u / fx, g_v = G_v / fy. The inner derivatives (s'' = 2 k2):
 *     de/dx = G_u,  de/dy = G_v,
 *     dG_u/dx = 4 s' m1 x + 4 s'' a x^2 + 2 s' a,
 *     dG_u/dy = 2 s' m1 y + 4 s'' a x y + 2 s' m2 x,
 *     dG_v/dx = 2 s' m2 x + 4 s'' a x y + 2 s' m1 y,
 *     dG_v/dy = 4 s' m2 y + 4 s'' a y^2 + 2 s' a,
 *     k1: de = rho a,    dG_u = rho m1 + 2 a x,       dG_v = rho m2 + 2 a y,
 *     k2: de = rho^2 a,  dG_u = rho^2 m1 + 4 rho a x, dG_v = rho^2 m2 + 4 rho a y,
 *     m1: de = s x,      dG_u = s + 2 s' x^2,         dG_v = 2 s' x y,
 *     m2: de = s y,      dG_u = 2 s' x y,             dG_v = s + 2 s' y^2,
 *     m3: de = 1,        dG_u = dG_v = 0,
 * and the chain through x = (ud - u0)/fx, y = (vd - v0)/fy:
 *     dx/du0 = -1/fx, dx/dfx = -x/fx, dy/dv0 = -1/fy, dy/dfy = -y/fy.
 * The side's normal m and the pose: the rotation is perturbed on the left,
 * R <- exp([omega]x) R, about omega = 0 at every step (so no angle
 * parameterisation ever reaches a singularity), and
 *     dm/domega_k = (e_k x R P) x X_Q + X_P x (e_k x R Q),
 *     dm/dT_k     = e_k x (X_Q - X_P),
 *     dm/dh       = (R dP/dh) x X_Q + X_P x (R dQ/dh),  dC/dh = dD/dh = (0, 1, 0).
 * tests/unit/test_refine.c checks every one against central differences.
 *
 * ---- The solve ----------------------------------------------------------------
 * The normal equations (J^T W J + mu diag(J^T W J)) dx = -J^T W r
 * (Marquardt) have an arrow structure: the globals couple with every view,
 * the views' poses only with the globals. So they are never formed
 * densely: per view the 6 x 6 pose block C_i, the globals x pose block
 * B_i, the view's share A_i of the globals' block, and the gradients. The
 * poses are eliminated (Schur complement)
 *     S = sum_i (A_i - B_i C_i^-1 B_i^T),  rhs = b_g - sum_i B_i C_i^-1 b_i,
 * S dg = rhs is solved by Cholesky after scaling S to unit diagonal, and
 * each view's step follows as dp_i = C_i^-1 (b_i - B_i^T dg). Memory and
 * time are linear in the number of views. mu starts at 1e-10 (nearly
 * Gauss-Newton: the paper's result is close), is divided by 10 after an
 * accepted step and multiplied by 10 after a rejected one; a step outside
 * the model's domain (f, h <= 0, a vertex behind the camera, the
 * correction not monotonic over the points) is rejected.
 *
 * ---- The statistics -------------------------------------------------------------
 * At the optimum, with N points and P free parameters (poses included),
 *     sigma_noise^2 = sum w r^2 / (N - P),
 *     Cov(g) = sigma_noise^2 S^-1,  S = sum_i S_i (undamped),
 * the marginal covariance of the globals (the Schur complement is exactly
 * the inverse of the globals' block of (J^T W J)^-1). Under a robust loss
 * the scale is an M-estimator's (Huber 1981, sec. 7.6): with psi = w r
 * and psi' its derivative,
 *     Cov(g) = [sum psi^2 / (N - P)] / (mean psi')^2 (J^T J)^-1,
 * and (J^T J)^-1 ~ mean(w) (J^T W J)^-1, so sigma_noise^2 above becomes
 *     sum psi^2 / (N - P) * N sum w / (sum psi')^2,
 * which is sum r^2 / (N - P) for least squares. (The IRLS shortcut,
 * sum w r^2 / (N - P) with (J^T W J)^-1, is 13% low in sigma for the
 * Cauchy loss at 2.385 sigma on Gaussian noise.) noise_px stays
 * sqrt(sum w r^2 / (N - P)). The condition number
 * is that of S scaled to unit diagonal. A view's contribution is S_i, so
 * the covariance without view i is sigma_noise^2 (S - S_i)^-1, which says
 * what the view adds (sigma_gain; redundant below redundant_rel).
 *
 * The target test: the noise is estimated a second time, from the second
 * differences of the residuals along each side (d_j = r_{j+1} - 2 r_j +
 * r_{j-1}, E d_j^2 = 6 sigma^2 for independent noise), which a smooth
 * systematic error (a bent side, a rectangle that is not one, a lens the
 * model cannot follow) barely touches; a view whose residual variance
 * (over its degrees of freedom) exceeds flat_ratio times that, and whose
 * rms exceeds flat_min_px, is inconsistent with a flat rectangle:
 *     excess_i = [sum_i r^2 / (n_i - 6 - P_g n_i / N)] / [sum d^2 / (6 n_d)],
 * n_i the view's points, N all of them, P_g the free globals, the local
 * noise pooled over every view's n_d second differences. Under least
 * squares the sums run over every point. Under a robust loss they run over
 * the inliers only, unweighted: a point is an outlier when a second
 * difference that holds it (centred on it or on a neighbour) exceeds
 * FLAT_JUMP_SIGMAS (5) times 1.4826 median |d| at the optimum (the robust
 * stage's own evidence, blind to smooth misfits), and d runs over triples
 * of consecutive inliers (n_i, N the inliers' counts). Why:
 *   - sum w r^2 lets the loss discount the very misfit the test is to see:
 *     a redescending fit gives up the view the others disagree with most,
 *     as if its smooth misfit were outlying (test_refine's screen
 *     keystoned by 2% with every 37th point thrown 10 px: view 1 is at
 *     excess 42 on its inliers);
 *   - d over every point lets an outlier of e px add about e^2 (100 px^2
 *     at 10 px) to the local noise: that screen came out f +12% with
 *     every excess below 4 and only the warning outliers;
 *   - the points the loss weighs below 1/2 (|r| > c, n_downweighted's) are
 *     no better as the outliers: a smooth misfit reaches c too, and
 *     dropping its largest residuals hides it (the sheet curled by 2%
 *     with those outliers: excess 3.1-4.7 that way, 12-15 on the inliers,
 *     11-13 by least squares without the outliers).
 * A Gaussian second difference exceeds 5 sigma once in 1.7 million, so
 * clean data lose nothing; an isolated displacement e below the cutoff
 * adds e^2 to sum r^2 and (e^2 + 4 e^2 + e^2) / 6 = e^2 to sum d^2 / 6,
 * both sides alike. Domain: isolated outliers. A run of consecutive points
 * displaced alike (half a side misread on the same side of the line) makes
 * no jump inside the run and counts as its view's misfit: that view is
 * flagged (opencv-left's left02 among 13, as least squares flags it).
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "geom.h"
#include "linalg.h"
#include "refine.h"
#include "rectcal/model.h"

#define NG RECTCAL_REFINE_NG
#define NP RECTCAL_REFINE_NP
enum { FX = RECTCAL_PARAM_FX, FY, U0, V0, K1, K2, HH };

#define MU0 1e-10
#define MU_MAX 1e12
/* A step is converged when every component is below XTOL times its
 * parameter's scale (f for fx, fy, u0, v0; 1 for k and rotations; h; |T| + 1). */
#define XTOL 1e-10
/* A step is accepted when it does not raise the cost by more than this
 * relative amount: near the optimum a Gauss-Newton step's true decrease
 * falls below the rounding of the cost itself (a step of 1e-9 of the
 * parameters changes the cost by ~1e-18 of it), and a strict test would
 * stop there, a few 1e-9 from the optimum, where the gradient (accurate
 * to ~1e-14) still points on. */
#define COST_EPS 1e-13
/* The robust fit's first stage (lm_robust) hands over to the second when an
 * accepted step lowers the cost by less than this fraction of it. */
#define IRLS_SLOW 1e-2
/* sigma_gain when removing the view leaves the problem singular. */
#define GAIN_ESSENTIAL 1e6
/* Views whose tilt axes spread less than this (the resultant length of
 * their doubled axis angles, weighted by sin(tilt)) share one axis:
 * 0.64 = cos(2 * 25 deg). */
#define ONE_AXIS_R 0.64
/* All views below this tilt are "nearly frontal". */
#define FRONTAL_DEG 15.0

#define RAD_TO_DEG (180.0 / 3.14159265358979323846)

/* ---- names --------------------------------------------------------------- */

#define NAME2_(e, name) name,
#define NAME3_(e, name, msg) name,
#define MSG3_(e, name, msg) msg,
static const char *const loss_names[] = {RECTCAL_LOSS_LIST(NAME2_)};
static const char *const param_names[] = {RECTCAL_PARAM_LIST(NAME2_)};
static const char *const stop_names[] = {RECTCAL_REFINE_STOP_LIST(NAME2_)};
static const char *const advice_names[] = {RECTCAL_ADVICE_LIST(NAME3_)};
static const char *const advice_msgs[] = {RECTCAL_ADVICE_LIST(MSG3_)};
static const char *const warning_names[] = {RECTCAL_WARNING_LIST(NAME3_)};
static const char *const warning_msgs[] = {RECTCAL_WARNING_LIST(MSG3_)};
#undef NAME2_
#undef NAME3_
#undef MSG3_

const char *rectcal_loss_name(rectcal_loss_t l)
{
    return (unsigned)l < (unsigned)RECTCAL_LOSS_COUNT ? loss_names[l] : "unknown";
}

const char *rectcal_param_name(rectcal_param_t p)
{
    return (unsigned)p < (unsigned)RECTCAL_PARAM_COUNT ? param_names[p] : "none";
}

const char *rectcal_refine_stop_name(rectcal_refine_stop_t s)
{
    return (unsigned)s < (unsigned)RECTCAL_REFINE_STOP_COUNT ? stop_names[s] : "unknown";
}

const char *rectcal_advice_name(rectcal_advice_t a)
{
    return (unsigned)a < (unsigned)RECTCAL_ADVICE_COUNT ? advice_names[a] : "unknown";
}

const char *rectcal_advice_str(rectcal_advice_t a)
{
    return (unsigned)a < (unsigned)RECTCAL_ADVICE_COUNT ? advice_msgs[a] : "unknown advice code";
}

const char *rectcal_warning_name(rectcal_warning_t w)
{
    return (unsigned)w < (unsigned)RECTCAL_WARNING_COUNT ? warning_names[w] : "unknown";
}

const char *rectcal_warning_str(rectcal_warning_t w)
{
    return (unsigned)w < (unsigned)RECTCAL_WARNING_COUNT ? warning_msgs[w] : "unknown warning";
}

/* ---- the workspace ---------------------------------------------------------- */

typedef struct {
    double R[9], T[3]; /* R_cam_rect, T_cam_rect */
} vpose_t;

/* One view's share of the normal equations and of the statistics. Blocks
 * over the free globals use the leading dimension NG (rows j < n_free). */
typedef struct {
    double A[NG * NG];  /* J_g^T W J_g */
    double B[NG * NP];  /* J_g^T W J_p */
    double C[NP * NP];  /* J_p^T W J_p */
    double Cf[NP * NP]; /* Cholesky factor of the damped (or undamped) C */
    double bg[NG];      /* -J_g^T W r */
    double bp[NP];      /* -J_p^T W r */
    double dp[NP];      /* the view's step */
    double cost;        /* sum rho_loss(r) */
    double ss;          /* sum r^2, px^2 */
    double ssw;         /* sum w r^2, px^2 */
    double spsi2;       /* sum psi^2, psi = w r = rho_loss'(r) / 2, px^2 */
    double sdpsi, sh;   /* sum psi'(r) and sum h (the curvature's weight) */
    double d2, n_d2;    /* second differences: sum d^2 and their count */
    double n;           /* points */
} vblock_t;

#define WS_MAGIC 0x52464e45u

typedef struct {
    uint32_t magic;
    int max_views;
    vblock_t *blk;
    vpose_t *pose, *trial;
} ws_t;

#define ALIGN_UP(x) (((x) + sizeof(double) - 1) / sizeof(double) * sizeof(double))

size_t rectcal_refine_work_size(int max_views)
{
    if (max_views < 1 || max_views > RECTCAL_MAX_VIEWS)
        return 0;
    return sizeof(double) + ALIGN_UP(sizeof(ws_t)) +
           (size_t)max_views * (ALIGN_UP(sizeof(vblock_t)) + 2 * ALIGN_UP(sizeof(vpose_t)));
}

static ws_t *ws_place(void *work, size_t size, int n_views)
{
    char *p = work;
    ws_t *w;
    size_t r;
    if (!work || n_views < 1 || n_views > RECTCAL_MAX_VIEWS ||
        size < rectcal_refine_work_size(n_views))
        return NULL;
    r = (uintptr_t)p % sizeof(double);
    if (r)
        p += sizeof(double) - r;
    w = (ws_t *)(void *)p;
    p += ALIGN_UP(sizeof(ws_t));
    w->magic = WS_MAGIC;
    w->max_views = n_views;
    w->blk = (vblock_t *)(void *)p;
    p += (size_t)n_views * ALIGN_UP(sizeof(vblock_t));
    w->pose = (vpose_t *)(void *)p;
    p += (size_t)n_views * ALIGN_UP(sizeof(vpose_t));
    w->trial = (vpose_t *)(void *)p;
    return w;
}

/* ---- the problem --------------------------------------------------------------- */

typedef struct {
    const rectcal_view_t *views;
    int n_views;
    int rot[RECTCAL_MAX_VIEWS]; /* rectangle side s is the view's side (s + rot) & 3 */
    int n_free;
    int free_idx[NG];           /* free parameter j is global free_idx[j] */
    int fy_tied;                /* fy = fx / lambda (the pixel ratio is known) */
    double lambda;
    rectcal_loss_t loss;
    double loss_c;              /* 0: least squares */
    int exact_curv;             /* 1: the curvature weighs by psi', not w (lm_robust) */
    double n_points;
} prob_t;

/* ---- small vector helpers ---------------------------------------------------------- */

static void mat3_vec(double out[3], const double R[9], const double v[3])
{
    rectcal_la_mat3_vec(out, R, v);
}

static void cross(double out[3], const double a[3], const double b[3])
{
    rectcal_geom_cross3(out, a, b);
}

void rectcal_refine_rotate(double out[9], const double w[3], const double R[9])
{
    double th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2], a, b, E[9];
    /* exp([w]x) = I + a [w]x + b [w]x^2, a = sin t / t, b = (1 - cos t) / t^2;
     * their Taylor series below 1e-4 rad (error < 1e-17). */
    if (th2 < 1e-8) {
        a = 1.0 - th2 / 6.0;
        b = 0.5 - th2 / 24.0;
    } else {
        double th = sqrt(th2);
        a = sin(th) / th;
        b = (1.0 - cos(th)) / th2;
    }
    E[0] = 1.0 - b * (w[1] * w[1] + w[2] * w[2]);
    E[1] = -a * w[2] + b * w[0] * w[1];
    E[2] = a * w[1] + b * w[0] * w[2];
    E[3] = a * w[2] + b * w[0] * w[1];
    E[4] = 1.0 - b * (w[0] * w[0] + w[2] * w[2]);
    E[5] = -a * w[0] + b * w[1] * w[2];
    E[6] = -a * w[1] + b * w[0] * w[2];
    E[7] = a * w[0] + b * w[1] * w[2];
    E[8] = 1.0 - b * (w[0] * w[0] + w[1] * w[1]);
    rectcal_la_mat3_mul(out, E, R);
}

/* Rectangle vertex v (0..3 = A..D) in its own frame. */
static void rect_vertex(double X[3], int v, double h)
{
    static const double vx[4] = {0.0, 1.0, 1.0, 0.0}, vy[4] = {0.0, 0.0, 1.0, 1.0};
    X[0] = vx[v & 3];
    X[1] = vy[v & 3] * h;
    X[2] = 0.0;
}

/*
 * The normal m = X_P x X_Q of rectangle side rs (P = vertex rs, Q = vertex
 * rs + 1) and, when dm is not NULL, dm[i][k] = dm_i / d(omega_k, T_k, h)
 * for k = 0..2 (rotation), 3..5 (translation), 6 (h).
 */
static void side_normal(double m[3], double dm[3][NP + 1], const vpose_t *ps, double h, int rs)
{
    static const double vy[4] = {0.0, 0.0, 1.0, 1.0};
    double P[3], Q[3], RP[3], RQ[3], XP[3], XQ[3], d[3], t1[3], t2[3], ek[3], a[3], b[3];
    int i, k;
    rect_vertex(P, rs, h);
    rect_vertex(Q, rs + 1, h);
    mat3_vec(RP, ps->R, P);
    mat3_vec(RQ, ps->R, Q);
    for (i = 0; i < 3; i++) {
        XP[i] = RP[i] + ps->T[i];
        XQ[i] = RQ[i] + ps->T[i];
        d[i] = XQ[i] - XP[i];
    }
    cross(m, XP, XQ);
    if (!dm)
        return;
    for (k = 0; k < 3; k++) {
        ek[0] = ek[1] = ek[2] = 0.0;
        ek[k] = 1.0;
        cross(a, ek, RP); /* dX_P / domega_k */
        cross(b, ek, RQ);
        cross(t1, a, XQ);
        cross(t2, XP, b);
        for (i = 0; i < 3; i++)
            dm[i][k] = t1[i] + t2[i];
        cross(t1, ek, d);
        for (i = 0; i < 3; i++)
            dm[i][3 + k] = t1[i];
    }
    /* dX/dh = R (0, 1, 0) for C and D: column 1 of R. */
    for (i = 0; i < 3; i++) {
        a[i] = ps->R[3 * i + 1] * vy[rs & 3];
        b[i] = ps->R[3 * i + 1] * vy[(rs + 1) & 3];
    }
    cross(t1, a, XQ);
    cross(t2, XP, b);
    for (i = 0; i < 3; i++)
        dm[i][6] = t1[i] + t2[i];
}

/* The range of gn^2 = g_u^2 + g_v^2 where gn = sqrt(gn^2) is as good as
 * hypot(g_u, g_v): the square is a normal double (DBL_MIN = 2^-1022), so
 * it carries full precision, and it is finite (below 2^1000, far under
 * DBL_MAX), so nothing overflowed; the sum then rounds once and the root
 * once (within about 1 ulp of hypot's result, against r's own rounding of
 * ~1e-16 relative). Outside, hypot scales its arguments. In practice gn is
 * |m| O(1) / f with |m| the product of two vertices' depths in units of
 * |AB|: 1e-8 to 1e5, hundreds of orders of magnitude inside the range, so
 * the fallback never runs on real data (test_refine scales a pose by
 * 1e+-80 to reach it). */
#define GN2_MIN 0x1p-1022
#define GN2_MAX 0x1p1000

/*
 * One point's residual r (distorted pixels, see the top of the file) and,
 * when jg is not NULL, dr/dg (jg[NG], the h slot 0: h enters through m)
 * and dr/dm (jm[3]; jg only with jm). Returns 0, or -1 where the gradient
 * of e vanishes.
 */
static int point_residual(double *r_out, double *rho_out, double jg[NG], double jm[3],
                          const double g[NG], const double inv_f[2], const double m[3], double ud,
                          double vd)
{
    /* Multiplications by the reciprocals of fx, fy (inv_f, the caller's,
     * once for all points) and gn instead of divisions (such a quotient
     * rounds twice: ~1e-16 of it), but for x and y themselves, which
     * everything else follows: rounded as before, they keep the bundled
     * sets' solves on their paths (test_refine_real's rendered udacity
     * seed 7 takes another way through the joining of views from a 1-ulp
     * change in x and y, and fails) */
    double k1 = g[K1], k2 = g[K2], ifx = inv_f[0], ify = inv_f[1];
    double x = (ud - g[U0]) / g[FX], y = (vd - g[V0]) / g[FY], rho = x * x + y * y;
    double s = 1.0 + rho * (k1 + rho * k2), s1 = k1 + 2.0 * k2 * rho, s2 = 2.0 * k2;
    double a = m[0] * x + m[1] * y, e = s * a + m[2];
    double Gu = s * m[0] + 2.0 * s1 * a * x, Gv = s * m[1] + 2.0 * s1 * a * y;
    double gu = Gu * ifx, gv = Gv * ify, gn2 = gu * gu + gv * gv, gn, ign, r, cu, cv;
    double Gu_x, Gu_y, Gv_x, Gv_y, g_x, g_y;
    /* |grad e| by sqrt where its square is a normal double, by hypot
     * where that over- or underflows (GN2_MIN, GN2_MAX) */
    gn = gn2 >= GN2_MIN && gn2 <= GN2_MAX ? sqrt(gn2) : hypot(gu, gv);
    if (!(gn > 0.0) || !isfinite(gn) || !isfinite(e))
        return -1;
    ign = 1.0 / gn;
    r = e * ign;
    *r_out = r;
    if (rho_out)
        *rho_out = rho;
    if (!jm)
        return 0;
    /* dg_n for inner derivatives (dG_u, dG_v); dr from (de, dg_n). */
    cu = gu * ifx * ign;
    cv = gv * ify * ign;
#define DGN(dGu, dGv) (cu * (dGu) + cv * (dGv))
#define DR(de, dg) (((de) - r * (dg)) * ign)
    jm[0] = DR(s * x, DGN(s + 2.0 * s1 * x * x, 2.0 * s1 * x * y));
    jm[1] = DR(s * y, DGN(2.0 * s1 * x * y, s + 2.0 * s1 * y * y));
    jm[2] = ign;
    if (!jg)
        return 0;
    Gu_x = 4.0 * s1 * m[0] * x + 4.0 * s2 * a * x * x + 2.0 * s1 * a;
    Gu_y = 2.0 * s1 * m[0] * y + 4.0 * s2 * a * x * y + 2.0 * s1 * m[1] * x;
    Gv_x = 2.0 * s1 * m[1] * x + 4.0 * s2 * a * x * y + 2.0 * s1 * m[0] * y;
    Gv_y = 4.0 * s1 * m[1] * y + 4.0 * s2 * a * y * y + 2.0 * s1 * a;
    g_x = DGN(Gu_x, Gv_x);
    g_y = DGN(Gu_y, Gv_y);
    jg[U0] = -DR(Gu, g_x) * ifx;
    jg[V0] = -DR(Gv, g_y) * ify;
    jg[FX] = DR(-Gu * x * ifx, -g_x * x * ifx - gu * cu);
    jg[FY] = DR(-Gv * y * ify, -g_y * y * ify - gv * cv);
    jg[K1] = DR(rho * a, DGN(rho * m[0] + 2.0 * a * x, rho * m[1] + 2.0 * a * y));
    jg[K2] = DR(rho * rho * a,
                DGN(rho * rho * m[0] + 4.0 * rho * a * x, rho * rho * m[1] + 4.0 * rho * a * y));
    jg[HH] = 0.0;
#undef DGN
#undef DR
    return 0;
}

int rectcal_refine_point(double *r, double dg[NG], double dpose[NP], const double g[NG],
                         const double R_cam_rect[9], const double T_cam_rect[3], int side,
                         double ud, double vd)
{
    vpose_t ps;
    double m[3], dm[3][NP + 1], jm[3], inv_f[2];
    int k;
    memcpy(ps.R, R_cam_rect, sizeof(ps.R));
    memcpy(ps.T, T_cam_rect, sizeof(ps.T));
    side_normal(m, dm, &ps, g[HH], side & 3);
    inv_f[0] = 1.0 / g[FX];
    inv_f[1] = 1.0 / g[FY];
    if (point_residual(r, NULL, dg, jm, g, inv_f, m, ud, vd) != 0)
        return -1;
    dg[HH] = jm[0] * dm[0][6] + jm[1] * dm[1][6] + jm[2] * dm[2][6];
    for (k = 0; k < NP; k++)
        dpose[k] = jm[0] * dm[0][k] + jm[1] * dm[1][k] + jm[2] * dm[2][k];
    return 0;
}

/* ---- the loss ------------------------------------------------------------------------ */

/* rho_loss(r), the IRLS weight w = rho_loss'(r) / (2 r) and, when dpsi is
 * not NULL, psi'(r) with psi = w r = rho_loss'(r) / 2 (1 for least
 * squares; Huber 1 inside c, 0 beyond; Cauchy (1 - q) / (1 + q)^2). */
static double loss_of(double *w, double *dpsi, const prob_t *pb, double r)
{
    double c = pb->loss_c, ar = fabs(r), one;
    if (!dpsi)
        dpsi = &one;
    if (!(c > 0.0)) {
        *w = *dpsi = 1.0;
        return r * r;
    }
    if (pb->loss == RECTCAL_LOSS_CAUCHY) {
        double q = r * r / (c * c);
        *w = 1.0 / (1.0 + q);
        *dpsi = (1.0 - q) * *w * *w;
        return c * c * log1p(q);
    }
    if (ar <= c) {
        *w = *dpsi = 1.0;
        return r * r;
    }
    *w = c / ar;
    *dpsi = 0.0;
    return 2.0 * c * ar - c * c;
}

/* ---- the automatic robust stage ------------------------------------------------------------ */

/*
 * After a least-squares fit, an outlier is a point whose residual jumps
 * away from its neighbours' along the side, measured on a scale the
 * outliers cannot inflate. The second differences of the residuals along
 * each side, d_j = r_{j+1} - 2 r_j + r_{j-1} (as for local_noise_px), are
 * blind to smooth misfits (a lens the model cannot follow at the frame's
 * edges, a curled sheet: real, but no reason to discount points) and
 * jump by 2 e at a point displaced by e. Their scale is sigma_d = 1.4826
 * median |d| (1.4826 = 1 / Phi^-1(3/4) makes a median absolute value
 * sigma for Gaussian noise; half the values can be outliers before it
 * breaks, Hampel 1974), and a d beyond outlier_sigmas sigma_d (5: a
 * Gaussian value lies that far once in 1.7 million; the largest of 10^4
 * is about 4 sigma) says there is an outlier.
 *
 * Then the fit is redone with the Cauchy loss at c = 2.385 sigma_r, the
 * scale at which its estimate keeps 95% of least squares' efficiency on
 * Gaussian noise (Holland and Welsch 1977), sigma_r = 1.4826 median |r|
 * sqrt(N / (N - P)) the residuals' own robust scale (a fit's residuals
 * are smaller than the noise: their mean square is sigma^2 (N - P) / N, N
 * points, P free parameters, poses included; with two or three views P
 * is a quarter of N). sigma_r is taken again from the Cauchy fit (the
 * outliers no longer bend it, so the inliers' residuals shrink) and the
 * fit redone until it changes by less than RB_SCALE_TOL (RB_ROUNDS at
 * most). Cauchy rather than Huber because it is redescending: a corner
 * 2 px off pulls a least-squares or Huber fit in proportion to its
 * distance, a Cauchy fit hardly at all; its non-convexity is harmless
 * from the least-squares optimum, a good start when the outliers are few.
 *
 * sigma_d is taken no smaller than RB_FLOOR_PX (1e-3 px, far above the
 * rounding of noise-free data, ~1e-12 px, whose second differences are
 * no Gaussian and would otherwise "find" outliers of 1e-11 px, and far
 * below any detector's noise).
 *
 * Not with two views (RB_MIN_VIEWS): at the method's minimum the poses and
 * the intrinsics are fitted to so few points that down-weighting a few
 * trades the calibration for them. opencv-left's two views (left02, whose
 * corners are off by up to 2 px along half a side, and left05): least
 * squares f -4.6% with sigma 15.5 px; the robust stage down-weights 3
 * points and gives -8.6% with sigma 3.7 px, an error 12 of its sigmas.
 *
 * A median needs no storage: it is the t where the count of values above
 * t falls to half, found by bisection over [0, max], each step one pass
 * over the points (RB_MEDIAN_STEPS halvings: 2^-30 of the largest value,
 * far below the scale's own sampling error ~1/sqrt(N)).
 */
#define MAD_TO_SIGMA 1.4826
#define CAUCHY_EFF95 2.385
#define RB_MEDIAN_STEPS 30
#define RB_LEVELS 5 /* bisection steps per pass over the points */
#define RB_MAX_THRESHOLDS 31 /* 2^RB_LEVELS - 1 */
#define RB_ROUNDS 8
#define RB_MIN_VIEWS 3
#define RB_FLOOR_PX 1e-3
#define RB_SCALE_TOL 0.01
/* The target test's outliers under a robust loss (top of the file): a
 * second difference beyond this many robust sigmas, as the robust stage
 * finds them at its default outlier_sigmas. */
#define FLAT_JUMP_SIGMAS 5.0

/* Over every point at (g, poses), of |r| (diff 0) or of the residuals'
 * |second differences| along the sides (diff 1): how many exceed each of
 * the nt thresholds t (ascending; n_above[k] for t[k]), how many there
 * are (*n_all) and the largest (*v_max). Returns 0, or -1 where a
 * residual is undefined. */
static int values_above(double *n_above, int nt, const double *t, double *n_all, double *v_max,
                        const prob_t *pb, const double g[NG], const vpose_t *poses, int diff)
{
    double hist[RB_MAX_THRESHOLDS + 1], inv_f[2];
    int i, s, j, k;
    inv_f[0] = 1.0 / g[FX];
    inv_f[1] = 1.0 / g[FY];
    *n_all = *v_max = 0.0;
    for (k = 0; k <= nt; k++)
        hist[k] = 0.0;
    for (i = 0; i < pb->n_views; i++) {
        const rectcal_view_t *vw = &pb->views[i];
        for (s = 0; s < 4; s++) {
            int s_in = (s + pb->rot[i]) & 3;
            const double *pts = vw->pts[s_in];
            double m[3], rm1 = 0.0, rm2 = 0.0;
            side_normal(m, NULL, &poses[i], g[HH], s);
            for (j = 0; j < vw->n[s_in]; j++) {
                double r, v;
                int lo, hi;
                if (point_residual(&r, NULL, NULL, NULL, g, inv_f, m, pts[2 * j],
                                   pts[2 * j + 1]) != 0)
                    return -1;
                v = fabs(diff ? r - 2.0 * rm1 + rm2 : r);
                rm2 = rm1;
                rm1 = r;
                if (diff && j < 2)
                    continue;
                *n_all += 1.0;
                /* how many thresholds v exceeds (they ascend: a prefix) */
                lo = 0;
                hi = nt;
                while (lo < hi) {
                    int mid = (lo + hi) / 2;
                    if (v > t[mid])
                        lo = mid + 1;
                    else
                        hi = mid;
                }
                hist[lo] += 1.0;
                if (v > *v_max)
                    *v_max = v;
            }
        }
    }
    /* n_above[k]: the values beyond more than k thresholds */
    for (k = nt - 1; k >= 0; k--) {
        n_above[k] = hist[k + 1];
        hist[k] += hist[k + 1];
    }
    return 0;
}

/* The thresholds of `levels` bisection steps from [lo, hi] into t, in
 * order (2^levels - 1, ascending), as the steps would take them: level by
 * level, in 1-based positions p = 0..2^levels (0 stands for lo,
 * 2^levels for hi), the node at p with stride q halves [p - q, p + q]. */
static void bisect_thresholds(double *t, double lo, double hi, int levels)
{
    int n = 1 << levels, q, p;
    for (q = n / 2; q >= 1; q /= 2)
        for (p = q; p < n; p += 2 * q)
            t[p - 1] = 0.5 * ((p - q == 0 ? lo : t[p - q - 1]) + (p + q == n ? hi : t[p + q - 1]));
}

/* 1.4826 times the median of the values of values_above(diff) into *scale.
 * Returns 0, or -1 when there are none or a residual is undefined. The
 * bisection's RB_MEDIAN_STEPS steps are taken RB_LEVELS at a time: one
 * pass counts the values above every threshold the next RB_LEVELS steps
 * could try, then the steps walk down that tree (the same thresholds and
 * decisions as one pass per step, in a fifth of the passes). */
static int robust_scale(double *scale, const prob_t *pb, const double g[NG],
                        const vpose_t *poses, int diff)
{
    double lo = 0.0, hi, n, n_all, mx, t[RB_MAX_THRESHOLDS], cnt[RB_MAX_THRESHOLDS];
    double inf = HUGE_VAL;
    int k;
    if (values_above(&n, 1, &inf, &n_all, &hi, pb, g, poses, diff) != 0 || !(n_all > 0.0))
        return -1;
    for (k = 0; k < RB_MEDIAN_STEPS; k += RB_LEVELS) {
        int levels = RB_MEDIAN_STEPS - k < RB_LEVELS ? RB_MEDIAN_STEPS - k : RB_LEVELS;
        int base = 0, half = 1 << (levels - 1), l;
        bisect_thresholds(t, lo, hi, levels);
        values_above(cnt, (1 << levels) - 1, t, &n_all, &mx, pb, g, poses, diff);
        /* the subtree of in-order indices [base, base + 2 half - 1) */
        for (l = 0; l < levels; l++) {
            double mid = t[base + half - 1];
            if (cnt[base + half - 1] > 0.5 * n_all) {
                lo = mid;
                base += half;
            } else {
                hi = mid;
            }
            half /= 2;
        }
    }
    *scale = MAD_TO_SIGMA * hi;
    return 0;
}

/* sigma_r: the residuals' robust scale with the fit's degrees of freedom. */
static int residual_scale(double *sigma_r, const prob_t *pb, const double g[NG],
                          const vpose_t *poses)
{
    double dof = pb->n_points - pb->n_free - (double)NP * pb->n_views;
    if (!(dof > 0.0) || robust_scale(sigma_r, pb, g, poses, 0) != 0)
        return -1;
    *sigma_r *= sqrt(pb->n_points / dof);
    return 0;
}

/* ---- evaluating the cost and the normal equations ------------------------------------------ */

/* The correction stays monotonic along the radius over [0, rho_max]:
 * d(r s(r^2))/dr = 1 + 3 k1 rho + 5 k2 rho^2 > 0 (model.c). */
static int monotonic_over(double k1, double k2, double rho_max)
{
    double c;
    if (!(1.0 + rho_max * (3.0 * k1 + 5.0 * k2 * rho_max) > 0.0))
        return 0;
    if (k2 > 0.0 && k1 < 0.0) {
        c = -3.0 * k1 / (10.0 * k2);
        if (c < rho_max && !(1.0 + c * (3.0 * k1 + 5.0 * k2 * c) > 0.0))
            return 0;
    }
    return 1;
}

static int globals_valid(const double g[NG])
{
    int i;
    for (i = 0; i < NG; i++)
        if (!isfinite(g[i]))
            return 0;
    return g[FX] > 0.0 && g[FY] > 0.0 && g[HH] > 0.0;
}

/* Every vertex in front of the camera. */
static int pose_valid(const vpose_t *ps, double h)
{
    double X[3], Y[3];
    int v;
    for (v = 0; v < 4; v++) {
        rect_vertex(X, v, h);
        mat3_vec(Y, ps->R, X);
        if (!(Y[2] + ps->T[2] > 0.0))
            return 0;
    }
    return 1;
}

/*
 * The cost at (g, poses) into *cost; with blk (one per view) also each
 * view's blocks and statistics. Returns 0, or -1 outside the domain.
 */
static int evaluate(double *cost, const prob_t *pb, const double g[NG], const vpose_t *poses,
                    vblock_t *blk)
{
    double total = 0.0, rho_max = 0.0, inv_f[2];
    int i, s, j, a, b;
    if (!globals_valid(g))
        return -1;
    inv_f[0] = 1.0 / g[FX];
    inv_f[1] = 1.0 / g[FY];
    for (i = 0; i < pb->n_views; i++) {
        const rectcal_view_t *vw = &pb->views[i];
        vblock_t *bk = blk ? &blk[i] : NULL;
        double vcost = 0.0;
        if (!pose_valid(&poses[i], g[HH]))
            return -1;
        if (bk)
            memset(bk, 0, sizeof(*bk));
        for (s = 0; s < 4; s++) {
            int s_in = (s + pb->rot[i]) & 3, n = vw->n[s_in];
            const double *pts = vw->pts[s_in];
            double m[3], dm[3][NP + 1], rm1 = 0.0, rm2 = 0.0;
            side_normal(m, bk ? dm : NULL, &poses[i], g[HH], s);
            for (j = 0; j < n; j++) {
                double ud = pts[2 * j], vd = pts[2 * j + 1], r, rho, w, dpsi, h, jg[NG], jm[3];
                double jf[NG], jp[NP];
                /* (jg, jm are outputs, filled by point_residual) */
                /* cppcheck-suppress legacyUninitvar */
                if (point_residual(&r, &rho, bk && pb->n_free > 0 ? jg : NULL, bk ? jm : NULL, g,
                                   inv_f, m, ud, vd) != 0)
                    return -1;
                if (rho > rho_max)
                    rho_max = rho;
                vcost += loss_of(&w, &dpsi, pb, r);
                if (!bk)
                    continue;
                bk->ss += r * r;
                bk->ssw += w * r * r;
                bk->spsi2 += w * w * r * r;
                bk->sdpsi += dpsi;
                h = pb->exact_curv ? dpsi : w;
                bk->sh += h;
                bk->n += 1.0;
                if (j >= 2) {
                    double d = r - 2.0 * rm1 + rm2;
                    bk->d2 += d * d;
                    bk->n_d2 += 1.0;
                }
                rm2 = rm1;
                rm1 = r;
                if (pb->n_free > 0) { /* (none with the calibration held) */
                    jg[HH] = jm[0] * dm[0][6] + jm[1] * dm[1][6] + jm[2] * dm[2][6];
                    if (pb->fy_tied)
                        jg[FX] += jg[FY] / pb->lambda;
                }
                for (a = 0; a < pb->n_free; a++)
                    jf[a] = jg[pb->free_idx[a]];
                for (a = 0; a < NP; a++)
                    jp[a] = jm[0] * dm[0][a] + jm[1] * dm[1][a] + jm[2] * dm[2][a];
                /* Lower triangles of A and C; B in full. The gradient
                 * weighs by w, the curvature by h (the top of the file). */
                for (a = 0; a < pb->n_free; a++) {
                    double ha = h * jf[a];
                    bk->bg[a] -= w * jf[a] * r;
                    for (b = 0; b <= a; b++)
                        bk->A[a * NG + b] += ha * jf[b];
                    for (b = 0; b < NP; b++)
                        bk->B[a * NP + b] += ha * jp[b];
                }
                for (a = 0; a < NP; a++) {
                    double ha = h * jp[a];
                    bk->bp[a] -= w * jp[a] * r;
                    for (b = 0; b <= a; b++)
                        bk->C[a * NP + b] += ha * jp[b];
                }
            }
        }
        if (bk) {
            for (a = 0; a < pb->n_free; a++)
                for (b = a + 1; b < pb->n_free; b++)
                    bk->A[a * NG + b] = bk->A[b * NG + a];
            for (a = 0; a < NP; a++)
                for (b = a + 1; b < NP; b++)
                    bk->C[a * NP + b] = bk->C[b * NP + a];
            bk->cost = vcost;
        }
        total += vcost;
    }
    if (!monotonic_over(g[K1], g[K2], rho_max) || !isfinite(total))
        return -1;
    *cost = total;
    return 0;
}

/* ---- the damped step ---------------------------------------------------------------------- */

/* Cholesky of a (n x n, leading dimension ld) scaled to unit diagonal, in
 * l (n x n packed) with the scales in d. Returns 0 or -1. */
static int scaled_cholesky(double *l, double *d, const double *a, int ld, int n)
{
    int i, j;
    for (i = 0; i < n; i++) {
        if (!(a[i * ld + i] > 0.0))
            return -1;
        d[i] = sqrt(a[i * ld + i]);
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            l[i * n + j] = a[i * ld + j] / (d[i] * d[j]);
    return rectcal_la_cholesky(l, n);
}

/* x <- C^-1 x for the view's factor Cf. */
static void pose_solve(const vblock_t *bk, double *x)
{
    rectcal_la_cholesky_solve(bk->Cf, NP, x);
}

/*
 * Factors every view's damped pose block and forms the reduced system
 * S (n_free x n_free, ld NG) and its right side; mu = 0 gives the
 * undamped information. Returns 0, or -1 when a pose block is singular.
 */
static int reduce(double *S, double *rhs, const prob_t *pb, vblock_t *blk, double mu)
{
    int i, a, b, k, nf = pb->n_free;
    for (a = 0; a < nf; a++) {
        rhs[a] = 0.0;
        for (b = 0; b < nf; b++)
            S[a * NG + b] = 0.0;
    }
    for (i = 0; i < pb->n_views; i++) {
        vblock_t *bk = &blk[i];
        double X[NG * NP];
        memcpy(bk->Cf, bk->C, sizeof(bk->Cf));
        for (a = 0; a < NP; a++)
            bk->Cf[a * NP + a] += mu * (bk->C[a * NP + a] > 0.0 ? bk->C[a * NP + a] : 1.0);
        if (rectcal_la_cholesky(bk->Cf, NP) != 0)
            return -1;
        for (a = 0; a < nf; a++) {
            memcpy(&X[a * NP], &bk->B[a * NP], sizeof(double) * NP);
            pose_solve(bk, &X[a * NP]);
        }
        for (a = 0; a < nf; a++) {
            double t = bk->bg[a];
            for (k = 0; k < NP; k++)
                t -= X[a * NP + k] * bk->bp[k];
            rhs[a] += t;
            for (b = 0; b < nf; b++) {
                double u = bk->A[a * NG + b];
                for (k = 0; k < NP; k++)
                    u -= X[a * NP + k] * bk->B[b * NP + k];
                S[a * NG + b] += u;
            }
        }
    }
    for (a = 0; a < nf; a++)
        S[a * NG + a] += mu * (S[a * NG + a] > 0.0 ? S[a * NG + a] : 1.0);
    return 0;
}

/* The damped step: dg (n_free) and every view's dp. Returns 0 or -1. */
static int damped_step(double *dg, const prob_t *pb, vblock_t *blk, double mu)
{
    double S[NG * NG], rhs[NG], L[NG * NG], d[NG];
    int i, a, k, nf = pb->n_free;
    if (reduce(S, rhs, pb, blk, mu) != 0)
        return -1;
    if (nf > 0) {
        if (scaled_cholesky(L, d, S, NG, nf) != 0)
            return -1;
        for (a = 0; a < nf; a++)
            dg[a] = rhs[a] / d[a];
        rectcal_la_cholesky_solve(L, nf, dg);
        for (a = 0; a < nf; a++)
            dg[a] /= d[a];
    }
    for (i = 0; i < pb->n_views; i++) {
        vblock_t *bk = &blk[i];
        for (k = 0; k < NP; k++) {
            double t = bk->bp[k];
            for (a = 0; a < nf; a++)
                t -= bk->B[a * NP + k] * dg[a];
            bk->dp[k] = t;
        }
        pose_solve(bk, bk->dp);
    }
    return 0;
}

/* The trial point g + dg, poses exp(omega) R, T + dT; *small when every
 * component is below XTOL of its scale. */
static void apply_step(double *gt, vpose_t *trial, int *small, const prob_t *pb, const double *g,
                       const vpose_t *poses, const double *dg, const vblock_t *blk)
{
    double sc[NG];
    int i, a;
    *small = 1;
    sc[FX] = sc[FY] = sc[U0] = sc[V0] = g[FX];
    sc[K1] = sc[K2] = 1.0;
    sc[HH] = g[HH];
    memcpy(gt, g, sizeof(double) * NG);
    for (a = 0; a < pb->n_free; a++) {
        int q = pb->free_idx[a];
        gt[q] = g[q] + dg[a];
        if (!(fabs(dg[a]) <= XTOL * sc[q]))
            *small = 0;
    }
    if (pb->fy_tied)
        gt[FY] = gt[FX] / pb->lambda;
    for (i = 0; i < pb->n_views; i++) {
        const double *dp = blk[i].dp;
        double tn = fabs(poses[i].T[0]) + fabs(poses[i].T[1]) + fabs(poses[i].T[2]) + 1.0;
        rectcal_refine_rotate(trial[i].R, dp, poses[i].R);
        for (a = 0; a < 3; a++) {
            trial[i].T[a] = poses[i].T[a] + dp[3 + a];
            if (!(fabs(dp[a]) <= XTOL) || !(fabs(dp[3 + a]) <= XTOL * tn))
                *small = 0;
        }
    }
}

/*
 * Levenberg-Marquardt from (g, poses); on return they hold the best point
 * and blk its normal equations and statistics. *iters: steps tried.
 * Returns the stop reason, or RECTCAL_REFINE_STOP_NONE when the start lies
 * outside the domain (nothing changed). With slow > 0 it also returns
 * (RECTCAL_REFINE_STOP_NO_PROGRESS) after an accepted step that lowered
 * the cost by less than slow times it (lm_robust's hand-over).
 *
 * Each trial is evaluated once, with its normal equations: into spare
 * when the caller has room for a second set of blocks (swapped in when
 * the step is accepted), else straight into blk, whose blocks of the
 * current point are then evaluated again when the step is rejected (the
 * same numbers to the bit; the refinement's own fits reject few steps,
 * and an accepted one then costs one evaluation instead of two, its cost
 * alone and then again with the blocks).
 */
static rectcal_refine_stop_t lm_spare(int *iters, double *cost_out, const prob_t *pb, double *g,
                                      vpose_t *poses, vpose_t *trial, vblock_t **blk,
                                      vblock_t **spare, int max_iter, double slow)
{
    double mu = MU0, cost, cost_prev, tcost, dg[NG], gt[NG];
    int it, small;
    *iters = 0;
    if (evaluate(&cost, pb, g, poses, *blk) != 0)
        return RECTCAL_REFINE_STOP_NONE;
    for (it = 0; it < max_iter; it++) {
        *iters = it + 1;
        if (damped_step(dg, pb, *blk, mu) != 0) {
            mu *= 10.0;
            if (mu > MU_MAX)
                break;
            continue;
        }
        apply_step(gt, trial, &small, pb, g, poses, dg, *blk);
        cost_prev = cost;
        if (evaluate(&tcost, pb, gt, trial, spare ? *spare : *blk) == 0 &&
            tcost <= cost * (1.0 + COST_EPS)) {
            memcpy(g, gt, sizeof(gt));
            memcpy(poses, trial, sizeof(vpose_t) * (size_t)pb->n_views);
            if (spare) { /* the trial's blocks are the new point's */
                vblock_t *t = *blk;
                *blk = *spare;
                *spare = t;
            }
            cost = tcost;
            mu = mu / 10.0 > MU0 ? mu / 10.0 : MU0;
            if (small || cost == 0.0) {
                *cost_out = cost;
                return RECTCAL_REFINE_STOP_CONVERGED;
            }
            if (slow > 0.0 && cost_prev - cost < slow * cost_prev) {
                *cost_out = cost;
                return RECTCAL_REFINE_STOP_NO_PROGRESS;
            }
        } else {
            /* without spare blocks the trial overwrote the point's: they
             * are evaluated again (the same numbers, to the bit) */
            if (!spare)
                evaluate(&cost, pb, g, poses, *blk);
            if (small) { /* the step is already below the test: this is the optimum */
                *cost_out = cost;
                return RECTCAL_REFINE_STOP_CONVERGED;
            }
            mu *= 10.0;
            if (mu > MU_MAX)
                break;
        }
    }
    /* blk may hold a damped factor of a rejected step: the caller
     * re-evaluates before the statistics. */
    *cost_out = cost;
    return it >= max_iter ? RECTCAL_REFINE_STOP_MAX_ITERATIONS : RECTCAL_REFINE_STOP_NO_PROGRESS;
}

/* lm without spare blocks (the trials are evaluated into blk). */
static rectcal_refine_stop_t lm(int *iters, double *cost_out, const prob_t *pb, double *g,
                                vpose_t *poses, vpose_t *trial, vblock_t *blk, int max_iter)
{
    return lm_spare(iters, cost_out, pb, g, poses, trial, &blk, NULL, max_iter, 0.0);
}

/*
 * lm under a robust loss. Iteratively reweighted least squares (the
 * curvature weighed by w, as the gradient) is safe from afar but, for the
 * redescending Cauchy loss, only linear near the optimum (opencv-left's
 * 13 views: 50 steps shrink the step by 0.84 each). So a Cauchy fit is
 * then polished with the Gauss-Newton curvature of the loss itself, each
 * point weighed by psi'(r) = (1 - q) / (1 + q)^2 (negative beyond c: the
 * damping keeps the system definite), which converges in a few steps from
 * there; a step is still accepted only when it lowers the cost, so the
 * polish never loses what the first stage found. The blocks are left
 * weighed by w (positive: the statistics invert them).
 *
 * The first stage hands over as soon as its steps stop paying (a step
 * lowers the cost by less than IRLS_SLOW, 1%): its linear tail, run to its
 * own step tolerance, was most of every robust fit (udacity's 16 views:
 * 44-50 steps in each of the robust stage's rounds, the polish then 2;
 * now 1-2 and 8-9) and of every refit of the check and the views'
 * jackknife (warm from the optimum of all: one step, then the polish).
 * Both stages descend the same cost to its step tolerance, so the optimum
 * is the same within that tolerance (the bundled sets' results to ~1e-12
 * relative). Should the polish not converge from there, the fit falls
 * back to the first stage run to its own convergence and the polish again
 * (as before the hand-over).
 */
static rectcal_refine_stop_t lm_robust(int *iters, double *cost_out, prob_t *pb, double *g,
                                       vpose_t *poses, vpose_t *trial, vblock_t *blk,
                                       int max_iter)
{
    int cauchy = pb->loss_c > 0.0 && pb->loss == RECTCAL_LOSS_CAUCHY, it2, pass;
    rectcal_refine_stop_t stop, stop2 = RECTCAL_REFINE_STOP_NONE;
    *iters = 0;
    /* pass 0 hands over early; pass 1 (the fallback) does not */
    for (pass = 0; pass < 2 && stop2 != RECTCAL_REFINE_STOP_CONVERGED; pass++) {
        stop = lm_spare(&it2, cost_out, pb, g, poses, trial, &blk, NULL, max_iter,
                        cauchy && pass == 0 ? IRLS_SLOW : 0.0);
        *iters += it2;
        if (stop == RECTCAL_REFINE_STOP_NONE || !cauchy)
            return stop;
        pb->exact_curv = 1;
        stop2 = lm(&it2, cost_out, pb, g, poses, trial, blk, max_iter);
        pb->exact_curv = 0;
        *iters += it2;
    }
    if (stop2 == RECTCAL_REFINE_STOP_CONVERGED)
        stop = stop2;
    evaluate(cost_out, pb, g, poses, blk);
    return stop;
}

/* ---- setting the problem up ------------------------------------------------------------------- */

static void globals_of(double g[NG], const rectcal_result_t *r)
{
    g[FX] = r->cam.fx;
    g[FY] = r->cam.fy;
    g[U0] = r->cam.u0;
    g[V0] = r->cam.v0;
    g[K1] = r->dist.n > 0 ? r->dist.k[0] : 0.0;
    g[K2] = r->dist.n > 1 ? r->dist.k[1] : 0.0;
    g[HH] = 1.0 / r->aspect;
}

static void prob_init(prob_t *pb, const rectcal_view_t *views, int n_views,
                      const rectcal_calib_params_t *p)
{
    int i, s;
    memset(pb, 0, sizeof(*pb));
    pb->views = views;
    pb->n_views = n_views;
    pb->loss = p->refine_loss;
    pb->loss_c = p->refine_loss_px > 0.0 ? p->refine_loss_px : 0.0;
    for (i = 0; i < n_views; i++)
        for (s = 0; s < 4; s++)
            pb->n_points += views[i].n[s];
}

/* The free globals under the user's knowledge (params). */
static void free_globals(prob_t *pb, const rectcal_calib_params_t *p)
{
    int nf = 0;
    pb->fy_tied = p->pixel_ratio_known;
    pb->lambda = p->pixel_ratio;
    pb->free_idx[nf++] = FX;
    if (!pb->fy_tied)
        pb->free_idx[nf++] = FY;
    if (!p->fix_principal_point) {
        pb->free_idx[nf++] = U0;
        pb->free_idx[nf++] = V0;
    }
    if (p->n_radial > 0 && !(p->fix_k & RECTCAL_FIX_K1))
        pb->free_idx[nf++] = K1;
    if (p->n_radial > 1 && !(p->fix_k & RECTCAL_FIX_K2))
        pb->free_idx[nf++] = K2;
    if (!(p->aspect > 0.0))
        pb->free_idx[nf++] = HH;
    pb->n_free = nf;
}

/* ---- the statistics ------------------------------------------------------------------------- */

/* inv = (a)^-1 (n x n, ld NG) through the scaled Cholesky; 0 or -1. */
static int sym_inverse(double *inv, const double *a, int n)
{
    double L[NG * NG], d[NG];
    int i, j;
    if (n == 0)
        return 0;
    if (scaled_cholesky(L, d, a, NG, n) != 0)
        return -1;
    rectcal_la_cholesky_invert(L, n);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            inv[i * NG + j] = L[i * n + j] / (d[i] * d[j]);
    return 0;
}

/* Condition number of a (n x n, ld NG) scaled to unit diagonal. */
static double scaled_condition(const double *a, int n)
{
    double s[NG * NG], w[NG], d[NG];
    int i, j;
    if (n == 0)
        return 1.0;
    for (i = 0; i < n; i++) {
        if (!(a[i * NG + i] > 0.0))
            return 0.0;
        d[i] = sqrt(a[i * NG + i]);
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            s[i * n + j] = a[i * NG + j] / (d[i] * d[j]);
    if (rectcal_la_sym_eig(w, NULL, s, n) != 0 || !(w[0] > 0.0))
        return 0.0;
    return w[n - 1] / w[0];
}

/* Each view's undamped contribution S_i to the globals' information. */
static int view_information(double *Si, const prob_t *pb, vblock_t *bk)
{
    double X[NG * NP];
    int a, b, k, nf = pb->n_free;
    memcpy(bk->Cf, bk->C, sizeof(bk->Cf));
    if (rectcal_la_cholesky(bk->Cf, NP) != 0)
        return -1;
    for (a = 0; a < nf; a++) {
        memcpy(&X[a * NP], &bk->B[a * NP], sizeof(double) * NP);
        pose_solve(bk, &X[a * NP]);
    }
    for (a = 0; a < nf; a++)
        for (b = 0; b < nf; b++) {
            double u = bk->A[a * NG + b];
            for (k = 0; k < NP; k++)
                u -= X[a * NP + k] * bk->B[b * NP + k];
            Si[a * NG + b] = u;
        }
    return 0;
}

/* Largest normalised radius of the image corners about (u0, v0). */
static double corner_radius(const double g[NG], int width, int height)
{
    double best = 0.0;
    int c;
    for (c = 0; c < 4; c++) {
        double u = (c & 1) ? width - 1 : 0, v = (c & 2) ? height - 1 : 0;
        double x = (u - g[U0]) / g[FX], y = (v - g[V0]) / g[FY], r = sqrt(x * x + y * y);
        if (r > best)
            best = r;
    }
    return best;
}

/*
 * What view would help (rectcal/refine.h). The geometry first: when the
 * focal length or the principal point is weak (geometric), the views'
 * tilts say why: all below FRONTAL_DEG (nearly frontal), or all about one
 * axis (their normals' tilt axes e_z x n, as doubled angles weighted by
 * sin(tilt), have a resultant above ONE_AXIS_R: advise the other axis),
 * or neither (another view). Otherwise a weak distortion asks for points
 * nearer the image's corners.
 */
static rectcal_advice_t advise(int geometric, const vpose_t *poses, int n_views)
{
    double cx = 0.0, sy = 0.0, wsum = 0.0, max_tilt = 0.0;
    int i;
    if (!geometric)
        return RECTCAL_ADVICE_COVER_CORNERS;
    for (i = 0; i < n_views; i++) {
        /* Normal n = R e_z (column 2); tilt axis e_z x n = (-n_y, n_x, 0). */
        double nx = poses[i].R[2], ny = poses[i].R[5], nz = poses[i].R[8];
        double st = hypot(nx, ny), tilt = atan2(st, fabs(nz)) * RAD_TO_DEG, phi;
        if (tilt > max_tilt)
            max_tilt = tilt;
        if (!(st > 0.0))
            continue;
        phi = atan2(nx, -ny);
        cx += st * cos(2.0 * phi);
        sy += st * sin(2.0 * phi);
        wsum += st;
    }
    if (max_tilt < FRONTAL_DEG)
        return RECTCAL_ADVICE_MORE_TILT;
    if (n_views >= 2 && wsum > 0.0 && hypot(cx, sy) / wsum > ONE_AXIS_R) {
        double axis = 0.5 * atan2(sy, cx); /* the common tilt axis, from the u axis */
        return fabs(cos(axis)) >= fabs(sin(axis)) ? RECTCAL_ADVICE_TILT_ABOUT_VERTICAL
                                                  : RECTCAL_ADVICE_TILT_ABOUT_HORIZONTAL;
    }
    return RECTCAL_ADVICE_ADD_VIEW;
}

/* ---- filling the result ------------------------------------------------------------------------- */

static void view_geometry(rectcal_view_result_t *vr, const vpose_t *ps, const double g[NG],
                          const rectcal_camera_t *cam, const rectcal_distortion_t *dist)
{
    int v;
    memcpy(vr->pose.R_cam_rect, ps->R, sizeof(ps->R));
    memcpy(vr->pose.T_cam_rect, ps->T, sizeof(ps->T));
    vr->has_pose = 1;
    vr->tilt_deg = acos(fabs(ps->R[8]) > 1.0 ? 1.0 : fabs(ps->R[8])) * RAD_TO_DEG;
    for (v = 0; v < 4; v++) {
        double X[3], Y[3], u, w;
        rect_vertex(X, v, g[HH]);
        mat3_vec(Y, ps->R, X);
        Y[0] += ps->T[0];
        Y[1] += ps->T[1];
        Y[2] += ps->T[2];
        u = cam->fx * Y[0] / Y[2] + cam->u0;
        w = cam->fy * Y[1] / Y[2] + cam->v0;
        /* A vertex the inverse cannot reach stays ideal (as in candidates.c). */
        if (rectcal_distort(&vr->vertices[v][0], &vr->vertices[v][1], cam, dist, u, w,
                            RECTCAL_INVERSE_NEWTON) != RECTCAL_OK) {
            vr->vertices[v][0] = u;
            vr->vertices[v][1] = w;
        }
    }
}

static void cam_dist_of(rectcal_camera_t *cam, rectcal_distortion_t *dist, const double g[NG],
                        int n_radial)
{
    cam->fx = g[FX];
    cam->fy = g[FY];
    cam->u0 = g[U0];
    cam->v0 = g[V0];
    memset(dist, 0, sizeof(*dist));
    dist->n = n_radial;
    if (n_radial > 0)
        dist->k[0] = g[K1];
    if (n_radial > 1)
        dist->k[1] = g[K2];
}

static void pose_from_result(vpose_t *ps, const rectcal_pose_t *p)
{
    memcpy(ps->R, p->R_cam_rect, sizeof(ps->R));
    memcpy(ps->T, p->T_cam_rect, sizeof(ps->T));
}

/* An error result that keeps what says why (calib.h): the diagnostics. */
static void underdetermined(rectcal_result_t *r)
{
    int n_views = r->n_views;
    rectcal_sigma_t sigma = r->sigma;
    double rel[RECTCAL_PARAM_COUNT], condition = r->condition;
    int has_sigma = r->has_sigma, iters = r->refine_iterations, n_params = r->n_params;
    rectcal_refine_stop_t stop = r->refine_stop;
    uint32_t warnings = r->warnings;
    rectcal_param_t weakest = r->weakest;
    rectcal_advice_t advice = r->advice;
    memcpy(rel, r->rel_sigma, sizeof(rel));
    memset(r, 0, sizeof(*r));
    r->status = RECTCAL_ERR_UNDERDETERMINED;
    r->bad_view = r->bad_side = -1;
    r->method = RECTCAL_METHOD_REFINED;
    r->n_views = n_views;
    r->sigma = sigma;
    r->has_sigma = has_sigma;
    r->condition = condition;
    memcpy(r->rel_sigma, rel, sizeof(rel));
    r->refine_iterations = iters;
    r->refine_stop = stop;
    r->n_params = n_params;
    r->warnings = warnings;
    r->weakest = weakest;
    r->advice = advice;
}

void rectcal_refine_refuse(rectcal_result_t *r)
{
    r->warnings &= ~(1u << RECTCAL_WARN_FORCED);
    underdetermined(r);
}

/* The target test's sums over view i at (g, ps) (top of the file) under
 * a robust loss, over its inliers: a point is an outlier when a second
 * difference of the residuals that holds it (centred on it or on a
 * neighbour) exceeds t. s[0] = sum r^2 over the inliers and s[1] their
 * count; s[2] = sum d^2 over the second differences of triples of
 * consecutive inliers and s[3] their count. Streamed along each side: the
 * second difference centred on j - 1 is known once r_j is, so point
 * k = j - 2 is decided at j (rings of 5: residuals j-4..j, jumps
 * j-3..j-1). Returns 0, or -1 where a residual is undefined. */
static int inlier_sums(double s[4], const prob_t *pb, const double g[NG], const vpose_t *ps,
                       int i, double t)
{
    const rectcal_view_t *vw = &pb->views[i];
    double inv_f[2];
    int side, j;
    inv_f[0] = 1.0 / g[FX];
    inv_f[1] = 1.0 / g[FY];
    s[0] = s[1] = s[2] = s[3] = 0.0;
    for (side = 0; side < 4; side++) {
        int s_in = (side + pb->rot[i]) & 3, n = vw->n[s_in], run = 0, jump[5] = {0};
        const double *pts = vw->pts[s_in];
        double m[3], r[5] = {0.0};
        side_normal(m, NULL, ps, g[HH], side);
        for (j = 0; j < n + 2; j++) {
            int k = j - 2, out;
            if (j < n) {
                if (point_residual(&r[j % 5], NULL, NULL, NULL, g, inv_f, m, pts[2 * j],
                                   pts[2 * j + 1]) != 0)
                    return -1;
                if (j >= 2) /* the second difference centred on j - 1 (1 .. n - 2) */
                    jump[(j - 1) % 5] =
                        fabs(r[j % 5] - 2.0 * r[(j - 1) % 5] + r[(j - 2) % 5]) > t;
            }
            if (k < 0)
                continue;
            /* point k is held by the second differences centred on k - 1, k, k + 1 */
            out = (k >= 2 && jump[(k - 1) % 5]) || (k >= 1 && k <= n - 2 && jump[k % 5]) ||
                  (k + 1 <= n - 2 && jump[(k + 1) % 5]);
            if (out) {
                run = 0;
                continue;
            }
            s[0] += r[k % 5] * r[k % 5];
            s[1] += 1.0;
            if (++run >= 3) {
                double d = r[k % 5] - 2.0 * r[(k - 1) % 5] + r[(k - 2) % 5];
                s[2] += d * d;
                s[3] += 1.0;
            }
        }
    }
    return 0;
}

/* The target test (top of the file) at (g, poses), blk the views' blocks
 * there: the local noise variance into *local2, each view's excess into
 * vr[i].excess (n_views of them; vr NULL: not wanted), the views flagged
 * (excess above flat_ratio, rms above flat_min_px) into *flagged. Least
 * squares takes its sums from blk (every point: w = 1); a robust loss
 * from the inliers (inlier_sums: one pass over the points for the local
 * noise, one for the views). Returns 0, or -1 where a residual is
 * undefined. */
static int target_test(uint32_t *flagged, rectcal_view_result_t *vr, double *local2,
                       const prob_t *pb, const double g[NG], const vpose_t *poses,
                       const vblock_t *blk, const rectcal_calib_params_t *p)
{
    double d2 = 0.0, n_d2 = 0.0, n_all = 0.0, s[4], sigma_d, t = 0.0;
    int i, pass;
    *flagged = 0;
    *local2 = 0.0;
    if (pb->loss_c > 0.0) {
        if (robust_scale(&sigma_d, pb, g, poses, 1) != 0)
            return -1;
        t = FLAT_JUMP_SIGMAS * (sigma_d > RB_FLOOR_PX ? sigma_d : RB_FLOOR_PX);
    }
    for (pass = 0; pass < 2; pass++)
        for (i = 0; i < pb->n_views; i++) {
            double n, dof_i, var, rms, ex;
            if (pb->loss_c > 0.0) {
                if (inlier_sums(s, pb, g, &poses[i], i, t) != 0)
                    return -1;
            } else {
                s[0] = blk[i].ssw;
                s[1] = blk[i].n;
                s[2] = blk[i].d2;
                s[3] = blk[i].n_d2;
            }
            if (pass == 0) {
                d2 += s[2];
                n_d2 += s[3];
                n_all += s[1];
                if (i == pb->n_views - 1)
                    *local2 = n_d2 > 0.0 ? d2 / (6.0 * n_d2) : 0.0;
                continue;
            }
            n = s[1];
            dof_i = n - NP - pb->n_free * n / n_all;
            var = dof_i > 0.0 ? s[0] / dof_i : 0.0;
            rms = n > 0.0 ? sqrt(s[0] / n) : 0.0;
            ex = *local2 > 0.0 ? var / *local2 : 0.0;
            if (vr)
                vr[i].excess = ex;
            if (ex > p->flat_ratio && rms > p->flat_min_px)
                *flagged |= 1u << i;
        }
    return 0;
}

/* S0 = sum of the views' S_i, the globals' information (n_free x n_free,
 * ld NG). Returns 0, or -1 when a pose block is singular. */
static int total_information(double *S0, const prob_t *pb, vblock_t *blk)
{
    double Si[NG * NG];
    int i, a, b, nf = pb->n_free;
    for (a = 0; a < nf; a++)
        for (b = 0; b < nf; b++)
            S0[a * NG + b] = 0.0;
    for (i = 0; i < pb->n_views; i++) {
        if (view_information(Si, pb, &blk[i]) != 0)
            return -1;
        for (a = 0; a < nf; a++)
            for (b = 0; b < nf; b++)
                S0[a * NG + b] += Si[a * NG + b];
    }
    return 0;
}

/*
 * Step 1 of statistics: the noise r->noise_px, sqrt(sum w r^2 / (N - P)), and r->n_params,
 * P = the free globals + NP per view. Returns the covariance's scale (top of the file):
 * noise^2 under least squares, the M-estimator's sandwich under a robust loss; 0 without
 * degrees of freedom.
 */
static double covariance_scale(rectcal_result_t *r, const prob_t *pb, const vblock_t *blk)
{
    double ssw = 0.0, spsi2 = 0.0, sdpsi = 0.0, sh = 0.0, dof, noise2, var2;
    double P = pb->n_free + (double)NP * pb->n_views;
    int i;
    for (i = 0; i < pb->n_views; i++) {
        ssw += blk[i].ssw;
        spsi2 += blk[i].spsi2;
        sdpsi += blk[i].sdpsi;
        sh += blk[i].sh;
    }
    dof = pb->n_points - P;
    noise2 = dof > 0.0 ? ssw / dof : 0.0;
    r->noise_px = sqrt(noise2);
    var2 = noise2;
    if (pb->loss_c > 0.0 && dof > 0.0 && sdpsi > 0.0)
        var2 = spsi2 / dof * pb->n_points * sh / (sdpsi * sdpsi);
    r->n_params = (int)P;
    return var2;
}

/*
 * Step 2: the globals' sigmas from their covariance var2 inv (inv: (n_free, n_free), ld NG):
 * sig (NG; 0 for a held parameter, every one 0 when singular), fy's from fx's where fy is
 * tied to it (fy = fx / lambda), and r->sigma, with the aspect's (aspect = 1/h: sigma_h /
 * h^2) and, when fx and fy are both free, lambda's (fx / fy, to first order with their
 * correlation).
 */
static void global_sigmas(double sig[NG], rectcal_result_t *r, const prob_t *pb,
                          const double g[NG], const double *inv, double var2, int singular)
{
    int a, nf = pb->n_free;
    for (a = 0; a < NG; a++)
        sig[a] = 0.0;
    if (!singular)
        for (a = 0; a < nf; a++) {
            double v = var2 * inv[a * NG + a];
            sig[pb->free_idx[a]] = v > 0.0 ? sqrt(v) : 0.0;
        }
    if (pb->fy_tied)
        sig[FY] = sig[FX] / pb->lambda;

    memset(&r->sigma, 0, sizeof(r->sigma));
    r->sigma.fx = sig[FX];
    r->sigma.fy = sig[FY];
    r->sigma.u0 = sig[U0];
    r->sigma.v0 = sig[V0];
    r->sigma.k[0] = sig[K1];
    r->sigma.k[1] = sig[K2];
    r->sigma.aspect = sig[HH] / (g[HH] * g[HH]);
    if (!pb->fy_tied && !singular) {
        int jx = -1, jy = -1;
        for (a = 0; a < nf; a++) {
            if (pb->free_idx[a] == FX)
                jx = a;
            if (pb->free_idx[a] == FY)
                jy = a;
        }
        if (jx >= 0 && jy >= 0) {
            double dx = 1.0 / g[FY], dy = -g[FX] / (g[FY] * g[FY]);
            double v = var2 * (dx * dx * inv[jx * NG + jx] + dy * dy * inv[jy * NG + jy] +
                                 2.0 * dx * dy * inv[jx * NG + jy]);
            r->sigma.lambda = v > 0.0 ? sqrt(v) : 0.0;
        }
    }
}

/*
 * Step 3: the relative sigmas on one scale (calib.h) in r->rel_sigma: f and the principal
 * point over f, the k over their effect at the farthest image corner (r_c, normalised), the
 * aspect over itself; and r->dist_rel_sigma, the distortion as a whole: the sigma of the
 * correction's scale k1 r_c^2 + k2 r_c^4 at that corner, correlations included (k1 and k2
 * are strongly correlated, so each alone looks worse than what they leave uncertain
 * together; 0 when singular).
 */
static void relative_sigmas(rectcal_result_t *r, const prob_t *pb, const double g[NG],
                            const double sig[NG], const double *inv, double var2, int singular,
                            int width, int height)
{
    double rc = corner_radius(g, width, height), q[NG], v = 0.0;
    int a, b, nf = pb->n_free;
    r->rel_sigma[RECTCAL_PARAM_FX] = sig[FX] / g[FX];
    r->rel_sigma[RECTCAL_PARAM_FY] = sig[FY] / g[FY];
    r->rel_sigma[RECTCAL_PARAM_U0] = sig[U0] / g[FX];
    r->rel_sigma[RECTCAL_PARAM_V0] = sig[V0] / g[FY];
    r->rel_sigma[RECTCAL_PARAM_K1] = sig[K1] * rc * rc;
    r->rel_sigma[RECTCAL_PARAM_K2] = sig[K2] * rc * rc * rc * rc;
    r->rel_sigma[RECTCAL_PARAM_ASPECT] = sig[HH] / g[HH];
    for (a = 0; a < nf; a++) {
        int gi = pb->free_idx[a];
        q[a] = gi == K1 ? rc * rc : (gi == K2 ? rc * rc * rc * rc : 0.0);
    }
    for (a = 0; a < nf && !singular; a++)
        for (b = 0; b < nf; b++)
            v += q[a] * q[b] * var2 * inv[a * NG + b];
    r->dist_rel_sigma = v > 0.0 ? sqrt(v) : 0.0;
}

/*
 * Step 4: r->weakest, the free parameter with the largest relative sigma, the distortion
 * counted as one (dist_rel_sigma, reported as the k with the larger share; a tied fy is not
 * free); RECTCAL_PARAM_COUNT when none is free. Returns its relative sigma, or -1.
 */
static double weakest_parameter(rectcal_result_t *r, const prob_t *pb)
{
    double worst = -1.0;
    int a, b, nf = pb->n_free;
    r->weakest = RECTCAL_PARAM_COUNT;
    for (a = 0; a < NG; a++) {
        int is_free = 0;
        double rel = r->rel_sigma[a];
        for (b = 0; b < nf; b++)
            if (pb->free_idx[b] == a)
                is_free = 1;
        if (!is_free || (a == FY && pb->fy_tied))
            continue;
        if (a == K1 || a == K2) {
            int other = a == K1 ? K2 : K1;
            if (r->rel_sigma[other] > rel || (r->rel_sigma[other] == rel && a == K2))
                continue; /* the distortion is counted once, as its larger k */
            rel = r->dist_rel_sigma;
        }
        if (rel > worst) {
            worst = rel;
            r->weakest = (rectcal_param_t)a;
        }
    }
    return worst;
}

/*
 * Step 5: what each view adds, from the covariance without it, (S0 - S_i)^-1 against inv =
 * S0^-1 (both (n_free, n_free), ld NG): r->views[i].sigma_gain, the largest relative growth
 * of a global's sigma without view i (GAIN_ESSENTIAL when the rest cannot determine them),
 * and the views that add less than redundant_rel in r->redundant_views. 0, or -1 when a
 * view's pose block is singular.
 */
static int view_gains(rectcal_result_t *r, const prob_t *pb, vblock_t *blk, const double *S0,
                      const double *inv, double redundant_rel)
{
    double Si[NG * NG], inv_i[NG * NG];
    int i, a, b, nf = pb->n_free;
    for (i = 0; i < pb->n_views; i++) {
        double gain = 0.0;
        if (view_information(Si, pb, &blk[i]) != 0)
            return -1;
        for (a = 0; a < nf; a++)
            for (b = 0; b < nf; b++)
                Si[a * NG + b] = S0[a * NG + b] - Si[a * NG + b];
        if (nf == 0 || sym_inverse(inv_i, Si, nf) != 0) {
            gain = nf == 0 ? 0.0 : GAIN_ESSENTIAL;
        } else {
            for (a = 0; a < nf; a++) {
                double q = inv_i[a * NG + a] / inv[a * NG + a], gq;
                gq = q > 0.0 ? sqrt(q) - 1.0 : GAIN_ESSENTIAL;
                if (!(gq <= GAIN_ESSENTIAL))
                    gq = GAIN_ESSENTIAL;
                if (gq > gain)
                    gain = gq;
            }
        }
        r->views[i].sigma_gain = gain;
        if (gain < redundant_rel)
            r->redundant_views |= 1u << i;
    }
    return 0;
}

/* Step 6: whether the weakness is the geometry's (what advise() is told): f or the
 * principal point above weak_rel_sigma, or the distortion not above it (so it is not what
 * is weak). */
static int weak_geometry(const rectcal_result_t *r, double weak_rel_sigma)
{
    double geo = r->rel_sigma[RECTCAL_PARAM_FX];
    int a;
    for (a = RECTCAL_PARAM_FY; a <= RECTCAL_PARAM_V0; a++)
        if (r->rel_sigma[a] > geo)
            geo = r->rel_sigma[a];
    return geo > weak_rel_sigma || !(r->dist_rel_sigma > weak_rel_sigma);
}

/*
 * The statistics at the optimum (top of the file) into r: sigma, noise,
 * condition, rel_sigma, weakest, advice, each view's sigma_gain and
 * excess, redundant and inconsistent views, local noise. Returns 0, or -1
 * when the information matrix is singular (no sigma: has_sigma stays 0).
 */
static int statistics(rectcal_result_t *r, const prob_t *pb, const double g[NG],
                      const vpose_t *poses, vblock_t *blk, int width, int height,
                      const rectcal_calib_params_t *p)
{
    double S0[NG * NG], inv[NG * NG], sig[NG], var2, local2, worst;
    int nf = pb->n_free, singular, geometric;

    var2 = covariance_scale(r, pb, blk);

    /* Local noise and the target test. */
    if (target_test(&r->inconsistent_views, r->views, &local2, pb, g, poses, blk, p) != 0)
        return -1;
    r->local_noise_px = sqrt(local2);
    if (r->inconsistent_views)
        r->warnings |= 1u << RECTCAL_WARN_TARGET_NOT_FLAT;

    /* The globals' information and covariance, and what the sigmas say. */
    if (total_information(S0, pb, blk) != 0)
        return -1;
    r->condition = scaled_condition(S0, nf);
    singular = sym_inverse(inv, S0, nf) != 0;
    global_sigmas(sig, r, pb, g, inv, var2, singular);
    relative_sigmas(r, pb, g, sig, inv, var2, singular, width, height);
    worst = weakest_parameter(r, pb);
    if (!singular && view_gains(r, pb, blk, S0, inv, p->redundant_rel) != 0)
        return -1;

    geometric = singular || weak_geometry(r, p->weak_rel_sigma);
    if (singular) {
        r->has_sigma = 0;
        r->advice = advise(geometric, poses, pb->n_views);
        return -1;
    }
    r->has_sigma = 1;
    if (worst > p->weak_rel_sigma) {
        r->warnings |= 1u << RECTCAL_WARN_WEAK_PARAMETER;
        r->advice = advise(geometric, poses, pb->n_views);
    } else {
        r->advice = RECTCAL_ADVICE_NONE;
    }
    return 0;
}

static int all_finite(const double *v, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

/*
 * The automatic robust stage from the least-squares optimum (g, poses,
 * blk) in place: returns 1 when it ran (pb's loss set, *stop, *iters and
 * *cost updated), 0 when no outlier was found, -1 when its fit left the
 * domain (nothing usable: the caller keeps the paper's result).
 */
static int robust_stage(double *sigma_r, rectcal_refine_stop_t *stop, int *iters, double *cost,
                        prob_t *pb, double *g, ws_t *w, const rectcal_calib_params_t *p)
{
    double sigma_d, n_out, n_all, mx, s_new, t_out;
    int round, it;
    if (robust_scale(&sigma_d, pb, g, w->pose, 1) != 0 ||
        (t_out = p->outlier_sigmas * (sigma_d > RB_FLOOR_PX ? sigma_d : RB_FLOOR_PX),
         values_above(&n_out, 1, &t_out, &n_all, &mx, pb, g, w->pose, 1)) != 0 ||
        !(n_out > 0.0) || residual_scale(sigma_r, pb, g, w->pose) != 0 || !(*sigma_r > 0.0))
        return 0;
    pb->loss = RECTCAL_LOSS_CAUCHY;
    for (round = 0; round < RB_ROUNDS; round++) {
        pb->loss_c = CAUCHY_EFF95 * *sigma_r;
        *stop = lm_robust(&it, cost, pb, g, w->pose, w->trial, w->blk, p->refine_max_iterations);
        *iters += it;
        if (*stop == RECTCAL_REFINE_STOP_NONE || !all_finite(g, NG))
            return -1;
        if (residual_scale(&s_new, pb, g, w->pose) != 0 || !(s_new > 0.0) ||
            fabs(s_new - *sigma_r) <= RB_SCALE_TOL * *sigma_r)
            break;
        *sigma_r = s_new;
    }
    return 1;
}

rectcal_status_t rectcal_refine_run(rectcal_result_t *r, const rectcal_view_t *views, int n_views,
                                    int width, int height, const rectcal_calib_params_t *p,
                                    void *work, size_t work_size)
{
    ws_t *w = ws_place(work, work_size, n_views);
    prob_t pb;
    double g[NG], cost, ss = 0.0, sigma_r, n_out, n_all, v_max, t_down;
    rectcal_refine_stop_t stop;
    rectcal_camera_t cam;
    rectcal_distortion_t dist;
    int i, iters, stats_ok, auto_robust;

    if (!w)
        return RECTCAL_ERR_MEMORY;
    if (!r || !views || !p || r->status != RECTCAL_OK || r->n_views != n_views)
        return RECTCAL_ERR_ARGUMENT;
    prob_init(&pb, views, n_views, p);
    free_globals(&pb, p);
    for (i = 0; i < n_views; i++) {
        if (!r->views[i].has_pose)
            return RECTCAL_OK; /* nothing to start from: the paper's result stands */
        pb.rot[i] = r->views[i].relabelled & 1;
        pose_from_result(&w->pose[i], &r->views[i].pose);
    }
    if (!(pb.n_points > pb.n_free + (double)NP * n_views))
        return RECTCAL_OK; /* no redundancy to fit or to estimate noise from */
    globals_of(g, r);
    stop = lm_robust(&iters, &cost, &pb, g, w->pose, w->trial, w->blk, p->refine_max_iterations);
    if (stop == RECTCAL_REFINE_STOP_NONE || !all_finite(g, NG))
        return RECTCAL_OK;
    sigma_r = 0.0;
    auto_robust = 0;
    if (pb.loss_c == 0.0 && p->outlier_sigmas > 0.0 && n_views >= RB_MIN_VIEWS) {
        auto_robust = robust_stage(&sigma_r, &stop, &iters, &cost, &pb, g, w, p);
        if (auto_robust < 0)
            return RECTCAL_OK;
    }
    if (!(sigma_r > 0.0))
        residual_scale(&sigma_r, &pb, g, w->pose);

    r->method = RECTCAL_METHOD_REFINED;
    r->refine_iterations = iters;
    r->refine_stop = stop;
    r->warnings = 0;
    r->redundant_views = r->inconsistent_views = 0;
    if (stop != RECTCAL_REFINE_STOP_CONVERGED)
        r->warnings |= 1u << RECTCAL_WARN_NOT_CONVERGED;
    if (auto_robust)
        r->warnings |= 1u << RECTCAL_WARN_OUTLIERS;
    r->robust_noise_px = sigma_r;
    r->robust_loss = pb.loss;
    r->robust_loss_px = pb.loss_c;
    r->n_downweighted = 0;
    t_down = pb.loss == RECTCAL_LOSS_CAUCHY ? pb.loss_c : 2.0 * pb.loss_c;
    if (pb.loss_c > 0.0 && values_above(&n_out, 1, &t_down, &n_all, &v_max, &pb, g, w->pose, 0) == 0)
        r->n_downweighted = (int)n_out;
    cam_dist_of(&cam, &dist, g, p->n_radial);
    r->cam = cam;
    r->dist = dist;
    r->lambda = g[FX] / g[FY];
    r->aspect = 1.0 / g[HH];
    r->C = (1.0 - r->aspect * r->aspect) / (1.0 + r->aspect * r->aspect);
    for (i = 0; i < n_views; i++) {
        rectcal_view_result_t *vr = &r->views[i];
        view_geometry(vr, &w->pose[i], g, &cam, &dist);
        vr->n_points = (int)w->blk[i].n;
        vr->rms_px = w->blk[i].n > 0.0 ? sqrt(w->blk[i].ss / w->blk[i].n) : 0.0;
        ss += w->blk[i].ss;
    }
    r->rms_px = sqrt(ss / pb.n_points);
    stats_ok = statistics(r, &pb, g, w->pose, w->blk, width, height, p) == 0;

    if (!stats_ok || r->rel_sigma[RECTCAL_PARAM_FX] > p->max_rel_sigma_f) {
        if (!p->force) {
            underdetermined(r);
            return RECTCAL_ERR_UNDERDETERMINED;
        }
        r->warnings |= 1u << RECTCAL_WARN_FORCED;
    }
    return RECTCAL_OK;
}

rectcal_status_t rectcal_refine_view_pose(rectcal_view_result_t *out, double *cost,
                                          const rectcal_view_t *view, int rot,
                                          const rectcal_pose_t *pose,
                                          const rectcal_result_t *cal,
                                          const rectcal_calib_params_t *p, void *work,
                                          size_t work_size)
{
    ws_t *w = ws_place(work, work_size, 1);
    prob_t pb;
    double g[NG], c;
    rectcal_camera_t cam;
    rectcal_distortion_t dist;
    vblock_t *blk, *spare;
    int iters;
    if (!w)
        return RECTCAL_ERR_MEMORY;
    prob_init(&pb, view, 1, p);
    pb.n_free = 0; /* the calibration is held */
    pb.rot[0] = rot & 1;
    pose_from_result(&w->pose[0], pose);
    globals_of(g, cal);
    /* A workspace for two views or more has room for a second block after
     * this one's: the trials are evaluated into it, once (lm_spare). */
    blk = w->blk;
    spare = work_size >= rectcal_refine_work_size(2)
                ? (vblock_t *)(void *)((char *)w->trial + ALIGN_UP(sizeof(vpose_t)))
                : NULL;
    if (lm_spare(&iters, &c, &pb, g, w->pose, w->trial, &blk, spare ? &spare : NULL,
                 p->refine_max_iterations, 0.0) == RECTCAL_REFINE_STOP_NONE)
        return RECTCAL_ERR_NO_SOLUTION;
    memset(out, 0, sizeof(*out));
    cam_dist_of(&cam, &dist, g, cal->dist.n);
    view_geometry(out, &w->pose[0], g, &cam, &dist);
    out->relabelled = rot & 1;
    out->n_points = (int)blk->n;
    out->rms_px = blk->n > 0.0 ? sqrt(blk->ss / blk->n) : 0.0;
    *cost = blk->ss;
    return RECTCAL_OK;
}

/* ---- leaving one view out ------------------------------------------------------------------- */

/*
 * The others' calibration: the refinement of every view but left_out and
 * the excluded, started from r's optimum (one view fewer moves it little:
 * a few steps), under r's loss (least squares, or the loss and scale r's
 * fit used; the automatic stage's Cauchy loss only for 3 others or more,
 * as the stage itself), into out's calibration and converged; pb, g and
 * w's poses and blocks hold the fit for the caller.
 */
static rectcal_status_t refit_others(rectcal_refine_loo_t *out, prob_t *pb, double g[NG],
                                     ws_t *w, const rectcal_result_t *r,
                                     const rectcal_view_t *views, int n_views, int left_out,
                                     uint32_t excluded, rectcal_view_t *others,
                                     const rectcal_calib_params_t *p)
{
    double cost;
    rectcal_refine_stop_t stop;
    int i, m, iters;

    if (!out || !r || !views || !others || !p || r->status != RECTCAL_OK || r->n_views != n_views ||
        n_views < 2 || left_out < 0 || left_out >= n_views || !r->views[left_out].has_pose)
        return RECTCAL_ERR_ARGUMENT;
    memset(out, 0, sizeof(*out));
    for (i = m = 0; i < n_views; i++) {
        if (i == left_out || ((excluded >> i) & 1u))
            continue;
        if (!r->views[i].has_pose)
            return RECTCAL_ERR_ARGUMENT;
        others[m] = views[i];
        pose_from_result(&w->pose[m], &r->views[i].pose);
        m++;
    }
    prob_init(pb, others, m, p);
    free_globals(pb, p);
    for (i = m = 0; i < n_views; i++)
        if (i != left_out && !((excluded >> i) & 1u))
            pb->rot[m++] = r->views[i].relabelled & 1;
    /* r's loss; but the automatic robust stage's only where it would run
     * (RB_MIN_VIEWS: with two views, down-weighting trades the calibration
     * for a few points) */
    if (r->robust_loss_px > 0.0 && (p->refine_loss_px > 0.0 || m >= RB_MIN_VIEWS)) {
        pb->loss = r->robust_loss;
        pb->loss_c = r->robust_loss_px;
    } else {
        pb->loss_c = 0.0;
    }
    if (!(pb->n_points > pb->n_free + (double)NP * m))
        return RECTCAL_ERR_UNDERDETERMINED;
    globals_of(g, r);
    stop = lm_robust(&iters, &cost, pb, g, w->pose, w->trial, w->blk, p->refine_max_iterations);
    if (stop == RECTCAL_REFINE_STOP_NONE || !all_finite(g, NG))
        return RECTCAL_ERR_NO_SOLUTION;
    out->converged = stop == RECTCAL_REFINE_STOP_CONVERGED;
    out->fx = g[FX];
    out->fy = g[FY];
    out->u0 = g[U0];
    out->v0 = g[V0];
    for (i = 0; i < RECTCAL_MAX_RADIAL; i++)
        out->k[i] = i < r->dist.n ? g[K1 + i] : 0.0;
    out->aspect = 1.0 / g[HH];
    out->lambda = g[FX] / g[FY];
    return RECTCAL_OK;
}

rectcal_status_t rectcal_refine_others(rectcal_refine_loo_t *out, const rectcal_result_t *r,
                                       const rectcal_view_t *views, int n_views, int left_out,
                                       uint32_t excluded, rectcal_view_t *others,
                                       const rectcal_calib_params_t *p, void *work,
                                       size_t work_size)
{
    ws_t *w = ws_place(work, work_size, n_views);
    prob_t pb;
    double g[NG];
    if (!w)
        return RECTCAL_ERR_MEMORY;
    return refit_others(out, &pb, g, w, r, views, n_views, left_out, excluded, others, p);
}

/*
 * The others' calibration (refit_others), and
 * its noise (sqrt of sum w r^2 over the degrees of freedom, as noise_px),
 * sigma(f)/f (the covariance's scale as in statistics()) and target test.
 * Then left_out's pose alone, every calibration parameter held at the
 * others' values, by least squares from its pose in r (as
 * rectcal_calib_check_view, in r's labelling): its rms is how far the
 * view misses the calibration the others make. views.c decides from these
 * whether a view is dropped.
 */
rectcal_status_t rectcal_refine_leave_one_out(rectcal_refine_loo_t *out, const rectcal_result_t *r,
                                              const rectcal_view_t *views, int n_views,
                                              int left_out, uint32_t excluded,
                                              rectcal_view_t *others,
                                              const rectcal_calib_params_t *p, void *work,
                                              size_t work_size)
{
    ws_t *w = ws_place(work, work_size, n_views);
    prob_t pb, p1;
    double g[NG], cost, S0[NG * NG], inv[NG * NG], ssw = 0.0;
    double spsi2 = 0.0, sdpsi = 0.0, sh = 0.0, dof, noise2, var2, local2;
    uint32_t flagged;
    rectcal_status_t st;
    int i, m, iters;

    if (!w)
        return RECTCAL_ERR_MEMORY;
    st = refit_others(out, &pb, g, w, r, views, n_views, left_out, excluded, others, p);
    if (st != RECTCAL_OK)
        return st;
    m = pb.n_views;

    /* The others' noise, sigma(f) and target test (statistics()). */
    for (i = 0; i < m; i++) {
        ssw += w->blk[i].ssw;
        spsi2 += w->blk[i].spsi2;
        sdpsi += w->blk[i].sdpsi;
        sh += w->blk[i].sh;
    }
    dof = pb.n_points - pb.n_free - (double)NP * m;
    noise2 = ssw / dof;
    var2 = noise2;
    if (pb.loss_c > 0.0 && sdpsi > 0.0)
        var2 = spsi2 / dof * pb.n_points * sh / (sdpsi * sdpsi);
    out->noise_px = sqrt(noise2);
    if (residual_scale(&out->robust_px, &pb, g, w->pose) != 0)
        out->robust_px = 0.0;
    if (target_test(&flagged, NULL, &local2, &pb, g, w->pose, w->blk, p) != 0)
        return RECTCAL_ERR_NO_SOLUTION;
    for (i = 0; i < m; i++)
        out->n_inconsistent += (int)((flagged >> i) & 1u);
    out->rel_sigma_f = GAIN_ESSENTIAL; /* undetermined unless the information says otherwise */
    if (total_information(S0, &pb, w->blk) == 0 && sym_inverse(inv, S0, pb.n_free) == 0 &&
        var2 * inv[0] > 0.0) /* free parameter 0 is always fx */
        out->rel_sigma_f = sqrt(var2 * inv[0]) / g[FX];

    /* The view left out, under the others' calibration and their loss,
     * measured as noise_px measures theirs (weighted squares). */
    prob_init(&p1, &views[left_out], 1, p);
    p1.n_free = 0;
    p1.rot[0] = r->views[left_out].relabelled & 1;
    p1.loss = pb.loss;
    p1.loss_c = pb.loss_c;
    pose_from_result(&w->pose[0], &r->views[left_out].pose);
    if (lm_robust(&iters, &cost, &p1, g, w->pose, w->trial, w->blk, p->refine_max_iterations) ==
        RECTCAL_REFINE_STOP_NONE)
        return RECTCAL_ERR_NO_SOLUTION;
    out->miss_px = w->blk[0].n > 0.0 ? sqrt(w->blk[0].ssw / w->blk[0].n) : 0.0;
    return RECTCAL_OK;
}
