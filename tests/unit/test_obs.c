/*
 * test_obs.c: the observation file grammar of DESIGN.md, rule by rule.
 * Every bad file is refused with the file name, the line of the fault and
 * a message that says what is wrong; every good form is read to the exact
 * values; and writer -> reader gives back the same bits.
 *
 * Bad cases mark the line the error must name with a leading '@' (removed
 * before parsing), so the expected line numbers cannot drift from the text.
 */
#include "testutil.h"

#include <errno.h>
#include <string.h>

#include "obs.h"
#include "scene.h"

#define HEAD "rectcal-obs 1\nimage 640 480\n"
#define SIDES                                                                                \
    "side AB 2\n0 0\n10 0\nside BC 2\n10 0\n10 10\nside CD 2\n10 10\n0 10\nside DA 2\n0 10\n" \
    "0 0\n"
#define VIEW(name) "view " name "\n" SIDES

/* Parses text (with its '@' marker removed) as file "t.obs" into set. */
static obs_status_t parse(obs_set_t *set, const char *text, const char *name, obs_error_t *err,
                          int *marked_line)
{
    char *buf = malloc(strlen(text) + 1);
    const char *p;
    char *o = buf;
    int line = 1;
    FILE *f;
    obs_status_t st;
    assert_non_null(buf);
    *marked_line = 0;
    for (p = text; *p; p++) {
        if (*p == '@' && (p == text || p[-1] == '\n')) {
            *marked_line = line;
            continue;
        }
        if (*p == '\n')
            line++;
        *o++ = *p;
    }
    *o = '\0';
    f = fmemopen(buf, strlen(buf) ? strlen(buf) : 1, "r");
    assert_non_null(f);
    if (!strlen(buf))
        fgetc(f); /* fmemopen refuses size 0: read the one byte away */
    st = obs_read_stream(set, f, name, err);
    fclose(f);
    free(buf);
    return st;
}

typedef struct {
    const char *text;
    const char *says; /* a phrase the message must contain */
} bad_t;

static void check_bad(const bad_t *cases, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        obs_set_t set;
        obs_error_t err;
        int line;
        char prefix[64];
        obs_status_t st;
        obs_init(&set);
        st = parse(&set, cases[i].text, "t.obs", &err, &line);
        if (st != OBS_ERR_PARSE)
            fail_msg("case %zu: accepted (status %d): %s", i, (int)st, cases[i].text);
        if (line == 0)
            fail_msg("case %zu has no '@' marker", i);
        print_message("case %zu: %s\n", i, err.message);
        if (err.line != line)
            fail_msg("case %zu: line: got %d, expected %d (%s)", i, err.line, line, err.message);
        assert_string_equal(err.file, "t.obs");
        snprintf(prefix, sizeof(prefix), "t.obs:%d: ", line);
        if (strncmp(err.message, prefix, strlen(prefix)) != 0)
            fail_msg("case %zu: message does not start with \"%s\": %s", i, prefix, err.message);
        if (!strstr(err.message, cases[i].says))
            fail_msg("case %zu: message lacks \"%s\": %s", i, cases[i].says, err.message);
        assert_int_equal(set.n_views, 0);
        obs_free(&set);
    }
}

/* ---- the header ---------------------------------------------------------- */

static void header_must_come_first_with_version_1(void **state)
{
    static const bad_t cases[] = {
        {"@hello\n", "expected the header 'rectcal-obs 1'"},
        {"@image 640 480\nrectcal-obs 1\n", "expected the header"},
        {"@rectcal-obs 2\n" HEAD, "version 2 is not supported"},
        {"@rectcal-obs\n", "the header is 'rectcal-obs <version>'"},
        {"@rectcal-obs 1 x\n", "the header is"},
        {"@rectcal-obs one\n", "the header is"},
        {"# only a comment\n@\n", "no header"},
    };
    obs_set_t set;
    obs_error_t err;
    int line;
    (void)state;
    check_bad(cases, sizeof(cases) / sizeof(cases[0]));
    obs_init(&set);
    assert_int_equal(parse(&set, "", "t.obs", &err, &line), OBS_ERR_PARSE);
    assert_int_equal(err.line, 1);
    assert_non_null(strstr(err.message, "t.obs:1: the file is empty"));
    obs_free(&set);
}

