/*
 * test_calfile.c: the calibration files (tools/common/calfile.h).
 *   - PREFIX.ros.yaml read back by a real YAML parser (libyaml), in ROS
 *     camera_info layout, every number a YAML 1.1 float that reads back
 *     bit-exact, and the same distortion form as the OpenCV file;
 *   - numbers formatted so they round-trip and always look like floats;
 *   - nothing is written for an ambiguous or non-finite result.
 * The OpenCV file is read by cv::FileStorage in tests/cv/test_calfile_yaml.cpp.
 */
#include "testutil.h"

#include <errno.h>
#include <regex.h>
#include <string.h>
#include <unistd.h>
#include <yaml.h>

#include "calfile.h"

static rectcal_result_t sample_result(double k1, double k2)
{
    rectcal_result_t r;
    memset(&r, 0, sizeof(r));
    r.status = RECTCAL_OK;
    r.method = RECTCAL_METHOD_REFINED;
    r.cam.fx = 600.0 + 1.0 / 3.0;
    r.cam.fy = 600.25;
    r.cam.u0 = 450.1;
    r.cam.v0 = 319.9;
    r.lambda = r.cam.fx / r.cam.fy;
    r.dist.n = 2;
    r.dist.k[0] = k1;
    r.dist.k[1] = k2;
    r.aspect = 0.75;
    r.n_views = 2;
    return r;
}

/* ---- a small libyaml document walker --------------------------------------- */

static yaml_node_t *map_get(yaml_document_t *doc, yaml_node_t *map, const char *key)
{
    yaml_node_pair_t *p;
    if (!map || map->type != YAML_MAPPING_NODE)
        return NULL;
    for (p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top; p++) {
        yaml_node_t *k = yaml_document_get_node(doc, p->key);
        if (k && k->type == YAML_SCALAR_NODE && strcmp((char *)k->data.scalar.value, key) == 0)
            return yaml_document_get_node(doc, p->value);
    }
    return NULL;
}

static const char *scalar(yaml_node_t *n)
{
    return (n && n->type == YAML_SCALAR_NODE) ? (const char *)n->data.scalar.value : NULL;
}

/* YAML 1.1's float resolver (yaml.org/type/float.html, the one PyYAML
 * uses): a plain scalar is a float only if it matches this. */
static int is_yaml11_float(const char *s)
{
    regex_t re;
    int ok;
    assert_int_equal(regcomp(&re, "^[-+]?([0-9][0-9_]*)?\\.[0-9.]*([eE][-+][0-9]+)?$",
                             REG_EXTENDED | REG_NOSUB),
                     0);
    ok = regexec(&re, s, 0, NULL, 0) == 0;
    regfree(&re);
    return ok;
}

/* A ROS matrix {rows, cols, data}: checks the shape, returns the values. */
static void ros_matrix(yaml_document_t *doc, yaml_node_t *root, const char *key, int rows,
                       int cols, double *out)
{
    yaml_node_t *m = map_get(doc, root, key), *data;
    yaml_node_item_t *it;
    int n = 0;
    if (!m)
        fail_msg("ROS file: no %s", key);
    assert_string_equal(scalar(map_get(doc, m, "rows")), rows == 1 ? "1" : "3");
    assert_int_equal(atoi(scalar(map_get(doc, m, "cols"))), cols);
    data = map_get(doc, m, "data");
    assert_non_null(data);
    assert_int_equal(data->type, YAML_SEQUENCE_NODE);
    for (it = data->data.sequence.items.start; it < data->data.sequence.items.top; it++) {
        const char *s = scalar(yaml_document_get_node(doc, *it));
        assert_non_null(s);
        if (!is_yaml11_float(s))
            fail_msg("ROS file: %s value '%s' is not a YAML 1.1 float", key, s);
        assert_true(n < rows * cols);
        out[n++] = strtod(s, NULL);
    }
    assert_int_equal(n, rows * cols);
}

