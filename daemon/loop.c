/*
 * loop.c: rectcald's event loop (see loop.h): the frame source with its
 * faults, the session, the files, signals, the control socket and the
 * service manager.
 */
#include "loop.h"

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ctl.h"
#include "dlog.h"
#include "notify.h"
#include "output.h"
#include "session.h"
#include "sig.h"
#include "tool_exit.h"

#define BACKOFF_FIRST_S 0.25 /* first wait before reopening a lost device */
#define SUMMARY_EVERY_S 10.0 /* progress line while no view gets judged */
#define REPLAY_WAIT_MS 100   /* longest a paced replay wait may hold the loop */
#define STATS_SAMPLES 8192   /* per-frame times kept for the median and p95 */
#define DRAIN_MAX 64         /* most frames taken from a live device per wakeup */

typedef enum { DEV_CLOSED, DEV_OPEN, DEV_ENDED } dev_state_t;

typedef struct {
    long frames;        /* dequeued */
    long processed;     /* converted, detected and judged */
    long dropped;       /* dequeued but superseded by a newer frame */
    long flagged;       /* the driver said damaged */
    long corrupt;       /* MJPEG that would not decode */
    long unreadable;    /* other conversion failures */
    long reopens;       /* device opened again after a loss */
    double proc_ms[STATS_SAMPLES]; /* ring of per-frame processing times, wall clock */
    double proc_cpu_ms[STATS_SAMPLES]; /* the same in this thread's CPU time */
    long n_proc;
    double proc_max_ms, proc_sum_ms;
    double cpu0_s, wall0_s;
} stats_t;

typedef struct {
    const cfg_t *cfg;
    const cap_ops_t *ops;

    notify_t ntf;
    long notify_failures; /* notifications the service manager did not take */
    int sig_fd;
    ctl_t ctl;

    cap_device_t *dev;
    cap_info_t info;
    dev_state_t dev_state;
    double reopen_at, backoff;
    long dev_frames; /* taken since the source was (re)opened */
    char last_open_error[320];
    int opened_once;

    ses_t *ses;
    int want_collect;   /* a recalibration was asked for before the session existed */
    uint8_t *scratch;   /* MJPEG decode target */
    size_t scratch_size;

    double deadline;     /* oneshot */
    double next_ping, ping_every;
    double next_summary;
    long window_frames, window_not_found;
    char last_reason[SES_MESSAGE_MAX];
    long found_moving;   /* since collecting began: frames found but not (yet) still */
    long views_judged;   /* and views judged (accepted or rejected) */
    char files[600];     /* what the last write produced, or why it failed */
    int written;         /* files written at least once */

    int done, exit_code;
    stats_t st;
} loop_t;

static double clock_s(clockid_t id)
{
    struct timespec t;
    clock_gettime(id, &t);
    return (double)t.tv_sec + t.tv_nsec * 1e-9;
}

static double now_s(void) { return clock_s(CLOCK_MONOTONIC); }

static void finish(loop_t *L, int code)
{
    if (!L->done) {
        L->done = 1;
        L->exit_code = code;
    }
}

/* Logs at 1, 10, 100, ... occurrences: bounded noise for per-frame faults. */
static int power_of_ten(long n)
{
    while (n >= 10 && n % 10 == 0)
        n /= 10;
    return n == 1;
}

static const char *source_path(const cfg_t *c)
{
    switch (c->source) {
    case CFG_SOURCE_REPLAY: return c->replay;
    case CFG_SOURCE_LIBCAMERA: return c->camera_id[0] ? c->camera_id : "first camera";
    default: return c->device;
    }
}

/* The last reason for a oneshot that gives up, for its "(last: ...)": when
 * the rectangle was found but never still for stable_frames frames, so no
 * view was ever judged, what to do about that (a recording with one frame
 * per pose, as `rectcal render` writes, is the usual case); else the last
 * verdict worth a line. */
static void last_reason(const loop_t *L, char *buf, size_t size)
{
    const cfg_t *c = L->cfg;
    if (L->views_judged == 0 && L->found_moving > 0)
        snprintf(buf, size, "no view judged: the rectangle was found in %ld frame%s but never held "
                 "still for stable_frames = %d frames in a row (corners within stable_px = %g px); "
                 "hold each pose still for %d frames%s", L->found_moving,
                 L->found_moving == 1 ? "" : "s", c->stable_frames,
                 c->stable_px, c->stable_frames,
                 c->source == CFG_SOURCE_REPLAY
                     ? ", or for a recording of one frame per pose (rectcal render) use "
                       "--set stable_frames=1"
                     : "");
    else
        snprintf(buf, size, "%s", L->last_reason[0] ? L->last_reason : "no frame judged");
}

