/*
 * test_detect_io.c: detect_io_quad_distance, which `rectcal calibrate`
 * uses to count a pose held over several video frames once (same_view):
 * the largest corner distance under the best correspondence of labels, so
 * a relabelled detection of one pose (rotated or reflected A..D) is the
 * same view, and a real move is not.
 */
#include "testutil.h"

#include "detect_io.h"

static const double Q[4][2] = {{100, 80}, {420, 95}, {400, 330}, {120, 300}};

static void relabel(double out[4][2], const double in[4][2], int shift, int reflect)
{
    int i;
    for (i = 0; i < 4; i++) {
        int j = reflect ? (shift - i + 4) % 4 : (shift + i) % 4;
        out[i][0] = in[j][0];
        out[i][1] = in[j][1];
    }
}

static void the_same_quad_under_any_labelling_is_0_px_away(void **state)
{
    double r[4][2];
    int shift, reflect;
    (void)state;
    for (reflect = 0; reflect < 2; reflect++)
        for (shift = 0; shift < 4; shift++) {
            relabel(r, Q, shift, reflect);
            assert_near(detect_io_quad_distance(Q, (const double(*)[2])r), 0.0, 0.0,
                        "relabelled copy");
        }
}

static void the_distance_is_the_largest_corner_move(void **state)
{
    double r[4][2], t[4][2];
    (void)state;
    memcpy(r, Q, sizeof(r));
    r[2][0] += 0.6; /* C moves 1.0 px (0.6, 0.8), A 0.5 px */
    r[2][1] += 0.8;
    r[0][1] -= 0.5;
    assert_near(detect_io_quad_distance(Q, (const double(*)[2])r), 1.0, 1e-12, "C's move");
    relabel(t, (const double(*)[2])r, 1, 1); /* relabelled as well: the same */
    assert_near(detect_io_quad_distance(Q, (const double(*)[2])t), 1.0, 1e-12,
                "C's move, relabelled");
    memcpy(r, Q, sizeof(r));
    r[1][0] += 40.0; /* a real move of one corner */
    assert_near(detect_io_quad_distance(Q, (const double(*)[2])r), 40.0, 1e-12, "B's move");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_same_quad_under_any_labelling_is_0_px_away),
        cmocka_unit_test(the_distance_is_the_largest_corner_move),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