static void ros_file_reads_back_with_libyaml(double k1, double k2, const char *model)
{
    char path[] = "/tmp/rectcal-ros-XXXXXX";
    int fd = mkstemp(path), i;
    FILE *f = fdopen(fd, "w+");
    rectcal_result_t r = sample_result(k1, k2);
    calfile_meta_t meta = {800, 600, "front: left", NULL, NULL, "2024-05-01T12:00:00Z", 0.0};
    calfile_opencv_t o;
    yaml_parser_t parser;
    yaml_document_t doc;
    yaml_node_t *root;
    double K[9], D[8], R[9], P[12];
    int nd;

    assert_int_equal(calfile_opencv_compute(&o, &r, 800, 600, 0.0), RECTCAL_OK);
    assert_int_equal(calfile_write_ros_yaml(f, &r, &o, &meta), 0);
    rewind(f);
    assert_true(yaml_parser_initialize(&parser));
    yaml_parser_set_input_file(&parser, f);
    if (!yaml_parser_load(&parser, &doc))
        fail_msg("libyaml: %s at line %d", parser.problem ? parser.problem : "?",
                 (int)parser.problem_mark.line + 1);
    root = yaml_document_get_root_node(&doc);
    assert_non_null(root);
    assert_string_equal(scalar(map_get(&doc, root, "image_width")), "800");
    assert_string_equal(scalar(map_get(&doc, root, "image_height")), "600");
    assert_string_equal(scalar(map_get(&doc, root, "camera_name")), "front: left");
    assert_string_equal(scalar(map_get(&doc, root, "distortion_model")), model);

    ros_matrix(&doc, root, "camera_matrix", 3, 3, K);
    assert_true(K[0] == r.cam.fx && K[4] == r.cam.fy && K[2] == r.cam.u0 && K[5] == r.cam.v0);
    assert_true(K[1] == 0.0 && K[3] == 0.0 && K[6] == 0.0 && K[7] == 0.0 && K[8] == 1.0);
    nd = o.fits[o.chosen].n_coeffs;
    ros_matrix(&doc, root, "distortion_coefficients", 1, nd, D);
    for (i = 0; i < nd; i++)
        if (D[i] != o.fits[o.chosen].coeffs[i])
            fail_msg("D[%d]: read %.17g, written %.17g", i, D[i], o.fits[o.chosen].coeffs[i]);
    ros_matrix(&doc, root, "rectification_matrix", 3, 3, R);
    for (i = 0; i < 9; i++)
        assert_true(R[i] == (i % 4 == 0 ? 1.0 : 0.0));
    ros_matrix(&doc, root, "projection_matrix", 3, 4, P);
    assert_true(P[0] == r.cam.fx && P[2] == r.cam.u0 && P[5] == r.cam.fy && P[6] == r.cam.v0 &&
                P[10] == 1.0 && P[3] == 0.0 && P[7] == 0.0 && P[11] == 0.0);
    printf("ROS file for k = (%g, %g): %s with %d coefficients, read back exactly\n", k1, k2,
           model, nd);
    yaml_document_delete(&doc);
    yaml_parser_delete(&parser);
    fclose(f);
    unlink(path);
}

static void ros_file_plumb_bob_for_a_mild_lens(void **state)
{
    (void)state;
    ros_file_reads_back_with_libyaml(0.05, 0.0, "plumb_bob");
}

/* The paper's k: plumb_bob is 0.14 px off, beyond the 0.02 px default, so
 * the ROS file carries rational_polynomial (8 coefficients), as the OpenCV
 * file does. */
static void ros_file_rational_for_the_paper_lens(void **state)
{
    (void)state;
    ros_file_reads_back_with_libyaml(0.25, 0.04, "rational_polynomial");
}

/* The summary line says the form, how close, and why not plumb_bob. */
static void summary_says_why(void **state)
{
    rectcal_result_t mild = sample_result(0.05, 0.0), strong = sample_result(0.25, 0.04);
    calfile_opencv_t o;
    char buf[256];
    (void)state;
    assert_int_equal(calfile_opencv_compute(&o, &mild, 800, 600, 0.0), RECTCAL_OK);
    calfile_opencv_summary(buf, sizeof(buf), &o);
    printf("%s\n", buf);
    assert_non_null(strstr(buf, "OpenCV: plumb_bob, within"));
    assert_null(strstr(buf, "strong"));
    assert_int_equal(calfile_opencv_compute(&o, &strong, 800, 600, 0.0), RECTCAL_OK);
    calfile_opencv_summary(buf, sizeof(buf), &o);
    printf("%s\n", buf);
    assert_non_null(strstr(buf, "rational_polynomial"));
    assert_non_null(strstr(buf, "strong lens"));
    assert_int_equal(calfile_opencv_compute(&o, &strong, 800, 600, 1e-12), RECTCAL_OK);
    calfile_opencv_summary(buf, sizeof(buf), &o);
    assert_non_null(strstr(buf, "NOT within the tolerance"));
}