/* ---- status, for the service manager and the control socket ---------- */

/* A notification that did not go out (notify_send never waits: a manager
 * that does not read gets -EAGAIN): said at 1, 10, 100, ... failures. */
static void notified(loop_t *L, int rc)
{
    if (rc == 0)
        return;
    L->notify_failures++;
    if (power_of_ten(L->notify_failures))
        dlog(DLOG_WARNING, "cannot notify the service manager: %s (%ld so far)", strerror(-rc),
             L->notify_failures);
}

static void status_line(const loop_t *L, char *buf, size_t size)
{
    const cfg_t *c = L->cfg;
    char advice[SES_MESSAGE_MAX];
    int n;
    if (L->dev_state == DEV_CLOSED && !L->ses) {
        snprintf(buf, size, "waiting for %.150s%s%.200s", source_path(c),
                 L->last_open_error[0] ? ": " : "", L->last_open_error);
        return;
    }
    if (!L->ses) {
        snprintf(buf, size, "starting");
        return;
    }
    switch (ses_state(L->ses)) {
    case SES_COLLECTING:
        n = snprintf(buf, size, "collecting: %d of %d views accepted%s", ses_n_views(L->ses),
                     c->views,
                     L->dev_state == DEV_OPEN    ? ""
                     : L->dev_state == DEV_ENDED ? " (the recording ended)"
                                                 : " (device away, reopening)");
        /* Collecting on after a solve that could not pin f down: what would help. */
        if (n > 0 && (size_t)n < size && ses_advice(L->ses, advice, sizeof(advice), NULL))
            snprintf(buf + n, size - (size_t)n, "; %s", advice);
        break;
    case SES_DONE:
    case SES_STOPPED:
        if (L->written)
            snprintf(buf, size, "calibrated: wrote %.300s", L->files);
        else if (L->files[0])
            snprintf(buf, size, "not written: %.300s", L->files);
        else
            snprintf(buf, size, "idle, no calibration yet: waiting for SIGHUP or recalibrate");
        break;
    case SES_FAILED:
        if (ses_advice(L->ses, advice, sizeof(advice), NULL))
            snprintf(buf, size, "calibration failed: %s", advice);
        else
            snprintf(buf, size, "calibration failed: %s",
                     rectcal_status_name(ses_result(L->ses)->status));
        break;
    }
}

#define STATUS_MAX (SES_MESSAGE_MAX + 400) /* a status line, advice included */

static void report_status(loop_t *L)
{
    char buf[STATUS_MAX];
    status_line(L, buf, sizeof(buf));
    notified(L, notify_status(&L->ntf, "%s", buf));
}

/* ---- the frame source ---------------------------------------------------- */

static void schedule_reopen(loop_t *L)
{
    L->dev_state = DEV_CLOSED;
    L->reopen_at = now_s() + L->backoff;
    L->backoff = fmin(L->backoff * 2, L->cfg->reopen_max_s);
}

static void close_device(loop_t *L)
{
    if (L->dev)
        L->ops->close(L->dev);
    L->dev = NULL;
}

static void device_lost(loop_t *L, const char *why)
{
    double wait = L->backoff;
    dlog(DLOG_WARNING, "%s %s lost: %s; reopening in %.2g s", L->ops->name, source_path(L->cfg),
         why, wait);
    close_device(L);
    schedule_reopen(L);
    report_status(L);
}

/* Session for the frames the source delivers: made at the first open;
 * remade when the size changes before any view was accepted; else kept,
 * and the frames of the other size are refused by it. */
static int ensure_session(loop_t *L)
{
    ses_params_t p;
    char err[256];
    if (L->ses && (ses_width(L->ses) == L->info.width && ses_height(L->ses) == L->info.height))
        return 0;
    if (L->ses) {
        if (ses_state(L->ses) != SES_COLLECTING || ses_n_views(L->ses) > 0) {
            dlog(DLOG_WARNING, "the source now delivers %dx%d frames, but this calibration is "
                 "for %dx%d: its frames will be refused", L->info.width, L->info.height,
                 ses_width(L->ses), ses_height(L->ses));
            return 0;
        }
        dlog(DLOG_INFO, "frame size changed from %dx%d to %dx%d before any view: starting over",
             ses_width(L->ses), ses_height(L->ses), L->info.width, L->info.height);
        ses_destroy(L->ses);
        L->ses = NULL;
    }
    ses_params_from_cfg(&p, L->cfg);
    L->ses = ses_create(&p, L->info.width, L->info.height, err, sizeof(err));
    if (!L->ses) {
        dlog(DLOG_ERROR, "cannot set up the session for %dx%d frames: %s", L->info.width,
             L->info.height, err);
        return -1;
    }
    if (!L->cfg->oneshot && !L->cfg->calibrate_on_start && !L->want_collect)
        ses_stop(L->ses);
    L->want_collect = 0;
    return 0;
}

