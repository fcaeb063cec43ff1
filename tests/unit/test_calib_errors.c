/*
 * test_calib_errors.c: bad input gets a named status with the view and
 * side it is about, every numeric field of the result zero (never NaN);
 * and on success no NaN anywhere in the result.
 */
#include "testutil.h"

#include "calib_scenes.h"

/* The result on error: status, bad_view, bad_side set, all else zero. */
static void assert_zeroed_error(const rectcal_result_t *r, rectcal_status_t st, int view, int side)
{
    rectcal_result_t z;
    assert_status(r->status, st);
    assert_int_equal(r->bad_view, view);
    assert_int_equal(r->bad_side, side);
    memset(&z, 0, sizeof(z));
    z.status = r->status;
    z.bad_view = r->bad_view;
    z.bad_side = r->bad_side;
    assert_memory_equal(r, &z, sizeof(z));
}

/* Every double in a successful result is finite. */
static void assert_all_finite(const rectcal_result_t *r)
{
    const double *d;
    int v, i;
    assert_true(isfinite(r->cam.fx) && isfinite(r->cam.fy) && isfinite(r->cam.u0) &&
                isfinite(r->cam.v0) && isfinite(r->lambda) && isfinite(r->aspect) &&
                isfinite(r->C) && isfinite(r->rms_px) && isfinite(r->noise_px) &&
                isfinite(r->condition));
    for (i = 0; i < RECTCAL_MAX_RADIAL; i++)
        assert_true(isfinite(r->dist.k[i]));
    for (v = 0; v < RECTCAL_MAX_VIEWS; v++) {
        const rectcal_view_result_t *w = &r->views[v];
        assert_true(isfinite(w->rms_px) && isfinite(w->tilt_deg));
        d = &w->vertices[0][0];
        for (i = 0; i < 8; i++)
            assert_true(isfinite(d[i]));
        for (i = 0; i < 9; i++)
            assert_true(isfinite(w->pose.R_cam_rect[i]));
        for (i = 0; i < 3; i++)
            assert_true(isfinite(w->pose.T_cam_rect[i]));
    }
    for (v = 0; v < RECTCAL_MAX_CANDIDATES; v++) {
        const rectcal_candidate_t *c = &r->candidates[v];
        assert_true(isfinite(c->cam.fx) && isfinite(c->cam.u0) && isfinite(c->aspect) &&
                    isfinite(c->rms_px) && isfinite(c->lambda) && isfinite(c->dist.k[0]));
    }
    d = &r->sigma.fx;
    for (i = 0; i < (int)(sizeof(r->sigma) / sizeof(double)); i++)
        assert_true(isfinite(d[i]));
}

typedef struct {
    scene_t s;
    cs_obs_t o;
    cs_engine_t e;
    rectcal_result_t r;
    rectcal_calib_params_t p;
} fixture_t;

/* Three good views of a random scene (seed fixed), no distortion. */
static int setup(void **state)
{
    static fixture_t f;
    scene_rng_t rng;
    scene_rng_seed(&rng, 9001);
    cs_random_scene(&f.s, &rng, 3, 0);
    if (cs_sample(&f.o, &f.s, 1) != 0 || !cs_engine(&f.e, 4, 100))
        return -1;
    f.p = rectcal_calib_params_default();
    f.p.n_radial = 0;
    *state = &f;
    return 0;
}

static int teardown(void **state)
{
    fixture_t *f = *state;
    cs_free(&f->o);
    cs_engine_free(&f->e);
    return 0;
}

static rectcal_status_t solve(fixture_t *f, int n)
{
    return rectcal_calib_solve(f->e.calib, &f->r, f->o.views, n, f->s.width, f->s.height, &f->p);
}

static void good_views_succeed_without_nan(void **state)
{
    fixture_t *f = *state;
    assert_status(solve(f, 3), RECTCAL_OK);
    assert_all_finite(&f->r);
    f->p.n_radial = 2; /* and with the distortion alternation */
    assert_status(solve(f, 3), RECTCAL_OK);
    assert_all_finite(&f->r);
    assert_near(f->r.dist.k[0], 0.0, 1e-9, "k1 of an undistorted scene");
    f->p.n_radial = 0;
}