/* ---- numbers ------------------------------------------------------------------- */

static void numbers_round_trip_and_look_like_floats(void **state)
{
    static const double vs[] = {600.0, 0.0, -0.0, 1.0 / 3.0, 0.1, 1e20, 1e-300, -2.5e-7,
                                123456789012345678.0, 5e-324};
    size_t i;
    char buf[40];
    (void)state;
    for (i = 0; i < sizeof(vs) / sizeof(vs[0]); i++) {
        calfile_format_real(buf, vs[i]);
        if (strtod(buf, NULL) != vs[i])
            fail_msg("'%s' does not read back as %.17g", buf, vs[i]);
        if (!is_yaml11_float(buf))
            fail_msg("'%s' is not a YAML 1.1 float", buf);
    }
    calfile_format_real(buf, 0.1);
    assert_string_equal(buf, "0.1"); /* the shortest form, not 0.10000000000000001 */
    calfile_format_real(buf, 600.0);
    assert_string_equal(buf, "600.0");
    calfile_format_real(buf, 1e20);
    assert_string_equal(buf, "1.0e+20");
}

/* ---- refusals ------------------------------------------------------------------- */

static void ambiguous_and_nonfinite_results_are_not_written(void **state)
{
    calfile_meta_t meta = {800, 600, NULL, NULL, NULL, NULL, 0.0};
    rectcal_result_t r = sample_result(0.1, 0.0);
    char msg[256];
    (void)state;
    assert_int_equal(calfile_check_result(&r, &meta, msg, sizeof(msg)), 0);
    r.status = RECTCAL_AMBIGUOUS;
    assert_int_equal(calfile_check_result(&r, &meta, msg, sizeof(msg)), -EINVAL);
    assert_non_null(strstr(msg, "ambiguous"));
    r = sample_result(0.1, 0.0);
    r.dist.k[1] = NAN;
    assert_int_equal(calfile_check_result(&r, &meta, msg, sizeof(msg)), -EINVAL);
    r = sample_result(0.1, 0.0);
    r.cam.fy = 0.0;
    assert_int_equal(calfile_check_result(&r, &meta, msg, sizeof(msg)), -EINVAL);
    r = sample_result(0.1, 0.0);
    meta.width = 0;
    assert_int_equal(calfile_check_result(&r, &meta, msg, sizeof(msg)), -EINVAL);
    assert_non_null(strstr(msg, "frame size"));
}

/* A distortion whose correction folds over inside the frame has no OpenCV
 * form: the fit says so, and the JSON section carries the reason. */
static void folding_distortion_has_no_opencv_form(void **state)
{
    rectcal_result_t r = sample_result(-0.5, 0.0);
    calfile_opencv_t o;
    char buf[512] = {0};
    FILE *f = fmemopen(buf, sizeof(buf), "w");
    json_writer_t w;
    (void)state;
    assert_int_equal(calfile_opencv_compute(&o, &r, 800, 600, 0.0), RECTCAL_ERR_DISTORTION_DOMAIN);
    json_init(&w, f, 0);
    json_begin_object(&w);
    calfile_opencv_json(&w, &o);
    json_end_object(&w);
    json_finish(&w);
    fclose(f);
    assert_non_null(strstr(buf, "\"status\":\"distortion_domain\""));
    assert_null(strstr(buf, "coefficients"));
}

/* ---- the three files and the loader ------------------------------------------------ */

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    long n;
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    rewind(f);
    buf = calloc(1, (size_t)n + 1);
    assert_int_equal(fread(buf, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    return buf;
}

static int exists(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f)
        fclose(f);
    return f != NULL;
}

