/*
 * test_calib_start.c: how the solver starts on strongly distorted views
 * (rectcal_start_t, lib/alternate.c "Distortion first"), and what it keeps
 * from the paper's alternation with method refined.
 *
 * The paper's t = 0 solve takes the vertices of the uncorrected points
 * (k = 0). With a strong lens the bent sides move the vertices, the
 * linear solve finds no valid root or a wrong one, and the alternation
 * cannot recover. Measured here on random scenes (calib_scenes.h: f
 * 400-1500 px, tilts 20-50 degrees, aspect 0.3-3, images 640x480 to
 * 1920x1080, 50 points per side, Gaussian noise 0.1 px, fixed seeds) with
 * barrel distortion k1 r_c^2 in [0.2, 0.35] (r_c: the normalised radius of
 * the image corner; k1 r_c^2 = 0.3 is the correction of a lens with
 * OpenCV k1 near -0.25 at the corner), and in [0.05, 0.1] (moderate).
 * "Right" is f within 1% of the truth or within 4 of its own sigma
 * (the refinement reports one: a few scenes' views pin f down to 1.5%
 * only, whatever the start).
 *
 * Measured with the defaults (method refined; distortion-first start),
 * against the same with the paper's k = 0 start (everything else as now),
 * and against the solver before this start, the input-label preference
 * and the refinement's start from the round of least straightness cost
 * (main at 55cda12, the same scenes):
 *   3 views, strong:   95 right; k = 0: 78; before: 70. The 5 others are
 *     refused, none reported wrong: 3 parallel_sides (lines fitted to the
 *     raw points of bent sides that meet past 100 image diagonals: the
 *     input check runs before any correction), 2 no_valid_root.
 *   2 views, strong:   88 right; k = 0: 64; before: 58. Of the 12 others
 *     11 are refused (no_valid_root, parallel_sides, underdetermined, ...)
 *     and 1 is "ok" 4.2% off, with the warnings weak_parameter and
 *     refine_not_converged.
 *   3 views, moderate: 100 right; k = 0: 99; before: 96.
 * Required: at least 92, 85 and 96 (3 to 4 below the measured counts, for
 * the last bits of another compiler's arithmetic flipping a scene or two),
 * and the distortion-first start right in at least as many scenes as
 * the k = 0 start in each family. RB_DEBUG=1 in the environment lists the
 * scenes that are not right.
 *
 * Also: method paper keeps the paper's t = 0 (round 0 with k = 0) unless
 * asked; a noise-free distorted scene is still fitted exactly from the
 * distortion-first start (test_calib_random holds the undistorted ones to
 * 1e-9 with the defaults); and a near-square rectangle keeps the labels it
 * was given.
 */
#include "testutil.h"

#include "calib_scenes.h"

/* Scenes per family: 100, or 25 under valgrind (tests/valgrind.sh sets
 * RECTCAL_UNDER_VALGRIND; its job there is memory, not statistics: the
 * counts are printed, the required share held only on the full run). */
static int under_valgrind(void)
{
    return getenv("RECTCAL_UNDER_VALGRIND") != NULL;
}

static int n_scenes(void)
{
    return under_valgrind() ? 25 : 100;
}

/* The first round the progress callback saw. */
typedef struct {
    int seen;
    rectcal_round_t first;
} first_round_t;

static void keep_first(const rectcal_round_t *r, void *ctx)
{
    first_round_t *fr = ctx;
    if (!fr->seen) {
        fr->first = *r;
        fr->seen = 1;
    }
}

/* A random scene of calib_scenes.h with barrel distortion k1 r_c^2 in
 * [klo, khi] (about the principal point, to the farthest image corner)
 * and Gaussian noise of noise_px. */
static void distorted_scene(scene_t *s, scene_rng_t *rng, int n_views, double klo, double khi,
                            double noise_px)
{
    double du, dv, rc2;
    cs_random_scene(s, rng, n_views, 0);
    du = fmax(s->cam.u0, s->width - 1 - s->cam.u0);
    dv = fmax(s->cam.v0, s->height - 1 - s->cam.v0);
    rc2 = (du * du + dv * dv) / (s->cam.fx * s->cam.fx);
    s->dist.n = 2;
    s->dist.k[0] = cs_uniform(rng, klo, khi) / rc2;
    s->dist.k[1] = 0.0;
    s->noise = noise_px > 0.0 ? SCENE_NOISE_GAUSSIAN : SCENE_NOISE_NONE;
    s->noise_px = noise_px;
}

