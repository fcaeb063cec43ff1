/*
 * test_result_json.c: the "rectcal-result 1" JSON of DESIGN.md for ok,
 * ambiguous and error results built by hand (independent of the solver):
 * every key of the schema with its value, candidates for "ambiguous", no
 * numeric keys on error and a message naming the view and side, never a
 * NaN or Inf whatever the struct holds; and the JSON file written
 * atomically (mode 0644, the previous file intact when the write fails).
 */
#include "testutil.h"

#include <ctype.h>
#include <errno.h>
#include <signal.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "result_json.h"

static const char *const NAMES[3] = {"left02", "left08", "left11"};

static rectcal_result_t ok_result(void)
{
    rectcal_result_t r;
    int i, j;
    memset(&r, 0, sizeof(r));
    r.status = RECTCAL_OK;
    r.bad_view = r.bad_side = -1;
    r.method = RECTCAL_METHOD_PAPER;
    r.cam.fx = 536.25;
    r.cam.fy = 535.125;
    r.cam.u0 = 342.5;
    r.cam.v0 = 234.0625;
    r.lambda = r.cam.fx / r.cam.fy;
    r.lambda_estimated = 1;
    r.dist.n = 2;
    r.dist.k[0] = 0.25;
    r.dist.k[1] = -0.0625;
    r.aspect = 1.6;
    r.iterations = 12;
    r.stop_reason = RECTCAL_STOP_RULE;
    r.rms_px = 0.125;
    r.n_views = 3;
    for (i = 0; i < 3; i++) {
        rectcal_view_result_t *v = &r.views[i];
        v->relabelled = i == 2;
        v->rms_px = 0.1 * (i + 1);
        for (j = 0; j < 4; j++) {
            v->vertices[j][0] = 100 + 10 * j + i;
            v->vertices[j][1] = 200 - 10 * j;
        }
        v->has_pose = i != 1; /* view 2 without a pose */
        for (j = 0; j < 9; j++)
            v->pose.R_cam_rect[j] = j % 4 == 0 ? 1 : 0;
        v->pose.T_cam_rect[0] = -0.5;
        v->pose.T_cam_rect[1] = 0.25;
        v->pose.T_cam_rect[2] = 3.0 + i;
        v->tilt_deg = 30 + i;
    }
    return r;
}

/* Writes r as JSON into a heap string. */
static char *to_json(const rectcal_result_t *r, const result_json_info_t *info)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    json_writer_t w;
    assert_non_null(f);
    json_init(&w, f, 1);
    result_json_write(&w, r, info);
    assert_int_equal(json_finish(&w), 0);
    fclose(f);
    return buf;
}

static json_value_t *parse_or_fail(const char *text)
{
    char err[128];
    json_value_t *v = json_parse(text, strlen(text), err, sizeof(err));
    if (!v)
        fail_msg("not JSON (%s):\n%s", err, text);
    return v;
}

static double num(const json_value_t *obj, const char *key)
{
    const json_value_t *v = json_get(obj, key);
    if (!v || v->type != JSON_NUMBER)
        fail_msg("key '%s' missing or not a number", key);
    return v->number;
}

static const char *str(const json_value_t *obj, const char *key)
{
    const json_value_t *v = json_get(obj, key);
    if (!v || v->type != JSON_STRING)
        fail_msg("key '%s' missing or not a string", key);
    return v->string;
}

static void assert_absent(const json_value_t *obj, const char *const *keys)
{
    for (; *keys; keys++)
        if (json_get(obj, *keys))
            fail_msg("key '%s' must be absent", *keys);
}

static const char *const NUMERIC_KEYS[] = {"fx",     "fy",  "u0",         "v0",
                                           "lambda", "k",   "aspect",     "rms",
                                           "iterations", "stop_reason", "lambda_estimated",
                                           "refine_iterations", NULL};