static void writes_three_files_and_reads_the_json_back(void **state)
{
    char dir[] = "/tmp/rectcal-calfile-XXXXXX", prefix[64], path[80], msg[512];
    rectcal_result_t r = sample_result(0.25, 0.04);
    calfile_meta_t meta = {800, 600, "left", "solve paper.obs", NULL, "2024-05-01T12:00:00Z", 0};
    calfile_opencv_t o;
    calfile_calib_t c;
    json_value_t *j;
    const json_value_t *ocv;
    char *text;
    (void)state;
    assert_non_null(mkdtemp(dir));
    snprintf(prefix, sizeof(prefix), "%s/cam", dir);
    if (calfile_write(prefix, &r, NULL, &meta, &o, msg, sizeof(msg)) != 0)
        fail_msg("calfile_write: %s", msg);
    assert_int_equal(o.chosen, RECTCAL_OPENCV_RATIONAL);

    snprintf(path, sizeof(path), "%s.yaml", prefix);
    text = slurp(path);
    assert_non_null(text);
    assert_true(strncmp(text, "%YAML:1.0\n", 10) == 0);
    free(text);
    snprintf(path, sizeof(path), "%s.ros.yaml", prefix);
    assert_true(exists(path));

    /* The JSON: the result, the "opencv" key with both forms, the metadata. */
    snprintf(path, sizeof(path), "%s.json", prefix);
    text = slurp(path);
    j = json_parse(text, strlen(text), msg, sizeof(msg));
    assert_non_null(j);
    ocv = json_get(j, "opencv");
    assert_non_null(ocv);
    assert_string_equal(json_get(ocv, "chosen")->string, "rational_polynomial");
    assert_int_equal(json_get(json_get(ocv, "plumb_bob"), "coefficients")->count, 5);
    assert_int_equal(json_get(json_get(ocv, "rational_polynomial"), "coefficients")->count, 8);
    assert_near(json_get(json_get(ocv, "rational_polynomial"), "max_px")->number,
                o.fits[RECTCAL_OPENCV_RATIONAL].max_px, 0.0, "max_px in the JSON");
    assert_string_equal(json_get(j, "source")->string, "solve paper.obs");
    assert_string_equal(json_get(j, "camera_name")->string, "left");
    assert_string_equal(json_get(j, "date")->string, "2024-05-01T12:00:00Z");
    json_free(j);
    free(text);

    /* The loader gets back what was written, bit for bit. */
    if (calfile_read_json(&c, path, msg, sizeof(msg)) != 0)
        fail_msg("calfile_read_json: %s", msg);
    assert_int_equal(c.width, 800);
    assert_int_equal(c.height, 600);
    assert_true(c.cam.fx == r.cam.fx && c.cam.fy == r.cam.fy && c.cam.u0 == r.cam.u0 &&
                c.cam.v0 == r.cam.v0);
    assert_int_equal(c.dist.n, 2);
    assert_true(c.dist.k[0] == 0.25 && c.dist.k[1] == 0.04);
    assert_string_equal(c.source, "solve paper.obs");

    /* ... and refuses frames of another size, saying both sizes. */
    assert_int_equal(calfile_check_size(&c, path, "frame.png", 800, 600, msg, sizeof(msg)), 0);
    assert_int_equal(calfile_check_size(&c, path, "frame.png", 1600, 1200, msg, sizeof(msg)),
                     -EINVAL);
    printf("%s\n", msg);
    assert_non_null(strstr(msg, "800x600"));
    assert_non_null(strstr(msg, "1600x1200"));
    assert_non_null(strstr(msg, "frame.png"));

    remove(path);
    snprintf(path, sizeof(path), "%s.yaml", prefix);
    remove(path);
    snprintf(path, sizeof(path), "%s.ros.yaml", prefix);
    remove(path);
    rmdir(dir);
}

