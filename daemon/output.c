/*
 * output.c: the calibration files of a finished session (see output.h).
 *
 * PREFIX.json goes through result_json_save (the tool's writer), with the
 * daemon's own keys added by the extra callback: where the frames came
 * from. The OpenCV and ROS YAML files come from tools/common/calfile.h
 * once it is on main; until then only the JSON is written (README says so).
 */
#include "output.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "atomic.h"
#include "result_json.h"

static void source_keys(json_writer_t *w, const rectcal_result_t *r, const result_json_info_t *info)
{
    const out_meta_t *m = info->extra_ctx;
    (void)r;
    json_key(w, "source");
    json_begin_object(w);
    json_kv_str(w, "backend", m->backend);
    json_kv_str(w, "requested", m->source);
    if (m->info) {
        if (m->info->path[0])
            json_kv_str(w, "path", m->info->path);
        if (m->info->driver[0])
            json_kv_str(w, "driver", m->info->driver);
        if (m->info->card[0])
            json_kv_str(w, "card", m->info->card);
        if (m->info->bus[0])
            json_kv_str(w, "bus", m->info->bus);
        json_kv_str(w, "pixel_format", cap_format_name(m->info->format));
    }
    json_end_object(w);
    json_kv_str(w, "camera_name", m->camera_name);
    json_kv_str(w, "writer", "rectcald " RECTCAL_VERSION_STRING);
}

int out_write(const out_meta_t *m, const ses_t *ses, char *msg, size_t msg_size)
{
    const char *names[RECTCAL_MAX_VIEWS];
    result_json_info_t info;
    atomic_step_t failed = ATOMIC_STEP_NONE;
    char path[4096];
    int i, n = ses_n_views(ses), rc;

    for (i = 0; i < n; i++)
        names[i] = ses_view_name(ses, i);
    memset(&info, 0, sizeof(info));
    info.width = ses_width(ses);
    info.height = ses_height(ses);
    info.view_names = names;
    info.n_names = n;
    info.extra = source_keys;
    info.extra_ctx = (void *)m;

    if ((size_t)snprintf(path, sizeof(path), "%s.json", m->prefix) >= sizeof(path)) {
        snprintf(msg, msg_size, "cannot write %s.json: the name is too long", m->prefix);
        return -ENAMETOOLONG;
    }
    rc = result_json_save(path, ses_result(ses), &info, &failed);
    if (rc != 0) {
        snprintf(msg, msg_size, "cannot write %s: %s: %s", path, atomic_step_name(failed),
                 strerror(-rc));
        return rc;
    }
    snprintf(msg, msg_size, "%s", path);
    return 0;
}
