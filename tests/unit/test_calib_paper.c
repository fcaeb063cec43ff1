/*
 * test_calib_paper.c: the paper's simulation §5.1.1 (METHOD.md §9):
 * 2 views, 501 points per side, k = (0.25, 0.04), 15 rounds of the
 * alternation. Tolerances from the brief (the paper's eq. 68 or better):
 * |du0|, |dv0| <= 2e-3 px, |df| <= 3e-4 px, |dk1| <= 1e-5, |dk2| <= 3e-5,
 * |dmu| <= 1e-6. METHOD.md's reference lands at u0 = 450.00113,
 * v0 = 319.99870, f = 600.00012, k1 = 0.2499990, k2 = 0.0400056, with the
 * error halving per round; 14 rounds miss the principal point by 2e-3.
 */
#include "testutil.h"

#include "calib_scenes.h"

#define MAX_ROUNDS_SEEN 64

typedef struct {
    int n;
    rectcal_round_t r[RECTCAL_MAX_CANDIDATES][MAX_ROUNDS_SEEN];
    int count[RECTCAL_MAX_CANDIDATES];
} rounds_t;

static void on_round(const rectcal_round_t *r, void *ctx)
{
    rounds_t *rs = ctx;
    if (r->candidate >= 0 && r->candidate < RECTCAL_MAX_CANDIDATES &&
        rs->count[r->candidate] < MAX_ROUNDS_SEEN)
        rs->r[r->candidate][rs->count[r->candidate]++] = *r;
}

static double pp_f_error(const rectcal_camera_t *c)
{
    return fabs(c->u0 - 450.0) + fabs(c->v0 - 320.0) + fabs(c->fx - 600.0);
}

static void check_paper_tolerances(const rectcal_camera_t *cam, const rectcal_distortion_t *d,
                                   double aspect)
{
    printf("u0 %.6f v0 %.6f f %.6f fy %.6f k1 %.9f k2 %.9f mu %.9f\n", cam->u0, cam->v0,
           cam->fx, cam->fy, d->k[0], d->k[1], aspect);
    assert_near(cam->u0, 450.0, 2e-3, "u0");
    assert_near(cam->v0, 320.0, 2e-3, "v0");
    assert_near(cam->fx, 600.0, 3e-4, "fx");
    assert_near(cam->fy, 600.0, 3e-4, "fy");
    assert_int_equal(d->n, 2);
    assert_near(d->k[0], 0.25, 1e-5, "k1");
    assert_near(d->k[1], 0.04, 3e-5, "k2");
    assert_near(aspect, 0.75, 1e-6, "mu");
}

static rectcal_status_t solve_paper(rectcal_result_t *r, rounds_t *rs, rectcal_inverse_t inv,
                                    double aspect, int iterations)
{
    static cs_obs_t o;
    scene_t s;
    cs_engine_t e;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_status_t st;
    scene_paper(&s);
    s.inverse = inv;
    assert_int_equal(cs_sample(&o, &s, 1), 0);
    assert_non_null(cs_engine(&e, 2, 501));
    p.method = RECTCAL_METHOD_PAPER; /* these tests are about the paper's method */
    p.iterations = iterations;
    p.aspect = aspect;
    p.on_round = rs ? on_round : NULL;
    p.on_round_ctx = rs;
    if (rs)
        memset(rs, 0, sizeof(*rs));
    st = rectcal_calib_solve(e.calib, r, o.views, 2, s.width, s.height, &p);
    cs_engine_free(&e);
    cs_free(&o);
    return st;
}

/* Without the aspect ratio two views are a two-labelling problem (METHOD.md
 * §5): the result is "ambiguous". The second candidate (the other
 * labelling, f = 133 px) cannot straighten the sides (rms 0.68 px against
 * 6e-6 px), so the preferred first candidate, which fills the result, is the
 * paper's answer. */
