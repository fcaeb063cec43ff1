/*
 * test_session.c: the daemon's view gating, with detections made up from
 * synthetic scenes (tools/common/scene.h, no images): tilt is measured
 * from the quad alone; a view is judged once, when it has held still;
 * blurred, barely tilted, side-on and repeated views are refused with the
 * reason and what to do; frames of another size are refused; and with
 * enough good views the session calibrates, or gives up at max_views.
 *
 * The camera: 640x480, f = 600 px, principal point at the frame centre
 * (so the tilt test's own assumption holds and its numbers are exact),
 * no distortion. The rectangle is 8 x 6 units at 20 units: about 240 px.
 */
#include "testutil.h"

#include <string.h>

#include "config.h"
#include "refine_scenes.h"
#include "scene.h"
#include "session.h"

#define W 640
#define H 480
#define F 600.0
#define PPS 40 /* points per side */
#define PI 3.14159265358979323846

static void make_scene(scene_t *s)
{
    memset(s, 0, sizeof(*s));
    s->cam.fx = s->cam.fy = F;
    s->cam.u0 = (W - 1) / 2.0;
    s->cam.v0 = (H - 1) / 2.0;
    s->width = W;
    s->height = H;
    s->dist.n = 0;
    s->ab = 6;
    s->bc = 8;
    s->points_per_side = PPS;
    s->noise = SCENE_NOISE_NONE;
    s->inverse = RECTCAL_INVERSE_NEWTON;
}

/* View i: the rectangle turned by spin degrees in its plane, then tilted
 * by tilt_y degrees about the camera's y axis and tilt degrees about its x
 * axis (R_cam_world = Rx(-tilt) Ry(-tilt_y) Rz(-spin)), at (tx, ty, 20). */
static void set_view_xy(scene_t *s, int i, double spin, double tilt, double tilt_y, double tx,
                        double ty)
{
    s->angles_deg[i][0] = spin;
    s->angles_deg[i][1] = tilt_y;
    s->angles_deg[i][2] = tilt;
    s->T[i][0] = tx;
    s->T[i][1] = ty;
    s->T[i][2] = 20;
    if (s->n_views < i + 1)
        s->n_views = i + 1;
}

static void set_view(scene_t *s, int i, double spin, double tilt, double tx, double ty)
{
    set_view_xy(s, i, spin, tilt, 0, tx, ty);
}

/* A detection of view i as the detector would report it. */
static void detect_view(rectcal_detection_t *det, double *pts, const scene_t *s, int i,
                        double blur_px, uint64_t seed)
{
    scene_rng_t rng;
    int k;
    memset(det, 0, sizeof(*det));
    scene_rng_seed(&rng, seed);
    assert_int_equal(scene_sample_view(&det->view, pts, s, i, &rng), RECTCAL_OK);
    for (k = 0; k < 4; k++) {
        double p[3], u, v;
        scene_vertex(p, s, k);
        assert_int_equal(scene_project(&det->quad[k][0], &det->quad[k][1], &u, &v, s, i, p),
                         RECTCAL_OK);
    }
    det->status = RECTCAL_OK;
    det->score.blur_px = blur_px;
    det->score.total = 0.9;
    det->n_candidates = 1;
}

static ses_t *make_session(ses_params_t *p)
{
    char err[256] = "";
    ses_t *s = ses_create(p, W, H, err, sizeof(err));
    if (!s)
        fail_msg("ses_create: %s", err);
    return s;
}

/* The parameters of the default configuration with key set to value as
 * a config file's line would (none when key is NULL), for this camera. */
static void params_with(ses_params_t *p, const char *key, const char *value)
{
    cfg_t c;
    char err[512] = "";
    cfg_defaults(&c);
    if (key && cfg_set(&c, key, value, "test.conf", 1, err, sizeof(err)) != 0)
        fail_msg("%s = %s refused: %s", key, value, err);
    ses_params_from_cfg(p, &c);
    p->focal_guess_px = F;
    p->detect.points_per_side = PPS;
    p->calib.n_radial = 0;
}

static void default_params(ses_params_t *p) { params_with(p, NULL, NULL); }

/* Offers det n times; returns the last verdict's code and copies it. */
static ses_verdict_code_t offer_n(ses_t *s, const rectcal_detection_t *det, int n,
                                  ses_verdict_t *last)
{
    int i;
    for (i = 0; i < n; i++)
        ses_offer(s, last, det, W, H, "test");
    return last->code;
}

static void expect_code(const ses_verdict_t *v, ses_verdict_code_t want)
{
    if (v->code != want)
        fail_msg("verdict %s (\"%s\"), expected %s", ses_verdict_name(v->code), v->message,
                 ses_verdict_name(want));
    if (v->logged)
        print_message("log: %s\n", v->message);
}

static void tilt_is_measured_from_the_quad(void **state)
{
    static const double tilts[] = {10, 20, 35, 50};
    scene_t s;
    rectcal_detection_t det;
    double pts[4 * PPS * 2];
    ses_geometry_t g;
    size_t i;
    (void)state;
    make_scene(&s);
    for (i = 0; i < sizeof(tilts) / sizeof(tilts[0]); i++) {
        /* Spun 45 degrees, the tilt axis is a diagonal: both side pairs
         * leave the image plane by asin(sin(tilt) sin(45 deg)). */
        double side = asin(sin(tilts[i] * PI / 180) * sqrt(0.5)) * 180 / PI;
        set_view(&s, 0, 45, tilts[i], 1, -0.5);
        detect_view(&det, pts, &s, 0, 1, 1);
        assert_int_equal(ses_quad_geometry(&g, &det.quad[0][0], W, H, F), 0);
        /* exact camera, exact quad: only rounding remains */
        assert_near(g.tilt_deg, tilts[i], 1e-9, "tilt, true focal length");
        assert_near(g.side_tilt_deg[0], side, 1e-9, "AB/CD out of the image plane");
        assert_near(g.side_tilt_deg[1], side, 1e-9, "BC/DA out of the image plane");
        /* With the default guess 0.8 x 640 = 512 px (15% short) the
         * measure is a few degrees off: good enough for a gate. */
        assert_int_equal(ses_quad_geometry(&g, &det.quad[0][0], W, H, 0.8 * W), 0);
        assert_near(g.tilt_deg, tilts[i], 0.2 * tilts[i], "tilt, guessed focal length");
        print_message("tilt %.0f deg: measured %.2f with f guessed 512 px\n", tilts[i],
                      g.tilt_deg);
    }
}

