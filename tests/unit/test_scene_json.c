/*
 * test_scene_json.c: the scene file of DESIGN.md. The bundled paper scene
 * reads to exactly scene_paper(); writer -> reader gives the same scene;
 * the renderer's "render" settings stay reachable; and every bad scene is
 * refused with its file, line and what to fix.
 */
#include "testutil.h"

#include <string.h>

#include "scene_json.h"

static void paper_scene_file_is_the_papers_scene(void **state)
{
    char path[512];
    scene_file_t sf;
    scene_t ref;
    int i, j;
    (void)state;
    snprintf(path, sizeof(path), "%s/scenes/paper.json", testdata_dir());
    if (scene_file_load(&sf, path) != SCENE_FILE_OK)
        fail_msg("%s", sf.err);
    scene_paper(&ref);
    assert_near(sf.scene.cam.fx, ref.cam.fx, 0, "fx");
    assert_near(sf.scene.cam.fy, ref.cam.fy, 0, "fy");
    assert_near(sf.scene.cam.u0, ref.cam.u0, 0, "u0");
    assert_near(sf.scene.cam.v0, ref.cam.v0, 0, "v0");
    assert_int_equal(sf.scene.width, ref.width);
    assert_int_equal(sf.scene.height, ref.height);
    assert_int_equal(sf.scene.dist.n, ref.dist.n);
    assert_near(sf.scene.dist.k[0], ref.dist.k[0], 0, "k1");
    assert_near(sf.scene.dist.k[1], ref.dist.k[1], 0, "k2");
    assert_near(sf.scene.ab, ref.ab, 0, "|AB|");
    assert_near(sf.scene.bc, ref.bc, 0, "|BC|");
    assert_int_equal(sf.scene.n_views, ref.n_views);
    for (i = 0; i < ref.n_views; i++)
        for (j = 0; j < 3; j++) {
            assert_near(sf.scene.angles_deg[i][j], ref.angles_deg[i][j], 0, "angle");
            assert_near(sf.scene.T[i][j], ref.T[i][j], 0, "T");
        }
    assert_int_equal(sf.scene.points_per_side, ref.points_per_side);
    assert_int_equal(sf.scene.noise, SCENE_NOISE_NONE);
    assert_int_equal(sf.scene.inverse, RECTCAL_INVERSE_NEWTON);
    assert_int_equal((int)sf.scene.seed, 0);
    assert_string_equal(sf.names[0], "1");
    assert_string_equal(sf.names[1], "2");
    scene_file_free(&sf);
}

static const char GOOD[] =
    "{\"camera\": {\"fx\": 800, \"fy\": 790.5, \"u0\": 320, \"v0\": 240, \"width\": 640,"
    " \"height\": 480},\n"
    " \"k\": [-0.1],\n"
    " \"rectangle\": [2.97, 2.1],\n"
    " \"views\": [{\"name\": \"left\", \"angles_deg\": [10, 30, -20], \"T\": [0.1, 0, 6]},\n"
    "            {\"angles_deg\": [-80, -25, 35], \"T\": [0, 0.2, 5.5]}],\n"
    " \"points_per_side\": 40,\n"
    " \"noise\": {\"type\": \"gaussian\", \"amplitude\": 0.3},\n"
    " \"seed\": 9007199254740992,\n"
    " \"inverse\": \"paper15\",\n"
    " \"render\": {\"blur\": 1.5, \"target\": \"paper\"}}\n";

static void writer_then_reader_gives_the_same_scene(void **state)
{
    scene_file_t a, b;
    char *text = NULL;
    size_t len = 0;
    FILE *f;
    json_writer_t w;
    (void)state;
    if (scene_file_parse(&a, GOOD, strlen(GOOD), "good.json") != SCENE_FILE_OK)
        fail_msg("%s", a.err);
    assert_string_equal(a.names[0], "left");
    assert_string_equal(a.names[1], "2");
    assert_int_equal(a.scene.dist.n, 1);
    assert_true(a.scene.seed == 9007199254740992ull);
    f = open_memstream(&text, &len);
    json_init(&w, f, 1);
    json_begin_object(&w);
    scene_json_write_members(&w, &a.scene, (const char(*)[OBS_NAME_MAX])a.names);
    json_end_object(&w);
    assert_int_equal(json_finish(&w), 0);
    fclose(f);
    if (scene_file_parse(&b, text, len, "written.json") != SCENE_FILE_OK)
        fail_msg("%s\n%s", b.err, text);
    /* Everything but the render settings, which the writer leaves to the renderer. */
    assert_int_equal(memcmp(&a.scene, &b.scene, sizeof(a.scene)), 0);
    assert_int_equal(memcmp(a.names, b.names, sizeof(a.names)), 0);
    free(text);
    scene_file_free(&a);
    scene_file_free(&b);
}

static void render_settings_stay_reachable_for_the_renderer(void **state)
{
    scene_file_t sf;
    const json_value_t *r;
    (void)state;
    assert_int_equal(scene_file_parse(&sf, GOOD, strlen(GOOD), "good.json"), SCENE_FILE_OK);
    r = json_get(sf.root, "render");
    assert_non_null(r);
    assert_near(json_get(r, "blur")->number, 1.5, 0, "render.blur");
    assert_int_equal(json_get(r, "blur")->line, 10);
    assert_string_equal(json_get(r, "target")->string, "paper");
    scene_file_free(&sf);
    assert_null(sf.root);
}