static void ok_result_has_every_key_of_the_schema(void **state)
{
    rectcal_result_t r = ok_result();
    result_json_info_t info = {640, 480, NAMES, 3, NULL, NULL, NULL, 0.0, NULL, 0, 0};
    char *text = to_json(&r, &info);
    json_value_t *j = parse_or_fail(text), *views;
    const json_value_t *v, *k, *pose;
    static const char *const absent[] = {"candidates", "view", "side", "file", "line",
                                         "refine_iterations", NULL};
    (void)state;
    print_message("%s", text);
    assert_string_equal(j->child->key, "format"); /* first, so a reader can dispatch */
    assert_string_equal(str(j, "format"), "rectcal-result 1");
    assert_string_equal(str(j, "status"), "ok");
    assert_string_equal(str(j, "message"), "calibrated from 3 views");
    assert_string_equal(str(j, "method"), "paper");
    assert_int_equal(json_get(j, "image")->count, 2);
    assert_near(json_at(json_get(j, "image"), 0)->number, 640, 0, "image[0]");
    assert_near(json_at(json_get(j, "image"), 1)->number, 480, 0, "image[1]");
    /* %.17g: every double comes back with the same bits. */
    assert_near(num(j, "fx"), r.cam.fx, 0, "fx");
    assert_near(num(j, "fy"), r.cam.fy, 0, "fy");
    assert_near(num(j, "u0"), r.cam.u0, 0, "u0");
    assert_near(num(j, "v0"), r.cam.v0, 0, "v0");
    assert_near(num(j, "lambda"), r.lambda, 0, "lambda");
    assert_int_equal(json_get(j, "lambda_estimated")->type, JSON_BOOL);
    assert_near(json_get(j, "lambda_estimated")->number, 1, 0, "lambda_estimated");
    k = json_get(j, "k");
    assert_int_equal(k->count, 2);
    assert_near(json_at(k, 0)->number, 0.25, 0, "k1");
    assert_near(json_at(k, 1)->number, -0.0625, 0, "k2");
    assert_near(num(j, "aspect"), 1.6, 0, "aspect");
    assert_near(num(j, "rms"), 0.125, 0, "rms");
    assert_near(num(j, "iterations"), 12, 0, "iterations");
    assert_string_equal(str(j, "stop_reason"), "stop_rule");
    assert_absent(j, absent);

    views = (json_value_t *)json_get(j, "views");
    assert_int_equal(views->count, 3);
    v = json_at(views, 0);
    assert_string_equal(str(v, "name"), "left02");
    assert_near(json_get(v, "relabelled")->number, 0, 0, "view 0 relabelled");
    assert_near(num(v, "rms"), 0.1, 0, "view 0 rms");
    assert_near(num(v, "tilt_deg"), 30, 0, "view 0 tilt");
    assert_int_equal(json_get(v, "vertices")->count, 4);
    assert_near(json_at(json_at(json_get(v, "vertices"), 3), 0)->number, 130, 0, "D.u");
    pose = json_get(v, "pose");
    assert_int_equal(json_get(pose, "R_cam_rect")->count, 9);
    assert_int_equal(json_get(pose, "T_cam_rect")->count, 3);
    assert_near(json_at(json_get(pose, "T_cam_rect"), 2)->number, 3.0, 0, "T_z");
    assert_null(json_get(json_at(views, 1), "pose")); /* has_pose 0 */
    assert_null(json_get(json_at(views, 1), "tilt_deg"));
    assert_near(json_get(json_at(views, 2), "relabelled")->number, 1, 0, "view 2 relabelled");
    json_free(j);
    free(text);

    /* The refined method adds its iteration count; Q = 0 gives k = []. */
    r.method = RECTCAL_METHOD_REFINED;
    r.refine_iterations = 4;
    r.dist.n = 0;
    text = to_json(&r, &info);
    j = parse_or_fail(text);
    assert_string_equal(str(j, "method"), "refined");
    assert_near(num(j, "refine_iterations"), 4, 0, "refine_iterations");
    assert_int_equal(json_get(j, "k")->count, 0);
    json_free(j);
    free(text);
}

/* "sigma" when the refinement estimated it; "sigma_jackknife" beside it
 * only when the views' jackknife ran (has_jackknife), same keys. */
