/*
 * result_json.h: a calibration result (rectcal_result_t) as the
 * "rectcal-result 1" JSON object of DESIGN.md, the one answer `rectcal
 * solve` prints and the JSON file the tool and the daemon write.
 *
 * Keys, in order (more may be added, none removed or renamed):
 *   format            "rectcal-result 1"
 *   status            "ok", "ambiguous", or the error's name (core.h), or a
 *                     tool-level "usage" / "parse_error" / "io_error"
 *   message           what happened and, on error, what to do; an error
 *                     about one view names it ("view 2: sides AB and CD
 *                     are parallel in the image; tilt the rectangle ...")
 *   view, side        on error: the view name and side (or pair "AB/CD")
 *                     the error is about, when it is about one
 *   file, line        tool-level errors about an input file
 *   image             [width, height] pixels
 *   method            "paper" | "refined"
 *   -- only with status "ok" (numbers are never NaN: a non-finite value
 *      loses its key) --
 *   fx, fy, u0, v0    pixels
 *   lambda            dy/dx = fx/fy;  lambda_estimated  true | false
 *   k                 [k1, ...] the paper's correction model (METHOD.md §2), Q terms
 *   aspect            |AB| / |BC| of the rectangle (view 0's labelling)
 *   rms               px, all points of all views, distorted image
 *   iterations        rounds of the alternation after the t = 0 solve
 *   stop_reason       "no_distortion" | "stop_rule" | "iterations" | "max_rounds"
 *   refine_iterations with method "refined"
 *   sigma             with status "ok" and uncertainties: 1-sigma of fx, fy, u0,
 *                     v0, k [..], aspect, lambda (0 for what was fixed or
 *                     known), noise_px (noise estimated from the residuals),
 *                     condition (of the scaled normal matrix)
 *   sigma_jackknife   beside sigma when the views' jackknife ran (calib.h
 *                     jackknife_min_views): the same keys, from the spread of
 *                     the calibrations leaving each view out
 *   -- with method "refined" (status "ok", or "underdetermined" for the
 *      first four, with refine_iterations and condition) --
 *   refine_stop_reason "converged" | "max_iterations" | "no_progress"
 *   rel_sigma         {fx, fy, u0, v0, k1, k2, aspect}: relative 1-sigma on one
 *                     scale (calib.h: sigma/f, sigma/f for the principal point,
 *                     sigma r_c^2 and r_c^4 for k, sigma/aspect)
 *   weakest           {parameter, rel_sigma, advice (rectcal/refine.h name),
 *                     message (what view would help)}
 *   warnings          [{code, message}]: target_not_flat, weak_parameter,
 *                     forced, refine_not_converged, joined_views
 *   local_noise_px    noise from the residuals' second differences along sides
 *   n_params          free parameters, poses included
 *   rejected_candidates  paper candidates the refined fit ruled out
 *   redundant_views, inconsistent_views, joined_views  [names] (joined: left
 *                     out of the paper's method, joined in the refinement)
 *   opencv            with status "ok" and an image size: the distortion in
 *                     OpenCV's models (calfile.h): status, chosen (the form
 *                     the .yaml files carry), tolerance_px, meets_tolerance,
 *                     r_max, and per form ("plumb_bob", "rational_polynomial")
 *                     coefficients (OpenCV's order k1 k2 p1 p2 k3 [k4 k5 k6]),
 *                     max_px, rms_px, max_undistort_px, monotonic, r_monotonic
 *   -- always --
 *   views             [{name, and with "ok": relabelled, rms (px), vertices
 *                     [[u, v] x4] A..D, tilt_deg and pose {R_cam_rect (9,
 *                     row-major), T_cam_rect (3, units of |AB|)} once known;
 *                     refined: n_points, sigma_gain, redundant, excess,
 *                     inconsistent (calib.h, rectcal_view_result_t)}]
 *   -- with "ambiguous" --
 *   candidates        [{fx, fy, u0, v0, lambda, k, aspect, rms, relabelled:
 *                     [names of the views relabelled in this candidate]}]
 *
 * To add keys: write a section function in
 * result_json.c and add it to RESULT_JSON_SECTIONS there; or, for keys
 * only one program writes, pass an extra callback in result_json_info_t.
 */
