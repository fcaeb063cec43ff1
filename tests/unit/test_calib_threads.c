/*
 * test_calib_threads.c: calib.h's thread-safety promise. Engines in
 * separate memory solve concurrently, since the library keeps no state of
 * its own: four threads, each with its own engine, released together by a
 * barrier, solve the same four noisy, distorted scenes (the default,
 * refined method: the robust stage, the views' jackknife) in different
 * orders, twice each, and every result must carry the same bits as the
 * same solve run alone first (status, intrinsics, k, rms, sigmas).
 * A race shows only when two threads meet in it: a scratch array of the
 * refinement made static (lib/refine.c view_information) was caught in 2
 * of 3 runs; the deterministic guard on global state is make cross-check's
 * data = bss = 0 for every object.
 */
#include "testutil.h"

#include <pthread.h>

#include "calib_scenes.h"

#define N_SCENES 4
#define N_THREADS 4
#define ROUNDS 20

typedef struct {
    scene_t s;
    cs_obs_t o;
    rectcal_result_t ref;
} case_t;

static case_t cases[N_SCENES];
static pthread_barrier_t start;

typedef struct {
    int id;
    int mismatches;
    int failed_setup;
    rectcal_result_t r;
} worker_t;

/* The fields a caller reads, bit for bit (no tolerance: the same code on
 * the same inputs in other memory must give the same doubles). */
static int same_result(const rectcal_result_t *a, const rectcal_result_t *b)
{
    return a->status == b->status && memcmp(&a->cam, &b->cam, sizeof(a->cam)) == 0 &&
           memcmp(a->dist.k, b->dist.k, sizeof(a->dist.k)) == 0 &&
           memcmp(&a->rms_px, &b->rms_px, sizeof(double)) == 0 &&
           memcmp(&a->sigma, &b->sigma, sizeof(a->sigma)) == 0 &&
           memcmp(&a->sigma_jackknife, &b->sigma_jackknife, sizeof(a->sigma_jackknife)) == 0 &&
           a->refine_iterations == b->refine_iterations && a->warnings == b->warnings;
}

static void *work(void *arg)
{
    worker_t *w = arg;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    cs_engine_t e;
    int k, i;
    if (!cs_engine(&e, 5, 50))
        w->failed_setup = 1;
    pthread_barrier_wait(&start);
    if (w->failed_setup)
        return NULL;
    for (k = 0; k < ROUNDS * N_SCENES; k++) {
        case_t *c = &cases[(k + w->id) % N_SCENES]; /* each thread its own order */
        i = (int)(c - cases);
        rectcal_calib_solve(e.calib, &w->r, c->o.views, c->s.n_views, c->s.width, c->s.height,
                            &p);
        if (!same_result(&w->r, &c->ref)) {
            printf("thread %d, scene %d: fx %.17g (alone %.17g), status %s (%s)\n", w->id, i,
                   w->r.cam.fx, c->ref.cam.fx, rectcal_status_name(w->r.status),
                   rectcal_status_name(c->ref.status));
            w->mismatches++;
        }
    }
    cs_engine_free(&e);
    return NULL;
}

static void engines_in_separate_memory_solve_concurrently(void **state)
{
    static worker_t workers[N_THREADS];
    pthread_t th[N_THREADS];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    cs_engine_t e;
    scene_rng_t rng;
    int i, ok = 0;
    (void)state;

    assert_non_null(cs_engine(&e, 5, 50));
    for (i = 0; i < N_SCENES; i++) {
        case_t *c = &cases[i];
        scene_rng_seed(&rng, 7100 + (uint64_t)i);
        cs_random_scene(&c->s, &rng, 5, 0);
        c->s.dist.n = 1;
        c->s.dist.k[0] = 0.05;
        c->s.noise = SCENE_NOISE_GAUSSIAN;
        c->s.noise_px = 0.3;
        assert_int_equal(cs_sample(&c->o, &c->s, 7100 + (uint64_t)i), 0);
        rectcal_calib_solve(e.calib, &c->ref, c->o.views, c->s.n_views, c->s.width,
                            c->s.height, &p);
        printf("scene %d alone: %s, fx %.6f (true %.6f), has_jackknife %d\n", i,
               rectcal_status_name(c->ref.status), c->ref.cam.fx, c->s.cam.fx,
               c->ref.has_jackknife);
        ok += c->ref.status == RECTCAL_OK;
    }
    cs_engine_free(&e);
    /* the comparison means something only when the solves do real work */
    assert_true(ok >= N_SCENES - 1);

    assert_int_equal(pthread_barrier_init(&start, NULL, N_THREADS), 0);
    for (i = 0; i < N_THREADS; i++) {
        workers[i].id = i;
        assert_int_equal(pthread_create(&th[i], NULL, work, &workers[i]), 0);
    }
    for (i = 0; i < N_THREADS; i++)
        assert_int_equal(pthread_join(th[i], NULL), 0);
    pthread_barrier_destroy(&start);
    for (i = 0; i < N_THREADS; i++) {
        assert_int_equal(workers[i].failed_setup, 0);
        printf("thread %d: %d of %d solves differ from the solve alone\n", i,
               workers[i].mismatches, ROUNDS * N_SCENES);
        assert_int_equal(workers[i].mismatches, 0);
    }
    for (i = 0; i < N_SCENES; i++)
        cs_free(&cases[i].o);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(engines_in_separate_memory_solve_concurrently),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