/* ---- image ----------------------------------------------------------------- */

static void image_comes_once_before_the_first_view(void **state)
{
    static const bad_t cases[] = {
        {"rectcal-obs 1\n@view a\n" SIDES, "'view' before 'image'"},
        {HEAD "@image 640 480\n" VIEW("a"), "a second 'image' line"},
        {HEAD VIEW("a") "@image 640 480\n", "a second 'image' line"},
        {"rectcal-obs 1\n@image 640\n", "'image' needs the width and height"},
        {"rectcal-obs 1\n@image 0 480\n", "two integers from 1"},
        {"rectcal-obs 1\n@image -640 480\n", "two integers"},
        {"rectcal-obs 1\n@image 640.0 480\n", "two integers"},
        {"rectcal-obs 1\n@image 640 480 3\n", "two integers"},
        {"rectcal-obs 1\n@image 640 4800000000000\n", "two integers"},
        {"rectcal-obs 1\n# no image yet\n@\n", "ends before 'image"},
        {HEAD "\n@\n", "has no view"},
    };
    (void)state;
    check_bad(cases, sizeof(cases) / sizeof(cases[0]));
}

/* ---- views ------------------------------------------------------------------ */

static void view_names_are_valid_and_unique(void **state)
{
    static const bad_t cases[] = {
        {HEAD "@view a/b\n" SIDES, "view name 'a/b' is not valid"},
        {HEAD "@view \n" SIDES, "'view' needs a name"},
        {HEAD "@view a b\n" SIDES, "extra text after 'view a'"},
        {HEAD "@view caf\xc3\xa9\n" SIDES, "is not valid"},
        {HEAD "@view "
              "abcdefghijklmnopqrstuvwxyzabcdefghijklmnopqrstuvwxyzabcdefghijkl\n" SIDES,
         "at most 63"},
        {HEAD VIEW("a") "@view a\n" SIDES, "view name 'a' is already used (t.obs:3)"},
    };
    (void)state;
    check_bad(cases, sizeof(cases) / sizeof(cases[0]));
}

/* ---- sides ------------------------------------------------------------------- */

static void sides_come_in_order_once_each_with_n_at_least_2(void **state)
{
    static const bad_t cases[] = {
        {HEAD "view a\n@side BC 2\n", "expected 'side AB <n>' for view 'a'"},
        {HEAD "view a\nside AB 2\n0 0\n1 0\n@side CD 2\n", "expected 'side BC <n>'"},
        {HEAD "view a\nside AB 2\n0 0\n1 0\n@side AB 2\n", "in the order AB, BC, CD, DA"},
        {HEAD "view a\n@side AB 1\n0 0\n", "an integer from 2"},
        {HEAD "view a\n@side AB 2.0\n", "point count"},
        {HEAD "view a\n@side AB -3\n", "point count"},
        {HEAD "view a\n@side AB\n", "point count"},
        {HEAD "view a\n@side AB 1000001\n", "point count"},
        {HEAD "view a\n@side ab 2\n", "expected 'side AB <n>'"},
        {HEAD "@side AB 2\n", "'side' before 'view'"},
        {HEAD VIEW("a") "@side AB 2\n0 0\n1 1\n", "a fifth side"},
        {HEAD "view a\nside AB 2\n0 0\n1 0\n@view b\n" SIDES, "view 'a' (line 3) ends after side AB"},
        {HEAD "view a\nside AB 3\n0 0\n1 0\n@side BC 2\n", "side AB of view 'a' has 2 of the 3"},
        {HEAD "view a\nside AB 2\n0 0\n1 0\n@2 0\nside BC 2\n", "more points than the 2"},
        {HEAD "view a\n" SIDES "@5 5\n", "side DA of view 'a' has more points"},
        {HEAD "view a\nside AB 2\n0 0\n1 0\nside BC 2\n@1 0\n", "the file ends inside view 'a': side BC has 1 of the 2"},
        {HEAD "view a\nside AB 2\n0 0\n@1 0\n", "ends inside view 'a' (line 3) before side BC"},
        {HEAD "view a\nside AB 3\n0 0\n1 0\n@image 640 480\n", "has 2 of the 3"},
    };
    (void)state;
    check_bad(cases, sizeof(cases) / sizeof(cases[0]));
}