static void the_jackknife_sigma_sits_beside_the_jacobian_one(void **state)
{
    rectcal_result_t r = ok_result();
    result_json_info_t info = {640, 480, NAMES, 3, NULL, NULL, NULL, 0.0, NULL, 0, 0};
    char *text;
    json_value_t *j;
    const json_value_t *s, *jk;
    (void)state;
    r.method = RECTCAL_METHOD_REFINED;
    r.has_sigma = 1;
    r.sigma.fx = r.sigma.fy = 0.75;
    r.sigma.u0 = 0.5;
    r.sigma.v0 = 0.625;
    r.sigma.k[0] = 0.001;
    r.sigma.k[1] = 0.002;
    r.sigma.aspect = 0.0005;
    text = to_json(&r, &info);
    j = parse_or_fail(text);
    assert_non_null(json_get(j, "sigma"));
    assert_null(json_get(j, "sigma_jackknife"));
    json_free(j);
    free(text);

    r.has_jackknife = 1;
    r.sigma_jackknife = r.sigma;
    r.sigma_jackknife.fx = r.sigma_jackknife.fy = 2.25;
    r.sigma_jackknife.v0 = 3.5;
    r.sigma_jackknife.k[1] = 0.0075;
    text = to_json(&r, &info);
    j = parse_or_fail(text);
    s = json_get(j, "sigma");
    jk = json_get(j, "sigma_jackknife");
    assert_non_null(jk);
    assert_near(num(s, "fx"), 0.75, 0, "sigma fx");
    assert_near(num(jk, "fx"), 2.25, 0, "sigma_jackknife fx");
    assert_near(num(jk, "u0"), 0.5, 0, "sigma_jackknife u0");
    assert_near(num(jk, "v0"), 3.5, 0, "sigma_jackknife v0");
    assert_near(num(jk, "aspect"), 0.0005, 0, "sigma_jackknife aspect");
    assert_near(num(jk, "lambda"), 0.0, 0, "sigma_jackknife lambda");
    assert_int_equal(json_get(jk, "k")->count, 2);
    assert_near(json_at(json_get(jk, "k"), 1)->number, 0.0075, 0, "sigma_jackknife k2");
    json_free(j);
    free(text);

    /* an error carries neither */
    r.status = RECTCAL_ERR_NO_ROOT;
    text = to_json(&r, &info);
    j = parse_or_fail(text);
    assert_null(json_get(j, "sigma"));
    assert_null(json_get(j, "sigma_jackknife"));
    json_free(j);
    free(text);
}

/* ok_result() refused as underdetermined by the refinement, sigma(fx)
 * sigma_fx, fx the weakest parameter (its numbers kept, as rectcald's
 * session and the refusal of views that disagree keep them). */
static rectcal_result_t underdetermined_result(double sigma_fx)
{
    rectcal_result_t r = ok_result();
    r.status = RECTCAL_ERR_UNDERDETERMINED;
    r.method = RECTCAL_METHOD_REFINED;
    r.has_sigma = 1;
    r.sigma.fx = sigma_fx;
    r.rel_sigma[RECTCAL_PARAM_FX] = sigma_fx / r.cam.fx;
    r.weakest = RECTCAL_PARAM_FX;
    return r;
}

/* An underdetermined result that kept its numbers (rectcald's session
 * when the views' jackknife keeps target_sigma_f unmet at max_views)
 * names the larger sigma of f, the jackknife's, in its message. */
static void underdetermined_names_the_sigma_that_decided(void **state)
{
    rectcal_result_t r = underdetermined_result(0.5);
    result_json_info_t info = {640, 480, NAMES, 3, NULL, NULL, NULL, 0.0, NULL, 0, 0};
    char *text;
    json_value_t *j;
    (void)state;
    text = to_json(&r, &info);
    j = parse_or_fail(text);
    assert_non_null(strstr(str(j, "message"), "uncertain by 0.093% (1 sigma), above"));
    json_free(j);
    free(text);
    r.has_jackknife = 1;
    r.sigma_jackknife.fx = 2.0;
    text = to_json(&r, &info);
    j = parse_or_fail(text);
    assert_non_null(strstr(str(j, "message"), "uncertain by 0.37% (1 sigma, over the views)"));
    json_free(j);
    free(text);
}

/* Views that disagree beyond the limit (lib/views.c,
 * rectcal_views_refuse_disagreeing: advice check_views, the numbers kept):
 * the message says by how much, against the Jacobian's sigma, and names
 * the views the target test flags; the JSON carries the jackknife's
 * relative sigma of f and those views, and no calibration number. */
