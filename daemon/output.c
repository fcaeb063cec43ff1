/*
 * output.c: the calibration files of a finished session (see output.h),
 * written by calfile_write (tools/common/calfile.h, the tool's writer):
 * PREFIX.yaml, PREFIX.ros.yaml and PREFIX.json, atomically as a set. The JSON
 * gets the daemon's own "capture" key (what the frames came from) through
 * the extra callback.
 */
#include "output.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "atomic.h"
#include "calfile.h"
#include "config.h"
#include "dlog.h"
#include "result_json.h"

static void capture_keys(json_writer_t *w, const rectcal_result_t *r,
                         const result_json_info_t *info)
{
    const out_meta_t *m = info->extra_ctx;
    (void)r;
    json_key(w, "capture");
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
}

int out_write(const out_meta_t *m, const ses_t *ses, char *msg, size_t msg_size)
{
    const char *names[RECTCAL_MAX_VIEWS];
    result_json_info_t info;
    calfile_meta_t meta;
    calfile_opencv_t ocv;
    char source[400], summary[300];
    int i, n = ses_n_views(ses), rc;

    for (i = 0; i < n; i++)
        names[i] = ses_view_name(ses, i);
    memset(&info, 0, sizeof(info));
    info.view_names = names;
    info.n_names = n;
    info.extra = capture_keys;
    info.extra_ctx = (void *)m;

    /* "v4l2 /dev/video0 (HD Webcam)": what the files say they are for */
    snprintf(source, sizeof(source), "%s %s%s%s%s", m->backend,
             m->info && m->info->path[0] ? m->info->path : m->source,
             m->info && m->info->card[0] ? " (" : "", m->info ? m->info->card : "",
             m->info && m->info->card[0] ? ")" : "");
    memset(&meta, 0, sizeof(meta));
    meta.width = ses_width(ses);
    meta.height = ses_height(ses);
    meta.camera_name = m->camera_name;
    meta.source = source;
    meta.tool = "rectcald " RECTCAL_VERSION_STRING;

    memset(&ocv, 0, sizeof(ocv));
    rc = calfile_write(m->prefix, ses_result(ses), &info, &meta, &ocv, msg, msg_size);
    if (rc != 0) {
        /* what to do about it, as the tool says it ("; create the directory
         * first, or check the path"); nothing to add for a refused result */
        const char *hint = atomic_hint(rc);
        char unit[CFG_STR_MAX + 80];
        size_t len = strlen(msg);
        cfg_systemd_hint(-rc, m->prefix, unit, sizeof(unit));
        if (*hint && len < msg_size)
            snprintf(msg + len, msg_size - len, "; %s%s", hint, unit);
        return rc;
    }
    calfile_opencv_summary(summary, sizeof(summary), &ocv);
    dlog(ocv.meets ? DLOG_INFO : DLOG_WARNING, "%s", summary);
    snprintf(msg, msg_size, "%s.yaml, %s.ros.yaml, %s.json", m->prefix, m->prefix, m->prefix);
    return 0;
}