static int ensure_scratch(loop_t *L)
{
    size_t need = (size_t)L->info.width * (size_t)L->info.height;
    uint8_t *p;
    if (L->info.format != CAP_FMT_MJPEG || need <= L->scratch_size)
        return 0;
    p = realloc(L->scratch, need);
    if (!p)
        return -1;
    L->scratch = p;
    L->scratch_size = need;
    return 0;
}

static void open_device(loop_t *L)
{
    cap_config_t cc;
    int rc;
    char why[320];

    memset(&cc, 0, sizeof(cc));
    memset(&L->info, 0, sizeof(L->info));
    cc.path = L->cfg->source == CFG_SOURCE_REPLAY ? L->cfg->replay : L->cfg->device;
    cc.camera_id = L->cfg->camera_id[0] ? L->cfg->camera_id : NULL;
    cc.width = L->cfg->width;
    cc.height = L->cfg->height;
    cc.format = L->cfg->format;
    cc.buffers = L->cfg->buffers;
    cc.fps = L->cfg->fps;

    rc = L->ops->open(&L->dev, &L->info, &cc);
    if (rc == 0) {
        rc = L->ops->start(L->dev);
        if (rc != 0)
            snprintf(why, sizeof(why), "%s", L->ops->error(L->dev));
    } else {
        L->dev = NULL;
        snprintf(why, sizeof(why), "%s", L->info.error[0] ? L->info.error : strerror(-rc));
    }
    if (rc != 0) {
        close_device(L);
        if (L->cfg->source == CFG_SOURCE_REPLAY) {
            dlog(DLOG_ERROR, "cannot open the recording %s: %s", L->cfg->replay, why);
            finish(L, EXIT_SOURCE);
            return;
        }
        /* Not a device node, no V4L2 device (/dev/null, a file), or a node
         * that does not capture (a metadata node): no retry will make it
         * one (capture.h: -ENOTTY). */
        if (rc == -ENOTTY) {
            dlog(DLOG_ERROR, "cannot open %s %s: %s; this is not a video capture device: give "
                 "--device the camera's node or its /dev/v4l/by-id link (v4l2-ctl "
                 "--list-devices lists them)", L->ops->name, source_path(L->cfg), why);
            finish(L, EXIT_SOURCE);
            return;
        }
        /* Said once per distinct error; the retries go to the debug log. */
        dlog(strcmp(why, L->last_open_error) ? DLOG_WARNING : DLOG_DEBUG,
             "cannot open %s %s: %s; retrying in %.2g s", L->ops->name, source_path(L->cfg), why,
             L->backoff);
        snprintf(L->last_open_error, sizeof(L->last_open_error), "%s", why);
        schedule_reopen(L);
        report_status(L);
        return;
    }
    L->dev_state = DEV_OPEN;
    L->dev_frames = 0;
    L->last_open_error[0] = '\0';
    if (L->opened_once)
        L->st.reopens++;
    dlog(DLOG_INFO, "%s %s %s: %dx%d %s%s%s%s", L->ops->name, L->opened_once ? "reopened" : "opened",
         L->info.path[0] ? L->info.path : source_path(L->cfg), L->info.width, L->info.height,
         cap_format_name(L->info.format), L->info.card[0] ? " (" : "", L->info.card,
         L->info.card[0] ? ")" : "");
    if (L->info.frames > 0)
        dlog(DLOG_INFO, "the recording has %d frames", L->info.frames);
    /* A recording cannot be asked for a size: its frames are its files'. */
    if (L->cfg->width && (L->cfg->width != L->info.width || L->cfg->height != L->info.height)) {
        if (L->cfg->source == CFG_SOURCE_REPLAY)
            dlog(DLOG_WARNING, "asked for %dx%d frames (width, height), but a recording plays at "
                 "the size of its files: %s's first frame is %dx%d, and the calibration will be "
                 "for that; drop width and height for a recording, or replay one of %dx%d "
                 "frames", L->cfg->width, L->cfg->height, L->cfg->replay, L->info.width,
                 L->info.height, L->cfg->width, L->cfg->height);
        else
            dlog(DLOG_WARNING, "asked for %dx%d frames; the source gives %dx%d", L->cfg->width,
                 L->cfg->height, L->info.width, L->info.height);
    }
    L->opened_once = 1;
    if (ensure_session(L) != 0) { /* it said why */
        finish(L, EXIT_INTERNAL);
        return;
    }
    if (ensure_scratch(L) != 0) {
        dlog(DLOG_ERROR, "out of memory for decoding %dx%d MJPEG frames", L->info.width,
             L->info.height);
        finish(L, EXIT_INTERNAL);
        return;
    }
    report_status(L);
}

