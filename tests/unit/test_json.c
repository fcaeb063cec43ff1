/*
 * test_json.c: the shared JSON writer never prints NaN and escapes
 * strings; the reader is strict and names the line of an error.
 */
#include "testutil.h"

#include <string.h>

#include "json.h"

static void writer_omits_nonfinite_numbers(void **state)
{
    char buf[512] = {0};
    FILE *f = fmemopen(buf, sizeof(buf), "w");
    json_writer_t w;
    double xs[2] = {1.0, NAN};
    (void)state;
    json_init(&w, f, 0);
    json_begin_object(&w);
    json_kv_num(&w, "a", 0.5);
    json_kv_num(&w, "nan", NAN);
    json_kv_num(&w, "inf", INFINITY);
    json_kv_nums(&w, "xs", xs, 2);
    json_kv_str(&w, "s", "q\"\\\n");
    json_key(&w, "arr");
    json_begin_array(&w);
    json_int(&w, 1);
    json_int(&w, 2);
    json_end_array(&w);
    json_end_object(&w);
    assert_int_equal(json_finish(&w), 0);
    fclose(f);
    assert_string_equal(buf, "{\"a\":0.5,\"s\":\"q\\\"\\\\\\n\",\"arr\":[1,2]}\n");
}

static void reader_round_trips_writer_output(void **state)
{
    const char *text = "{\n \"camera\": {\"fx\": 600, \"u0\": 4.5e2},\n \"views\": [[1, -2.5], []],"
                       " \"name\": \"a\\u00e9\", \"ok\": true, \"none\": null}";
    char err[128];
    json_value_t *v = json_parse(text, strlen(text), err, sizeof(err));
    (void)state;
    assert_non_null(v);
    assert_near(json_get(json_get(v, "camera"), "u0")->number, 450.0, 0, "u0");
    assert_int_equal(json_get(v, "views")->count, 2);
    assert_near(json_at(json_at(json_get(v, "views"), 0), 1)->number, -2.5, 0, "views[0][1]");
    assert_string_equal(json_get(v, "name")->string, "a\xc3\xa9");
    assert_int_equal(json_get(v, "none")->type, JSON_NULL);
    assert_null(json_get(v, "missing"));
    json_free(v);
}

static void reader_rejects_what_json_does_not_allow(void **state)
{
    static const char *bad[] = {"{\"a\": NaN}", "[1,]",      "{\"a\" 1}", "[01]",  "[1.]",
                                "[-]",          "\"abc",     "[1] x",      "{a: 1}", "[1e999]",
                                "",             "[\"\\x\"]", "[infinity]"};
    char err[128];
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        json_value_t *v = json_parse(bad[i], strlen(bad[i]), err, sizeof(err));
        if (v)
            fail_msg("accepted bad JSON: %s", bad[i]);
        assert_true(strncmp(err, "line ", 5) == 0);
    }
}

static void reader_names_the_line_of_an_error(void **state)
{
    const char *text = "{\n\"a\": 1,\n\"b\": [1, 2,\n]\n}";
    char err[128];
    (void)state;
    assert_null(json_parse(text, strlen(text), err, sizeof(err)));
    assert_true(strncmp(err, "line 4:", 7) == 0);
}

static void reader_caps_nesting(void **state)
{
    char text[300];
    char err[128];
    (void)state;
    memset(text, '[', 200);
    text[200] = '\0';
    assert_null(json_parse(text, strlen(text), err, sizeof(err)));
    assert_non_null(strstr(err, "nesting"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(writer_omits_nonfinite_numbers),
        cmocka_unit_test(reader_round_trips_writer_output),
        cmocka_unit_test(reader_rejects_what_json_does_not_allow),
        cmocka_unit_test(reader_names_the_line_of_an_error),
        cmocka_unit_test(reader_caps_nesting),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