static void one_view_is_too_few(void **state)
{
    fixture_t *f = *state;
    assert_status(solve(f, 1), RECTCAL_ERR_TOO_FEW_VIEWS);
    assert_zeroed_error(&f->r, RECTCAL_ERR_TOO_FEW_VIEWS, -1, -1);
    assert_status(solve(f, 0), RECTCAL_ERR_TOO_FEW_VIEWS);
    /* An unknown pixel ratio needs three. */
    f->p.pixel_ratio_known = 0;
    assert_status(solve(f, 2), RECTCAL_ERR_TOO_FEW_VIEWS);
    f->p.pixel_ratio_known = 1;
    /* A known principal point makes one view enough. */
    f->p.fix_principal_point = 1;
    f->p.u0 = f->s.cam.u0;
    f->p.v0 = f->s.cam.v0;
    assert_status(solve(f, 1), RECTCAL_OK);
    assert_rel(f->r.cam.fx, f->s.cam.fx, 1e-9, "f from one view and a known principal point");
    assert_rel(f->r.aspect, f->s.ab / f->s.bc, 1e-9, "mu from one view");
    f->p.fix_principal_point = 0;
}

/* A view tilted about an axis parallel to one pair of sides keeps that
 * pair parallel in the image: PARALLEL_SIDES naming the view and the pair
 * (0: AB/CD, 1: BC/DA). AB lies along world y, so a turn about y (psi)
 * keeps AB and CD parallel; a turn about x (alpha) keeps BC and DA. */
static void fronto_parallel_view_names_view_and_pair(void **state)
{
    fixture_t *f = *state;
    scene_t s = f->s;
    cs_obs_t o;
    double a[3][3] = {{0, 0, 0}, {30, 35, 0}, {-20, 0, 35}};
    int pair_of[3] = {0, 0, 1}, k;
    for (k = 0; k < 3; k++) {
        s.angles_deg[1][0] = a[k][0];
        s.angles_deg[1][1] = a[k][1];
        s.angles_deg[1][2] = a[k][2];
        /* phi turns the rectangle in its plane, so a fronto-parallel view
         * with phi != 0 still has both pairs parallel; keep the depth. */
        if (k > 0)
            s.angles_deg[1][0] = 0;
        assert_int_equal(cs_sample(&o, &s, 2), 0);
        /* The paper's method refuses it; the refinement would join it
         * (test_refine.c a_fronto_parallel_view_is_joined_in_the_refinement). */
        f->p.method = RECTCAL_METHOD_PAPER;
        assert_status(rectcal_calib_solve(f->e.calib, &f->r, o.views, 3, s.width, s.height, &f->p),
                      RECTCAL_ERR_PARALLEL_SIDES);
        assert_zeroed_error(&f->r, RECTCAL_ERR_PARALLEL_SIDES, 1, pair_of[k]);
        cs_free(&o);
    }
}

/* With noise the lines of a fronto-parallel view meet somewhere far away;
 * their angle is within the noise of their own fits: still parallel. */
static void noisy_fronto_parallel_view_is_still_parallel(void **state)
{
    fixture_t *f = *state;
    scene_t s = f->s;
    int seed;
    s.angles_deg[2][0] = 17.0;
    s.angles_deg[2][1] = 0.0;
    s.angles_deg[2][2] = 0.0;
    s.noise = SCENE_NOISE_UNIFORM;
    s.noise_px = 0.5;
    for (seed = 0; seed < 20; seed++) {
        cs_obs_t o;
        assert_int_equal(cs_sample(&o, &s, (uint64_t)seed), 0);
        /* Views 0 and 1 then carry noise too; only view 2 must fail. */
        assert_status(rectcal_calib_solve(f->e.calib, &f->r, o.views, 3, s.width, s.height, &f->p),
                      RECTCAL_ERR_PARALLEL_SIDES);
        assert_int_equal(f->r.bad_view, 2);
        cs_free(&o);
    }
}

static void coincident_points_are_collinear(void **state)
{
    fixture_t *f = *state;
    static double same[2 * 50];
    const double *keep = f->o.views[1].pts[2];
    int j;
    for (j = 0; j < 50; j++) {
        same[2 * j] = 300.0;
        same[2 * j + 1] = 200.0;
    }
    f->o.views[1].pts[2] = same;
    assert_status(solve(f, 3), RECTCAL_ERR_COLLINEAR);
    assert_zeroed_error(&f->r, RECTCAL_ERR_COLLINEAR, 1, 2);
    f->o.views[1].pts[2] = keep;
}