static void disagreeing_views_are_named_with_the_spread(void **state)
{
    static const char *const omitted[] = {"fx", "fy", "u0", "v0", "k", "sigma", NULL};
    rectcal_result_t r = underdetermined_result(2.0);
    result_json_info_t info = {640, 480, NAMES, 3, NULL, NULL, NULL, 0.0, NULL, 0, 0};
    const json_value_t *flagged;
    char *text;
    json_value_t *j;
    (void)state;
    r.has_jackknife = 1;
    r.sigma_jackknife.fx = 40.0;
    r.inconsistent_views = 0x5;
    r.advice = RECTCAL_ADVICE_CHECK_VIEWS;
    text = to_json(&r, &info);
    j = parse_or_fail(text);
    printf("%s\n", str(j, "message"));
    assert_string_equal(str(j, "status"), "underdetermined");
    assert_non_null(strstr(str(j, "message"),
                           "the views disagree: leaving each out in turn moves f by 7.5% (1 "
                           "sigma over the views, 20 times the 0.37% their residuals give)"));
    assert_non_null(strstr(str(j, "message"), "; flagged: left02, left11; check that every view"));
    assert_near(num(j, "jackknife_rel_sigma_f"), 40.0 / 536.25, 1e-12, "jackknife_rel_sigma_f");
    flagged = json_get(j, "inconsistent_views");
    assert_true(flagged && flagged->type == JSON_ARRAY && flagged->count == 2);
    assert_string_equal(str(json_get(j, "weakest"), "advice"), "check_views");
    assert_absent(j, omitted);
    json_free(j);
    free(text);
    /* some refits stopped short: the spread is a lower bound */
    r.warnings |= 1u << RECTCAL_WARN_JACKKNIFE_SHORT;
    text = to_json(&r, &info);
    j = parse_or_fail(text);
    assert_non_null(strstr(str(j, "message"), "moves f by at least 7.5% (1 sigma over the views"));
    json_free(j);
    free(text);
}

/* not_converged has two causes in lib/: the round limit under the stop
 * rule, and a non-finite result (the safety net). Only the first, and only
 * when the user gave no --iterations, is told to give --iterations. */
static void not_converged_advises_more_rounds_only_at_the_round_limit(void **state)
{
    rectcal_result_t r;
    result_json_info_t info = {640, 480, NAMES, 3, NULL, NULL, NULL, 0.0, NULL, 0, 0};
    char buf[768];
    (void)state;
    memset(&r, 0, sizeof(r));
    r.status = RECTCAL_ERR_NOT_CONVERGED;
    r.bad_view = -1;
    r.bad_side = -1;
    info.iterations_option = "--iterations";

    info.round_limit_hit = 1; /* the stop rule ran into max_rounds */
    result_json_message(buf, sizeof(buf), &r, &info);
    printf("round limit: %s\n", buf);
    assert_non_null(strstr(buf, "give --iterations N"));

    info.round_limit_hit = 0; /* stopped before the limit: the safety net */
    result_json_message(buf, sizeof(buf), &r, &info);
    printf("no round limit: %s\n", buf);
    assert_null(strstr(buf, "give --iterations"));
    assert_non_null(strstr(buf, "no finite calibration"));
    assert_non_null(strstr(buf, "more rounds would not help"));

    r.stop_reason = RECTCAL_STOP_MAX_ROUNDS; /* should lib/ keep it in the result */
    result_json_message(buf, sizeof(buf), &r, &info);
    assert_non_null(strstr(buf, "give --iterations N"));

    info.round_limit_hit = 1; /* --iterations given: never "give --iterations" */
    info.iterations_given = 1;
    result_json_message(buf, sizeof(buf), &r, &info);
    printf("--iterations given: %s\n", buf);
    assert_null(strstr(buf, "give --iterations"));
    assert_non_null(strstr(buf, "leave --iterations out"));

    info.iterations_option = NULL; /* rectcald: the library's words */
    result_json_message(buf, sizeof(buf), &r, &info);
    assert_string_equal(buf, rectcal_status_str(RECTCAL_ERR_NOT_CONVERGED));
}