/* ---- points and numbers -------------------------------------------------------- */

static void points_are_two_c_locale_numbers(void **state)
{
    static const bad_t cases[] = {
        {HEAD "view a\nside AB 2\n@nan 1\n", "'nan' is not a finite C-locale decimal"},
        {HEAD "view a\nside AB 2\n@NaN 1\n", "'NaN'"},
        {HEAD "view a\nside AB 2\n@1 inf\n", "'inf'"},
        {HEAD "view a\nside AB 2\n@1 -infinity\n", "'-infinity'"},
        {HEAD "view a\nside AB 2\n@0x1p3 1\n", "'0x1p3'"},
        {HEAD "view a\nside AB 2\n@1,5 2\n", "'1,5'"},
        {HEAD "view a\nside AB 2\n@1e999 2\n", "'1e999'"},
        {HEAD "view a\nside AB 2\n@1.5.2 2\n", "not a finite"},
        {HEAD "view a\nside AB 2\n@- 2\n", "not a finite"},
        {HEAD "view a\nside AB 2\n@1e 2\n", "not a finite"},
        {HEAD "view a\nside AB 2\n@. 2\n", "not a finite"},
        {HEAD "view a\nside AB 2\n@1 2e+\n", "'2e+'"},
        {HEAD "view a\nside AB 2\n@1 2 3\n", "expected a point 'u v' (two numbers, one point per line)"},
        {HEAD "view a\nside AB 2\n@1\n", "expected a point 'u v'"},
        {HEAD "view a\nside AB 2\n@1 2 # a trailing comment\n", "comments must be on their own line"},
        {HEAD "@12 3\n", "a point outside any side"},
        {HEAD "@bogus line\n", "unknown line starting 'bogus'"},
    };
    static const struct {
        const char *tok;
        double value;
    } good[] = {{"1", 1.0},     {"-2.", -2.0},    {".5", 0.5},       {"+3e2", 300.0},
                {"1E-3", 1e-3}, {"007", 7.0},     {"-0", -0.0},      {"1e-400", 0.0},
                {"2.5e+1", 25}, {"123.25", 123.25}};
    static const char *rejected[] = {"", "+", "e5", "1e", "0x10", "nan", "inf", "1,0", "1 ", "1_0",
                                     "١"};
    size_t i;
    (void)state;
    check_bad(cases, sizeof(cases) / sizeof(cases[0]));
    for (i = 0; i < sizeof(good) / sizeof(good[0]); i++) {
        double v = 99;
        if (!obs_parse_number(good[i].tok, &v))
            fail_msg("refused '%s'", good[i].tok);
        assert_near(v, good[i].value, 0, good[i].tok);
    }
    for (i = 0; i < sizeof(rejected) / sizeof(rejected[0]); i++) {
        double v;
        if (obs_parse_number(rejected[i], &v))
            fail_msg("accepted '%s' as %g", rejected[i], v);
    }
}

/* A comment after data on any line is named as what it is (obs.h: comments
 * are whole lines), not as a malformed count, size or header. */
static void trailing_comments_are_refused_as_comments(void **state)
{
    static const bad_t cases[] = {
        {"@rectcal-obs 1 # c\n", "text after the data ('# c'): comments must be on their own line"},
        {"rectcal-obs 1\n@image 640 480 # c\n", "('# c'): comments must be on their own line"},
        {"rectcal-obs 1\n@image 640 480 #c\n", "('#c'): comments must be on their own line"},
        {HEAD "@view a # the left one\n", "('# the left one'): comments must be on their own"},
        {HEAD "view a\n@side AB 60 # c\n", "('# c'): comments must be on their own line"},
        {HEAD "view a\n@side AB 2\t# c\r\n", "('# c'): comments must be on their own line"},
        {HEAD "view a\nside AB 2\n@1 2#x\n", "('#x'): comments must be on their own line"},
    };
    (void)state;
    check_bad(cases, sizeof(cases) / sizeof(cases[0]));
}

/* ---- good files ------------------------------------------------------------------ */