/* ---- calibration outcome -------------------------------------------------- */

static void write_files(loop_t *L)
{
    out_meta_t m;
    int rc;
    m.prefix = L->cfg->output;
    m.camera_name = L->cfg->camera_name;
    m.backend = L->ops->name;
    m.source = source_path(L->cfg);
    m.info = &L->info;
    rc = out_write(&m, L->ses, L->files, sizeof(L->files));
    if (rc == 0) {
        L->written = 1;
        dlog(DLOG_INFO, "wrote %s", L->files);
        if (L->cfg->oneshot)
            finish(L, EXIT_OK);
    } else {
        L->written = 0;
        dlog(DLOG_ERROR, "%s%s", L->files, /* says which files are old, which new */
             L->cfg->oneshot ? "" : "; still running (SIGHUP or recalibrate to try again)");
        if (L->cfg->oneshot)
            finish(L, EXIT_OUTPUT);
    }
    ses_stop(L->ses);
    report_status(L);
}

static void session_failed(loop_t *L)
{
    rectcal_status_t s = ses_result(L->ses)->status;
    if (L->cfg->oneshot) {
        dlog(DLOG_ERROR, "calibration failed: %s", rectcal_status_str(s));
        finish(L, s == RECTCAL_AMBIGUOUS ? EXIT_AMBIGUOUS : EXIT_NO_SOLUTION);
        return;
    }
    dlog(DLOG_WARNING, "calibration failed: %s; starting over", rectcal_status_str(s));
    ses_restart(L->ses);
    L->found_moving = L->views_judged = 0;
    report_status(L);
}

static void recalibrate(loop_t *L, const char *why)
{
    if (!L->ses) {
        L->want_collect = 1;
        dlog(DLOG_INFO, "%s: will collect once the source is open", why);
        return;
    }
    ses_restart(L->ses);
    L->next_summary = now_s() + SUMMARY_EVERY_S;
    L->window_frames = L->window_not_found = 0;
    dlog(DLOG_INFO, "%s: collecting %d views", why, L->cfg->views);
    L->last_reason[0] = '\0';
    L->found_moving = L->views_judged = 0;
    /* A recording plays again from its start: the replay's "start over". */
    if (L->cfg->source == CFG_SOURCE_REPLAY && L->dev_state != DEV_CLOSED) {
        close_device(L);
        L->dev_state = DEV_CLOSED;
        L->reopen_at = now_s();
    }
    report_status(L);
}

/* ---- frames ---------------------------------------------------------------- */

static void record_time(stats_t *st, double ms, double cpu_ms)
{
    st->proc_cpu_ms[st->n_proc % STATS_SAMPLES] = cpu_ms;
    st->proc_ms[st->n_proc % STATS_SAMPLES] = ms;
    st->n_proc++;
    st->proc_sum_ms += ms;
    if (ms > st->proc_max_ms)
        st->proc_max_ms = ms;
}