#ifndef RECTCAL_RESULT_JSON_H
#define RECTCAL_RESULT_JSON_H

#include <stddef.h>

#include "atomic.h"
#include "json.h"
#include "rectcal.h"

#define RESULT_JSON_FORMAT "rectcal-result 1"

typedef struct result_json_info result_json_info_t;
struct result_json_info {
    int width, height;             /* frame size, pixels ("image") */
    const char *const *view_names; /* (n_names); NULL or short: "1", "2", ... */
    int n_names;
    const char *message;           /* overrides the generated message when not NULL */
    /* Called before the object closes, to add a program's own keys. */
    void (*extra)(json_writer_t *w, const rectcal_result_t *r, const result_json_info_t *info);
    void *extra_ctx;
    /* Tolerance for choosing the OpenCV form ("opencv"), distorted pixels;
     * 0: RECTCAL_OPENCV_DEFAULT_TOL_PX. */
    double opencv_tol_px;
    /* The program's option for the alternation's rounds ("--iterations"),
     * named in a not_converged message as the limit to raise; NULL: the
     * library's words (rectcald, which has no such option). */
    const char *iterations_option;
    /* 1: the user gave iterations_option (a fixed number of rounds, no
     * stop rule), so the round limit is not what a not_converged result
     * ran into. */
    int iterations_given;
    /* 1: the caller saw the alternation reach its round limit (max_rounds
     * under the stop rule: a round numbered max_rounds reported through
     * on_round, solve_cli.c). The result cannot say so itself: a failed
     * result is cleared (lib/candidates.c), so its stop_reason is not
     * RECTCAL_STOP_MAX_ROUNDS even when that was the cause. */
    int round_limit_hit;
};

/* "paper" / "refined"; NULL when out of range. */
const char *result_json_method_name(rectcal_method_t m);
/* "no_distortion", ...; "unknown" when out of range. */
const char *result_json_stop_name(rectcal_stop_t s);

/* 1 when r is "ok" and the target test flags every one of its views
 * (inconsistent_views all set): the fit bends to views that are not of one
 * flat rectangle through one camera, more likely than a lens that odd. */
int result_every_view_flagged(const rectcal_result_t *r);

/* Name of view i: view_names[i], or its 1-based number. buf holds the
 * number; the returned pointer is valid while buf and info are. */
const char *result_json_view_name(char *buf, size_t size, const result_json_info_t *info, int i);

/* The "message" value for r (see above), into buf. */
void result_json_message(char *buf, size_t size, const rectcal_result_t *r,
                         const result_json_info_t *info);

/* A view's "tilt_deg" and "pose" {R_cam_rect, T_cam_rect} inside its open
 * object, when it has a finite pose. */
void result_json_write_pose(json_writer_t *w, const rectcal_view_result_t *v);

/* A refined view's diagnostic keys (n_points, sigma_gain, redundant, excess,
 * inconsistent) inside its open object. */
void result_json_write_view_diagnostics(json_writer_t *w, const rectcal_result_t *r, int i);

/* Writes the whole object (begin to end) to w. */
void result_json_write(json_writer_t *w, const rectcal_result_t *r, const result_json_info_t *info);

/* A tool-level error as a whole object: format, status, message, and file
 * and line when given (file NULL / line 0: omitted). */
void result_json_write_error(json_writer_t *w, const char *status, const char *message,
                             const char *file, int line);

/* Writes the object, pretty-printed, to path atomically (atomic.h).
 * Returns 0 or -errno with the failing step in *failed. */
int result_json_save(const char *path, const rectcal_result_t *r, const result_json_info_t *info,
                     atomic_step_t *failed);

#endif /* RECTCAL_RESULT_JSON_H */