static void blank_lines_comments_tabs_and_crlf_are_accepted(void **state)
{
    const char *text = "# written by hand\n\n  # indented comment\nrectcal-obs 1\r\n"
                       "image\t800  600 \r\n\n"
                       "view left-02.a_b\n"
                       "side AB 3\n1.5 -2.\n  .25\t+3e2\n# between points\n7 8\n"
                       "side BC 2\n1 2\n3 4\n\n"
                       "side CD 2\n5 6\n7 8\n"
                       "side DA 2\n9 10\n11 12\n"
                       "view 2\n" SIDES;
    obs_set_t set;
    obs_error_t err;
    int line;
    (void)state;
    obs_init(&set);
    assert_int_equal(parse(&set, text, "good.obs", &err, &line), OBS_OK);
    assert_int_equal(set.width, 800);
    assert_int_equal(set.height, 600);
    assert_int_equal(set.n_views, 2);
    assert_string_equal(set.names[0], "left-02.a_b");
    assert_string_equal(set.names[1], "2");
    assert_int_equal(set.views[0].n[0], 3);
    assert_near(set.views[0].pts[0][0], 1.5, 0, "u of AB[0]");
    assert_near(set.views[0].pts[0][1], -2.0, 0, "v of AB[0]");
    assert_near(set.views[0].pts[0][2], 0.25, 0, "u of AB[1]");
    assert_near(set.views[0].pts[0][3], 300.0, 0, "v of AB[1]");
    assert_near(set.views[0].pts[3][3], 12.0, 0, "v of DA[1]");
    assert_int_equal(set.origins[0].line, 7);
    assert_int_equal(set.origins[1].line, 23);
    assert_int_equal(obs_max_points_per_side(&set), 3);
    obs_free(&set);
}

/* ---- several files in one call ------------------------------------------------------ */

static void files_of_one_call_share_the_image_and_keep_names_unique(void **state)
{
    obs_set_t set;
    obs_error_t err;
    int line;
    (void)state;
    obs_init(&set);
    assert_int_equal(parse(&set, HEAD VIEW("a") VIEW("b"), "one.obs", &err, &line), OBS_OK);
    assert_int_equal(parse(&set, HEAD "\n" VIEW("c"), "two.obs", &err, &line), OBS_OK);
    assert_int_equal(set.n_views, 3);
    assert_int_equal(set.n_files, 2);

    /* Another frame size: refused, naming both files and lines. */
    assert_int_equal(parse(&set, "rectcal-obs 1\nimage 800 600\n" VIEW("d"), "three.obs", &err,
                           &line),
                     OBS_ERR_PARSE);
    print_message("%s\n", err.message);
    assert_string_equal(err.file, "three.obs");
    assert_int_equal(err.line, 2);
    assert_non_null(strstr(err.message, "image 800x600 differs from 640x480 in one.obs:2"));

    /* A name another file used: refused, naming where it was first used. */
    assert_int_equal(parse(&set, HEAD VIEW("d") VIEW("b"), "four.obs", &err, &line), OBS_ERR_PARSE);
    print_message("%s\n", err.message);
    assert_int_equal(err.line, 16);
    assert_non_null(strstr(err.message, "view name 'b' is already used (one.obs:16)"));

    /* The failed files left nothing behind. */
    assert_int_equal(set.n_views, 3);
    assert_int_equal(set.n_files, 2);
    assert_string_equal(set.names[2], "c");
    assert_int_equal(set.origins[2].file, 1);
    obs_free(&set);
}

static void nul_byte_is_refused_naming_its_line(void **state)
{
    static const char text[] = HEAD "view a\nside AB 2\n1\0002\n";
    obs_set_t set;
    obs_error_t err;
    FILE *f = fmemopen((void *)text, sizeof(text) - 1, "r");
    (void)state;
    obs_init(&set);
    assert_int_equal(obs_read_stream(&set, f, "t.obs", &err), OBS_ERR_PARSE);
    fclose(f);
    assert_int_equal(err.line, 5);
    assert_string_equal(err.message, "t.obs:5: NUL byte in the line; is this a text file?");
    obs_free(&set);
}