/* Every side of the view on one line: the sides cannot meet in vertices. */
static void all_points_on_one_line_are_collinear(void **state)
{
    fixture_t *f = *state;
    static double line[4][2 * 50];
    rectcal_view_t keep = f->o.views[0];
    int s, j;
    for (s = 0; s < 4; s++) {
        for (j = 0; j < 50; j++) {
            line[s][2 * j] = 100.0 + 100.0 * s + 2.0 * j;
            line[s][2 * j + 1] = 50.0 + 0.5 * (100.0 * s + 2.0 * j);
        }
        f->o.views[0].pts[s] = line[s];
    }
    assert_status(solve(f, 3), RECTCAL_ERR_COLLINEAR);
    assert_int_equal(f->r.bad_view, 0);
    assert_zeroed_error(&f->r, RECTCAL_ERR_COLLINEAR, 0, f->r.bad_side);
    f->o.views[0] = keep;
}

static void nan_and_inf_are_refused_with_their_place(void **state)
{
    fixture_t *f = *state;
    double *p = (double *)f->o.views[2].pts[3];
    double keep = p[7];
    p[7] = NAN;
    assert_status(solve(f, 3), RECTCAL_ERR_NONFINITE);
    assert_zeroed_error(&f->r, RECTCAL_ERR_NONFINITE, 2, 3);
    p[7] = INFINITY;
    assert_status(solve(f, 3), RECTCAL_ERR_NONFINITE);
    assert_zeroed_error(&f->r, RECTCAL_ERR_NONFINITE, 2, 3);
    p[7] = keep;
    f->p.aspect = NAN;
    assert_status(solve(f, 3), RECTCAL_ERR_ARGUMENT);
    f->p.aspect = 0.0;
    f->p.fix_principal_point = 1;
    f->p.u0 = INFINITY;
    assert_status(solve(f, 3), RECTCAL_ERR_NONFINITE);
    f->p.fix_principal_point = 0;
}

static void identical_views_are_named(void **state)
{
    fixture_t *f = *state;
    rectcal_view_t keep = f->o.views[1];
    f->o.views[1] = f->o.views[0];
    assert_status(solve(f, 2), RECTCAL_ERR_IDENTICAL_VIEWS);
    assert_zeroed_error(&f->r, RECTCAL_ERR_IDENTICAL_VIEWS, 1, -1);
    f->o.views[1] = keep;
    /* The same frame again as the third view, relabelled by one vertex. */
    keep = f->o.views[2];
    f->o.views[2] = f->o.views[0];
    cs_shift_labels(&f->o, 2);
    assert_status(solve(f, 3), RECTCAL_ERR_IDENTICAL_VIEWS);
    assert_zeroed_error(&f->r, RECTCAL_ERR_IDENTICAL_VIEWS, 2, -1);
    f->o.views[2] = keep;
}

static void short_or_reversed_sides_are_named(void **state)
{
    fixture_t *f = *state;
    static double rev[2 * 50];
    const double *keep = f->o.views[1].pts[1];
    int j;
    f->o.views[1].n[1] = 1;
    assert_status(solve(f, 3), RECTCAL_ERR_TOO_FEW_POINTS);
    assert_zeroed_error(&f->r, RECTCAL_ERR_TOO_FEW_POINTS, 1, 1);
    f->o.views[1].n[1] = 50;
    for (j = 0; j < 50; j++) {
        rev[2 * j] = keep[2 * (49 - j)];
        rev[2 * j + 1] = keep[2 * (49 - j) + 1];
    }
    f->o.views[1].pts[1] = rev;
    assert_status(solve(f, 3), RECTCAL_ERR_DEGENERATE_QUAD);
    assert_zeroed_error(&f->r, RECTCAL_ERR_DEGENERATE_QUAD, 1, 1);
    f->o.views[1].pts[1] = keep;
}

/* Views of two different cameras mixed: no calibration fits them. The
 * cases are fixed draws of calib_scenes.h (seed 9). */
