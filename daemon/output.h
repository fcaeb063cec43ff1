/*
 * output.h: the daemon's calibration files, written through the writers
 * the tool shares (tools/common: result_json.h, calfile.h, atomic.h), each
 * file replaced atomically so a failure leaves the previous one intact.
 * Module prefix: out_.
 */
#ifndef RECTCALD_OUTPUT_H
#define RECTCALD_OUTPUT_H

#include <stddef.h>

#include "capture.h"
#include "session.h"

typedef struct {
    const char *prefix;      /* out/camera: out/camera.json, ... */
    const char *camera_name; /* ROS camera_name */
    const char *backend;     /* "v4l2", "libcamera", "replay" */
    const char *source;      /* the device, camera id or replay directory asked for */
    const cap_info_t *info;  /* what was opened */
} out_meta_t;

/* Writes the files for a session that is done (ses_state SES_DONE), as a
 * set (calfile_write): all three new, or (a failure before the renames)
 * all three as they were. Returns 0 with the files' names in msg
 * ("out/camera.json, ..."), or -errno with "cannot write FILE: STEP:
 * REASON; none of the three files was replaced ..." in msg (calfile.h
 * lists the rarer outcomes after a rename failed). */
int out_write(const out_meta_t *m, const ses_t *ses, char *msg, size_t msg_size);

#endif /* RECTCALD_OUTPUT_H */