static void missing_file_is_an_io_error_naming_it(void **state)
{
    obs_set_t set;
    obs_error_t err;
    (void)state;
    obs_init(&set);
    assert_int_equal(obs_read_file(&set, "/nonexistent/x.obs", &err), OBS_ERR_IO);
    assert_int_equal(err.line, 0);
    assert_string_equal(err.file, "/nonexistent/x.obs");
    assert_string_equal(err.message,
                        "/nonexistent/x.obs: cannot open: No such file or directory; check the path");
    assert_int_equal(obs_read_file(&set, "/", &err), OBS_ERR_IO);
    print_message("%s\n", err.message);
    /* a directory opens but does not read: say what to give instead */
    assert_string_equal(err.message, "/: is a directory; name the observation file(s) (.obs)");
    assert_int_equal(set.n_views, 0);
    obs_free(&set);
}

/* ---- writer ---------------------------------------------------------------------------- */

/* A double from random bits: every exponent, sign, subnormals; never NaN or Inf. */
static double random_double(scene_rng_t *rng)
{
    uint64_t bits;
    double d;
    do {
        bits = (uint64_t)(scene_rng_uniform(rng) * 4294967296.0) << 32 |
               (uint64_t)(scene_rng_uniform(rng) * 4294967296.0);
        memcpy(&d, &bits, sizeof(d));
    } while (!isfinite(d));
    return d;
}

static char *write_to_buffer(int w, int h, const rectcal_view_t *views, const char *const *names,
                             int n, const char *comment, int *ret)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    assert_non_null(f);
    *ret = obs_write(f, w, h, views, names, n, comment);
    fclose(f);
    return buf;
}

static void writer_then_reader_gives_the_same_bits(void **state)
{
    enum { NV = 3, NP = 200 };
    static double pts[NV][4][2 * NP];
    rectcal_view_t views[NV];
    const char *names[NV] = {"one", "view.2", "3_x-y"};
    double specials[] = {-0.0, 0.0, 5e-324, -2.2250738585072014e-308, 1.7976931348623157e308,
                         0.1, 1.0 / 3.0, 123.25};
    scene_rng_t rng;
    obs_set_t set;
    obs_error_t err;
    FILE *f;
    char *text;
    int i, s, j, r;
    (void)state;
    scene_rng_seed(&rng, 20141115);
    for (i = 0; i < NV; i++)
        for (s = 0; s < 4; s++) {
            views[i].n[s] = 2 + (i * 4 + s) * 13 % (NP - 1);
            views[i].pts[s] = pts[i][s];
            for (j = 0; j < 2 * views[i].n[s]; j++)
                pts[i][s][j] = random_double(&rng);
        }
    memcpy(pts[0][0], specials, sizeof(specials));
    text = write_to_buffer(1920, 1080, views, names, NV, "made by test_obs\nsecond line", &r);
    assert_int_equal(r, 0);
    assert_true(strncmp(text, "# made by test_obs\n# second line\nrectcal-obs 1\nimage 1920 1080\n",
                        60) == 0);
    f = fmemopen(text, strlen(text), "r");
    obs_init(&set);
    assert_int_equal(obs_read_stream(&set, f, "mem.obs", &err), OBS_OK);
    fclose(f);
    assert_int_equal(set.n_views, NV);
    for (i = 0; i < NV; i++) {
        assert_string_equal(set.names[i], names[i]);
        for (s = 0; s < 4; s++) {
            assert_int_equal(set.views[i].n[s], views[i].n[s]);
            for (j = 0; j < 2 * views[i].n[s]; j++)
                if (memcmp(&set.views[i].pts[s][j], &pts[i][s][j], sizeof(double)) != 0)
                    fail_msg("view %d side %d coordinate %d: wrote %.17g, read %.17g", i, s, j,
                             pts[i][s][j], set.views[i].pts[s][j]);
        }
    }
    obs_free(&set);
    free(text);
}

