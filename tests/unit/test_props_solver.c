/*
 * test_props_solver.c: properties of the solver that hold for any views,
 * noisy and distorted ones included, checked by solving each problem twice:
 * as given, and transformed in a way whose effect on the answer is known.
 *
 *   reordered views        the same intrinsics, k, aspect; each view's
 *                          result moves with it
 *   one view turned 180    A, B, C, D read as C, D, A, B: every pair of
 *   degrees                sides is kept, so the same answer, and the view
 *                          is not reported relabelled
 *   one view shifted by    A, B, C, D read as B, C, D, A (3+ views): that
 *   one vertex             view's aspect is inverted; the solver finds it
 *                          from the other views, reports it relabelled and
 *                          gives the same answer. Shifting view 0 (the
 *                          reference labelling) instead reports every other
 *                          view relabelled and inverts the aspect.
 *   the image mirrored     the same camera seen in a mirrored or rotated
 *   or rotated             frame; the expected transform is derived below
 *
 * The transforms of the image, for a W x H frame, pixel centres at
 * integers ((0,0) the top-left pixel, as core.h). Write x = (u - u0)/fx,
 * y = (v - v0)/fy for the normalised coordinates of a distorted point and
 * r^2 = x^2 + y^2; the correction (u, v) = (u0, v0) + (1 + k1 r^2 + k2 r^4)
 * (u_d - u0, v_d - v0) is radial about the principal point.
 *   mirror left-right   u' = W-1-u, v' = v:  the camera with u0' = W-1-u0
 *                       and everything else equal has x' = -x, y' = y, so
 *                       r' = r: fx' = fx, fy' = fy, v0' = v0, k' = k.
 *   mirror top-bottom   v' = H-1-v: v0' = H-1-v0, the rest equal.
 *   turn 180 degrees    both: u0' = W-1-u0, v0' = H-1-v0, the rest equal.
 *   turn 90 degrees     u' = H-1-v, v' = u, a H x W frame: the camera with
 *   clockwise           fx' = fy, fy' = fx, u0' = H-1-v0, v0' = u0 has
 *                       x' = (u' - u0')/fx' = -(v - v0)/fy = -y and
 *                       y' = (v' - v0')/fy' = x, so r' = r and k' = k;
 *                       the pixel ratio lambda = fx/fy becomes 1/lambda.
 *   turn 90 degrees     u' = v, v' = W-1-u: fx' = fy, fy' = fx, u0' = v0,
 *   anticlockwise       v0' = W-1-u0, k' = k, lambda' = 1/lambda.
 * A mirror reverses the quad's orientation (A, B, C, D run the other way
 * round); the aspect |AB|/|BC| and the labels are unchanged by all five.
 *
 * The solver is run as users run it (the default method: the paper's
 * alternation, then the joint refinement), and in some families with the
 * paper's method alone (--method paper), whose own properties differ.
 *
 * Tolerance: fx, fy, aspect and lambda to 1e-9 relative, u0 and v0 to
 * 1e-9 of the focal length (an angle of 1e-9 rad), k to 1e-9 absolute, on
 * every scene whose answer the data determine that well. Each pair of
 * problems differs only by how the same numbers are rounded (a coordinate
 * W-1-u instead of u, a sum taken in another order, a pose in another
 * rectangle frame), a few ulps; how far that moves the answer is the
 * scene's own conditioning, measured: the scene is solved once more with
 * every coordinate moved by up to 5e-13 px (a few ulps of a coordinate of
 * 1000 px), and the deviation of that answer is the scene's sensitivity.
 * The tolerance is 1e-9, or 100 times the sensitivity where that is
 * larger: an asymmetry of the method would show at the size of the noise
 * (1e-4 and more), far above either.
 *   - The refinement (Levenberg-Marquardt on the exact Jacobian, stopped
 *     when every step is below 1e-10 of its scale) lands twins within
 *     ~1e-12 of each other. It did not before this test: a step was taken
 *     only when it lowered the cost, and near the optimum the true
 *     decrease of a step falls below the rounding of the cost, so it
 *     stopped a few 1e-9 short, wherever rounding first refused a step
 *     (lib/refine.c COST_EPS now lets a step through within 1e-13 of the
 *     cost). Where it runs out of iterations (refine_max_iterations, 50;
 *     2 of the 70 distorted scenes here, a k1-k2 valley) the answer is not
 *     an optimum and gets the floor below.
 *   - The paper's alternation minimises the straightness cost over k by
 *     Nelder-Mead, from cost values alone, which locates a minimum only to
 *     about sqrt(machine epsilon) of the cost's scale (its ftol of 1e-15
 *     stops it there by design), and along the valley where k1 and k2
 *     trade off (noise makes k2 poorly determined: |k2| up to 9 here) far
 *     less well. Its path is also all or nothing: a rounding difference
 *     either leaves it unchanged or sends it elsewhere in that valley, so
 *     one perturbed solve can miss what a twin shows. Under that method
 *     with distortion the tolerance has a floor of 1e-4 (measured worst
 *     ~1e-5, in k2). Without distortion it is a linear solve polished by
 *     Gauss-Newton: 1e-9, a few ill-conditioned three-view scenes aside.
 *   - A finding: with an unknown pixel ratio the paper's §6 solve is not
 *     equivariant under a 90-degree turn. It eliminates along the image's
 *     u axis (u0 = A_U + B_U Lam, v0 = A_V / Lam + B_V, eqs. 43-51) and
 *     weighs its rows in raw pixels, so with noise the turned frame gives
 *     another least-squares estimate: 0.3 px of noise moves f by up to
 *     ~1e-3 between the two (mirrors, which keep the axes, agree to
 *     ~1e-12). Under the paper method that case is measured and printed,
 *     not held to a bound: two estimates from the same noisy data differ by
 *     their own spread, and no bound on that both holds and means
 *     anything. The refinement, whose cost is a distance in pixels, is
 *     held to the tolerance above there too, and meets it.
 * The alternation runs a fixed 8 rounds here: the stop rule (eq. 55, xi
 * 1e-3) could end two twins a round apart, a difference of the size of xi,
 * not of a symmetry. Where the answer itself went astray (more than 5%
 * off the truth: noise, distortion and an unknown ratio on three views
 * can send the alternation's start to a wrong root) the numbers are still
 * compared but not which views are reported relabelled: at such an answer
 * the labellings tie, and either report is as wrong as the other (counted
 * as "astray"). A scene whose status changes under the perturbation
 * lies on a decision boundary and is skipped (counted). Each test prints
 * its worst deviation, its largest tolerance and the counts.
 *
 * Scenes: random ones (calib_scenes.h: f 400-1500 px, tilts 20-50 degrees,
 * images 640x480 to 1920x1080, aspect 0.3-3 but not within 20% of a
 * square, whose two labellings are nearly one problem and whose reported
 * relabelling is then a coin toss) with a radial distortion
 * k1 in [-0.15, 0.15] and Gaussian noise of 0.3 px on every point, and the
 * paper's scene (METHOD.md §9) with a third view and uniform noise of
 * +-0.5 px; fixed seeds. Known pixel ratio (1) and unknown.
 */