/* f right: within 1% of the truth, or within 4 of the refinement's sigma. */
static int f_right(const rectcal_result_t *r, const scene_t *s)
{
    double e = fabs(r->cam.fx - s->cam.fx);
    return e <= 0.01 * s->cam.fx || (r->has_sigma && e <= 4.0 * r->sigma.fx);
}

/* Scenes of one family solved with the defaults and start; returns how
 * many came out right (ok, or the preferred candidate of an ambiguous
 * result). */
static int count_right(int n_views, double klo, double khi, uint64_t seed, rectcal_start_t start)
{
    cs_engine_t e;
    scene_rng_t rng;
    int k, right = 0;
    static rectcal_result_t r;
    assert_non_null(cs_engine(&e, n_views, 50));
    scene_rng_seed(&rng, seed);
    for (k = 0; k < n_scenes(); k++) {
        scene_t s;
        cs_obs_t o;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        rectcal_status_t st;
        distorted_scene(&s, &rng, n_views, klo, khi, 0.1);
        assert_int_equal(cs_sample(&o, &s, seed + 1000 + (uint64_t)k), 0);
        p.start = start;
        st = rectcal_calib_solve(e.calib, &r, o.views, n_views, s.width, s.height, &p);
        if ((st == RECTCAL_OK || st == RECTCAL_AMBIGUOUS) && f_right(&r, &s))
            right++;
        else if (getenv("RB_DEBUG"))
            printf("  scene %d: %s f %.1f (truth %.1f) rel_sigma_f %.4f stop %s warnings %x\n", k,
                   rectcal_status_name(st), r.cam.fx, s.cam.fx, r.rel_sigma[0],
                   rectcal_stop_name(r.stop_reason), r.warnings);
        cs_free(&o);
    }
    cs_engine_free(&e);
    return right;
}

static void family(int n_views, double klo, double khi, uint64_t seed, int required)
{
    int straight = count_right(n_views, klo, khi, seed, RECTCAL_START_AUTO);
    int zero = count_right(n_views, klo, khi, seed, RECTCAL_START_ZERO);
    printf("%d views, k1 r_c^2 in [%.2f, %.2f], noise 0.1 px: f right in %d of %d scenes with the "
           "distortion-first start (required >= %d), %d with k = 0\n",
           n_views, klo, khi, straight, n_scenes(), required, zero);
    if (straight < required && !under_valgrind())
        fail_msg("distortion-first start: %d right, required %d", straight, required);
    if (straight < zero)
        fail_msg("distortion-first start: %d right, fewer than the k = 0 start's %d", straight,
                 zero);
}

static void strong_barrel_three_views_distortion_first_start(void **state)
{
    (void)state;
    family(3, 0.2, 0.35, 12345, 92);
}

static void strong_barrel_two_views_distortion_first_start(void **state)
{
    (void)state;
    family(2, 0.2, 0.35, 23456, 85);
}

static void moderate_barrel_three_views_distortion_first_start(void **state)
{
    (void)state;
    family(3, 0.05, 0.1, 34567, 96);
}

/* Method paper runs the paper's t = 0 solve (k = 0) unless asked for the
 * other start; the default method starts from the distortion-first k. */
