/*
 * session.h: one calibration session: judges each detection, keeps the
 * good views, and calibrates when it has enough. Module prefix: ses_.
 *
 * A "view" is what a person presents by holding the rectangle still: a
 * detection that has stayed within stable_px for stable_frames frames.
 * Each such view is judged once (accepted or rejected with a reason), so
 * the log gets one line per view and not one per frame:
 *   found    the detector returned RECTCAL_OK for the frame
 *   still    vertices moved less than stable_px for stable_frames frames
 *   sharp    the detector's edge blur is at most max_blur_px
 *   tilted   the rectangle's normal is at least min_tilt_deg off the
 *            optical axis, and each pair of sides at least
 *            min_side_tilt_deg out of the image plane (else that pair is
 *            nearly parallel in the image and its vanishing point, which
 *            the method needs, is lost in the noise: METHOD.md §10)
 *   novel    the normal is at least min_novelty_deg from every accepted
 *            view's. Moving the rectangle without turning it adds nothing
 *            (the vanishing points depend on its orientation only), and
 *            even spinning it in its plane does not help: views with one
 *            normal share the vanishing line, and the lines the solver
 *            intersects for the principal point (l_C and the radical axis,
 *            METHOD.md §4-5) are then all perpendicular to it: parallel.
 * With `views` views it calibrates (rectcal_calib_solve); it is done when
 * that succeeds and, with a target, the relative sigma of f meets it; else
 * it collects more, up to max_views, solving after each new view.
 *
 * Memory: the session allocates once at ses_create (detector, solver,
 * view storage, all sized for the frame size and maxima) and never per
 * frame. One thread.
 */
#ifndef RECTCALD_SESSION_H
#define RECTCALD_SESSION_H

#include "config.h"
#include "rectcal.h"

#define SES_RECORDING_MAX 256 /* a replay directory's name + 1, as the replay backend takes */

typedef struct {
    int views;             /* views before the first solve, >= 2 */
    int max_views;         /* most views, views..RECTCAL_MAX_VIEWS */
    double target_sigma_f; /* relative 1-sigma of f to reach; 0: none */
    double min_tilt_deg, min_side_tilt_deg, min_novelty_deg; /* degrees */
    double max_blur_px;    /* pixels */
    int stable_frames;     /* >= 1 */
    double stable_px;      /* pixels */
    double focal_guess_px; /* 0: 0.8 x width */
    /* The replay directory when the frames come from a recording, "" for a
     * camera: a frame of another size is then refused with advice on the
     * recording (take its frames out, record again), not on the camera
     * (restart, set width and height), which would not help. */
    char recording[SES_RECORDING_MAX];
    rectcal_detect_params_t detect;
    rectcal_calib_params_t calib;
} ses_params_t;

/* The parameters a configuration asks for (one source of defaults: the
 * config table). */
void ses_params_from_cfg(ses_params_t *p, const cfg_t *c);

/* What became of one frame. X(enum, name, logged): logged 1 means the
 * verdict is about a view and gets a log line. */
#define SES_VERDICT_LIST(X)                                                    \
    X(SES_ACCEPTED, "accepted", 1)                                             \
    X(SES_BLURRED, "blurred", 1)                                               \
    X(SES_LOW_TILT, "low_tilt", 1)                                             \
    X(SES_SIDES_PARALLEL, "sides_parallel", 1)                                 \
    X(SES_NOT_NOVEL, "not_novel", 1)                                           \
    X(SES_DEGENERATE, "degenerate", 1)                                         \
    X(SES_WRONG_SIZE, "wrong_size", 1)                                         \
    X(SES_NOT_FOUND, "not_found", 0) /* the detector found no rectangle */    \
    X(SES_MOVING, "moving", 0)       /* found, not yet still */               \
    X(SES_HELD, "held", 0)           /* still the view already judged */      \
    X(SES_IDLE, "idle", 0)           /* not collecting */

#define SES_VERDICT_ENUM_(e, name, logged) e,
typedef enum { SES_VERDICT_LIST(SES_VERDICT_ENUM_) SES_VERDICT_COUNT } ses_verdict_code_t;
#undef SES_VERDICT_ENUM_

const char *ses_verdict_name(ses_verdict_code_t v);