#include "testutil.h"

#include <string.h>

#include "calib_scenes.h"

#define TOL 1e-9          /* see the top of the file */
#define TOL_NM 1e-4       /* floor: the paper's alternation with distortion, or a
                           * refinement out of iterations (see the top) */
#define SENS_FACTOR 100.0 /* tolerance = max(TOL, SENS_FACTOR * sensitivity) */
#define PERTURB_PX 1e-12  /* the sensitivity's perturbation: uniform +-PERTURB_PX / 2 */
/* Random scenes per family: 10, or 3 under valgrind (tests/valgrind.sh
 * sets RECTCAL_UNDER_VALGRIND; its job there is memory, not statistics,
 * and the full test would take six minutes under it). */
static int n_random(void)
{
    return getenv("RECTCAL_UNDER_VALGRIND") ? 3 : 10;
}
/* An answer off the truth by more than this (relative, f, u0, v0, aspect)
 * went astray: its numbers are still compared, its relabelled views not. */
#define ASTRAY 0.05

/* ---- problems: the views' points, owned ---------------------------------- */

typedef struct {
    double *pts;
    rectcal_view_t views[RECTCAL_MAX_VIEWS];
    int n_views, width, height;
} prob_t;

typedef void (*map_fn)(double *u, double *v, int width, int height);