static void ambiguous_result_lists_every_candidate(void **state)
{
    rectcal_result_t r = ok_result();
    result_json_info_t info = {640, 480, NAMES, 2, NULL, NULL, NULL, 0.0, NULL, 0, 0};
    char *text;
    json_value_t *j;
    const json_value_t *c, *c1;
    int i;
    (void)state;
    r.status = RECTCAL_AMBIGUOUS;
    r.n_views = 2;
    r.n_candidates = 3;
    for (i = 0; i < 3; i++) {
        r.candidates[i].cam.fx = r.candidates[i].cam.fy = 500 + 100 * i;
        r.candidates[i].cam.u0 = 320 + i;
        r.candidates[i].cam.v0 = 240 - i;
        r.candidates[i].lambda = 1;
        r.candidates[i].dist.n = 1;
        r.candidates[i].dist.k[0] = 0.01 * i;
        r.candidates[i].aspect = 1.5 + i;
        r.candidates[i].rms_px = 0.5;
        r.candidates[i].relabelled = (unsigned)i; /* 0: none, 1: view 0, 2: view 1 */
    }
    text = to_json(&r, &info);
    print_message("%s", text);
    j = parse_or_fail(text);
    assert_string_equal(str(j, "status"), "ambiguous");
    assert_non_null(strstr(str(j, "message"), "3 candidate calibrations"));
    /* The solver must not choose: no top-level calibration. */
    assert_absent(j, NUMERIC_KEYS);
    c = json_get(j, "candidates");
    assert_int_equal(c->count, 3);
    c1 = json_at(c, 1);
    assert_near(num(c1, "fx"), 600, 0, "candidate 1 fx");
    assert_near(num(c1, "fy"), 600, 0, "candidate 1 fy");
    assert_near(num(c1, "u0"), 321, 0, "candidate 1 u0");
    assert_near(num(c1, "v0"), 239, 0, "candidate 1 v0");
    assert_near(num(c1, "lambda"), 1, 0, "candidate 1 lambda");
    assert_near(json_at(json_get(c1, "k"), 0)->number, 0.01, 0, "candidate 1 k1");
    assert_near(num(c1, "aspect"), 2.5, 0, "candidate 1 aspect");
    assert_near(num(c1, "rms"), 0.5, 0, "candidate 1 rms");
    assert_int_equal(json_get(json_at(c, 0), "relabelled")->count, 0);
    assert_string_equal(json_at(json_get(c1, "relabelled"), 0)->string, "left02");
    assert_string_equal(json_at(json_get(json_at(c, 2), "relabelled"), 0)->string, "left08");
    assert_int_equal(json_get(j, "views")->count, 2);
    assert_null(json_get(json_at(json_get(j, "views"), 0), "rms"));
    json_free(j);
    free(text);
}

static void error_names_the_view_and_side_and_omits_numbers(void **state)
{
    static const struct {
        rectcal_status_t st;
        int view, side;
        const char *const *names;
        const char *message, *view_name, *side_name;
    } cases[] = {
        {RECTCAL_ERR_PARALLEL_SIDES, 1, 0, NULL,
         "view 2: sides AB and CD are parallel in the image (a fronto-parallel view); tilt the "
         "rectangle by 20 degrees or more",
         "2", "AB/CD"},
        {RECTCAL_ERR_PARALLEL_SIDES, 2, 1, NAMES,
         "view left11: sides BC and DA are parallel in the image (a fronto-parallel view); tilt "
         "the rectangle by 20 degrees or more",
         "left11", "BC/DA"},
        {RECTCAL_ERR_COLLINEAR, 0, 1, NAMES,
         "view left02: side BC: the points of a side do not define a line (they coincide), or two "
         "sides lie on one line; check the labelling and the point order",
         "left02", "BC"},
        {RECTCAL_ERR_IDENTICAL_VIEWS, 1, -1, NAMES,
         "view left08: two views constrain the camera the same way (the same or nearly the same "
         "view); move the rectangle or the camera between views",
         "left08", NULL},
        {RECTCAL_ERR_TOO_FEW_VIEWS, -1, -1, NAMES,
         "not enough views: 2 are needed with a known pixel ratio, 3 with an unknown one", NULL,
         NULL},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        rectcal_result_t r = ok_result(); /* numbers present, and must not leak */
        result_json_info_t info = {640, 480, cases[i].names, 3, NULL, NULL, NULL, 0.0, NULL, 0, 0};
        char *text;
        json_value_t *j;
        r.status = cases[i].st;
        r.bad_view = cases[i].view;
        r.bad_side = cases[i].side;
        text = to_json(&r, &info);
        print_message("case %zu: %s", i, text);
        j = parse_or_fail(text);
        assert_string_equal(str(j, "status"), rectcal_status_name(cases[i].st));
        assert_string_equal(str(j, "message"), cases[i].message);
        if (cases[i].view_name)
            assert_string_equal(str(j, "view"), cases[i].view_name);
        else
            assert_null(json_get(j, "view"));
        if (cases[i].side_name)
            assert_string_equal(str(j, "side"), cases[i].side_name);
        else
            assert_null(json_get(j, "side"));
        assert_absent(j, NUMERIC_KEYS);
        assert_null(json_get(json_at(json_get(j, "views"), 0), "rms"));
        assert_null(json_get(json_at(json_get(j, "views"), 0), "pose"));
        json_free(j);
        free(text);
    }
}

/* Every status of the library: valid JSON with its name, and numbers
 * only for "ok". */
