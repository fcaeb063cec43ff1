/*
 * calfile.c: the calibration files (calfile.h): the OpenCV FileStorage
 * YAML, the ROS camera_info YAML, the "opencv" section of the JSON, and
 * the checks that keep NaN and unfinished results out of every file.
 */
#include "calfile.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "atomic.h"

static const char *meta_tool(const calfile_meta_t *m)
{
    return (m && m->tool) ? m->tool : "rectcal " RECTCAL_VERSION_STRING;
}

static const char *meta_camera(const calfile_meta_t *m)
{
    return (m && m->camera_name && m->camera_name[0]) ? m->camera_name : "camera";
}

void calfile_now_utc(char *buf, size_t size)
{
    time_t t = time(NULL);
    struct tm tm;
    if (!gmtime_r(&t, &tm) || strftime(buf, size, "%Y-%m-%dT%H:%M:%SZ", &tm) == 0) {
        if (size)
            buf[0] = '\0';
    }
}

void calfile_format_real(char buf[40], double v)
{
    int prec;
    char *e;
    for (prec = 15; prec <= 17; prec++) {
        snprintf(buf, 40, "%.*g", prec, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    if (strchr(buf, '.'))
        return;
    e = strpbrk(buf, "eE");
    if (e) { /* "1e+20" -> "1.0e+20" */
        size_t at = (size_t)(e - buf), len = strlen(buf);
        memmove(buf + at + 2, buf + at, len - at + 1);
        buf[at] = '.';
        buf[at + 1] = '0';
    } else {
        strcat(buf, ".0");
    }
}

/* ---- checks ---------------------------------------------------------------- */

int calfile_check_result(const rectcal_result_t *r, const calfile_meta_t *meta, char *msg,
                         size_t msg_size)
{
    const rectcal_camera_t *c;
    if (!r || !meta) {
        snprintf(msg, msg_size, "no calibration to write");
        return -EINVAL;
    }
    c = &r->cam;
    if (r->status != RECTCAL_OK) {
        snprintf(msg, msg_size, "the calibration is not a single solution (%s); no files written",
                 rectcal_status_name(r->status));
        return -EINVAL;
    }
    if (meta->width < 2 || meta->height < 2) {
        snprintf(msg, msg_size, "the frame size %dx%d is not a frame size; no files written",
                 meta->width, meta->height);
        return -EINVAL;
    }
    if (!isfinite(c->fx) || !isfinite(c->fy) || !isfinite(c->u0) || !isfinite(c->v0) ||
        !(c->fx > 0.0) || !(c->fy > 0.0) || r->dist.n < 0 || r->dist.n > RECTCAL_MAX_RADIAL ||
        !json_all_finite(r->dist.k, r->dist.n) || !isfinite(r->lambda) || !isfinite(r->aspect)) {
        snprintf(msg, msg_size,
                 "the calibration holds a non-finite or non-positive value (fx %g, fy %g, u0 %g, "
                 "v0 %g); no files written",
                 c->fx, c->fy, c->u0, c->v0);
        return -EINVAL;
    }
    return 0;
}

/* ---- the OpenCV forms ------------------------------------------------------- */

rectcal_status_t calfile_opencv_compute(calfile_opencv_t *o, const rectcal_result_t *r,
                                        int width, int height, double tol_px)
{
    int f;
    memset(o, 0, sizeof(*o));
    o->tol_px = tol_px > 0.0 ? tol_px : RECTCAL_OPENCV_DEFAULT_TOL_PX;
    o->status = RECTCAL_OK;
    for (f = 0; f < RECTCAL_OPENCV_FORM_COUNT && o->status == RECTCAL_OK; f++)
        o->status = rectcal_opencv_fit(&o->fits[f], (rectcal_opencv_form_t)f, &r->cam, &r->dist,
                                       width, height, NULL);
    if (o->status == RECTCAL_OK)
        o->chosen = rectcal_opencv_choose(&o->meets, o->fits, o->tol_px);
    return o->status;
}

void calfile_opencv_summary(char *buf, size_t size, const calfile_opencv_t *o)
{
    const rectcal_opencv_fit_t *c = &o->fits[o->chosen], *pb = &o->fits[RECTCAL_OPENCV_PLUMB_BOB];
    char why[160] = "";
    if (o->status != RECTCAL_OK) {
        snprintf(buf, size, "OpenCV: no form (%s)", rectcal_status_str(o->status));
        return;
    }
    if (o->chosen != RECTCAL_OPENCV_PLUMB_BOB)
        snprintf(why, sizeof(why), " (plumb_bob would be %.2g px off%s: a strong lens)",
                 pb->max_px, pb->monotonic ? "" : " and folds over");
    snprintf(buf, size, "OpenCV: %s, within %.2g px of rectcal's model%s%s",
             rectcal_opencv_form_name(o->chosen), c->max_px, why,
             o->meets ? "" : "; NOT within the tolerance: use the .json's own model where "
                             "it matters");
}

static void fit_json(json_writer_t *w, const rectcal_opencv_fit_t *f)
{
    json_key(w, rectcal_opencv_form_name(f->form));
    json_begin_object(w);
    json_kv_nums(w, "coefficients", f->coeffs, f->n_coeffs);
    json_kv_num(w, "max_px", f->max_px);
    json_kv_num(w, "rms_px", f->rms_px);
    json_kv_num(w, "max_undistort_px", f->max_undistort_px);
    json_kv_bool(w, "monotonic", f->monotonic);
    json_kv_num(w, "r_monotonic", f->r_monotonic);
    json_end_object(w);
}

void calfile_opencv_json(json_writer_t *w, const calfile_opencv_t *o)
{
    int f;
    json_key(w, "opencv");
    json_begin_object(w);
    json_kv_str(w, "status", rectcal_status_name(o->status));
    if (o->status != RECTCAL_OK) {
        json_kv_str(w, "message", rectcal_status_str(o->status));
        json_end_object(w);
        return;
    }
    json_kv_str(w, "chosen", rectcal_opencv_form_name(o->chosen));
    json_kv_num(w, "tolerance_px", o->tol_px);
    json_kv_bool(w, "meets_tolerance", o->meets);
    json_kv_num(w, "r_max", o->fits[0].r_max);
    for (f = 0; f < RECTCAL_OPENCV_FORM_COUNT; f++)
        fit_json(w, &o->fits[f]);
    json_end_object(w);
}

/* ---- YAML -------------------------------------------------------------------- */

static void put_real(FILE *out, double v)
{
    char buf[40];
    calfile_format_real(buf, v);
    fputs(buf, out);
}

static void put_reals(FILE *out, const double *v, int n)
{
    int i;
    fputs("[", out);
    for (i = 0; i < n; i++) {
        fputs(i ? ", " : " ", out);
        put_real(out, v[i]);
    }
    fputs(n ? " ]" : "]", out);
}

/* A double-quoted scalar, valid in YAML 1.1/1.2 and for FileStorage:
 * backslash and quote escaped, control characters as \xNN... except that
 * FileStorage knows only \\ \" \n \t \r; anything else below 0x20 becomes
 * a space. */
static void put_string(FILE *out, const char *s)
{
    fputc('"', out);
    for (; s && *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\') {
            fputc('\\', out);
            fputc(ch, out);
        } else if (ch == '\n') {
            fputs("\\n", out);
        } else if (ch == '\t') {
            fputs("\\t", out);
        } else if (ch < 0x20 || ch == 0x7f) {
            fputc(' ', out);
        } else {
            fputc(ch, out);
        }
    }
    fputc('"', out);
}

static void put_key_real(FILE *out, const char *key, double v)
{
    fprintf(out, "%s: ", key);
    put_real(out, v);
    fputc('\n', out);
}

static void put_key_string(FILE *out, const char *key, const char *s)
{
    fprintf(out, "%s: ", key);
    put_string(out, s);
    fputc('\n', out);
}

static void camera_matrix(double K[9], const rectcal_camera_t *c)
{
    K[0] = c->fx, K[1] = 0.0, K[2] = c->u0;
    K[3] = 0.0, K[4] = c->fy, K[5] = c->v0;
    K[6] = 0.0, K[7] = 0.0, K[8] = 1.0;
}

static void opencv_matrix(FILE *out, const char *key, const double *v, int rows, int cols)
{
    fprintf(out, "%s: !!opencv-matrix\n   rows: %d\n   cols: %d\n   dt: d\n   data: ", key, rows,
            cols);
    put_reals(out, v, rows * cols);
    fputc('\n', out);
}


/* One set of 1-sigmas (rectcal_sigma_t) under the heading (a comment
 * and the key), when every one is finite. */
static void put_sigma(FILE *out, const char *heading, const rectcal_sigma_t *s, int n_k)
{
    static const char *const names[] = {"fx", "fy", "u0", "v0"};
    double sv[4 + RECTCAL_MAX_RADIAL + 2];
    int i;
    sv[0] = s->fx, sv[1] = s->fy, sv[2] = s->u0, sv[3] = s->v0;
    for (i = 0; i < n_k; i++)
        sv[4 + i] = s->k[i];
    sv[4 + n_k] = s->aspect;
    sv[5 + n_k] = s->lambda;
    if (!json_all_finite(sv, 6 + n_k))
        return;
    fputs(heading, out);
    for (i = 0; i < 4; i++) {
        fprintf(out, "   %s: ", names[i]);
        put_real(out, sv[i]);
        fputc('\n', out);
    }
    fputs("   k: ", out);
    if (n_k > 0)
        put_reals(out, sv + 4, n_k);
    else
        fputs("[]", out);
    fputs("\n   aspect: ", out);
    put_real(out, s->aspect);
    fputs("\n   lambda: ", out);
    put_real(out, s->lambda);
    fputc('\n', out);
}

static const char *date_or_now(char *buf, size_t size, const calfile_meta_t *meta)
{
    if (meta->date)
        return meta->date;
    calfile_now_utc(buf, size);
    return buf;
}

int calfile_write_opencv_yaml(FILE *out, const rectcal_result_t *r, const calfile_opencv_t *o,
                              const calfile_meta_t *meta)
{
    const rectcal_opencv_fit_t *f = &o->fits[o->chosen];
    char date[32];
    double K[9];

    camera_matrix(K, &r->cam);
    fputs("%YAML:1.0\n---\n", out);
    fprintf(out,
            "# Camera calibration by %s, from views of a rectangle.\n"
            "# Read with cv::FileStorage: camera_matrix, distortion_coefficients\n"
            "# (OpenCV's %s model, fitted over the whole frame to rectcal's\n"
            "# distortion paper_k: distortion_max_deviation_px says how closely),\n"
            "# image_width, image_height. Pixel (0,0) is the centre of the top-left pixel.\n",
            meta_tool(meta), rectcal_opencv_form_name(o->chosen));
    put_key_string(out, "rectcal_format", CALFILE_YAML_FORMAT);
    put_key_string(out, "calibration_time", date_or_now(date, sizeof(date), meta));
    put_key_string(out, "tool", meta_tool(meta));
    put_key_string(out, "camera_name", meta_camera(meta));
    if (meta->source)
        put_key_string(out, "source", meta->source);
    fprintf(out, "image_width: %d\nimage_height: %d\n", meta->width, meta->height);
    opencv_matrix(out, "camera_matrix", K, 3, 3);
    put_key_string(out, "distortion_model", rectcal_opencv_form_name(o->chosen));
    opencv_matrix(out, "distortion_coefficients", f->coeffs, 1, f->n_coeffs);
    put_key_real(out, "distortion_max_deviation_px", f->max_px);
    put_key_real(out, "distortion_rms_deviation_px", f->rms_px);
    put_key_real(out, "distortion_max_undistort_deviation_px", f->max_undistort_px);
    put_key_real(out, "distortion_tolerance_px", o->tol_px);
    fprintf(out, "distortion_meets_tolerance: %d\n", o->meets ? 1 : 0);
    fputs("# radii: ideal normalised, |(x, y)| with x = (u - u0)/fx, y = (v - v0)/fy; the\n"
          "# fit covers the frame (out to its farthest corner, distortion_fit_radius); the\n"
          "# fitted model stays monotonic out to distortion_valid_radius\n",
          out);
    put_key_real(out, "distortion_fit_radius", f->r_max);
    put_key_real(out, "distortion_valid_radius", f->r_monotonic);
    fputs("# rectcal's own model (distorted -> ideal), normalised by fx, fy about (u0, v0):\n"
          "#   (u, v) = (u0, v0) + (1 + k1 r^2 + k2 r^4) (u_d - u0, v_d - v0)\n",
          out);
    fputs("paper_k: ", out);
    if (r->dist.n > 0)
        put_reals(out, r->dist.k, r->dist.n);
    else
        fputs("[]", out);
    fputc('\n', out);
    put_key_string(out, "method", r->method == RECTCAL_METHOD_PAPER ? "paper" : "refined");
    put_key_real(out, "lambda", r->lambda);
    fprintf(out, "lambda_estimated: %d\n", r->lambda_estimated ? 1 : 0);
    put_key_real(out, "aspect", r->aspect);
    if (isfinite(r->rms_px))
        put_key_real(out, "rms_px", r->rms_px);
    fprintf(out, "views: %d\n", r->n_views);
    if (r->has_sigma) {
        put_sigma(out, "# one standard deviation of each estimate\nsigma:\n", &r->sigma,
                  r->dist.n);
        if (r->has_jackknife)
            put_sigma(out,
                      "# the same from the spread over the views (leaving each out in turn)\n"
                      "sigma_jackknife:\n",
                      &r->sigma_jackknife, r->dist.n);
        if (isfinite(r->noise_px))
            put_key_real(out, "noise_px", r->noise_px);
    }
    return atomic_stream_error(out);
}

static void ros_matrix(FILE *out, const char *key, const double *v, int rows, int cols)
{
    fprintf(out, "%s:\n  rows: %d\n  cols: %d\n  data: ", key, rows, cols);
    put_reals(out, v, rows * cols);
    fputc('\n', out);
}

/*
 * ROS camera_info, as camera_calibration_parsers writes and reads it.
 * Monocular: R = identity, P = [K | 0] (the undistorted image keeps the
 * camera matrix; `rectcal undistort` does the same).
 */
int calfile_write_ros_yaml(FILE *out, const rectcal_result_t *r, const calfile_opencv_t *o,
                           const calfile_meta_t *meta)
{
    const rectcal_opencv_fit_t *f = &o->fits[o->chosen];
    static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double K[9], P[12];
    char date[32];

    camera_matrix(K, &r->cam);
    memset(P, 0, sizeof(P));
    P[0] = K[0], P[2] = K[2], P[5] = K[4], P[6] = K[5], P[10] = 1.0;
    fprintf(out,
            "# ROS camera_info by %s (%s), from views of a rectangle.\n"
            "# distortion: OpenCV's %s fitted to rectcal's model, within %.3g px\n"
            "# (largest deviation over the frame); the full result is in the .json.\n",
            meta_tool(meta), date_or_now(date, sizeof(date), meta),
            rectcal_opencv_form_name(o->chosen), f->max_px);
    fprintf(out, "image_width: %d\nimage_height: %d\n", meta->width, meta->height);
    put_key_string(out, "camera_name", meta_camera(meta));
    ros_matrix(out, "camera_matrix", K, 3, 3);
    fprintf(out, "distortion_model: %s\n", rectcal_opencv_form_name(o->chosen));
    ros_matrix(out, "distortion_coefficients", f->coeffs, 1, f->n_coeffs);
    ros_matrix(out, "rectification_matrix", I, 3, 3);
    ros_matrix(out, "projection_matrix", P, 3, 4);
    return atomic_stream_error(out);
}

/* ---- the three files ----------------------------------------------------------- */

typedef struct {
    const rectcal_result_t *r;
    const calfile_opencv_t *o;
    const calfile_meta_t *meta;
    const result_json_info_t *info;     /* the caller's, for its extra keys */
} write_ctx_t;

static int write_yaml_cb(FILE *out, void *ctx)
{
    const write_ctx_t *c = ctx;
    return calfile_write_opencv_yaml(out, c->r, c->o, c->meta);
}

static int write_ros_cb(FILE *out, void *ctx)
{
    const write_ctx_t *c = ctx;
    return calfile_write_ros_yaml(out, c->r, c->o, c->meta);
}

/* The JSON's file keys, then the caller's own extra keys. */
static void meta_json(json_writer_t *w, const rectcal_result_t *r, const result_json_info_t *info)
{
    const write_ctx_t *c = info->extra_ctx;
    json_kv_str(w, "camera_name", meta_camera(c->meta));
    if (c->meta->source)
        json_kv_str(w, "source", c->meta->source);
    json_kv_str(w, "tool", meta_tool(c->meta));
    json_kv_str(w, "date", c->meta->date);
    if (c->info && c->info->extra)
        c->info->extra(w, r, c->info);
}

static int write_json_cb(FILE *out, void *ctx)
{
    const write_ctx_t *c = ctx;
    result_json_info_t info;
    json_writer_t w;
    if (c->info)
        info = *c->info;
    else
        memset(&info, 0, sizeof(info));
    info.width = c->meta->width;
    info.height = c->meta->height;
    info.opencv_tol_px = c->o->tol_px;
    info.extra = meta_json;
    info.extra_ctx = (void *)c;
    json_init(&w, out, 1);
    result_json_write(&w, c->r, &info);
    json_end_line(&w);
    return atomic_stream_error(out);
}

int calfile_check_prefix(const char *prefix, char *msg, size_t msg_size)
{
    const char *base;
    if (!prefix || !*prefix) {
        snprintf(msg, msg_size, "no output prefix given; give one such as out/camera (for "
                                "out/camera.yaml, out/camera.ros.yaml, out/camera.json)");
        return -EINVAL;
    }
    base = strrchr(prefix, '/');
    base = base ? base + 1 : prefix;
    if (!*base || strcmp(base, ".") == 0 || strcmp(base, "..") == 0) {
        snprintf(msg, msg_size,
                 "the output prefix '%s' names a directory; give a file prefix such as "
                 "%s%scamera (for %s%scamera.yaml, .ros.yaml and .json)",
                 prefix, prefix, *base ? "/" : "", prefix, *base ? "/" : "");
        return -EINVAL;
    }
    return 0;
}

/* What a failed set write (atomic_write_set) left, in words: which file
 * and step failed, and whether the previous files are all kept, the set is
 * mixed, or it is new but perhaps not durable. */
static void set_failure_message(char *msg, size_t msg_size, const atomic_file_t *files,
                                const atomic_set_fail_t *why, int rc)
{
    const char *failed = files[why->file < 0 ? 0 : why->file].path;
    if (why->renamed == 0 && why->restored > 0)
        snprintf(msg, msg_size,
                 "cannot write %s: %s: %s; none of the three files was replaced (the previous "
                 "ones are kept: %d put back)",
                 failed, atomic_step_name(why->step), strerror(-rc), why->restored);
    else if (why->renamed == 0)
        snprintf(msg, msg_size,
                 "cannot write %s: %s: %s; none of the three files was replaced (the previous "
                 "ones are kept)",
                 failed, atomic_step_name(why->step), strerror(-rc));
    else if (why->renamed == 1)
        snprintf(msg, msg_size,
                 "cannot write %s: %s: %s; a mixed set: %s is new, %s and %s are the previous "
                 "ones: write again",
                 failed, atomic_step_name(why->step), strerror(-rc), files[0].path, files[1].path,
                 files[2].path);
    else if (why->renamed == 2)
        snprintf(msg, msg_size,
                 "cannot write %s: %s: %s; a mixed set: %s and %s are new, %s is the previous "
                 "one: write again",
                 failed, atomic_step_name(why->step), strerror(-rc), files[0].path, files[1].path,
                 files[2].path);
    else
        snprintf(msg, msg_size,
                 "%s, %s and %s are in place, but the last step failed (%s: %s); they may "
                 "not survive a crash",
                 files[0].path, files[1].path, files[2].path, atomic_step_name(why->step),
                 strerror(-rc));
}

int calfile_write(const char *prefix, const rectcal_result_t *r, const result_json_info_t *info,
                  const calfile_meta_t *meta, calfile_opencv_t *opencv, char *msg,
                  size_t msg_size)
{
    return calfile_write_why(prefix, r, info, meta, opencv, msg, msg_size, NULL);
}

int calfile_write_why(const char *prefix, const rectcal_result_t *r,
                      const result_json_info_t *info, const calfile_meta_t *meta,
                      calfile_opencv_t *opencv, char *msg, size_t msg_size, calfile_fail_t *fail)
{
    static const char *const suffix[3] = {".yaml", ".ros.yaml", ".json"};
    static const atomic_writer_fn writers[3] = {write_yaml_cb, write_ros_cb, write_json_cb};
    calfile_opencv_t o;
    calfile_meta_t m;
    write_ctx_t ctx;
    atomic_file_t files[3];
    atomic_set_fail_t why;
    char date[32], *path;
    size_t plen;
    int i, rc;
    calfile_fail_t fail_local;

    if (!fail)
        fail = &fail_local;
    fail->status = RECTCAL_OK;
    fail->file[0] = '\0';
    rc = calfile_check_prefix(prefix, msg, msg_size);
    if (rc)
        return rc;
    rc = calfile_check_result(r, meta, msg, msg_size);
    if (rc)
        return rc;
    m = *meta;
    if (!m.date) {
        calfile_now_utc(date, sizeof(date));
        m.date = date; /* one date in all three files */
    }
    if (calfile_opencv_compute(&o, r, m.width, m.height, m.tol_px) != RECTCAL_OK) {
        fail->status = o.status;
        snprintf(fail->file, sizeof(fail->file), "%s.yaml", prefix);
        snprintf(msg, msg_size,
                 "the distortion has no OpenCV form for %dx%d frames (%s: %s); no files written",
                 m.width, m.height, rectcal_status_name(o.status), rectcal_status_str(o.status));
        return -EINVAL;
    }
    if (opencv)
        *opencv = o;
    ctx.r = r;
    ctx.o = &o;
    ctx.meta = &m;
    ctx.info = info;
    plen = strlen(prefix);
    path = malloc(3 * (plen + 16));
    if (!path) {
        snprintf(msg, msg_size, "out of memory");
        return -ENOMEM;
    }
    for (i = 0; i < 3; i++) {
        char *p = path + (size_t)i * (plen + 16);
        memcpy(p, prefix, plen);
        strcpy(p + plen, suffix[i]);
        files[i].path = p;
        files[i].write = writers[i];
        files[i].ctx = &ctx;
    }
    rc = atomic_write_set(files, 3, &why);
    if (rc) {
        set_failure_message(msg, msg_size, files, &why, rc);
        snprintf(fail->file, sizeof(fail->file), "%s", files[why.file < 0 ? 0 : why.file].path);
    }
    free(path);
    return rc;
}

/* ---- reading back ----------------------------------------------------------------- */

static int get_num(double *v, const json_value_t *obj, const char *key)
{
    const json_value_t *n = json_get(obj, key);
    if (!n || n->type != JSON_NUMBER || !isfinite(n->number))
        return -1;
    *v = n->number;
    return 0;
}

static void get_str(char *buf, size_t size, const json_value_t *obj, const char *key)
{
    const json_value_t *s = json_get(obj, key);
    buf[0] = '\0';
    if (s && s->type == JSON_STRING && s->string)
        snprintf(buf, size, "%s", s->string);
}

int calfile_read_json(calfile_calib_t *c, const char *path, char *msg, size_t msg_size)
{
    char err[256];
    json_value_t *root;
    const json_value_t *v, *img, *k;
    FILE *f;
    int rc = -EINVAL, i;

    memset(c, 0, sizeof(*c));
    f = fopen(path, "rb");
    if (!f) {
        int e = errno > 0 ? errno : EIO;
        snprintf(msg, msg_size, "cannot read %s: %s", path, strerror(e));
        return -e;
    }
    fclose(f);
    root = json_parse_file(path, err, sizeof(err));
    if (!root) {
        snprintf(msg, msg_size, "%s: %s", path, err);
        return -EINVAL;
    }
    v = json_get(root, "format");
    if (root->type != JSON_OBJECT || !v || v->type != JSON_STRING ||
        strcmp(v->string, RESULT_JSON_FORMAT) != 0) {
        snprintf(msg, msg_size,
                 "%s: not a rectcal calibration (no \"format\": \"" RESULT_JSON_FORMAT
                 "\"); give the PREFIX.json that rectcal solve -o or rectcald wrote",
                 path);
        goto out;
    }
    v = json_get(root, "status");
    if (!v || v->type != JSON_STRING || strcmp(v->string, "ok") != 0) {
        const char *st = (v && v->type == JSON_STRING) ? v->string : "missing";
        snprintf(msg, msg_size, "%s: line %d: status \"%s\" is not a calibration%s", path,
                 v ? v->line : 1, st,
                 strcmp(st, "ambiguous") == 0
                     ? " (it lists candidates); add a view or give --aspect, and solve again"
                     : "; solve again with better views");
        goto out;
    }
    img = json_get(root, "image");
    if (!img || img->type != JSON_ARRAY || img->count != 2 || json_at(img, 0)->type != JSON_NUMBER ||
        json_at(img, 1)->type != JSON_NUMBER || json_at(img, 0)->number < 2 ||
        json_at(img, 1)->number < 2 || json_at(img, 0)->number > 1e6 ||
        json_at(img, 1)->number > 1e6 ||
        json_at(img, 0)->number != (int)json_at(img, 0)->number ||
        json_at(img, 1)->number != (int)json_at(img, 1)->number) {
        snprintf(msg, msg_size,
                 "%s: no valid \"image\": [width, height]; the frame size the calibration is "
                 "for must be recorded",
                 path);
        goto out;
    }
    c->width = (int)json_at(img, 0)->number;
    c->height = (int)json_at(img, 1)->number;
    if (get_num(&c->cam.fx, root, "fx") || get_num(&c->cam.fy, root, "fy") ||
        get_num(&c->cam.u0, root, "u0") || get_num(&c->cam.v0, root, "v0") ||
        !(c->cam.fx > 0.0) || !(c->cam.fy > 0.0)) {
        snprintf(msg, msg_size, "%s: fx, fy, u0, v0 must be finite numbers, fx and fy > 0", path);
        goto out;
    }
    if (get_num(&c->lambda, root, "lambda"))
        c->lambda = c->cam.fx / c->cam.fy;
    k = json_get(root, "k");
    if (k) {
        if (k->type != JSON_ARRAY || k->count > RECTCAL_MAX_RADIAL) {
            snprintf(msg, msg_size, "%s: line %d: \"k\" must be an array of at most %d numbers",
                     path, k->line, RECTCAL_MAX_RADIAL);
            goto out;
        }
        for (i = 0; i < k->count; i++) {
            const json_value_t *e = json_at(k, i);
            if (e->type != JSON_NUMBER || !isfinite(e->number)) {
                snprintf(msg, msg_size, "%s: line %d: \"k\" must hold finite numbers", path,
                         e->line);
                goto out;
            }
            c->dist.k[i] = e->number;
        }
        c->dist.n = k->count;
    }
    get_str(c->camera_name, sizeof(c->camera_name), root, "camera_name");
    get_str(c->source, sizeof(c->source), root, "source");
    rc = 0;
out:
    json_free(root);
    return rc;
}

int calfile_check_size(const calfile_calib_t *c, const char *calib_path, const char *what,
                       int width, int height, char *msg, size_t msg_size)
{
    if (c->width == width && c->height == height)
        return 0;
    snprintf(msg, msg_size,
             "%s is a calibration for %dx%d frames but %s is %dx%d; a resized or cropped frame "
             "has other intrinsics: calibrate at %dx%d, or use %dx%d frames",
             calib_path, c->width, c->height, what, width, height, width, height, c->width,
             c->height);
    return -EINVAL;
}