/* A deep copy of views, each point mapped by map (NULL: as it is). */
static void prob_copy(prob_t *out, const prob_t *in, map_fn map)
{
    size_t n = 0;
    int i, s, j;
    double *q;
    for (i = 0; i < in->n_views; i++)
        for (s = 0; s < 4; s++)
            n += (size_t)in->views[i].n[s];
    out->pts = malloc(2 * n * sizeof(double));
    assert_non_null(out->pts);
    out->n_views = in->n_views;
    out->width = in->width;
    out->height = in->height;
    q = out->pts;
    for (i = 0; i < in->n_views; i++)
        for (s = 0; s < 4; s++) {
            out->views[i].pts[s] = q;
            out->views[i].n[s] = in->views[i].n[s];
            for (j = 0; j < in->views[i].n[s]; j++) {
                q[2 * j] = in->views[i].pts[s][2 * j];
                q[2 * j + 1] = in->views[i].pts[s][2 * j + 1];
                if (map)
                    map(&q[2 * j], &q[2 * j + 1], in->width, in->height);
            }
            q += 2 * in->views[i].n[s];
        }
}

static void prob_free(prob_t *p)
{
    free(p->pts);
    p->pts = NULL;
}

/* Relabels view v by `by` vertices: side s of the new labelling is side
 * (s + by) mod 4 of the old (by 1: A, B, C, D read as B, C, D, A; by 2:
 * as C, D, A, B). Only pointers move. */
static void prob_relabel(prob_t *p, int v, int by)
{
    rectcal_view_t w = p->views[v];
    int s;
    for (s = 0; s < 4; s++) {
        p->views[v].pts[s] = w.pts[(s + by) & 3];
        p->views[v].n[s] = w.n[(s + by) & 3];
    }
}

/* ---- the image transforms (derived at the top of the file) ---------------- */

static void mirror_lr(double *u, double *v, int w, int h)
{
    (void)v;
    (void)h;
    *u = (w - 1) - *u;
}

static void mirror_tb(double *u, double *v, int w, int h)
{
    (void)u;
    (void)w;
    *v = (h - 1) - *v;
}

static void turn_180(double *u, double *v, int w, int h)
{
    *u = (w - 1) - *u;
    *v = (h - 1) - *v;
}

static void turn_cw(double *u, double *v, int w, int h)
{
    double uu = *u;
    (void)w;
    *u = (h - 1) - *v;
    *v = uu;
}

static void turn_acw(double *u, double *v, int w, int h)
{
    double uu = *u;
    (void)h;
    *u = *v;
    *v = (w - 1) - uu;
}

typedef enum { T_MIRROR_LR, T_MIRROR_TB, T_TURN_180, T_TURN_CW, T_TURN_ACW, T_COUNT } transform_t;

static const char *const transform_name[T_COUNT] = {"mirror left-right", "mirror top-bottom",
                                                    "turn 180", "turn 90 clockwise",
                                                    "turn 90 anticlockwise"};
static const map_fn transform_map[T_COUNT] = {mirror_lr, mirror_tb, turn_180, turn_cw, turn_acw};

typedef struct {
    rectcal_camera_t cam;
    double k[RECTCAL_MAX_RADIAL];
    double aspect, lambda;
} answer_t;

static answer_t answer_of(const rectcal_result_t *r)
{
    answer_t a;
    a.cam = r->cam;
    a.k[0] = r->dist.k[0];
    a.k[1] = r->dist.k[1];
    a.aspect = r->aspect;
    a.lambda = r->lambda;
    return a;
}

/* The answer for the transformed frame, from the answer for the original
 * W x H frame: the table at the top of the file. */