static void every_status_gives_valid_json(void **state)
{
    int s;
    (void)state;
    for (s = 0; s < RECTCAL_STATUS_COUNT; s++) {
        rectcal_result_t r = ok_result();
        char *text;
        json_value_t *j;
        r.status = (rectcal_status_t)s;
        r.bad_view = s % 4 - 1;
        r.bad_side = s % 5 - 1;
        text = to_json(&r, NULL);
        j = parse_or_fail(text);
        assert_string_equal(str(j, "status"), rectcal_status_name(r.status));
        assert_true(strlen(str(j, "message")) > 0);
        if (s == RECTCAL_OK)
            assert_non_null(json_get(j, "fx"));
        else
            assert_absent(j, NUMERIC_KEYS);
        json_free(j);
        free(text);
    }
}

/* Lower-case copy contains "nan" or "inf" (the names and messages used
 * here contain neither). */
static int mentions_nonfinite(const char *text)
{
    char *low = strdup(text);
    size_t i;
    int found;
    for (i = 0; low[i]; i++)
        low[i] = (char)tolower((unsigned char)low[i]);
    found = strstr(low, "nan") || strstr(low, "inf");
    free(low);
    return found;
}

static void nan_and_inf_never_reach_the_output(void **state)
{
    const double bad[3] = {NAN, INFINITY, -INFINITY};
    int b;
    (void)state;
    for (b = 0; b < 3; b++) {
        rectcal_result_t r = ok_result();
        result_json_info_t info = {640, 480, NAMES, 3, NULL, NULL, NULL, 0.0, NULL, 0, 0};
        char *text;
        json_value_t *j;
        const json_value_t *v0;
        r.cam.fx = r.cam.v0 = r.lambda = r.aspect = r.rms_px = bad[b];
        r.dist.k[1] = bad[b];
        r.views[0].rms_px = bad[b];
        r.views[0].vertices[2][1] = bad[b];
        r.views[0].pose.T_cam_rect[2] = bad[b];
        r.views[2].pose.R_cam_rect[4] = bad[b];
        r.views[2].tilt_deg = bad[b];
        text = to_json(&r, &info);
        print_message("%s", text);
        if (mentions_nonfinite(text))
            fail_msg("non-finite number in the output:\n%s", text);
        j = parse_or_fail(text);
        /* The non-finite values lost their keys; the finite ones stayed. */
        assert_null(json_get(j, "fx"));
        assert_null(json_get(j, "v0"));
        assert_null(json_get(j, "lambda"));
        assert_null(json_get(j, "k")); /* an array with one bad element goes whole */
        assert_near(num(j, "fy"), r.cam.fy, 0, "fy");
        assert_near(num(j, "u0"), r.cam.u0, 0, "u0");
        v0 = json_at(json_get(j, "views"), 0);
        assert_null(json_get(v0, "rms"));
        assert_null(json_get(v0, "vertices"));
        assert_null(json_get(v0, "pose"));
        assert_null(json_get(json_at(json_get(j, "views"), 2), "pose"));
        json_free(j);
        free(text);

        /* And in the candidates of an ambiguous result. */
        r.status = RECTCAL_AMBIGUOUS;
        r.n_candidates = 2;
        r.candidates[0].cam.fx = bad[b];
        r.candidates[1].dist.n = 2;
        r.candidates[1].dist.k[0] = bad[b];
        r.candidates[1].rms_px = bad[b];
        text = to_json(&r, &info);
        if (mentions_nonfinite(text))
            fail_msg("non-finite number in the output:\n%s", text);
        j = parse_or_fail(text);
        assert_null(json_get(json_at(json_get(j, "candidates"), 0), "fx"));
        assert_null(json_get(json_at(json_get(j, "candidates"), 1), "k"));
        json_free(j);
        free(text);
    }
}

static void tool_errors_carry_file_and_line(void **state)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    json_writer_t w;
    json_value_t *j;
    (void)state;
    json_init(&w, f, 0);
    result_json_write_error(&w, "parse_error", "a.obs:7: expected 'side BC <n>'", "a.obs", 7);
    assert_int_equal(json_finish(&w), 0);
    fclose(f);
    assert_string_equal(buf, "{\"format\":\"rectcal-result 1\",\"status\":\"parse_error\","
                             "\"message\":\"a.obs:7: expected 'side BC <n>'\",\"file\":\"a.obs\","
                             "\"line\":7}\n");
    j = parse_or_fail(buf);
    json_free(j);
    free(buf);
}

/* A program's own keys go in through the extra callback, before the end. */
static void add_source(json_writer_t *w, const rectcal_result_t *r, const result_json_info_t *info)
{
    (void)r;
    json_kv_str(w, "source", (const char *)info->extra_ctx);
}

