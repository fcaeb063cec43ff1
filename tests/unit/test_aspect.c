/*
 * test_aspect.c: the aspect-ratio parser every --aspect and rectcald's
 * aspect key share (tools/common/aspect.h): numbers, W:H and the paper
 * presets give |AB|/|BC| exactly; anything else is refused and leaves the
 * output untouched.
 */
#include "testutil.h"

#include "aspect.h"

static void every_form_gives_ab_over_bc(void **state)
{
    static const struct {
        const char *text;
        double want;
    } cases[] = {
        {"1.41421", 1.41421},
        {".75", 0.75},
        {"16:9", 16.0 / 9.0},
        {"6:8", 0.75},
        {"8.5:11", 8.5 / 11.0},
        {"a4", 1.4142135623730951},
        {"a3", 1.4142135623730951},
        {"a5-landscape", 1.4142135623730951},
        {"a4-portrait", 1.0 / 1.4142135623730951},
        {"letter", 11.0 / 8.5},
        {"letter-portrait", 1.0 / (11.0 / 8.5)}, /* -portrait: 1 / the preset */
        {"legal", 14.0 / 8.5},
        {"legal-portrait", 1.0 / (14.0 / 8.5)},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        double got = -1;
        if (aspect_parse(cases[i].text, &got) != 0)
            fail_msg("'%s' refused", cases[i].text);
        /* Exact: the parser divides the numbers it was given, nothing more. */
        assert_near(got, cases[i].want, 0, cases[i].text);
    }
}

static void anything_else_is_refused_and_leaves_the_output_alone(void **state)
{
    static const char *bad[] = {"", "0", "-1.5", "nan", "inf", "0x1p1", "1,5", "a4 ", " a4",
                                "A4", "a4-sideways", "a6", "letters", "16:", ":9", "16:0",
                                "0:9", "-16:9", "16:9:1", "16/9", "1e999", "1e-320:1e300",
                                "portrait"};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        double got = 42;
        if (aspect_parse(bad[i], &got) == 0)
            fail_msg("'%s' accepted as %.17g", bad[i], got);
        assert_near(got, 42, 0, "output untouched");
    }
    assert_int_equal(aspect_parse(NULL, NULL), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_form_gives_ab_over_bc),
        cmocka_unit_test(anything_else_is_refused_and_leaves_the_output_alone),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
