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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ros_file_plumb_bob_for_a_mild_lens),
        cmocka_unit_test(ros_file_rational_for_the_paper_lens),
        cmocka_unit_test(numbers_round_trip_and_look_like_floats),
        cmocka_unit_test(ambiguous_and_nonfinite_results_are_not_written),
        cmocka_unit_test(folding_distortion_has_no_opencv_form),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