static answer_t transformed(const rectcal_result_t *r, transform_t t, int w, int h)
{
    answer_t a = answer_of(r);
    switch (t) {
    case T_MIRROR_LR: a.cam.u0 = (w - 1) - r->cam.u0; break;
    case T_MIRROR_TB: a.cam.v0 = (h - 1) - r->cam.v0; break;
    case T_TURN_180:
        a.cam.u0 = (w - 1) - r->cam.u0;
        a.cam.v0 = (h - 1) - r->cam.v0;
        break;
    case T_TURN_CW:
        a.cam.fx = r->cam.fy;
        a.cam.fy = r->cam.fx;
        a.cam.u0 = (h - 1) - r->cam.v0;
        a.cam.v0 = r->cam.u0;
        a.lambda = 1.0 / r->lambda;
        break;
    case T_TURN_ACW:
        a.cam.fx = r->cam.fy;
        a.cam.fy = r->cam.fx;
        a.cam.u0 = r->cam.v0;
        a.cam.v0 = (w - 1) - r->cam.u0;
        a.lambda = 1.0 / r->lambda;
        break;
    default: break;
    }
    return a;
}

/* ---- comparing ----------------------------------------------------------- */

#define N_QTY 8
static const char *const qty_name[N_QTY] = {"fx", "fy", "u0", "v0", "k1", "k2", "aspect",
                                            "lambda"};

/* Deviations of got from want: fx, fy, aspect, lambda relative; u0, v0
 * relative to the focal length; k absolute. */
static void deviations(double d[N_QTY], const rectcal_result_t *got, const answer_t *want)
{
    d[0] = fabs(got->cam.fx - want->cam.fx) / fabs(want->cam.fx);
    d[1] = fabs(got->cam.fy - want->cam.fy) / fabs(want->cam.fy);
    d[2] = fabs(got->cam.u0 - want->cam.u0) / fabs(want->cam.fx);
    d[3] = fabs(got->cam.v0 - want->cam.v0) / fabs(want->cam.fy);
    d[4] = fabs(got->dist.k[0] - want->k[0]);
    d[5] = fabs(got->dist.k[1] - want->k[1]);
    d[6] = fabs(got->aspect - want->aspect) / fabs(want->aspect);
    d[7] = fabs(got->lambda - want->lambda) / fabs(want->lambda);
}

static double max_dev(const rectcal_result_t *got, const answer_t *want)
{
    double d[N_QTY], m = 0.0;
    int i;
    deviations(d, got, want);
    for (i = 0; i < N_QTY; i++)
        m = d[i] > m ? d[i] : (isfinite(d[i]) ? m : HUGE_VAL);
    return m;
}

typedef struct {
    const char *what;
    double worst_dev, worst_tol;
    int compared, failed_alike, boundary, loosened, astray, unconverged;
} tally_t;

static void tally_init(tally_t *t, const char *what)
{
    memset(t, 0, sizeof(*t));
    t->what = what;
}

/* got must be want (within tol); its status that of the original (st0);
 * its relabelled views those of want_mask (bit i: view i). */
static void compare_k(tally_t *t, uint64_t seed, const char *how, rectcal_status_t st0,
                      double tol, double tol_k, const rectcal_result_t *got, const answer_t *want,
                      int check_mask, unsigned want_mask)
{
    unsigned mask = 0;
    double d[N_QTY];
    int i;
    if (got->status != st0)
        fail_msg("%s, scene %llu, %s: status %s, the original gave %s", t->what,
                 (unsigned long long)seed, how, rectcal_status_name(got->status),
                 rectcal_status_name(st0));
    if (st0 != RECTCAL_OK) {
        t->failed_alike++;
        return;
    }
    for (i = 0; i < got->n_views && i < RECTCAL_MAX_VIEWS; i++)
        mask |= (unsigned)got->views[i].relabelled << i;
    if (check_mask && mask != want_mask)
        fail_msg("%s, scene %llu, %s: relabelled views 0x%x, expected 0x%x (aspect %.6f)",
                 t->what, (unsigned long long)seed, how, mask, want_mask, got->aspect);
    deviations(d, got, want);
    for (i = 0; i < N_QTY; i++) {
        double ti = i == 4 || i == 5 ? tol_k : tol;
        if (d[i] > t->worst_dev)
            t->worst_dev = d[i];
        if (!(d[i] <= ti)) {
            double g[N_QTY] = {got->cam.fx, got->cam.fy, got->cam.u0, got->cam.v0,
                               got->dist.k[0], got->dist.k[1], got->aspect, got->lambda};
            double w[N_QTY] = {want->cam.fx, want->cam.fy, want->cam.u0, want->cam.v0,
                               want->k[0], want->k[1], want->aspect, want->lambda};
            fail_msg("%s, scene %llu, %s: %s %.17g, expected %.17g (deviation %.3g > "
                     "tolerance %.3g)",
                     t->what, (unsigned long long)seed, how, qty_name[i], g[i], w[i], d[i], ti);
        }
    }
    t->compared++;
}