/* Replaces the first occurrence of from in GOOD by to. */
static char *edit(const char *from, const char *to)
{
    const char *at = strstr(GOOD, from);
    char *out;
    if (!at)
        fail_msg("'%s' is not in the good scene", from);
    out = malloc(strlen(GOOD) + strlen(to) + 1);
    memcpy(out, GOOD, (size_t)(at - GOOD));
    strcpy(out + (at - GOOD), to);
    strcat(out, at + strlen(from));
    return out;
}

static void bad_scenes_are_refused_naming_file_and_line(void **state)
{
    static const struct {
        const char *from, *to;
        int line;
        const char *says;
    } cases[] = {
        {"\"fx\": 800", "\"fx\": -800", 1, "camera.fx must be a number > 0 (pixels); got -800"},
        {"\"fx\": 800, ", "", 1, "camera needs the key 'fx'"},
        {"\"fy\": 790.5", "\"fy\": \"790\"", 1, "camera.fy must be a number; got a string"},
        {"\"width\": 640", "\"width\": 640.5", 1, "camera.width must be an integer from 1"},
        {"\"height\": 480", "\"height\": 480, \"skew\": 0", 1, "unknown key 'skew' in camera"},
        {" \"k\": [-0.1],", " \"k\": [-0.1, 0.2, 0.3],", 2, "k must be an array of 0 to 2 numbers"},
        {" \"k\": [-0.1],", " \"k\": [-0.1, true],", 2, "k[1] must be a number; got a boolean"},
        {"[2.97, 2.1]", "[2.97, 0]", 3, "rectangle is [|AB|, |BC|], two lengths > 0"},
        {"[2.97, 2.1]", "[2.97]", 3, "rectangle must be an array of 2 numbers"},
        {"\"T\": [0.1, 0, 6]", "\"T\": [0.1, 0, -6]", 4, "views[0].T[2] must be > 0"},
        {"\"T\": [0.1, 0, 6]", "\"T\": [0.1, 0]", 4, "views[0].T must be an array of 3 numbers"},
        {"{\"angles_deg\": [-80", "{\"name\": \"left\", \"angles_deg\": [-80", 5,
         "views[1] is named 'left' like views[0]"},
        {"\"name\": \"left\"", "\"name\": \"le ft\"", 4, "views[0].name must be a string"},
        {"{\"angles_deg\": [-80, -25, 35], ", "{", 5, "views[1] needs the key 'angles_deg'"},
        {"\"T\": [0, 0.2, 5.5]}", "\"T\": [0, 0.2, 5.5], \"R\": 1}", 5, "unknown key 'R' in views[1]"},
        {"\"points_per_side\": 40", "\"points_per_side\": 1", 6,
         "points_per_side must be an integer from 2"},
        {"\"gaussian\"", "\"laplace\"", 7, "noise.type must be \"none\", \"uniform\" or \"gaussian\""},
        {"\"amplitude\": 0.3", "\"amplitude\": -0.3", 7, "noise.amplitude must be a number >= 0"},
        {"9007199254740992", "9007199254740994", 8, "seed must be an integer from 0"},
        {"\"paper15\"", "\"exact\"", 9, "inverse must be \"newton\" or \"paper15\""},
        {" \"seed\"", " \"seeds\"", 8, "unknown key 'seeds' in the scene; the keys are camera, k"},
        {" \"seed\": 9007199254740992,", " \"k\": [],", 8, "key 'k' in the scene appears twice (also line 2)"},
        {"\"views\": [{\"name\": \"left\", \"angles_deg\": [10, 30, -20], \"T\": [0.1, 0, 6]},\n"
         "            {\"angles_deg\": [-80, -25, 35], \"T\": [0, 0.2, 5.5]}]",
         "\"views\": []", 4, "views must hold 1 to 32 views; it has 0"},
        {" \"points_per_side\": 40,\n", "", 1, "needs the key 'points_per_side'"},
        {"\"target\": \"paper\"}}", "\"target\": \"paper\"}", 11, "not valid JSON"},
        {"[2.97, 2.1]", "[2.97, 2.1,]", 3, "not valid JSON: bad number or unexpected token"},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        char *text = edit(cases[i].from, cases[i].to), prefix[64];
        scene_file_t sf;
        scene_file_status_t st = scene_file_parse(&sf, text, strlen(text), "s.json");
        if (st != SCENE_FILE_PARSE)
            fail_msg("case %zu accepted:\n%s", i, text);
        print_message("case %zu: %s\n", i, sf.err);
        snprintf(prefix, sizeof(prefix), "s.json:%d: ", cases[i].line);
        if (strncmp(sf.err, prefix, strlen(prefix)) != 0)
            fail_msg("case %zu: expected the prefix \"%s\": %s", i, prefix, sf.err);
        assert_int_equal(sf.err_line, cases[i].line);
        if (!strstr(sf.err, cases[i].says))
            fail_msg("case %zu: message lacks \"%s\": %s", i, cases[i].says, sf.err);
        assert_null(sf.root);
        scene_file_free(&sf);
        free(text);
    }
}

static void missing_scene_file_is_an_io_error(void **state)
{
    scene_file_t sf;
    (void)state;
    assert_int_equal(scene_file_load(&sf, "/nonexistent.json"), SCENE_FILE_IO);
    assert_string_equal(sf.err,
                        "/nonexistent.json: cannot open: No such file or directory; check the path");
    scene_file_free(&sf);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(paper_scene_file_is_the_papers_scene),
        cmocka_unit_test(writer_then_reader_gives_the_same_scene),
        cmocka_unit_test(render_settings_stay_reachable_for_the_renderer),
        cmocka_unit_test(bad_scenes_are_refused_naming_file_and_line),
        cmocka_unit_test(missing_scene_file_is_an_io_error),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