static void judge_frame(loop_t *L, const cap_frame_t *f)
{
    rectcal_image_t img;
    ses_verdict_t v;
    char name[64];
    double t0, c0;
    int rc;

    if (f->error && f->name) {
        /* A recording's file that would not read (an empty, truncated or
         * foreign file): no driver to blame, and a recording is finite, so
         * each is named with what is wrong with it. */
        L->st.unreadable++;
        dlog(DLOG_WARNING, "frame %s skipped: %s", f->name, L->ops->error(L->dev));
        return;
    }
    if (f->error) {
        L->st.flagged++;
        if (power_of_ten(L->st.flagged))
            dlog(DLOG_WARNING, "frame %lu flagged as damaged by the driver, skipped (%ld so far)",
                 (unsigned long)f->sequence, L->st.flagged);
        return;
    }
    if (!L->ses || ses_state(L->ses) != SES_COLLECTING)
        return;
    t0 = now_s();
    c0 = clock_s(CLOCK_THREAD_CPUTIME_ID);
    rc = cap_frame_gray(&img, f, L->scratch, L->scratch_size);
    if (rc != 0) {
        long *count = rc == -EBADMSG ? &L->st.corrupt : &L->st.unreadable;
        ++*count;
        if (power_of_ten(*count))
            dlog(DLOG_WARNING, "frame %lu%s%s skipped: %s (%ld so far)", (unsigned long)f->sequence,
                 f->name ? " " : "", f->name ? f->name : "",
                 rc == -EBADMSG ? "corrupt or truncated MJPEG data" : strerror(-rc), *count);
        return;
    }
    if (f->name)
        snprintf(name, sizeof(name), "%s", f->name);
    else
        snprintf(name, sizeof(name), "frame %lu", (unsigned long)f->sequence);
    ses_process(L->ses, &v, &img, name);
    L->st.processed++;
    record_time(&L->st, (now_s() - t0) * 1e3, (clock_s(CLOCK_THREAD_CPUTIME_ID) - c0) * 1e3);

    L->window_frames++;
    if (v.code == SES_NOT_FOUND)
        L->window_not_found++;
    if (v.code == SES_NOT_FOUND || v.logged)
        snprintf(L->last_reason, sizeof(L->last_reason), "%s", v.message);
    if (v.code == SES_MOVING)
        L->found_moving++;
    else if (v.logged && v.code != SES_WRONG_SIZE)
        L->views_judged++;
    if (v.logged) {
        dlog(v.code == SES_WRONG_SIZE ? DLOG_WARNING : DLOG_INFO, "%s", v.message);
        L->next_summary = now_s() + SUMMARY_EVERY_S;
        L->window_frames = L->window_not_found = 0;
        report_status(L);
    } else {
        dlog(DLOG_DEBUG, "%s: %s", name, v.message);
    }
    if (ses_state(L->ses) == SES_DONE)
        write_files(L);
    else if (ses_state(L->ses) == SES_FAILED)
        session_failed(L);
}

/* Takes what the source has: from a live device every queued frame,
 * judging only the newest (older ones are stale by the time we look); from
 * a recording one frame. */
static void take_frames(loop_t *L, int live)
{
    cap_frame_t f, newest;
    int have = 0, rc, taken;
    /* Bounded, so a device that always has a frame cannot hold the loop. */
    for (taken = 0; taken < DRAIN_MAX; taken++) {
        memset(&f, 0, sizeof(f));
        rc = L->ops->dequeue(L->dev, &f);
        if (rc == -EINTR)
            continue;
        if (rc == -EAGAIN || rc == -EIO)
            break; /* nothing yet; or one transient driver error: carry on */
        if (rc == -ENODATA) {
            if (have)
                break;
            dlog(DLOG_INFO, "the recording ended after %ld frames", L->dev_frames);
            close_device(L);
            L->dev_state = DEV_ENDED;
            if (L->ses && ses_state(L->ses) == SES_COLLECTING) {
                if (L->cfg->oneshot) {
                    char why[SES_MESSAGE_MAX + 400];
                    last_reason(L, why, sizeof(why));
                    dlog(DLOG_ERROR, "the recording ended with %d of %d views accepted (last: %s)",
                         ses_n_views(L->ses), L->cfg->views, why);
                    finish(L, EXIT_SOURCE);
                } else {
                    dlog(DLOG_INFO, "%d of %d views accepted; SIGHUP or recalibrate plays the "
                         "recording again", ses_n_views(L->ses), L->cfg->views);
                }
            } else if (L->cfg->oneshot && !L->done) {
                finish(L, EXIT_SOURCE);
            }
            report_status(L);
            return;
        }
        if (rc != 0) {
            char why[240];
            snprintf(why, sizeof(why), "%s", rc == -ENODEV ? "the device went away"
                                                          : L->ops->error(L->dev));
            if (!why[0])
                snprintf(why, sizeof(why), "%s", strerror(-rc));
            device_lost(L, why);
            return;
        }
        L->st.frames++;
        L->dev_frames++;
        if (have) {
            L->st.dropped++;
            if (L->ops->requeue(L->dev, &newest) == -ENODEV) {
                device_lost(L, "the device went away");
                return;
            }
        }
        newest = f;
        have = 1;
        if (!live)
            break;
    }
    if (!have)
        return;
    L->backoff = BACKOFF_FIRST_S; /* the source works again */
    judge_frame(L, &newest);
    /* The gray view pointed into the buffer: requeue only after judging. */
    if (L->dev && L->ops->requeue(L->dev, &newest) == -ENODEV)
        device_lost(L, "the device went away");
}