static void compare(tally_t *t, uint64_t seed, const char *how, rectcal_status_t st0, double tol,
                    const rectcal_result_t *got, const answer_t *want, int check_mask,
                    unsigned want_mask)
{
    compare_k(t, seed, how, st0, tol, tol, got, want, check_mask, want_mask);
}

static void report(const tally_t *t)
{
    printf("%s: %d pairs agree, worst deviation %.2g; tolerance 1e-9, larger on %d scenes "
           "(largest %.2g; %d refinements out of iterations); %d pairs failed alike, %d scenes "
           "on a boundary skipped, %d astray\n",
           t->what, t->compared, t->worst_dev, t->loosened, t->worst_tol, t->unconverged,
           t->failed_alike, t->boundary, t->astray);
    assert_true(t->compared >= 2 * n_random());
}

/* ---- scenes -------------------------------------------------------------- */

/* A random scene of calib_scenes.h, its rectangle not within 20% of a
 * square, with distortion (or none) and noise; views redrawn while a
 * corner leaves the image. */
static void random_scene(scene_t *s, scene_rng_t *rng, int n_views, int ratio_unknown,
                         int distorted)
{
    int v;
    cs_random_scene(s, rng, n_views, ratio_unknown);
    while (fabs(log(s->ab / s->bc)) < log(1.2))
        s->ab = exp(cs_uniform(rng, log(0.3), log(3.0)));
    s->dist.n = distorted ? 1 : 0;
    s->dist.k[0] = distorted ? cs_uniform(rng, -0.15, 0.15) : 0.0;
    s->noise = SCENE_NOISE_GAUSSIAN;
    s->noise_px = 0.3;
    for (v = 0; v < n_views; v++)
        if (!cs_view_ok(s, v))
            cs_random_view(s, v, rng, 20.0, 50.0);
}

/* The paper's scene with a third view tilted about another axis, and
 * uniform noise of +-0.5 px; its distortion, or none. */
static void paper_scene(scene_t *s, int distorted)
{
    scene_paper(s);
    if (!distorted)
        s->dist.n = 0;
    s->n_views = 3;
    s->angles_deg[2][0] = 20;
    s->angles_deg[2][1] = 10;
    s->angles_deg[2][2] = 38;
    s->T[2][0] = 0.5;
    s->T[2][1] = 0.0;
    s->T[2][2] = 11.0;
    s->points_per_side = 101;
    s->noise = SCENE_NOISE_UNIFORM;
    s->noise_px = 0.5;
}

typedef struct {
    int n_views, ratio_unknown, distorted;
    uint64_t seed0;
    const char *what;
    int paper; /* 1: --method paper; 0: the default */
} family_t;

/* Distorted: two radial terms, 8 rounds of the alternation (see the top);
 * else none. */
static rectcal_calib_params_t params_for(const family_t *f)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    p.pixel_ratio_known = !f->ratio_unknown;
    if (f->paper)
        p.method = RECTCAL_METHOD_PAPER;
    p.n_radial = f->distorted ? 2 : 0;
    if (f->distorted)
        p.iterations = 8;
    return p;
}

static rectcal_status_t solve(rectcal_calib_t *calib, rectcal_result_t *r, const prob_t *pb,
                              const rectcal_calib_params_t *p)
{
    return rectcal_calib_solve(calib, r, pb->views, pb->n_views, pb->width, pb->height, p);
}

/* One scene of a family, solved, with its tolerance. */
typedef struct {
    uint64_t seed;
    prob_t prob;
    rectcal_result_t r0;
    rectcal_status_t st0;
    double tol;
    int near_truth; /* the answer is within ASTRAY of the truth */
} case_t;

/* Case k of family f (n_random() random scenes, then the paper's): 0 when
 * there are no more, -1 when the scene lies on a decision boundary. */