static void inconsistent_views_have_no_valid_root(void **state)
{
    fixture_t *f = *state;
    scene_rng_t r;
    int t;
    (void)f;
    scene_rng_seed(&r, 9);
    for (t = 0; t < 2; t++) {
        scene_t a, b;
        cs_obs_t oa, ob;
        rectcal_result_t res;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        int nv = t ? 3 : 2;
        rectcal_status_t st;
        cs_random_scene(&a, &r, nv, 0);
        b = a;
        b.cam.fx = b.cam.fy = 3.0 * a.cam.fx;
        b.cam.u0 += 300.0;
        cs_random_view(&b, 1, &r, 20, 50);
        assert_int_equal(cs_sample(&oa, &a, (uint64_t)t), 0);
        assert_int_equal(cs_sample(&ob, &b, (uint64_t)t), 0);
        oa.views[1] = ob.views[1];
        p.n_radial = 0;
        p.pixel_ratio_known = nv == 2;
        st = rectcal_calib_solve(f->e.calib, &res, oa.views, nv, a.width, a.height, &p);
        /* Two views: no root with f^2 > 0 in both; three with an unknown
         * pixel ratio: the linear solve gives no valid Lam or C. */
        assert_status(st, t ? RECTCAL_ERR_NO_SOLUTION : RECTCAL_ERR_NO_ROOT);
        assert_zeroed_error(&res, st, -1, -1);
        cs_free(&oa);
        cs_free(&ob);
    }
}

static void bad_arguments_and_sizes(void **state)
{
    fixture_t *f = *state;
    char small[64];
    size_t n = rectcal_calib_size(4, 100);
    rectcal_calib_params_t p = f->p;
    assert_true(n > 0);
    assert_int_equal(rectcal_calib_size(0, 100), 0);
    assert_int_equal(rectcal_calib_size(RECTCAL_MAX_VIEWS + 1, 100), 0);
    assert_int_equal(rectcal_calib_size(4, 1), 0);
    assert_null(rectcal_calib_init(small, sizeof(small), 4, 100));
    assert_null(rectcal_calib_init(NULL, n, 4, 100));
    assert_status(rectcal_calib_solve(NULL, &f->r, f->o.views, 3, 640, 480, &f->p),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_calib_solve(f->e.calib, NULL, f->o.views, 3, 640, 480, &f->p),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_calib_solve(f->e.calib, &f->r, f->o.views, 3, 0, 480, &f->p),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_calib_solve(f->e.calib, &f->r, f->o.views, 5, 640, 480, &f->p),
                  RECTCAL_ERR_CAPACITY);
    f->p.n_radial = 3;
    assert_status(solve(f, 3), RECTCAL_ERR_ARGUMENT);
    f->p = p;
    f->p.pixel_ratio = -1.0;
    assert_status(solve(f, 3), RECTCAL_ERR_ARGUMENT);
    f->p = p;
    f->o.views[0].n[0] = 101; /* more than the engine was sized for */
    assert_status(solve(f, 3), RECTCAL_ERR_CAPACITY);
    assert_zeroed_error(&f->r, RECTCAL_ERR_CAPACITY, 0, 0);
    f->o.views[0].n[0] = 50;
    /* NULL params means the defaults. */
    assert_status(rectcal_calib_solve(f->e.calib, &f->r, f->o.views, 3, f->s.width, f->s.height,
                                      NULL),
                  RECTCAL_OK);
    assert_string_equal(rectcal_stop_name(RECTCAL_STOP_RULE), "stop_rule");
    assert_string_equal(rectcal_stop_name((rectcal_stop_t)99), "unknown");
}

/* The engine in memory of any alignment. */
static void engine_works_at_any_alignment(void **state)
{
    fixture_t *f = *state;
    size_t n = rectcal_calib_size(3, 50);
    char *mem = malloc(n + 8);
    int off;
    assert_non_null(mem);
    for (off = 1; off < 8; off += 3) {
        rectcal_calib_t *c = rectcal_calib_init(mem + off, n, 3, 50);
        assert_non_null(c);
        assert_status(rectcal_calib_solve(c, &f->r, f->o.views, 3, f->s.width, f->s.height, &f->p),
                      RECTCAL_OK);
        assert_rel(f->r.cam.fx, f->s.cam.fx, 1e-9, "fx");
    }
    free(mem);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(good_views_succeed_without_nan),
        cmocka_unit_test(one_view_is_too_few),
        cmocka_unit_test(fronto_parallel_view_names_view_and_pair),
        cmocka_unit_test(noisy_fronto_parallel_view_is_still_parallel),
        cmocka_unit_test(coincident_points_are_collinear),
        cmocka_unit_test(all_points_on_one_line_are_collinear),
        cmocka_unit_test(nan_and_inf_are_refused_with_their_place),
        cmocka_unit_test(identical_views_are_named),
        cmocka_unit_test(short_or_reversed_sides_are_named),
        cmocka_unit_test(inconsistent_views_have_no_valid_root),
        cmocka_unit_test(bad_arguments_and_sizes),
        cmocka_unit_test(engine_works_at_any_alignment),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