static void paper_scene_15_rounds_meets_the_paper_tolerances(void **state)
{
    static rounds_t rs;
    rectcal_result_t r;
    int i, best = -1, t;
    (void)state;
    assert_status(solve_paper(&r, &rs, RECTCAL_INVERSE_NEWTON, 0.0, 15), RECTCAL_AMBIGUOUS);
    assert_int_equal(r.iterations, 15);
    assert_int_equal(r.stop_reason, RECTCAL_STOP_ITERATIONS);
    assert_int_equal(r.method, RECTCAL_METHOD_PAPER);
    check_paper_tolerances(&r.cam, &r.dist, r.aspect);
    assert_true(r.n_candidates == 2);
    assert_near(r.candidates[0].cam.fx, r.cam.fx, 0.0, "candidate 0 is the result");
    printf("candidate 1: f %.3f u0 %.3f v0 %.3f rms %.3g px (candidate 0 rms %.3g px)\n",
           r.candidates[1].cam.fx, r.candidates[1].cam.u0, r.candidates[1].cam.v0,
           r.candidates[1].rms_px, r.candidates[0].rms_px);
    assert_true(r.candidates[1].rms_px > 1000.0 * r.candidates[0].rms_px);

    /* Geometric convergence, from the rounds of the candidate that won. */
    for (i = 0; i < RECTCAL_MAX_CANDIDATES; i++)
        if (rs.count[i] == 16 && pp_f_error(&rs.r[i][15].cam) < 1e-2)
            best = i;
    assert_true(best >= 0);
    for (t = 0; t <= 15; t++)
        printf("round %2d: |du0|+|dv0|+|df| = %.3e px  k1 %.9f k2 %.9f  change %.3g  cost %.3g px^2\n",
               t, pp_f_error(&rs.r[best][t].cam), rs.r[best][t].dist.k[0],
               rs.r[best][t].dist.k[1], rs.r[best][t].change, rs.r[best][t].cost);
    for (t = 5; t < 15; t++) {
        double ratio = pp_f_error(&rs.r[best][t + 1].cam) / pp_f_error(&rs.r[best][t].cam);
        if (!(ratio > 0.35 && ratio < 0.7))
            fail_msg("round %d -> %d: error ratio %.3f outside [0.35, 0.7] (it halves)", t,
                     t + 1, ratio);
    }
    assert_true(pp_f_error(&rs.r[best][15].cam) < 1e-3 * pp_f_error(&rs.r[best][1].cam));
}

/* The known aspect ratio (6:8) removes the ambiguity: OK, same numbers. */
static void paper_scene_with_known_aspect_is_unique(void **state)
{
    rectcal_result_t r;
    (void)state;
    assert_status(solve_paper(&r, NULL, RECTCAL_INVERSE_NEWTON, 0.75, 15), RECTCAL_OK);
    check_paper_tolerances(&r.cam, &r.dist, r.aspect);
    assert_int_equal(r.n_candidates, 0);
    assert_int_equal(r.views[0].relabelled, 0);
    assert_int_equal(r.views[1].relabelled, 0);
}

/* The paper distorts with 15 fixed-point steps (eqs. 7-9); on its scene
 * they agree with Newton to 3.6e-10 px, so both reproduce §9 alike. */
static void paper_fixed_point_inverse_gives_the_same_answer(void **state)
{
    rectcal_result_t a, b;
    (void)state;
    assert_status(solve_paper(&a, NULL, RECTCAL_INVERSE_NEWTON, 0.75, 15), RECTCAL_OK);
    assert_status(solve_paper(&b, NULL, RECTCAL_INVERSE_PAPER15, 0.75, 15), RECTCAL_OK);
    check_paper_tolerances(&b.cam, &b.dist, b.aspect);
    assert_near(b.cam.u0, a.cam.u0, 1e-6, "u0 paper15 vs newton");
    assert_near(b.cam.fx, a.cam.fx, 1e-6, "f paper15 vs newton");
    assert_near(b.dist.k[0], a.dist.k[0], 1e-8, "k1 paper15 vs newton");
}

/* More rounds converge to the truth (the alternation's fixed point is
 * exact on noise-free data): 40 rounds reach 1e-7 px. */