static void extra_keys_are_added_by_callback(void **state)
{
    rectcal_result_t r = ok_result();
    result_json_info_t info = {640, 480, NAMES, 3, NULL, add_source, "/dev/video0", 0.0, NULL, 0, 0};
    char *text = to_json(&r, &info);
    json_value_t *j = parse_or_fail(text);
    (void)state;
    assert_string_equal(str(j, "source"), "/dev/video0");
    json_free(j);
    free(text);
}

/* ---- the JSON file ------------------------------------------------------- */

static void make_dir(char *dir, size_t size)
{
    const char *tmp = getenv("TMPDIR");
    snprintf(dir, size, "%s/rectcal-rj-XXXXXX", tmp ? tmp : "/tmp");
    assert_non_null(mkdtemp(dir));
}

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "r");
    char *buf;
    long n;
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    rewind(f);
    buf = calloc(1, (size_t)n + 1);
    assert_int_equal(fread(buf, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    return buf;
}

static void saved_file_is_the_json_with_mode_0644(void **state)
{
    char dir[256], path[300];
    rectcal_result_t r = ok_result();
    result_json_info_t info = {640, 480, NAMES, 3, NULL, NULL, NULL, 0.0, NULL, 0, 0};
    atomic_step_t step;
    struct stat st;
    char *text, *expected;
    mode_t old = umask(077);
    (void)state;
    make_dir(dir, sizeof(dir));
    snprintf(path, sizeof(path), "%s/camera.json", dir);
    assert_int_equal(result_json_save(path, &r, &info, &step), 0);
    umask(old);
    assert_int_equal(stat(path, &st), 0);
    if ((st.st_mode & 07777) != 0644)
        fail_msg("mode: got %o, expected 644", (unsigned)(st.st_mode & 07777));
    text = slurp(path);
    expected = to_json(&r, &info);
    assert_string_equal(text, expected);
    free(text);
    free(expected);
    unlink(path);
    rmdir(dir);
}

/* A failing save keeps the previous file: into a read-only directory (as
 * a non-root child, since root ignores directory permissions) and past a
 * file size limit (a real write error in the middle of the JSON). */
static void failed_save_keeps_the_previous_file(void **state)
{
    char dir[256], path[300];
    const char old_text[] = "{\"status\": \"ok\", \"fx\": 500}\n";
    int which;
    (void)state;
    make_dir(dir, sizeof(dir));
    snprintf(path, sizeof(path), "%s/camera.json", dir);
    for (which = 0; which < 2; which++) {
        pid_t pid;
        int status;
        char *text;
        FILE *f = fopen(path, "w");
        fputs(old_text, f);
        fclose(f);
        chmod(path, 0644);
        chmod(dir, which == 0 ? 0555 : 0700);
        pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            rectcal_result_t r = ok_result();
            result_json_info_t info = {640, 480, NAMES, 3, NULL, NULL, NULL, 0.0, NULL, 0, 0};
            atomic_step_t step;
            struct rlimit rl = {200, 200};
            int e;
            if (which == 0 && geteuid() == 0 && (setgid(65534) < 0 || setuid(65534) < 0))
                _exit(10);
            if (which == 1) {
                signal(SIGXFSZ, SIG_IGN);
                setrlimit(RLIMIT_FSIZE, &rl);
            }
            e = result_json_save(path, &r, &info, &step);
            fprintf(stderr, "child %d: %d (%s) at %s\n", which, e, strerror(-e),
                    atomic_step_name(step));
            _exit(e == (which == 0 ? -EACCES : -EFBIG) ? 0 : 11);
        }
        assert_int_equal(waitpid(pid, &status, 0), pid);
        chmod(dir, 0700);
        assert_true(WIFEXITED(status));
        assert_int_equal(WEXITSTATUS(status), 0);
        text = slurp(path);
        assert_string_equal(text, old_text);
        free(text);
    }
    unlink(path);
    assert_int_equal(rmdir(dir), 0); /* empty: no temporary file left */
}

/*
 * A refined result whose leave-one-view-out check dropped view 0: the
 * message names it and its ratio, "dropped_views" and "dropped" (its
 * reason, left-out numbers, its rms under the calibration and its pose,
 * as "holdout" has them), the warning, and every view's left_out_* keys.
 */
