/*
 * daemon_testutil.h: what the daemon's fault tests share: a recording of
 * flat grey frames for rectcald's replay source, written where the test
 * wants it (no rectangle in them: the loop runs, judges and finds none).
 */
#ifndef RECTCAL_DAEMON_TESTUTIL_H
#define RECTCAL_DAEMON_TESTUTIL_H

#include <stdio.h>
#include <string.h>

#include "image.h"
#include "testutil.h"

/* dir/name: a w x h PGM of grey level 100. */
static inline void tu_put_flat_pgm(const char *dir, const char *name, int w, int h)
{
    char path[160];
    image_t img;
    snprintf(path, sizeof(path), "%s/%s", dir, name);
    assert_int_equal(image_alloc(&img, w, h, 1), IMAGE_OK);
    memset(img.data, 100, img.stride * (size_t)h);
    assert_int_equal(image_write(path, IMAGE_FORMAT_PNM, &img, 0, NULL, 0), IMAGE_OK);
    image_free(&img);
}

#endif /* RECTCAL_DAEMON_TESTUTIL_H */