static int next_case(case_t *c, scene_rng_t *rng, int k, const family_t *f,
                     rectcal_calib_t *calib, const rectcal_calib_params_t *p, tally_t *t)
{
    scene_t s;
    cs_obs_t o;
    prob_t given, moved;
    rectcal_result_t r;
    scene_rng_t jitter;
    size_t i, n = 0;
    int v, side;
    double sens;

    if (k < n_random())
        random_scene(&s, rng, f->n_views, f->ratio_unknown, f->distorted);
    else if (k == n_random() && f->n_views == 3)
        paper_scene(&s, f->distorted);
    else
        return 0;
    c->seed = f->seed0 + (uint64_t)k;
    assert_int_equal(cs_sample(&o, &s, c->seed), 0);
    memset(&given, 0, sizeof(given));
    given.n_views = s.n_views;
    given.width = s.width;
    given.height = s.height;
    for (v = 0; v < s.n_views; v++)
        given.views[v] = o.views[v];
    prob_copy(&c->prob, &given, NULL);
    cs_free(&o);
    c->st0 = solve(calib, &c->r0, &c->prob, p);

    /* The scene's sensitivity to rounding. */
    prob_copy(&moved, &c->prob, NULL);
    scene_rng_seed(&jitter, c->seed ^ 0x5eed);
    for (v = 0; v < moved.n_views; v++)
        for (side = 0; side < 4; side++)
            n += 2 * (size_t)moved.views[v].n[side];
    for (i = 0; i < n; i++)
        moved.pts[i] += PERTURB_PX * (scene_rng_uniform(&jitter) - 0.5);
    solve(calib, &r, &moved, p);
    prob_free(&moved);
    if (r.status != c->st0) {
        t->boundary++;
        prob_free(&c->prob);
        return -1;
    }
    if (c->st0 == RECTCAL_OK) {
        answer_t a0 = answer_of(&c->r0);
        sens = max_dev(&r, &a0);
    } else {
        sens = 0.0;
    }
    c->near_truth = c->st0 == RECTCAL_OK && cs_max_rel_error(&c->r0.cam, c->r0.aspect, &s) <= ASTRAY;
    if (c->st0 == RECTCAL_OK && !c->near_truth)
        t->astray++;
    c->tol = SENS_FACTOR * sens > TOL ? SENS_FACTOR * sens : TOL;
    if (c->st0 == RECTCAL_OK && c->tol < TOL_NM &&
        ((c->r0.method == RECTCAL_METHOD_PAPER && c->r0.dist.n > 0) ||
         (c->r0.method == RECTCAL_METHOD_REFINED &&
          c->r0.refine_stop != RECTCAL_REFINE_STOP_CONVERGED))) {
        c->tol = TOL_NM;
        if (c->r0.method == RECTCAL_METHOD_REFINED)
            t->unconverged++;
    }
    if (c->tol > TOL)
        t->loosened++;
    if (c->tol > t->worst_tol)
        t->worst_tol = c->tol;
    return 1;
}

/* ---- the properties -------------------------------------------------------- */

static void reordered(const family_t *f)
{
    cs_engine_t e;
    scene_rng_t rng;
    case_t c;
    tally_t t;
    rectcal_calib_params_t p = params_for(f);
    int k, i, q, got;
    tally_init(&t, f->what);
    assert_non_null(cs_engine(&e, f->n_views, 101));
    scene_rng_seed(&rng, f->seed0);
    for (k = 0; (got = next_case(&c, &rng, k, f, e.calib, &p, &t)) != 0; k++) {
        if (got < 0)
            continue;
        for (q = 0; q < 3; q++) {
            /* q 0: reversed; 1: rotated by one; 2: the first two swapped */
            prob_t perm = c.prob; /* the same points, the views in another order */
            int order[RECTCAL_MAX_VIEWS], n = c.prob.n_views;
            rectcal_result_t r1;
            answer_t want = answer_of(&c.r0);
            char how[32];
            for (i = 0; i < n; i++) {
                order[i] = q == 0 ? n - 1 - i : q == 1 ? (i + 1) % n : (i < 2 ? 1 - i : i);
                perm.views[i] = c.prob.views[order[i]];
            }
            snprintf(how, sizeof(how), q == 0 ? "reversed" : q == 1 ? "rotated" : "swapped");
            solve(e.calib, &r1, &perm, &p);
            compare(&t, c.seed, how, c.st0, c.tol, &r1, &want, c.near_truth, 0);
            if (c.st0 == RECTCAL_OK)
                for (i = 0; i < n; i++) /* each view's result moved with it */
                    assert_near(r1.views[i].rms_px, c.r0.views[order[i]].rms_px,
                                1e-6 * c.r0.views[order[i]].rms_px + c.tol, "view rms");
        }
        prob_free(&c.prob);
    }
    report(&t);
    cs_engine_free(&e);
}

