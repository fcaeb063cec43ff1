/*
 * obs_set.h: a bundled observation set, tests/data/<set>/<set>-<which>.obs,
 * read with an engine sized for it (test_refine_real, test_joining), and
 * its views with the ends of every side cut off. Host-side (heap), for
 * tests.
 */
#ifndef OBS_SET_H
#define OBS_SET_H

#include <stdio.h>
#include <stdlib.h>

#include "obs.h"
#include "rectcal.h"
#include "testutil.h"

/* tests/data/<set>/<set>-<which>.obs into obs, and an engine sized for it
 * in *mem (the caller frees both). */
static inline rectcal_calib_t *read_set(obs_set_t *obs, void **mem, const char *set,
                                        const char *which)
{
    char path[512];
    obs_error_t err;
    rectcal_calib_t *c;
    size_t size;
    int maxp;
    snprintf(path, sizeof(path), "%s/%s/%s-%s.obs", testdata_dir(), set, set, which);
    obs_init(obs);
    if (obs_read_file(obs, path, &err) != OBS_OK)
        fail_msg("%s", err.message);
    maxp = obs_max_points_per_side(obs);
    size = rectcal_calib_size(obs->n_views, maxp);
    *mem = malloc(size);
    assert_non_null(*mem);
    c = rectcal_calib_init(*mem, size, obs->n_views, maxp);
    assert_non_null(c);
    return c;
}

/* cut[v]: obs's view v with its first and last point of every side cut
 * off (the points stay obs's). */
static inline void cut_side_ends(rectcal_view_t *cut, const obs_set_t *obs)
{
    int v, s;
    for (v = 0; v < obs->n_views; v++) {
        cut[v] = obs->views[v];
        for (s = 0; s < 4; s++) {
            cut[v].pts[s] = obs->views[v].pts[s] + 2;
            cut[v].n[s] = obs->views[v].n[s] - 2;
        }
    }
}

#endif /* OBS_SET_H */