typedef enum {
    SES_COLLECTING, /* judging frames */
    SES_DONE,       /* calibrated: ses_result() holds it */
    SES_FAILED,     /* max_views reached without a calibration: ses_result()->status says why */
    SES_STOPPED     /* not collecting (continuous mode between calibrations) */
} ses_state_t;

const char *ses_state_name(ses_state_t s);

#define SES_MESSAGE_MAX 640 /* a verdict's message, the library's advice included */

typedef struct {
    ses_verdict_code_t code;
    int logged;                   /* 1: log message at info level */
    rectcal_status_t detect;      /* the detector's status for the frame */
    double tilt_deg;              /* of a judged view; 0 otherwise */
    int view;                     /* accepted: its index from 0; else -1 */
    int solved;                   /* 1: a solve ran after this view */
    rectcal_status_t solve;       /* its status */
    char message[SES_MESSAGE_MAX]; /* "view 2 of 3 accepted: tilt 31 deg" */
} ses_verdict_t;

/* What the tilt and novelty tests look at, from the quad alone. */
typedef struct {
    double tilt_deg;         /* normal vs optical axis */
    double side_tilt_deg[2]; /* AB/CD and BC/DA directions out of the image plane */
    double normal[3];        /* unit normal of the rectangle, camera frame, z >= 0 */
} ses_geometry_t;

/*
 * The rectangle's orientation from its image quad, for a camera with focal
 * f pixels and its principal point at the frame centre. In normalised
 * coordinates x = (u - u0)/f, y = (v - v0)/f the vanishing point of AB,
 * F = (A x B) x (D x C), is the direction of AB in the camera frame, and
 * S = (A x D) x (B x C) that of AD (METHOD.md §1). Their angles out of the
 * image plane are asin|F_z|, asin|S_z| (unit F, S), and the normal is
 * F x S. Returns 0, or -1 when the quad is degenerate (coincident
 * vertices, three in a line).
 */
int ses_quad_geometry(ses_geometry_t *g, const double *quad /* (4,2) A..D, pixels */, int width,
                      int height, double f);

typedef struct ses ses_t;

/* A session for width x height frames. NULL when out of memory or when
 * the parameters are out of range (err says which). */
ses_t *ses_create(const ses_params_t *p, int width, int height, char *err, size_t err_size);
void ses_destroy(ses_t *s);

/* Runs the detector on a gray frame and judges the detection.
 * name labels the frame in messages and in the result (e.g. the replay
 * file name or "frame 1234"). */
void ses_process(ses_t *s, ses_verdict_t *v, const rectcal_image_t *image, const char *name);

/* Judges one detection of a width x height frame (what ses_process does
 * after detecting; the tests call it with made-up detections). */
void ses_offer(ses_t *s, ses_verdict_t *v, const rectcal_detection_t *det, int width, int height,
               const char *name);

/* Forget the views and collect again (SIGHUP, "recalibrate"). */
void ses_restart(ses_t *s);
/* Stop collecting (continuous mode after a calibration). */
void ses_stop(ses_t *s);

ses_state_t ses_state(const ses_t *s);
int ses_n_views(const ses_t *s);
int ses_width(const ses_t *s);
int ses_height(const ses_t *s);
const ses_params_t *ses_params(const ses_t *s);
/* The accepted views (points in the session's memory) and their names. */
const rectcal_view_t *ses_views(const ses_t *s);
const char *ses_view_name(const ses_t *s, int i);
/* The last solve's result (DONE: the calibration; FAILED: why). */
const rectcal_result_t *ses_result(const ses_t *s);

/*
 * What the views lack when the last solve was underdetermined
 * (RECTCAL_ERR_UNDERDETERMINED: the refinement's sigma of f above
 * max_rel_sigma_f; or target_sigma_f still missed at max_views): f's
 * uncertainty and the library's weakest parameter and advice
 * (rectcal/refine.h) as one sentence for the log, STATUS= and the control
 * socket, e.g. "calibration underdetermined: f uncertain by 9.5% (weakest:
 * fx); every view is tilted about the same, nearly horizontal axis: add a
 * view tilted about the vertical axis (...)". Returns 1 with it in buf and
 * the advice in *advice (may be NULL; RECTCAL_ADVICE_NONE when the library
 * has none), or 0 with buf "" when the last solve (since ses_restart) was
 * not underdetermined.
 */
int ses_advice(const ses_t *s, char *buf, size_t size, rectcal_advice_t *advice);

#endif /* RECTCALD_SESSION_H */