/* Labels turned by `by` vertices on one view at a time, then on all. */
static void relabelled(int by, const family_t *f)
{
    cs_engine_t e;
    scene_rng_t rng;
    case_t c;
    tally_t t;
    rectcal_calib_params_t p = params_for(f);
    int k, v, which, got;
    tally_init(&t, f->what);
    assert_non_null(cs_engine(&e, f->n_views, 101));
    scene_rng_seed(&rng, f->seed0);
    for (k = 0; (got = next_case(&c, &rng, k, f, e.calib, &p, &t)) != 0; k++) {
        int nv = c.prob.n_views;
        if (got < 0)
            continue;
        for (which = -1; which < nv; which++) {
            prob_t pb = c.prob;
            answer_t want = answer_of(&c.r0);
            unsigned mask = 0;
            rectcal_result_t r1;
            char how[32];
            for (v = 0; v < nv; v++)
                if (which < 0 || v == which)
                    prob_relabel(&pb, v, by);
            if (by == 1 && which == 0) {
                /* view 0 holds the reference labelling: the others are the
                 * odd ones out, and |AB|/|BC| is now the old |BC|/|CD| */
                want.aspect = 1.0 / c.r0.aspect;
                mask = ((1u << nv) - 1u) & ~1u;
            } else if (by == 1 && which > 0) {
                mask = 1u << which;
            } else if (by == 1) {
                want.aspect = 1.0 / c.r0.aspect; /* every view: one new labelling */
            }
            if (which < 0)
                snprintf(how, sizeof(how), "every view");
            else
                snprintf(how, sizeof(how), "view %d", which);
            solve(e.calib, &r1, &pb, &p);
            compare(&t, c.seed, how, c.st0, c.tol, &r1, &want, c.near_truth, mask);
        }
        prob_free(&c.prob);
    }
    report(&t);
    cs_engine_free(&e);
}

/* The paper method's deviation under a turn with an unknown ratio: the
 * worst over the intrinsics (fx, fy, u0, v0, aspect, lambda) and over k,
 * of the answers near the truth. */
static void note_paper_turn(tally_t *tu, const rectcal_result_t *got, const answer_t *want,
                            rectcal_status_t st0)
{
    double d[N_QTY];
    int i;
    if (st0 != RECTCAL_OK || got->status != RECTCAL_OK)
        return;
    deviations(d, got, want);
    for (i = 0; i < N_QTY; i++) {
        double *w = i == 4 || i == 5 ? &tu->worst_tol : &tu->worst_dev;
        if (d[i] > *w)
            *w = d[i];
    }
    tu->compared++;
}