/* ---- control socket ------------------------------------------------------- */

static int control(const char *cmd, char *reply, size_t size, void *ctx)
{
    loop_t *L = ctx;
    if (strcmp(cmd, "status") == 0) {
        char line[STATUS_MAX], fx[40] = "", advice[SES_MESSAGE_MAX], weak[64] = "";
        const rectcal_result_t *r = L->ses ? ses_result(L->ses) : NULL;
        rectcal_advice_t a;
        /* a result cleared by a restart is "ok" with no numbers: only a
         * calibration has fx > 0 */
        if (r && ses_state(L->ses) != SES_COLLECTING && r->status == RECTCAL_OK && r->cam.fx > 0)
            snprintf(fx, sizeof(fx), " fx=%.2f fy=%.2f", r->cam.fx, r->cam.fy);
        else if (r && ses_state(L->ses) != SES_COLLECTING && r->status == RECTCAL_OK)
            snprintf(fx, sizeof(fx), " calibration=none");
        /* the words are in status; advice= and weakest= are for programs */
        if (L->ses && ses_advice(L->ses, advice, sizeof(advice), &a))
            snprintf(weak, sizeof(weak), " weakest=%s advice=%s", rectcal_param_name(r->weakest),
                     rectcal_advice_name(a));
        status_line(L, line, sizeof(line));
        snprintf(reply, size,
                 "state=%s views=%d/%d frames=%ld judged=%ld source=%s size=%dx%d written=%s%s%s "
                 "status=\"%s\"",
                 L->ses ? ses_state_name(ses_state(L->ses)) : "waiting",
                 L->ses ? ses_n_views(L->ses) : 0, L->cfg->views, L->st.frames, L->st.processed,
                 L->ops->name, L->info.width, L->info.height, L->written ? "yes" : "no", fx, weak,
                 line);
        return 0;
    }
    if (strcmp(cmd, "recalibrate") == 0) {
        recalibrate(L, "recalibration requested on the control socket");
        snprintf(reply, size, "recalibrating");
        return 0;
    }
    if (strcmp(cmd, "help") == 0) {
        snprintf(reply, size, "commands: status recalibrate help");
        return 0;
    }
    snprintf(reply, size, "unknown command '%.40s' (try help)", cmd);
    return -1;
}

/* ---- stats ---------------------------------------------------------------- */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The q-quantile of n sorted samples by nearest rank: the smallest sample
 * with at least q*n samples at or below it (q in (0, 1]). One definition for
 * the median and the p95, so p95 >= median however few the samples. */
static double nearest_rank(const double *sorted, long n, double q)
{
    long rank = (long)ceil(q * (double)n); /* 1-based */
    if (rank < 1)
        rank = 1;
    if (rank > n)
        rank = n;
    return sorted[rank - 1];
}

static void log_stats(loop_t *L)
{
    stats_t *st = &L->st;
    double wall = now_s() - st->wall0_s, cpu = clock_s(CLOCK_PROCESS_CPUTIME_ID) - st->cpu0_s;
    long n = st->n_proc < STATS_SAMPLES ? st->n_proc : STATS_SAMPLES;
    dlog(DLOG_INFO, "stats: %ld frames dequeued, %ld judged, %ld superseded, %ld flagged, "
         "%ld corrupt, %ld unreadable, %ld reopens", st->frames, st->processed, st->dropped,
         st->flagged, st->corrupt, st->unreadable, st->reopens);
    if (n > 0) {
        double *sorted = malloc(sizeof(double) * (size_t)n);
        if (sorted) {
            memcpy(sorted, st->proc_ms, sizeof(double) * (size_t)n);
            qsort(sorted, (size_t)n, sizeof(double), cmp_double);
            dlog(DLOG_INFO, "stats: per judged frame (gray view, detection, gating, solves): "
                 "median %.2f ms, p95 %.2f ms, max %.2f ms, mean %.2f ms",
                 nearest_rank(sorted, n, 0.5), nearest_rank(sorted, n, 0.95), st->proc_max_ms,
                 st->proc_sum_ms / (double)st->n_proc);
            memcpy(sorted, st->proc_cpu_ms, sizeof(double) * (size_t)n);
            qsort(sorted, (size_t)n, sizeof(double), cmp_double);
            dlog(DLOG_INFO, "stats: the same in CPU time: median %.2f ms, p95 %.2f ms",
                 nearest_rank(sorted, n, 0.5), nearest_rank(sorted, n, 0.95));
            free(sorted);
        }
    }
    dlog(DLOG_INFO, "stats: CPU %.2f s in %.2f s wall (%.0f%% of one core)", cpu, wall,
         wall > 0 ? 100 * cpu / wall : 0.0);
    if (st->frames > 0)
        dlog(DLOG_INFO, "stats: CPU per dequeued frame %.2f ms (including the source's own "
             "work, e.g. decoding a recording's files)", 1e3 * cpu / (double)st->frames);
}