static void a_degenerate_quad_has_no_geometry(void **state)
{
    double line[8] = {0, 0, 100, 0, 200, 0, 300, 0}, same[8] = {5, 5, 5, 5, 5, 5, 5, 5};
    double folded[8] = {100, 100, 200, 100, 100, 100, 100, 200};
    ses_geometry_t g;
    (void)state;
    assert_int_equal(ses_quad_geometry(&g, line, W, H, F), -1);
    assert_int_equal(ses_quad_geometry(&g, same, W, H, F), -1);
    /* A = C: each pair of sides meets, but both in that corner, so the two
     * vanishing points coincide and give no normal */
    assert_int_equal(ses_quad_geometry(&g, folded, W, H, F), -1);
    assert_int_equal(ses_quad_geometry(&g, line, W, H, 0), -1);
}

static void a_view_is_judged_once_when_it_holds_still(void **state)
{
    scene_t s;
    rectcal_detection_t det;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    (void)state;
    make_scene(&s);
    set_view(&s, 0, 40, 30, 0, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    default_params(&p);
    ses = make_session(&p);
    offer_n(ses, &det, p.stable_frames - 1, &v);
    expect_code(&v, SES_MOVING);
    assert_false(v.logged);
    offer_n(ses, &det, 1, &v);
    expect_code(&v, SES_ACCEPTED);
    assert_true(v.logged);
    assert_int_equal(v.view, 0);
    assert_non_null(strstr(v.message, "view 1 of 3 accepted: tilt 30 deg"));
    assert_near(v.tilt_deg, 30, 1e-6, "tilt in the verdict");
    offer_n(ses, &det, 5, &v);
    expect_code(&v, SES_HELD);
    assert_false(v.logged);
    assert_int_equal(ses_n_views(ses), 1);
    assert_int_equal(ses_state(ses), SES_COLLECTING);
    ses_destroy(ses);
}

static void the_same_quad_labelled_from_another_corner_is_still(void **state)
{
    scene_t s;
    rectcal_detection_t det, turned;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    int k;
    (void)state;
    make_scene(&s);
    set_view(&s, 0, 40, 30, 0, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    turned = det;
    for (k = 0; k < 4; k++) { /* B, C, D, A: what a detector may start from */
        turned.quad[k][0] = det.quad[(k + 1) % 4][0];
        turned.quad[k][1] = det.quad[(k + 1) % 4][1];
    }
    default_params(&p);
    ses = make_session(&p);
    ses_offer(ses, &v, &det, W, H, "a");
    ses_offer(ses, &v, &turned, W, H, "b");
    ses_offer(ses, &v, &det, W, H, "c");
    expect_code(&v, SES_ACCEPTED);
    ses_destroy(ses);
}

/* A caller of ses_offer other than the detector (its contract: at least 2
 * points a side) may hand over a side of 1 point: the view is refused,
 * named, and not kept; the same quad with its points whole is accepted. */
static void a_side_with_one_point_is_refused(void **state)
{
    scene_t s;
    rectcal_detection_t det, thin;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    (void)state;
    make_scene(&s);
    set_view(&s, 0, 40, 30, 0, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    thin = det;
    thin.view.n[2] = 1;
    default_params(&p);
    ses = make_session(&p);
    offer_n(ses, &thin, p.stable_frames, &v); /* judged now: it held still */
    expect_code(&v, SES_DEGENERATE);
    assert_true(v.logged);
    assert_non_null(strstr(v.message, "a side has fewer than 2 edge points"));
    assert_int_equal(v.view, -1);
    assert_int_equal(ses_n_views(ses), 0);
    ses_destroy(ses);
    ses = make_session(&p);
    offer_n(ses, &det, p.stable_frames, &v);
    expect_code(&v, SES_ACCEPTED);
    assert_int_equal(ses_n_views(ses), 1);
    ses_destroy(ses);
}

static void a_moving_rectangle_is_never_judged(void **state)
{
    scene_t s;
    rectcal_detection_t det;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    int i;
    (void)state;
    make_scene(&s);
    default_params(&p);
    ses = make_session(&p);
    for (i = 0; i < 30; i++) {
        /* 0.5 units a frame at 20 units: about 15 px, far above stable_px */
        set_view(&s, 0, 40, 30, -4 + 0.25 * i, 0);
        detect_view(&det, pts, &s, 0, 1.0, 1);
        ses_offer(ses, &v, &det, W, H, "moving");
        expect_code(&v, SES_MOVING);
    }
    ses_destroy(ses);
}

static void losing_the_rectangle_restarts_the_stillness_count(void **state)
{
    scene_t s;
    rectcal_detection_t det, none;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    (void)state;
    make_scene(&s);
    set_view(&s, 0, 40, 30, 0, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    memset(&none, 0, sizeof(none));
    none.status = RECTCAL_ERR_CUT_BY_BORDER;
    default_params(&p);
    ses = make_session(&p);
    offer_n(ses, &det, p.stable_frames - 1, &v);
    ses_offer(ses, &v, &none, W, H, "lost");
    expect_code(&v, SES_NOT_FOUND);
    assert_false(v.logged);
    assert_non_null(strstr(v.message, "cut_by_border"));
    offer_n(ses, &det, p.stable_frames - 1, &v);
    expect_code(&v, SES_MOVING);
    offer_n(ses, &det, 1, &v);
    expect_code(&v, SES_ACCEPTED);
    ses_destroy(ses);
}

static void a_blurred_view_is_refused_once_and_taken_when_focus_settles(void **state)
{
    scene_t s;
    rectcal_detection_t det;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    (void)state;
    make_scene(&s);
    set_view(&s, 0, 40, 30, 0, 0);
    default_params(&p);
    ses = make_session(&p);
    detect_view(&det, pts, &s, 0, 3.4, 1);
    offer_n(ses, &det, p.stable_frames, &v);
    expect_code(&v, SES_BLURRED);
    assert_true(v.logged);
    assert_non_null(strstr(v.message, "edge blur 3.4 px > 2.5"));
    offer_n(ses, &det, 3, &v);
    expect_code(&v, SES_BLURRED);
    assert_false(v.logged); /* said once */
    det.score.blur_px = 1.1; /* the autofocus got there */
    offer_n(ses, &det, 1, &v);
    expect_code(&v, SES_ACCEPTED);
    ses_destroy(ses);
}

static void a_barely_tilted_view_is_refused_with_advice(void **state)
{
    scene_t s;
    rectcal_detection_t det;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    (void)state;
    make_scene(&s);
    set_view(&s, 0, 40, 9, 0, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    default_params(&p);
    ses = make_session(&p);
    offer_n(ses, &det, p.stable_frames, &v);
    expect_code(&v, SES_LOW_TILT);
    assert_non_null(strstr(v.message, "tilt 9 deg < 15: tilt the rectangle more"));
    ses_destroy(ses);
}

static void a_view_tilted_about_a_side_is_refused(void **state)
{
    scene_t s;
    rectcal_detection_t det;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    (void)state;
    make_scene(&s);
    /* no spin: the tilt axis is the camera's x, along AD and BC, which stay
     * parallel to the image plane and so parallel in the image */
    set_view(&s, 0, 0, 35, 0, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    default_params(&p);
    ses = make_session(&p);
    offer_n(ses, &det, p.stable_frames, &v);
    expect_code(&v, SES_SIDES_PARALLEL);
    assert_non_null(strstr(v.message, "sides BC and DA are nearly parallel"));
    assert_non_null(strstr(v.message, "tilts about a diagonal"));
    ses_destroy(ses);
}

static void a_repeated_orientation_is_refused_even_elsewhere_in_the_frame(void **state)
{
    scene_t s;
    rectcal_detection_t det, none;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    (void)state;
    make_scene(&s);
    default_params(&p);
    ses = make_session(&p);
    memset(&none, 0, sizeof(none));
    none.status = RECTCAL_ERR_NOT_FOUND;
    set_view(&s, 0, 40, 30, 0, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    offer_n(ses, &det, p.stable_frames, &v);
    expect_code(&v, SES_ACCEPTED);
    ses_offer(ses, &v, &none, W, H, "away");
    /* same orientation, moved 3 units right: about 90 px */
    set_view(&s, 0, 40, 30, 3, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    offer_n(ses, &det, p.stable_frames, &v);
    expect_code(&v, SES_NOT_NOVEL);
    assert_non_null(strstr(v.message, "from accepted view 1"));
    /* turned 20 degrees further: new */
    ses_offer(ses, &v, &none, W, H, "away");
    set_view(&s, 0, 40, 50, 3, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    offer_n(ses, &det, p.stable_frames, &v);
    expect_code(&v, SES_ACCEPTED);
    assert_non_null(strstr(v.message, "view 2 of 3 accepted"));
    ses_destroy(ses);
}

static void frames_of_another_size_are_refused_once_per_run(void **state)
{
    scene_t s;
    rectcal_detection_t det;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    (void)state;
    make_scene(&s);
    set_view(&s, 0, 40, 30, 0, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    default_params(&p);
    ses = make_session(&p);
    ses_offer(ses, &v, &det, 1280, 720, "big");
    expect_code(&v, SES_WRONG_SIZE);
    assert_true(v.logged);
    assert_non_null(strstr(v.message, "1280x720, but this calibration is for 640x480"));
    /* a camera: its size can be set again */
    assert_non_null(strstr(v.message, "(restart rectcald, or set width and height, to calibrate "
                                      "another size)"));
    ses_offer(ses, &v, &det, 1280, 720, "big");
    expect_code(&v, SES_WRONG_SIZE);
    assert_false(v.logged);
    offer_n(ses, &det, p.stable_frames, &v);
    expect_code(&v, SES_ACCEPTED);
    ses_destroy(ses);
}

/* From a recording (source = replay) the refusal names the file and the
 * recording and says to take the other size's frames out or record again:
 * restarting would play the same files, and width and height do not
 * resize a recording, so the camera's advice would send the user wrong. */
static void a_recordings_frame_of_another_size_gets_advice_on_the_recording(void **state)
{
    scene_t s;
    rectcal_detection_t det;
    double pts[4 * PPS * 2];
    cfg_t c;
    char err[512] = "";
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    (void)state;
    make_scene(&s);
    set_view(&s, 0, 40, 30, 0, 0);
    detect_view(&det, pts, &s, 0, 1.0, 1);
    cfg_defaults(&c);
    if (cfg_set(&c, "source", "replay", "test.conf", 1, err, sizeof(err)) != 0 ||
        cfg_set(&c, "replay", "/srv/frames", "test.conf", 2, err, sizeof(err)) != 0)
        fail_msg("refused: %s", err);
    ses_params_from_cfg(&p, &c);
    assert_string_equal(p.recording, "/srv/frames");
    p.focal_guess_px = F;
    p.detect.points_per_side = PPS;
    p.calib.n_radial = 0;
    ses = make_session(&p);
    ses_offer(ses, &v, &det, 320, 240, "0015a.pgm");
    expect_code(&v, SES_WRONG_SIZE);
    assert_true(v.logged);
    assert_string_equal(v.message,
                        "0015a.pgm refused: 320x240, but this calibration is for 640x480 frames, "
                        "the size of the recording's first frame; the recording /srv/frames mixes "
                        "frame sizes: take the 320x240 frames out of it (or replay them on their "
                        "own to calibrate that size), or record again at one size");
    assert_null(strstr(v.message, "restart"));
    assert_null(strstr(v.message, "set width"));
    ses_destroy(ses);
    /* a camera's configuration with a replay directory that is not played
     * (replay = DIR without source = replay) is still a camera's */
    cfg_defaults(&c);
    if (cfg_set(&c, "replay", "/srv/frames", "test.conf", 1, err, sizeof(err)) != 0)
        fail_msg("refused: %s", err);
    ses_params_from_cfg(&p, &c);
    assert_string_equal(p.recording, "");
}

/* Three views tilted about different axes, each a diagonal-ish one. (The
 * tilt axis matters, not the spin: views whose rectangles share a normal
 * share a vanishing line and give the solver parallel constraint lines.) */
static void three_good_views(scene_t *s)
{
    make_scene(s);
    set_view_xy(s, 0, 40, 30, 0, -1, 0.5);
    set_view_xy(s, 1, -50, 0, 35, 1, -0.5);
    set_view_xy(s, 2, 120, 25, -25, 0, 1);
}

static void enough_good_views_give_a_calibration(void **state)
{
    scene_t s;
    rectcal_detection_t det, none;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    int i;
    (void)state;
    three_good_views(&s);
    memset(&none, 0, sizeof(none));
    none.status = RECTCAL_ERR_NOT_FOUND;
    default_params(&p);
    ses = make_session(&p);
    for (i = 0; i < 3; i++) {
        detect_view(&det, pts, &s, i, 1.0, 1);
        offer_n(ses, &det, p.stable_frames, &v);
        expect_code(&v, SES_ACCEPTED);
        ses_offer(ses, &v, &none, W, H, "between");
    }
    assert_int_equal(ses_state(ses), SES_DONE);
    assert_status(ses_result(ses)->status, RECTCAL_OK);
    /* noise-free points of an exact pinhole: the solver's own accuracy
     * (1e-6 px and better in its tests) is far inside 1e-3 px */
    assert_near(ses_result(ses)->cam.fx, F, 1e-3, "fx");
    assert_near(ses_result(ses)->cam.u0, s.cam.u0, 1e-3, "u0");
    assert_string_equal(ses_view_name(ses, 2), "test");
    ses_offer(ses, &v, &det, W, H, "after");
    expect_code(&v, SES_IDLE);
    ses_restart(ses);
    assert_int_equal(ses_state(ses), SES_COLLECTING);
    assert_int_equal(ses_n_views(ses), 0);
    ses_destroy(ses);
}

/* Three views, 0.1 px noise, nine points per side (a chessboard's corner
 * rows), the second view's side DA misread on half its length (each point
 * 2-3 px off the side, a random sign); the session's verdict on the third
 * view and its result, with the config's drop_view_ratio as given (NULL:
 * its default). */
static void session_with_a_misread_view(ses_verdict_t *v, rectcal_result_t *r,
                                        const char *drop_ratio)
{
    scene_t s;
    rectcal_detection_t det, none;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_t *ses;
    scene_rng_t rng;
    int i, j;
    three_good_views(&s);
    s.points_per_side = 9;
    s.noise = SCENE_NOISE_GAUSSIAN;
    s.noise_px = 0.1;
    memset(&none, 0, sizeof(none));
    none.status = RECTCAL_ERR_NOT_FOUND;
    params_with(&p, drop_ratio ? "drop_view_ratio" : NULL, drop_ratio);
    p.detect.points_per_side = 9;
    ses = make_session(&p);
    scene_rng_seed(&rng, 1);
    for (i = 0; i < 3; i++) {
        char name[16];
        detect_view(&det, pts, &s, i, 1.0, 20 + (uint64_t)i);
        if (i == 1) {
            double *q = (double *)det.view.pts[3];
            int n = det.view.n[3];
            double du = q[2 * (n - 1)] - q[0], dv = q[2 * (n - 1) + 1] - q[1];
            double len = hypot(du, dv);
            for (j = n / 2; j < n; j++) {
                double m = (2.0 + scene_rng_uniform(&rng)) *
                           (scene_rng_uniform(&rng) < 0.5 ? -1.0 : 1.0);
                q[2 * j] += m * -dv / len;
                q[2 * j + 1] += m * du / len;
            }
        }
        snprintf(name, sizeof(name), "view%d", i);
        for (j = 0; j < p.stable_frames; j++)
            ses_offer(ses, v, &det, W, H, name);
        expect_code(v, SES_ACCEPTED);
        if (i < 2)
            ses_offer(ses, v, &none, W, H, "between");
    }
    assert_int_equal(ses_state(ses), SES_DONE);
    *r = *ses_result(ses);
    ses_destroy(ses);
}

/*
 * The misread view spoils the calibration of the three (f +3.7% with the
 * check off); the solver's leave-one-view-out check (lib/views.c) drops it
 * (the other two miss it by 9.4 times their noise), the session is done
 * with the other two's calibration (f within 1%), and the log line names
 * the dropped view and why. The check is rectcald's drop_view_ratio
 * (default 5; 0 turns it off).
 */
static void a_view_the_solver_drops_is_named_in_the_log(void **state)
{
    ses_verdict_t v;
    rectcal_result_t r;
    (void)state;
    session_with_a_misread_view(&v, &r, "0");
    print_message("check off: %s\n", v.message);
    assert_int_equal(r.dropped_views, 0);
    assert_true(fabs(r.cam.fx - F) > 0.02 * F);
    assert_null(strstr(v.message, "dropped"));
    session_with_a_misread_view(&v, &r, NULL);
    print_message("default: %s\n", v.message);
    assert_status(r.status, RECTCAL_OK);
    assert_int_equal(r.dropped_views, 1u << 1);
    assert_true(r.warnings & (1u << RECTCAL_WARN_DROPPED_VIEW));
    assert_near(r.cam.fx, F, 0.01 * F, "f without the misread view");
    assert_non_null(strstr(v.message, "; view view1 dropped: the other views' calibration "
                                      "misses it by"));
}

/*
 * A view from elsewhere among the session's: view 1 through a camera of
 * 1.8 times the focal length (another zoom), the others through this one.
 * With 3 and 4 views the fit bends to hold it and the target test flags
 * views (target_not_flat): the session does not stop there but collects more,
 * naming the flagged views; at 5 views the solver tells the stranger out
 * (lib/views.c, a view from elsewhere) and the session is done with the
 * others' calibration (f within 0.5%), the log line naming the dropped
 * view. With max_views 4 it ends at 4 with the bent calibration and a
 * warning that says so.
 */
static void a_view_from_another_zoom_is_collected_past_and_dropped(void **state)
{
    static const double spins[] = {40, -50, 120, 10, -80, 70, -120, 160};
    static const double tilts[] = {30, 0, 25, -20, 15, -30, 20, 0};
    static const double tilts_y[] = {0, 35, -25, 25, 30, -15, -30, -35};
    int max_views;
    (void)state;
    for (max_views = 8; max_views >= 4; max_views -= 4) {
        scene_t s, s2;
        rectcal_detection_t det, none;
        double pts[4 * PPS * 2];
        ses_params_t p;
        ses_verdict_t v;
        ses_t *ses;
        int i, k;
        make_scene(&s);
        s.noise = SCENE_NOISE_GAUSSIAN;
        s.noise_px = 0.1;
        memset(&none, 0, sizeof(none));
        none.status = RECTCAL_ERR_NOT_FOUND;
        default_params(&p);
        p.max_views = max_views;
        ses = make_session(&p);
        for (i = 0; i < 8 && ses_state(ses) == SES_COLLECTING; i++) {
            char name[16];
            set_view_xy(&s, i, spins[i], tilts[i], tilts_y[i], 0, 0);
            s2 = s;
            if (i == 1) {
                s2.cam.fx = s2.cam.fy = 1.8 * F;
                for (k = 0; k < 3; k++)
                    s2.T[i][k] *= 1.8;
            }
            detect_view(&det, pts, &s2, i, 1.0, 300 + (uint64_t)i);
            snprintf(name, sizeof(name), "view%d", i);
            for (k = 0; k < p.stable_frames; k++)
                ses_offer(ses, &v, &det, W, H, name);
            print_message("max_views %d, view %d: %s\n", max_views, i, v.message);
            expect_code(&v, SES_ACCEPTED);
            if (i == 2 || (i == 3 && max_views > 4)) {
                assert_int_equal(ses_state(ses), SES_COLLECTING);
                assert_non_null(strstr(v.message, i == 2 ? "; the residuals of views view0, "
                                                           "view1 and view2 are systematic "
                                                           "(target_not_flat)"
                                                         : "are systematic (target_not_flat)"));
                assert_non_null(strstr(v.message, "collecting more, up to"));
            }
            if (ses_state(ses) == SES_COLLECTING)
                ses_offer(ses, &v, &none, W, H, "between");
        }
        assert_int_equal(ses_state(ses), SES_DONE);
        if (max_views == 8) {
            assert_int_equal(i, 5);
            assert_int_equal(ses_result(ses)->dropped_views, 1u << 1);
            assert_near(ses_result(ses)->cam.fx, F, 0.005 * F, "f without the stranger");
            assert_non_null(strstr(v.message, "; view view1 dropped: the other views' "
                                              "calibration misses it by"));
        } else {
            assert_int_equal(i, 4);
            assert_int_equal(ses_result(ses)->dropped_views, 0);
            assert_true(ses_result(ses)->warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
            assert_non_null(strstr(v.message, "are still systematic with 4 views "
                                              "(target_not_flat)"));
        }
        ses_destroy(ses);
    }
}

static void an_unmet_uncertainty_target_ends_in_failure_at_max_views(void **state)
{
    static const double spins[] = {40, -50, 120, 10, -80};
    static const double tilts[] = {30, 0, 25, -20, 15};
    static const double tilts_y[] = {0, 35, -25, 25, 30};
    scene_t s;
    rectcal_detection_t det, none;
    double pts[4 * PPS * 2];
    ses_params_t p;
    ses_verdict_t v;
    ses_t *ses;
    int i;
    (void)state;
    make_scene(&s);
    s.noise = SCENE_NOISE_GAUSSIAN;
    s.noise_px = 0.3;
    memset(&none, 0, sizeof(none));
    none.status = RECTCAL_ERR_NOT_FOUND;
    default_params(&p);
    p.max_views = 5;
    p.target_sigma_f = 1e-9; /* unreachable with 0.3 px of noise */
    ses = make_session(&p);
    for (i = 0; i < 5; i++) {
        set_view_xy(&s, i, spins[i], tilts[i], tilts_y[i], 0, 0);
        detect_view(&det, pts, &s, i, 1.0, 100 + (uint64_t)i);
        offer_n(ses, &det, p.stable_frames, &v);
        expect_code(&v, SES_ACCEPTED);
        assert_int_equal(v.solved, i + 1 >= p.views);
        ses_offer(ses, &v, &none, W, H, "between");
        if (i < 4)
            assert_int_equal(ses_state(ses), SES_COLLECTING);
    }
    assert_int_equal(ses_state(ses), SES_FAILED);
    assert_status(ses_result(ses)->status, RECTCAL_ERR_UNDERDETERMINED);
    ses_destroy(ses);
}

/* Feeds views 0..n-1 of s (each still for stable_frames frames, then
 * lost). With bias_px > 0 each side of each view has its points shifted
 * together along the side's normal by one N(0, bias_px) (an edge detector
 * biased by the side's shading). sigma[i], jk[i] (when not NULL):
 * sigma(f)/f after view i from the Jacobian (-1 when not solved) and from
 * the views' jackknife (0 when it did not run). */
static void feed_views(ses_t *ses, const ses_params_t *p, const scene_t *s, int n,
                       double bias_px, double sigma[], double jk[])
{
    rectcal_detection_t det, none;
    double pts[4 * PPS * 2];
    ses_verdict_t v;
    scene_rng_t rng;
    int i, side, j;
    memset(&none, 0, sizeof(none));
    none.status = RECTCAL_ERR_NOT_FOUND;
    scene_rng_seed(&rng, 77);
    for (i = 0; i < n && ses_state(ses) == SES_COLLECTING; i++) {
        detect_view(&det, pts, s, i, 1.0, 100 + (uint64_t)i);
        for (side = 0; bias_px > 0 && side < 4; side++) {
            double *q = pts + 2 * PPS * side, du = q[2 * PPS - 2] - q[0],
                   dv = q[2 * PPS - 1] - q[1], len = sqrt(du * du + dv * dv),
                   d = bias_px * scene_rng_gauss(&rng);
            for (j = 0; j < PPS; j++) {
                q[2 * j] -= d * dv / len;
                q[2 * j + 1] += d * du / len;
            }
        }
        offer_n(ses, &det, p->stable_frames, &v);
        expect_code(&v, SES_ACCEPTED);
        if (sigma) {
            const rectcal_result_t *r = ses_result(ses);
            sigma[i] = v.solved && r->has_sigma ? r->sigma.fx / r->cam.fx : -1;
            if (jk)
                jk[i] = v.solved && r->has_jackknife ? r->sigma_jackknife.fx / r->cam.fx : 0;
        }
        ses_offer(ses, &v, &none, W, H, "between");
    }
}

/* s with views 0..n-1 as set_view_xy places them at the image centre,
 * Gaussian noise of noise_px. */
static void scene_of(scene_t *s, int n, const double *spins, const double *tilts,
                     const double *tilts_y, double noise_px)
{
    int i;
    make_scene(s);
    s->noise = SCENE_NOISE_GAUSSIAN;
    s->noise_px = noise_px;
    for (i = 0; i < n; i++)
        set_view_xy(s, i, spins[i], tilts[i], tilts_y[i], 0, 0);
}

/* A session under p fed views 0..n-1 of s (feed_views, bias_px) must end
 * in state with n_views views. */
static void expect_collected(ses_params_t *p, const scene_t *s, int n, double bias_px,
                             ses_state_t state, int n_views)
{
    ses_t *ses = make_session(p);
    feed_views(ses, p, s, n, bias_px, NULL, NULL);
    assert_int_equal(ses_state(ses), state);
    assert_int_equal(ses_n_views(ses), n_views);
    ses_destroy(ses);
}

static void an_uncertainty_target_stops_collecting_once_met(void **state)
{
    static const double spins[] = {40, -50, 120, 10, -80};
    static const double tilts[] = {30, 0, 25, -20, 15};
    static const double tilts_y[] = {0, 35, -25, 25, 30};
    double rel[5];
    scene_t s;
    ses_params_t p;
    ses_t *ses;
    (void)state;
    scene_of(&s, 5, spins, tilts, tilts_y, 0.3);
    /* first, what sigma the solver gives after 3 and 4 of these views */
    default_params(&p);
    p.max_views = 5;
    p.target_sigma_f = 1e-12;
    ses = make_session(&p);
    feed_views(ses, &p, &s, 5, 0.0, rel, NULL);
    ses_destroy(ses);
    print_message("relative sigma of f after 3, 4, 5 views: %.3g %.3g %.3g\n", rel[2], rel[3],
                  rel[4]);
    if (!(rel[2] > 0 && rel[3] > 0 && rel[3] < rel[2]))
        skip(); /* the solver gives no sigma, or it does not shrink: nothing to test */
    /* a target between them: done at the fourth view, not before, not after */
    p.target_sigma_f = 0.5 * (rel[2] + rel[3]);
    expect_collected(&p, &s, 5, 0.0, SES_DONE, 4);
    /* one already met: done at `views` */
    p.target_sigma_f = 2 * rel[2];
    expect_collected(&p, &s, 5, 0.0, SES_DONE, 3);
}

/* target_sigma_f is met only when the views' jackknife agrees (it runs
 * from the fifth view): with errors shared along each side, the
 * Jacobian's sigma of f after five views is below a target that the
 * jackknife's is above, and the session collects on; with the jackknife
 * off (jackknife_min_views 0) the same target stops it at five. */
static void an_uncertainty_target_is_met_only_when_the_jackknife_agrees(void **state)
{
    static const double spins[] = {40, -50, 120, 10, -80, 25, -35};
    static const double tilts[] = {30, 0, 25, -20, 15, -30, 10};
    static const double tilts_y[] = {0, 35, -25, 25, 30, -15, -35};
    double sigma[7], jk[7];
    scene_t s;
    ses_params_t p;
    ses_t *ses;
    (void)state;
    scene_of(&s, 7, spins, tilts, tilts_y, 0.1);
    default_params(&p);
    p.max_views = 7;
    p.target_sigma_f = 1e-12; /* first, the sigmas after each view */
    ses = make_session(&p);
    feed_views(ses, &p, &s, 7, 0.4, sigma, jk);
    ses_destroy(ses);
    print_message("sigma(f)/f after 5, 6, 7 views: Jacobian %.3g %.3g %.3g, jackknife %.3g "
                  "%.3g %.3g\n",
                  sigma[4], sigma[5], sigma[6], jk[4], jk[5], jk[6]);
    assert_true(sigma[3] > 0 && jk[3] == 0.0); /* four views: no jackknife */
    assert_true(sigma[4] > 0 && jk[4] > 2.0 * sigma[4]);
    assert_true(jk[5] > 0 && jk[6] > 0);
    /* between the two after five views (the session's first solve, views
     * = 5): not met there, nor later (the jackknife stays above it) */
    p.views = 5;
    p.target_sigma_f = 0.5 * (sigma[4] + jk[4]);
    assert_true(sigma[4] < p.target_sigma_f && p.target_sigma_f < jk[4]);
    expect_collected(&p, &s, 7, 0.4, SES_FAILED, 7); /* max_views, the target unmet */
    /* the jackknife off: met by the Jacobian's sigma at five views */
    p.calib.jackknife_min_views = 0;
    expect_collected(&p, &s, 7, 0.4, SES_DONE, 5);
}

/* rectcald's jackknife_min_views reaches the solver: with five views of
 * 0.1 px noise the session's result carries the views' jackknife at the
 * default (5), not with 0 (off) nor with 6 (more views than the fit has);
 * with 3 it has it already at the third view. */
static void jackknife_min_views_decides_whether_the_result_has_the_jackknife(void **state)
{
    static const double spins[] = {40, -50, 120, 10, -80};
    static const double tilts[] = {30, 0, 25, -20, 15};
    static const double tilts_y[] = {0, 35, -25, 25, 30};
    static const struct {
        const char *value; /* NULL: the default */
        int views;         /* views and max_views */
        int has_jackknife;
    } cases[] = {{NULL, 5, 1}, {"0", 5, 0}, {"6", 5, 0}, {"5", 5, 1}, {"3", 3, 1}, {NULL, 3, 0}};
    scene_t s;
    ses_params_t p;
    ses_t *ses;
    size_t k;
    int i;
    (void)state;
    make_scene(&s);
    s.noise = SCENE_NOISE_GAUSSIAN;
    s.noise_px = 0.1;
    for (i = 0; i < 5; i++)
        set_view_xy(&s, i, spins[i], tilts[i], tilts_y[i], 0, 0);
    for (k = 0; k < sizeof(cases) / sizeof(cases[0]); k++) {
        const rectcal_result_t *r;
        params_with(&p, cases[k].value ? "jackknife_min_views" : NULL, cases[k].value);
        p.views = p.max_views = cases[k].views;
        ses = make_session(&p);
        feed_views(ses, &p, &s, cases[k].views, 0.0, NULL, NULL);
        assert_int_equal(ses_state(ses), SES_DONE);
        r = ses_result(ses);
        assert_status(r->status, RECTCAL_OK);
        print_message("jackknife_min_views = %s, %d views: has_jackknife %d, sigma(f) %.3g px, "
                      "jackknife %.3g px\n",
                      cases[k].value ? cases[k].value : "(default)", cases[k].views,
                      r->has_jackknife, r->sigma.fx,
                      r->has_jackknife ? r->sigma_jackknife.fx : 0.0);
        if (r->has_jackknife != cases[k].has_jackknife)
            fail_msg("case %zu: has_jackknife %d, expected %d", k, r->has_jackknife,
                     cases[k].has_jackknife);
        if (r->has_jackknife)
            assert_true(r->sigma_jackknife.fx > 0);
        ses_destroy(ses);
    }
}

/* The refinement tests' one-axis pair (tests/unit/refine_scenes.h, as in
 * test_refine's an_underdetermined_calibration_is_refused_unless_forced):
 * two views of an 800x600 camera tilted about the same horizontal axis,
 * their sides turned 5 degrees from it. f is known to ~10% only, above
 * the 5% limit: the session collects on and says what the library
 * advises; a third view tilted about the vertical axis, as advised,
 * completes the calibration. */
static void an_underdetermined_calibration_collects_on_with_the_advice(void **state)
{
    scene_t s;
    rectcal_detection_t det, none;
    double pts[4 * 60 * 2];
    ses_params_t p;
    ses_verdict_t v;
    char advice[SES_MESSAGE_MAX];
    rectcal_advice_t a = RECTCAL_ADVICE_COUNT;
    char err[256] = "";
    ses_t *ses;
    int i;
    (void)state;
    scene_base(&s, 3, 0.2, 60);
    scene_view(&s, 0, 5, 35, 90, 0.6, 0, 0);
    scene_view(&s, 1, -5, 30, 270, 0.6, 0.05, 0);
    scene_view(&s, 2, 5, 35, 0, 0.6, 0, 0); /* about the vertical axis */
    memset(&none, 0, sizeof(none));
    none.status = RECTCAL_ERR_NOT_FOUND;
    default_params(&p);
    p.views = 2;
    p.focal_guess_px = s.cam.fx;
    p.min_side_tilt_deg = 2; /* the pair's sides leave the image plane by ~3 degrees */
    p.detect.points_per_side = 60;
    p.calib.n_radial = 2;
    ses = ses_create(&p, s.width, s.height, err, sizeof(err));
    if (!ses)
        fail_msg("ses_create: %s", err);
    assert_int_equal(ses_advice(ses, advice, sizeof(advice), &a), 0);
    assert_string_equal(advice, "");
    for (i = 0; i < 2; i++) {
        detect_view(&det, pts, &s, i, 1.0, 200 + (uint64_t)i);
        ses_offer(ses, &v, &none, s.width, s.height, "between");
        ses_offer(ses, &v, &det, s.width, s.height, i ? "up" : "down");
        while (v.code == SES_MOVING)
            ses_offer(ses, &v, &det, s.width, s.height, i ? "up" : "down");
        expect_code(&v, SES_ACCEPTED);
    }
    print_message("after 2 views: %s, relative sigma of f %.3g\n",
                  rectcal_status_name(ses_result(ses)->status),
                  ses_result(ses)->rel_sigma[RECTCAL_PARAM_FX]);
    assert_status(ses_result(ses)->status, RECTCAL_ERR_UNDERDETERMINED);
    assert_int_equal(ses_state(ses), SES_COLLECTING);
    assert_int_equal(ses_advice(ses, advice, sizeof(advice), &a), 1);
    print_message("advice: %s\n", advice);
    assert_int_equal(a, RECTCAL_ADVICE_TILT_ABOUT_VERTICAL);
    assert_non_null(strstr(advice, "calibration underdetermined: f uncertain by "));
    assert_non_null(strstr(advice, "(weakest: fx); "));
    assert_non_null(strstr(advice, rectcal_advice_str(RECTCAL_ADVICE_TILT_ABOUT_VERTICAL)));
    /* and the log line of the view that led to it says the same */
    if (!strstr(v.message, advice))
        fail_msg("the verdict \"%s\" lacks the advice", v.message);
    assert_non_null(strstr(v.message, ": collecting more, up to 8"));

    detect_view(&det, pts, &s, 2, 1.0, 202);
    ses_offer(ses, &v, &none, s.width, s.height, "between");
    do
        ses_offer(ses, &v, &det, s.width, s.height, "side");
    while (v.code == SES_MOVING);
    expect_code(&v, SES_ACCEPTED);
    assert_int_equal(ses_state(ses), SES_DONE);
    assert_status(ses_result(ses)->status, RECTCAL_OK);
    assert_int_equal(ses_advice(ses, advice, sizeof(advice), &a), 0);
    ses_destroy(ses);
}

static void parameters_out_of_range_are_refused(void **state)
{
    ses_params_t p;
    char err[256] = "";
    (void)state;
    default_params(&p);
    p.max_views = 2;
    assert_null(ses_create(&p, W, H, err, sizeof(err)));
    assert_non_null(strstr(err, "max_views"));
    default_params(&p);
    p.target_sigma_f = 0.01;
    p.calib.method = RECTCAL_METHOD_PAPER;
    assert_null(ses_create(&p, W, H, err, sizeof(err)));
    assert_non_null(strstr(err, "needs method = refined"));
    default_params(&p);
    assert_null(ses_create(&p, 4, 4, err, sizeof(err)));
    assert_non_null(strstr(err, "too small"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(tilt_is_measured_from_the_quad),
        cmocka_unit_test(a_degenerate_quad_has_no_geometry),
        cmocka_unit_test(a_view_is_judged_once_when_it_holds_still),
        cmocka_unit_test(the_same_quad_labelled_from_another_corner_is_still),
        cmocka_unit_test(a_side_with_one_point_is_refused),
        cmocka_unit_test(a_moving_rectangle_is_never_judged),
        cmocka_unit_test(losing_the_rectangle_restarts_the_stillness_count),
        cmocka_unit_test(a_blurred_view_is_refused_once_and_taken_when_focus_settles),
        cmocka_unit_test(a_barely_tilted_view_is_refused_with_advice),
        cmocka_unit_test(a_view_tilted_about_a_side_is_refused),
        cmocka_unit_test(a_repeated_orientation_is_refused_even_elsewhere_in_the_frame),
        cmocka_unit_test(frames_of_another_size_are_refused_once_per_run),
        cmocka_unit_test(a_recordings_frame_of_another_size_gets_advice_on_the_recording),
        cmocka_unit_test(enough_good_views_give_a_calibration),
        cmocka_unit_test(a_view_the_solver_drops_is_named_in_the_log),
        cmocka_unit_test(a_view_from_another_zoom_is_collected_past_and_dropped),
        cmocka_unit_test(an_unmet_uncertainty_target_ends_in_failure_at_max_views),
        cmocka_unit_test(an_uncertainty_target_stops_collecting_once_met),
        cmocka_unit_test(an_uncertainty_target_is_met_only_when_the_jackknife_agrees),
        cmocka_unit_test(jackknife_min_views_decides_whether_the_result_has_the_jackknife),
        cmocka_unit_test(an_underdetermined_calibration_collects_on_with_the_advice),
        cmocka_unit_test(parameters_out_of_range_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