static void nothing_is_written_for_an_ambiguous_result(void **state)
{
    char dir[] = "/tmp/rectcal-calfile-XXXXXX", prefix[64], path[80], msg[512];
    rectcal_result_t r = sample_result(0.1, 0.0);
    calfile_meta_t meta = {800, 600, NULL, NULL, NULL, NULL, 0};
    (void)state;
    assert_non_null(mkdtemp(dir));
    snprintf(prefix, sizeof(prefix), "%s/cam", dir);
    r.status = RECTCAL_AMBIGUOUS;
    assert_int_equal(calfile_write(prefix, &r, NULL, &meta, NULL, msg, sizeof(msg)), -EINVAL);
    snprintf(path, sizeof(path), "%s.json", prefix);
    assert_false(exists(path));
    snprintf(path, sizeof(path), "%s.yaml", prefix);
    assert_false(exists(path));
    rmdir(dir);
}

/* An unwritable directory: the error names the file and the step. */
static void a_failed_write_names_the_file(void **state)
{
    char msg[512];
    rectcal_result_t r = sample_result(0.1, 0.0);
    calfile_meta_t meta = {800, 600, NULL, NULL, NULL, NULL, 0};
    (void)state;
    assert_true(calfile_write("/nonexistent-dir/cam", &r, NULL, &meta, NULL, msg, sizeof(msg)) <
                0);
    printf("%s\n", msg);
    assert_non_null(strstr(msg, "/nonexistent-dir/cam.yaml"));
    assert_non_null(strstr(msg, "create the temporary file"));
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* The loader refuses what is not a calibration, saying what it is. */
static void loader_refuses_what_is_not_a_calibration(void **state)
{
    static const struct {
        const char *text, *says;
    } cases[] = {
        {"{\"format\": \"rectcal-result 1\", \"status\": \"ambiguous\", \"image\": [800, 600]}",
         "ambiguous"},
        {"{\"format\": \"rectcal-result 1\", \"status\": \"parallel_sides\"}", "parallel_sides"},
        {"{\"camera_matrix\": [1, 0, 0]}", "not a rectcal calibration"},
        {"{\"format\": \"rectcal-result 1\", \"status\": \"ok\", \"fx\": 600, \"fy\": 600,"
         " \"u0\": 1, \"v0\": 1}",
         "image"},
        {"{\"format\": \"rectcal-result 1\", \"status\": \"ok\", \"image\": [800, 600],"
         " \"fx\": 600, \"u0\": 1, \"v0\": 1}",
         "fx, fy"},
        {"{\"format\": \"rectcal-result 1\", \"status\": \"ok\", \"image\": [800, 600],"
         " \"fx\": 600, \"fy\": 600, \"u0\": 1, \"v0\": 1, \"k\": [0.1, \"x\"]}",
         "finite numbers"},
        {"{\"format\": \"rectcal-result 1\",\n \"status\": ", "line 2"},
    };
    char path[] = "/tmp/rectcal-calib-XXXXXX", msg[512];
    calfile_calib_t c;
    size_t i;
    int fd = mkstemp(path);
    (void)state;
    assert_true(fd >= 0);
    close(fd);
    for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        write_text(path, cases[i].text);
        assert_int_equal(calfile_read_json(&c, path, msg, sizeof(msg)), -EINVAL);
        printf("%s\n", msg);
        if (!strstr(msg, cases[i].says) || !strstr(msg, path))
            fail_msg("case %d: message '%s' lacks '%s' or the path", (int)i, msg, cases[i].says);
    }
    unlink(path);
    assert_int_equal(calfile_read_json(&c, path, msg, sizeof(msg)), -ENOENT);
    assert_non_null(strstr(msg, "cannot read"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ros_file_plumb_bob_for_a_mild_lens),
        cmocka_unit_test(ros_file_rational_for_the_paper_lens),
        cmocka_unit_test(summary_says_why),
        cmocka_unit_test(numbers_round_trip_and_look_like_floats),
        cmocka_unit_test(ambiguous_and_nonfinite_results_are_not_written),
        cmocka_unit_test(folding_distortion_has_no_opencv_form),
        cmocka_unit_test(writes_three_files_and_reads_the_json_back),
        cmocka_unit_test(nothing_is_written_for_an_ambiguous_result),
        cmocka_unit_test(a_failed_write_names_the_file),
        cmocka_unit_test(loader_refuses_what_is_not_a_calibration),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