/* ---- the loop --------------------------------------------------------------- */

static int poll_timeout_ms(const loop_t *L, double now)
{
    double t = 3600;
    if (L->ping_every > 0)
        t = fmin(t, L->next_ping - now);
    if (L->dev_state == DEV_CLOSED)
        t = fmin(t, L->reopen_at - now);
    if (L->cfg->oneshot)
        t = fmin(t, L->deadline - now);
    if (L->ses && ses_state(L->ses) == SES_COLLECTING)
        t = fmin(t, L->next_summary - now);
    if (t < 0)
        t = 0;
    return (int)ceil(t * 1e3);
}

static void on_timers(loop_t *L, double now)
{
    if (L->ping_every > 0 && now >= L->next_ping) {
        notified(L, notify_watchdog(&L->ntf));
        L->next_ping = now + L->ping_every;
    }
    if (L->cfg->oneshot && now >= L->deadline && !L->done) {
        char why[SES_MESSAGE_MAX + 400];
        last_reason(L, why, sizeof(why));
        if (L->ses)
            dlog(DLOG_ERROR, "timeout after %g s: %d of %d views accepted (last: %s)",
                 L->cfg->timeout, ses_n_views(L->ses), L->cfg->views, why);
        else
            dlog(DLOG_ERROR, "timeout after %g s: %s %s never opened (%s)", L->cfg->timeout,
                 L->ops->name, source_path(L->cfg),
                 L->last_open_error[0] ? L->last_open_error : "no error reported");
        finish(L, EXIT_TIMEOUT);
        return;
    }
    if (L->ses && ses_state(L->ses) == SES_COLLECTING && now >= L->next_summary) {
        if (L->window_frames > 0)
            dlog(DLOG_INFO, "%d of %d views so far; no view judged in %.0f s: %ld of %ld frames "
                 "without a rectangle (last: %s)", ses_n_views(L->ses), L->cfg->views,
                 SUMMARY_EVERY_S, L->window_not_found, L->window_frames,
                 L->last_reason[0] ? L->last_reason : "none");
        L->next_summary = now + SUMMARY_EVERY_S;
        L->window_frames = L->window_not_found = 0;
    }
    if (L->dev_state == DEV_CLOSED && now >= L->reopen_at && !L->done)
        open_device(L);
}

static void on_signals(loop_t *L)
{
    unsigned flags = sig_take();
    if (flags & SIG_STOP) {
        int signo = sig_stop_signal();
        dlog(DLOG_INFO, "stopping on %s", signo == SIGINT ? "SIGINT" : "SIGTERM");
        finish(L, L->cfg->oneshot ? EXIT_INTERRUPTED : EXIT_OK);
        return;
    }
    if (flags & SIG_RECALIBRATE)
        recalibrate(L, "SIGHUP");
}