static void writer_refuses_what_the_reader_would_refuse(void **state)
{
    double good[4] = {0, 0, 1, 1}, bad[4] = {0, 0, NAN, 1}, inf[4] = {0, 0, 1, -INFINITY};
    rectcal_view_t v = {{good, good, good, good}, {2, 2, 2, 2}};
    const char *name = "a", *badname = "a b";
    char *text;
    int r;
    (void)state;
    text = write_to_buffer(640, 480, &v, &name, 1, NULL, &r);
    assert_int_equal(r, 0);
    free(text);
    v.pts[2] = bad;
    text = write_to_buffer(640, 480, &v, &name, 1, NULL, &r);
    assert_int_equal(r, -EINVAL);
    assert_string_equal(text, ""); /* nothing written */
    free(text);
    v.pts[2] = inf;
    free(write_to_buffer(640, 480, &v, &name, 1, NULL, &r));
    assert_int_equal(r, -EINVAL);
    v.pts[2] = good;
    free(write_to_buffer(640, 480, &v, &badname, 1, NULL, &r));
    assert_int_equal(r, -EINVAL);
    v.n[1] = 1;
    free(write_to_buffer(640, 480, &v, &name, 1, NULL, &r));
    assert_int_equal(r, -EINVAL);
    v.n[1] = 2;
    free(write_to_buffer(0, 480, &v, &name, 1, NULL, &r));
    assert_int_equal(r, -EINVAL);
}

/* The observation files generated from the real sets (tools/corners2obs.sh)
 * read back with the views reference_calibration.json suggests. */
static void bundled_real_observation_files_parse(void **state)
{
    static const struct {
        const char *set;
        int width, height;
        const char *views2[2], *views3[3];
    } sets[] = {
        {"opencv-left", 640, 480, {"left02", "left05"}, {"left02", "left08", "left11"}},
        {"boofcv-sony-hx5v-chess", 640, 480, {"frame10", "frame12"},
         {"frame11", "frame12", "frame13"}},
        {"zhang-msr-1998", 640, 480, {"CalibIm3", "CalibIm5"}, {"CalibIm2", "CalibIm3", "CalibIm4"}},
        {"udacity-lane-camcal", 1280, 720, {"calibration13", "calibration9"},
         {"calibration13", "calibration2", "calibration9"}},
        {"mrpt-stereo-left", 1024, 768, {"0_left", "2_left"}, {"0_left", "2_left", "3_left"}},
    };
    size_t i;
    int n, v, s;
    (void)state;
    for (i = 0; i < sizeof(sets) / sizeof(sets[0]); i++)
        for (n = 2; n <= 3; n++) {
            char path[512];
            obs_set_t set;
            obs_error_t err;
            snprintf(path, sizeof(path), "%s/%s/%s-%d.obs", testdata_dir(), sets[i].set,
                     sets[i].set, n);
            obs_init(&set);
            if (obs_read_file(&set, path, &err) != OBS_OK)
                fail_msg("%s", err.message);
            assert_int_equal(set.width, sets[i].width);
            assert_int_equal(set.height, sets[i].height);
            assert_int_equal(set.n_views, n);
            for (v = 0; v < n; v++) {
                assert_string_equal(set.names[v], n == 2 ? sets[i].views2[v] : sets[i].views3[v]);
                /* Consecutive sides share their vertex (corners.json includes both). */
                for (s = 0; s < 4; s++) {
                    const rectcal_view_t *w = &set.views[v];
                    const double *end = w->pts[s] + 2 * (w->n[s] - 1), *start = w->pts[(s + 1) % 4];
                    assert_true(w->n[s] >= 4);
                    assert_near(end[0], start[0], 0, "shared vertex u");
                    assert_near(end[1], start[1], 0, "shared vertex v");
                }
            }
            obs_free(&set);
        }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(header_must_come_first_with_version_1),
        cmocka_unit_test(image_comes_once_before_the_first_view),
        cmocka_unit_test(view_names_are_valid_and_unique),
        cmocka_unit_test(sides_come_in_order_once_each_with_n_at_least_2),
        cmocka_unit_test(points_are_two_c_locale_numbers),
        cmocka_unit_test(trailing_comments_are_refused_as_comments),
        cmocka_unit_test(blank_lines_comments_tabs_and_crlf_are_accepted),
        cmocka_unit_test(files_of_one_call_share_the_image_and_keep_names_unique),
        cmocka_unit_test(nul_byte_is_refused_naming_its_line),
        cmocka_unit_test(missing_file_is_an_io_error_naming_it),
        cmocka_unit_test(writer_then_reader_gives_the_same_bits),
        cmocka_unit_test(writer_refuses_what_the_reader_would_refuse),
        cmocka_unit_test(bundled_real_observation_files_parse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