static void a_dropped_view_is_named_with_its_reason(void **state)
{
    rectcal_result_t r = ok_result();
    result_json_info_t info = {640, 480, NAMES, 3, NULL, NULL, NULL, 0.0, NULL, 0, 0};
    char *text;
    json_value_t *j;
    const json_value_t *d, *v, *w;
    int i, found = 0;
    (void)state;
    r.method = RECTCAL_METHOD_REFINED;
    r.views[1].has_pose = 1;
    for (i = 0; i < 3; i++) {
        r.views[i].left_out_rms_px = i == 0 ? 0.90625 : 0.125;
        r.views[i].left_out_noise_px = 0.125;
        r.views[i].left_out_ratio = r.views[i].left_out_rms_px / 0.125;
    }
    r.views[0].rms_px = 0.90625;
    r.views[0].n_points = 30;
    r.left_out_checked = 1;
    r.dropped_views = 1u << 0;
    r.warnings = 1u << RECTCAL_WARN_DROPPED_VIEW;
    text = to_json(&r, &info);
    j = parse_or_fail(text);
    print_message("%s", text);
    assert_non_null(strstr(str(j, "message"), "calibrated from 2 of 3 views; dropped left02"));
    assert_non_null(strstr(str(j, "message"), "7.2 times their noise"));
    assert_int_equal(json_get(j, "left_out_checked")->type, JSON_BOOL);
    assert_near(json_get(j, "left_out_checked")->number, 1, 0, "left_out_checked");
    d = json_get(j, "dropped_views");
    assert_non_null(d);
    assert_int_equal(d->count, 1);
    assert_string_equal(json_at(d, 0)->string, "left02");
    d = json_get(j, "dropped");
    assert_non_null(d);
    assert_int_equal(d->count, 1);
    v = json_at(d, 0);
    assert_string_equal(str(v, "name"), "left02");
    assert_string_equal(str(v, "reason"), "disagrees_with_others");
    assert_non_null(strstr(str(v, "message"), "misses it by 0.906 px rms, 7.2 times"));
    assert_near(num(v, "left_out_ratio"), 7.25, 0, "left_out_ratio");
    assert_near(num(v, "left_out_rms"), 0.90625, 0, "left_out_rms");
    assert_near(num(v, "left_out_noise_px"), 0.125, 0, "left_out_noise_px");
    assert_near(num(v, "rms"), 0.90625, 0, "rms under the calibration");
    assert_near(num(v, "n_points"), 30, 0, "n_points");
    assert_non_null(json_get(v, "pose"));
    w = json_get(j, "warnings");
    for (i = 0; w && i < w->count; i++)
        found += strcmp(str(json_at(w, i), "code"), "dropped_view") == 0;
    assert_int_equal(found, 1);
    for (i = 0; i < 3; i++) {
        v = json_at(json_get(j, "views"), i);
        assert_near(num(v, "left_out_ratio"), r.views[i].left_out_ratio, 0, "per view ratio");
        assert_int_equal(json_get(v, "dropped")->type, JSON_BOOL);
        assert_near(json_get(v, "dropped")->number, i == 0, 0, "per view dropped");
    }
    json_free(j);
    free(text);

    /* Not checked: no left_out keys at all, and no "dropped". */
    r = ok_result();
    r.method = RECTCAL_METHOD_REFINED;
    text = to_json(&r, &info);
    j = parse_or_fail(text);
    assert_null(json_get(j, "dropped"));
    assert_null(json_get(json_at(json_get(j, "views"), 0), "left_out_ratio"));
    assert_near(json_get(j, "left_out_checked")->number, 0, 0, "left_out_checked");
    json_free(j);
    free(text);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ok_result_has_every_key_of_the_schema),
        cmocka_unit_test(the_jackknife_sigma_sits_beside_the_jacobian_one),
        cmocka_unit_test(underdetermined_names_the_sigma_that_decided),
        cmocka_unit_test(disagreeing_views_are_named_with_the_spread),
        cmocka_unit_test(ambiguous_result_lists_every_candidate),
        cmocka_unit_test(not_converged_advises_more_rounds_only_at_the_round_limit),
        cmocka_unit_test(a_dropped_view_is_named_with_its_reason),
        cmocka_unit_test(error_names_the_view_and_side_and_omits_numbers),
        cmocka_unit_test(every_status_gives_valid_json),
        cmocka_unit_test(nan_and_inf_never_reach_the_output),
        cmocka_unit_test(tool_errors_carry_file_and_line),
        cmocka_unit_test(extra_keys_are_added_by_callback),
        cmocka_unit_test(saved_file_is_the_json_with_mode_0644),
        cmocka_unit_test(failed_save_keeps_the_previous_file),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