static void run(loop_t *L)
{
    struct pollfd fds[2 + 1 + CTL_MAX_CLIENTS];
    while (!L->done) {
        double now = now_s();
        int n = 0, n_ctl, cap_slot = -1, cap_fd = -1, timeout, collecting, rc;

        on_timers(L, now);
        if (L->done)
            break;
        collecting = L->ses && ses_state(L->ses) == SES_COLLECTING;

        fds[n].fd = L->sig_fd;
        fds[n].events = POLLIN;
        fds[n++].revents = 0;
        n_ctl = ctl_pollfds(&L->ctl, fds + n, 1 + CTL_MAX_CLIENTS);
        n += n_ctl;
        if (L->dev_state == DEV_OPEN) {
            cap_fd = L->ops->pollfd(L->dev);
            if (cap_fd >= 0) {
                cap_slot = n;
                fds[n].fd = cap_fd;
                fds[n].events = POLLIN;
                fds[n++].revents = 0;
            }
        }
        timeout = poll_timeout_ms(L, now_s());
        /* A recording has no descriptor: look at the others without
         * waiting, then let the source pace itself in wait(). */
        if (L->dev_state == DEV_OPEN && cap_fd < 0 && collecting)
            timeout = 0;
        rc = poll(fds, (nfds_t)n, timeout);
        if (rc < 0 && errno != EINTR) {
            dlog(DLOG_ERROR, "poll: %s", strerror(errno));
            finish(L, EXIT_INTERNAL);
            break;
        }
        if (fds[0].revents || rc < 0)
            on_signals(L);
        if (L->done)
            break;
        if (n_ctl > 0)
            ctl_dispatch(&L->ctl, fds + 1, n_ctl, control, L);
        if (L->dev_state != DEV_OPEN || L->done)
            continue;
        if (cap_slot >= 0 && fds[cap_slot].revents) {
            if (fds[cap_slot].revents & (POLLERR | POLLHUP | POLLNVAL))
                device_lost(L, fds[cap_slot].revents & POLLNVAL ? "poll: POLLNVAL"
                               : fds[cap_slot].revents & POLLERR ? "poll: POLLERR"
                                                                  : "poll: POLLHUP");
            else
                take_frames(L, 1);
        } else if (cap_fd < 0 && collecting) {
            int w = L->ops->wait(L->dev, REPLAY_WAIT_MS);
            if (w == 0)
                take_frames(L, 0);
            else if (w == -ENODEV)
                device_lost(L, "the device went away");
        }
    }
}

int loop_run(const cfg_t *cfg, const cap_ops_t *ops)
{
    loop_t *L = calloc(1, sizeof(*L));
    char path[CFG_STR_MAX];
    int rc, code;

    if (!L) {
        dlog(DLOG_ERROR, "out of memory");
        return EXIT_INTERNAL;
    }
    L->cfg = cfg;
    L->ops = ops;
    L->sig_fd = -1;
    L->backoff = BACKOFF_FIRST_S;
    L->dev_state = DEV_CLOSED;
    L->st.wall0_s = now_s();
    L->st.cpu0_s = clock_s(CLOCK_PROCESS_CPUTIME_ID);
    L->deadline = L->st.wall0_s + cfg->timeout;
    L->next_summary = L->st.wall0_s + SUMMARY_EVERY_S;
    ctl_none(&L->ctl);

    rc = notify_init(&L->ntf);
    if (rc != 0) {
        dlog(DLOG_ERROR, "NOTIFY_SOCKET or WATCHDOG_USEC is malformed: %s", strerror(-rc));
        code = EXIT_INTERNAL;
        goto free_loop;
    }
    if (notify_watchdog_usec(&L->ntf) > 0) {
        L->ping_every = notify_watchdog_usec(&L->ntf) * 1e-6 / 2;
        L->next_ping = L->st.wall0_s;
    }
    rc = sig_init(&L->sig_fd);
    if (rc != 0) {
        dlog(DLOG_ERROR, "cannot set up signal handling: %s", strerror(-rc));
        code = EXIT_INTERNAL;
        goto fini_notify;
    }
    if (cfg_control_path(cfg, path, sizeof(path))) {
        rc = ctl_open(&L->ctl, path);
        if (rc != 0) {
            dlog(DLOG_ERROR, "cannot create the control socket %s: %s", path,
                 rc == -EADDRINUSE ? "another rectcald answers on it"
                 : rc == -EEXIST   ? "something that is not a socket is in the way"
                                   : strerror(-rc));
            code = EXIT_INTERNAL;
            goto fini_signals;
        }
        dlog(DLOG_INFO, "control socket %s (mode 0600): status, recalibrate", path);
    }
    dlog(DLOG_INFO, "rectcald %s: %s mode, %s %s, writing %s.{yaml,ros.yaml,json}",
         RECTCAL_VERSION_STRING, cfg->oneshot ? "oneshot" : "continuous", ops->name,
         source_path(cfg), cfg->output);
    open_device(L);
    if (!L->done) {
        char line[STATUS_MAX];
        status_line(L, line, sizeof(line));
        notified(L, notify_ready(&L->ntf, line));
        run(L);
    }
    code = L->exit_code;
    notified(L, notify_stopping(&L->ntf));
    if (cfg->stats)
        log_stats(L);

    ses_destroy(L->ses);
    free(L->scratch);
    close_device(L);
    ctl_close(&L->ctl);
fini_signals:
    sig_fini();
fini_notify:
    notify_fini(&L->ntf);
free_loop:
    free(L);
    return code;
}