static void paper_method_keeps_k_zero_at_round_zero(void **state)
{
    cs_engine_t e;
    scene_rng_t rng;
    scene_t s;
    cs_obs_t o;
    rectcal_result_t r;
    first_round_t fr;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    (void)state;
    scene_rng_seed(&rng, 777);
    distorted_scene(&s, &rng, 3, 0.2, 0.2, 0.0);
    assert_int_equal(cs_sample(&o, &s, 778), 0);
    assert_non_null(cs_engine(&e, 3, 50));
    p.on_round = keep_first;
    p.on_round_ctx = &fr;

    p.method = RECTCAL_METHOD_PAPER;
    memset(&fr, 0, sizeof(fr));
    rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p);
    assert_true(fr.seen);
    printf("method paper: round 0 k %.6f %.6f\n", fr.first.dist.k[0], fr.first.dist.k[1]);
    assert_int_equal(fr.first.round, 0);
    assert_true(fr.first.dist.k[0] == 0.0 && fr.first.dist.k[1] == 0.0);

    p.start = RECTCAL_START_STRAIGHT;
    memset(&fr, 0, sizeof(fr));
    rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p);
    printf("method paper, start straight: round 0 f %.3f (truth %.3f) k1 %.6f (truth %.6f) k2 %.6f\n",
           fr.first.cam.fx, s.cam.fx, fr.first.dist.k[0], s.dist.k[0], fr.first.dist.k[1]);
    /* Noise-free: the start's k1 is the straightness minimum about the
     * image centre (not the principal point) with k2 held at 0, carried to
     * the round-0 f: within 5% of the truth here. */
    assert_rel(fr.first.dist.k[0], s.dist.k[0], 0.05, "round-0 k1, start straight");
    assert_true(fr.first.dist.k[1] == 0.0);

    p.method = RECTCAL_METHOD_REFINED;
    p.start = RECTCAL_START_AUTO;
    memset(&fr, 0, sizeof(fr));
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p),
                  RECTCAL_OK);
    assert_rel(fr.first.dist.k[0], s.dist.k[0], 0.05, "round-0 k1, method refined");
    printf("method refined: f %.9f (truth %.9f), k1 %.9f (truth %.9f)\n", r.cam.fx, s.cam.fx,
           r.dist.k[0], s.dist.k[0]);
    /* Noise-free: the refinement lands on the truth (test_refine's 1e-6 px). */
    assert_rel(r.cam.fx, s.cam.fx, 1e-9, "fx, noise-free, refined");
    assert_near(r.dist.k[0], s.dist.k[0], 1e-8, "k1, noise-free, refined");

    p.start = (rectcal_start_t)7;
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p),
                  RECTCAL_ERR_ARGUMENT);
    cs_engine_free(&e);
    cs_free(&o);
}

/* A rectangle that is a square, three views with noise: every labelling
 * fits about as well (C = 0 is its own negative), so the labels given are
 * kept: no view relabelled by the paper's method. Before (the labelling
 * of least consistency cost) 48 of these 150 views were relabelled, and
 * the refinement of a square seen with disagreeing labels can drift:
 * zhang-msr-1998's three views, relabelled so at the distortion-first
 * start, refined 2.3% off in f, against 0.16% with the given labels. The
 * refinement's own labelling check relabels a view only on a likelihood
 * ratio above e^10 (13 of 150 here, where the paper's aspect came out 2%
 * and more from 1; before, by the least cost: 65). */
static void near_square_keeps_the_given_labels(void **state)
{
    cs_engine_t e;
    scene_rng_t rng;
    int k, relabelled = 0, solved = 0, refined = 0, right = 0, relabelled_refined = 0;
    static rectcal_result_t r;
    (void)state;
    assert_non_null(cs_engine(&e, 3, 50));
    scene_rng_seed(&rng, 4242);
    for (k = 0; k < 50; k++) {
        scene_t s;
        cs_obs_t o;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        int v;
        distorted_scene(&s, &rng, 3, 0.05, 0.1, 0.2);
        s.ab = s.bc = 1.0;
        for (v = 0; v < 3; v++)
            cs_random_view(&s, v, &rng, 20.0, 50.0);
        assert_int_equal(cs_sample(&o, &s, 5000 + (uint64_t)k), 0);
        p.method = RECTCAL_METHOD_PAPER;
        if (rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p) == RECTCAL_OK) {
            solved++;
            for (v = 0; v < 3; v++)
                relabelled += r.views[v].relabelled;
        }
        p.method = RECTCAL_METHOD_REFINED;
        if (rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p) == RECTCAL_OK) {
            refined++;
            right += f_right(&r, &s);
            for (v = 0; v < 3; v++)
                relabelled_refined += r.views[v].relabelled;
        }
        cs_free(&o);
    }
    printf("squares, 3 views, 0.2 px noise: %d of 50 solved by the paper's method, %d views "
           "relabelled\n",
           solved, relabelled);
    printf("  refined: %d solved, f right in %d, %d views relabelled\n", refined, right,
           relabelled_refined);
    assert_true(solved >= 45);
    assert_int_equal(relabelled, 0);
    assert_int_equal(right, refined);
    cs_engine_free(&e);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(paper_method_keeps_k_zero_at_round_zero),
        cmocka_unit_test(near_square_keeps_the_given_labels),
        cmocka_unit_test(strong_barrel_three_views_distortion_first_start),
        cmocka_unit_test(strong_barrel_two_views_distortion_first_start),
        cmocka_unit_test(moderate_barrel_three_views_distortion_first_start),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