static void image_transformed(const family_t *f)
{
    cs_engine_t e;
    scene_rng_t rng;
    case_t c;
    tally_t t, tu;
    rectcal_calib_params_t p = params_for(f);
    int k, got;
    transform_t tr;
    tally_init(&t, f->what);
    tally_init(&tu, "  turned 90 degrees, paper method, unknown ratio (not equivariant)");
    assert_non_null(cs_engine(&e, f->n_views, 101));
    scene_rng_seed(&rng, f->seed0);
    for (k = 0; (got = next_case(&c, &rng, k, f, e.calib, &p, &t)) != 0; k++) {
        if (got < 0)
            continue;
        for (tr = 0; tr < T_COUNT; tr++) {
            prob_t pb;
            rectcal_result_t r1;
            answer_t want = transformed(&c.r0, tr, c.prob.width, c.prob.height);
            prob_copy(&pb, &c.prob, transform_map[tr]);
            if (tr == T_TURN_CW || tr == T_TURN_ACW) {
                pb.width = c.prob.height;
                pb.height = c.prob.width;
            }
            solve(e.calib, &r1, &pb, &p);
            if (f->ratio_unknown && r1.method == RECTCAL_METHOD_PAPER &&
                (tr == T_TURN_CW || tr == T_TURN_ACW)) {
                /* §6 is not equivariant under u <-> v (see the top):
                 * measured and reported, not held to a bound */
                note_paper_turn(&tu, &r1, &want, c.st0);
            } else {
                compare(&t, c.seed, transform_name[tr], c.st0, c.tol, &r1, &want, c.near_truth, 0);
            }
            prob_free(&pb);
        }
        prob_free(&c.prob);
    }
    report(&t);
    if (tu.compared > 0)
        printf("%s: %d pairs measured, not compared: worst deviation of the intrinsics %.2g, "
               "of k %.2g\n",
               tu.what, tu.compared, tu.worst_dev, tu.worst_tol);
    cs_engine_free(&e);
}

/* Families: views, unknown ratio, distortion, seed, name. */
static void views_reordered(void **state)
{
    static const family_t f[] = {
        {3, 0, 0, 9100, "reordered: 3 views, no distortion", 0},
        {3, 0, 1, 9110, "reordered: 3 views, distortion", 0},
        {4, 1, 0, 9200, "reordered: 4 views, unknown ratio, no distortion", 0},
        {4, 1, 1, 9210, "reordered: 4 views, unknown ratio, distortion", 0},
        {3, 0, 1, 9110, "reordered, paper method: 3 views, distortion", 1},
        {4, 1, 0, 9200, "reordered, paper method: 4 views, unknown ratio, no distortion", 1},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(f) / sizeof(f[0]); i++)
        reordered(&f[i]);
}

static void labels_turned_180_degrees_change_nothing(void **state)
{
    static const family_t f[] = {
        {3, 0, 0, 9300, "turned 180: 3 views, no distortion", 0},
        {3, 0, 1, 9310, "turned 180: 3 views, distortion", 0},
        {3, 1, 0, 9400, "turned 180: 3 views, unknown ratio, no distortion", 0},
        {3, 1, 1, 9410, "turned 180: 3 views, unknown ratio, distortion", 0},
        {3, 1, 1, 9410, "turned 180, paper method: 3 views, unknown ratio, distortion", 1},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(f) / sizeof(f[0]); i++)
        relabelled(2, &f[i]);
}

static void labels_shifted_by_one_vertex_are_found_and_reported(void **state)
{
    static const family_t f[] = {
        {3, 0, 0, 9500, "shifted by one: 3 views, no distortion", 0},
        {3, 0, 1, 9510, "shifted by one: 3 views, distortion", 0},
        {4, 1, 0, 9600, "shifted by one: 4 views, unknown ratio, no distortion", 0},
        {4, 1, 1, 9610, "shifted by one: 4 views, unknown ratio, distortion", 0},
        {3, 0, 1, 9510, "shifted by one, paper method: 3 views, distortion", 1},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(f) / sizeof(f[0]); i++)
        relabelled(1, &f[i]);
}

static void mirrored_or_turned_images_transform_the_intrinsics(void **state)
{
    static const family_t f[] = {
        {3, 0, 0, 9700, "image transformed: 3 views, no distortion", 0},
        {3, 0, 1, 9710, "image transformed: 3 views, distortion", 0},
        {3, 1, 0, 9800, "image transformed: 3 views, unknown ratio, no distortion", 0},
        {3, 1, 1, 9810, "image transformed: 3 views, unknown ratio, distortion", 0},
        {3, 0, 1, 9710, "image transformed, paper method: 3 views, distortion", 1},
        {3, 1, 0, 9800, "image transformed, paper method: 3 views, unknown ratio, no distortion",
         1},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(f) / sizeof(f[0]); i++)
        image_transformed(&f[i]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(views_reordered),
        cmocka_unit_test(labels_turned_180_degrees_change_nothing),
        cmocka_unit_test(labels_shifted_by_one_vertex_are_found_and_reported),
        cmocka_unit_test(mirrored_or_turned_images_transform_the_intrinsics),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