static void more_rounds_converge_to_the_truth(void **state)
{
    rectcal_result_t r;
    (void)state;
    assert_status(solve_paper(&r, NULL, RECTCAL_INVERSE_NEWTON, 0.75, 40), RECTCAL_OK);
    assert_near(r.cam.u0, 450.0, 1e-6, "u0 after 40");
    assert_near(r.cam.v0, 320.0, 1e-6, "v0 after 40");
    assert_near(r.cam.fx, 600.0, 1e-7, "f after 40");
    assert_near(r.dist.k[0], 0.25, 1e-8, "k1 after 40");
    assert_near(r.dist.k[1], 0.04, 1e-7, "k2 after 40");
}

/* The paper's stop rule (eq. 55, xi = 1e-3) stops early, a few rounds in;
 * stop_reason says so. */
static void paper_stop_rule_stops_and_says_why(void **state)
{
    rectcal_result_t r;
    (void)state;
    assert_status(solve_paper(&r, NULL, RECTCAL_INVERSE_NEWTON, 0.75, -1), RECTCAL_OK);
    printf("stop rule: %d rounds, u0 %.4f v0 %.4f f %.4f\n", r.iterations, r.cam.u0, r.cam.v0,
           r.cam.fx);
    assert_int_equal(r.stop_reason, RECTCAL_STOP_RULE);
    assert_true(r.iterations >= 3 && r.iterations < 15);
    assert_near(r.cam.fx, 600.0, 0.1, "f at the stop rule");
}

/* The pose of each view against the scene (METHOD.md §8): the rectangle
 * frame has its origin at A, x along A->B (world -y), y along A->D (world
 * +x), units of |AB| = 6. */
static void poses_match_the_scene(void **state)
{
    rectcal_result_t r;
    scene_t s;
    int v, i, j;
    (void)state;
    assert_status(solve_paper(&r, NULL, RECTCAL_INVERSE_NEWTON, 0.75, 15), RECTCAL_OK);
    scene_paper(&s);
    for (v = 0; v < 2; v++) {
        double Rw[9], A[3], Rt[9], Tt[3];
        const double xr[3] = {0, -1, 0}, yr[3] = {1, 0, 0}, zr[3] = {0, 0, 1};
        assert_true(r.views[v].has_pose);
        scene_rotation(Rw, &s, v);
        scene_vertex(A, &s, 0);
        for (i = 0; i < 3; i++) {
            for (j = 0; j < 3; j++) {
                const double *col = j == 0 ? xr : (j == 1 ? yr : zr);
                Rt[3 * i + j] = Rw[3 * i] * col[0] + Rw[3 * i + 1] * col[1] + Rw[3 * i + 2] * col[2];
            }
            Tt[i] = (Rw[3 * i] * A[0] + Rw[3 * i + 1] * A[1] + Rw[3 * i + 2] * A[2] + s.T[v][i]) / 6.0;
        }
        for (i = 0; i < 9; i++)
            assert_near(r.views[v].pose.R_cam_rect[i], Rt[i], 1e-5, "R_cam_rect");
        for (i = 0; i < 3; i++)
            assert_near(r.views[v].pose.T_cam_rect[i], Tt[i], 1e-5 * Tt[2], "T_cam_rect");
        assert_near(r.views[v].tilt_deg, acos(fabs(Rt[8])) * 180.0 / CS_PI, 1e-4, "tilt");
        assert_true(r.views[v].rms_px < 1e-4);
        /* Vertices in the distorted image: the scene's distorted vertex A. */
        {
            double ud, vd, u, w, p[3];
            scene_vertex(p, &s, 0);
            scene_project(&ud, &vd, &u, &w, &s, v, p);
            assert_near(r.views[v].vertices[0][0], ud, 1e-3, "vertex A u");
            assert_near(r.views[v].vertices[0][1], vd, 1e-3, "vertex A v");
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(paper_scene_15_rounds_meets_the_paper_tolerances),
        cmocka_unit_test(paper_scene_with_known_aspect_is_unique),
        cmocka_unit_test(paper_fixed_point_inverse_gives_the_same_answer),
        cmocka_unit_test(more_rounds_converge_to_the_truth),
        cmocka_unit_test(paper_stop_rule_stops_and_says_why),
        cmocka_unit_test(poses_match_the_scene),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
