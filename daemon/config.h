/*
 * config.h: rectcald's settings: one table of documented keys, used by
 * the config file, the command line (which overrides the file),
 * --print-config and the man page. Module prefix: cfg_.
 *
 * The file: one "key = value" per line; blank lines and comments ('#' at
 * the start of a line, or after a blank) are ignored; values are taken
 * as written (trimmed), without quotes. Every unknown key, malformed line,
 * repeated key or bad value is an error naming the file and line. Numbers
 * are C-locale decimals (no nan, inf, hex or decimal comma); booleans are
 * yes/no, true/false, on/off, 1/0.
 */
#ifndef RECTCALD_CONFIG_H
#define RECTCALD_CONFIG_H

#include <stddef.h>
#include <stdio.h>

#include "rectcal.h"

#define CFG_STR_MAX 1024 /* longest string value + 1 */

typedef enum { CFG_SOURCE_V4L2, CFG_SOURCE_LIBCAMERA, CFG_SOURCE_REPLAY } cfg_source_t;

/*
 * The keys. X(key, kind, choices, min, max, zero_word, default, doc)
 *   kind:      STR, INT, DBL, BOOL, ENUM (with a choices table below) or
 *              ASPECT (a DBL also written as W:H or a paper preset,
 *              tools/common/aspect.h, as `rectcal solve --aspect` takes it)
 *   min, max:  range of INT, DBL and ASPECT values (inclusive)
 *   zero_word: a word that stands for 0 (or the empty string), e.g.
 *              "auto"; NULL when none; "0" for an INT whose 0 lies
 *              outside min..max (jackknife_min_views: 0, or 3 to 32)
 *   default:   as it would be written in the file
 * The field of cfg_t has the key's name.
 */
#define CFG_KEY_LIST(X)                                                                       \
    X(source, ENUM, sources, 0, 0, NULL, "v4l2",                                              \
      "where frames come from: v4l2 (device), libcamera (camera_id) or replay (replay)")       \
    X(device, STR, NULL, 0, 0, NULL, "/dev/video0",                                           \
      "V4L2 capture device, a node or a stable /dev/v4l/by-id/... link")                       \
    X(camera_id, STR, NULL, 0, 0, "first", "first",                                           \
      "libcamera camera id (as `cam --list` prints it); first: the first camera")              \
    X(replay, STR, NULL, 0, 0, "none", "none",                                                \
      "directory of recorded frames (PNG, JPEG, PGM), read in byte order of their names; "   \
      "set where no source is chosen, it is the source (as --replay DIR sets both)")          \
    X(width, INT, NULL, 0, 16384, "auto", "auto",                                              \
      "frame width to ask the device for, pixels; auto (or 0): the device's current "       \
      "setting")                                                                              \
    X(height, INT, NULL, 0, 16384, "auto", "auto",                                             \
      "frame height to ask for, pixels; auto (or 0)")                                         \
    X(format, ENUM, formats, 0, 0, NULL, "auto",                                              \
      "pixel format to ask for: GREY, YUYV, NV12, MJPG; auto: the backend's choice")          \
    X(fps, INT, NULL, 0, 1000, "auto", "auto",                                                 \
      "frame rate to ask for (replay: pace of playback); auto (or 0): as the device or "      \
      "recording goes")                                                                       \
    X(buffers, INT, NULL, 2, 32, NULL, "4", "capture buffers to request from the driver")     \
    X(output, STR, NULL, 0, 0, NULL, "/var/lib/rectcald/camera",                              \
      "prefix of the calibration files: PREFIX.yaml (OpenCV), PREFIX.ros.yaml, PREFIX.json")  \
    X(camera_name, STR, NULL, 0, 0, NULL, "camera", "camera_name written to the ROS file")     \
    X(oneshot, BOOL, NULL, 0, 0, NULL, "no",                                                  \
      "yes: exit once the files are written (or on failure or timeout); no: keep running")    \
    X(timeout, DBL, NULL, 0.001, 604800, NULL, "120",                                          \
      "oneshot: seconds to wait for the views and the calibration before giving up")         \
    X(calibrate_on_start, BOOL, NULL, 0, 0, NULL, "yes",                                      \
      "continuous mode: start collecting views at once (no: wait for SIGHUP or recalibrate)") \
    X(views, INT, NULL, 2, RECTCAL_MAX_VIEWS, NULL, "3",                                      \
      "views to collect before calibrating (2 suffice with a known pixel ratio; 3 remove "    \
      "the two-view ambiguity)")                                                              \
    X(max_views, INT, NULL, 2, RECTCAL_MAX_VIEWS, NULL, "8",                                  \
      "most views to collect while the calibration fails or misses target_sigma_f")           \
    X(target_sigma_f, DBL, NULL, 0, 1, "none", "none",                                        \
      "relative 1-sigma of the focal length to reach before stopping (0.005: 0.5%); none (or " \
      "0): stop at `views` views")                                                            \
    X(min_tilt_deg, DBL, NULL, 0, 85, NULL, "15",                                             \
      "smallest angle between the rectangle's normal and the optical axis, degrees")          \
    X(min_side_tilt_deg, DBL, NULL, 0, 85, NULL, "4",                                         \
      "smallest angle of each pair of sides out of the image plane, degrees (tilt about a "   \
      "diagonal, not about a side)")                                                          \
    X(min_novelty_deg, DBL, NULL, 0, 90, NULL, "8",                                           \
      "smallest angle between this view's rectangle normal and every accepted view's, degrees") \
    X(max_blur_px, DBL, NULL, 0.01, 100, NULL, "2.5",                                         \
      "largest edge blur (Gaussian sigma, pixels) of an accepted view")                      \
    X(stable_frames, INT, NULL, 1, 1000, NULL, "3",                                           \
      "consecutive frames the rectangle must hold still before its view is judged")           \
    X(stable_px, DBL, NULL, 0.001, 1000, NULL, "1.5",                                         \
      "largest vertex movement between consecutive frames that counts as still, pixels")      \
    X(focal_guess_px, DBL, NULL, 1, 1e6, "auto", "auto",                                      \
      "focal length assumed when judging tilt, pixels; auto: 0.8 x frame width (a 64 degree " \
      "horizontal field of view)")                                                           \
    X(pixel_ratio, DBL, NULL, 0.1, 10, "unknown", "1",                                         \
      "pixel aspect dy/dx = fx/fy; unknown: estimate it (needs 3 or more views)")             \
    X(distortion, INT, NULL, 0, RECTCAL_MAX_RADIAL, NULL, "2", "radial terms to estimate")     \
    X(method, ENUM, methods, 0, 0, NULL, "refined",                                           \
      "paper: the paper's alternation only; refined: then the joint refinement")              \
    X(aspect, ASPECT, NULL, 0.01, 100, "unknown", "unknown",                                  \
      "the rectangle's |AB|/|BC| when known: a number, W:H (16:9), or a4, letter, legal "     \
      "(AB the long side; add -portrait when it is the short one); unknown")                  \
    X(force, BOOL, NULL, 0, 0, NULL, "no",                                                    \
      "yes: write a calibration even when the solver finds it underdetermined")              \
    X(drop_view_ratio, DBL, NULL, 0, 1e6, NULL, "5",                                          \
      "the solver's checks that drop a view (leave-one-view-out; from 5 views, a view from "  \
      "elsewhere): a view the other views' calibration misses by this many times their "     \
      "noise (and 3 times more than any other view) is dropped; 0: never (as rectcal solve "  \
      "--drop-ratio)")                                                                        \
    X(jackknife_min_views, INT, NULL, 3, RECTCAL_MAX_VIEWS, "0", "5",                         \
      "the views' jackknife (a second sigma, from the calibrations leaving each view out; "   \
      "target_sigma_f takes the larger) from this many views on, 3 to 32 (it costs 3 to "     \
      "4.4 times the solve with 8 to 16 views); 0: never (as rectcal solve "                  \
      "--jackknife-min-views)")                                                               \
    X(polarity, ENUM, polarities, 0, 0, NULL, "auto",                                         \
      "rectangle against background: auto, bright-on-dark (paper on a desk), dark-on-bright") \
    X(min_area, DBL, NULL, 0.0001, 1, NULL, "0.02",                                           \
      "smallest rectangle area as a fraction of the frame")                                  \
    X(points_per_side, INT, NULL, 8, RECTCAL_DETECT_MAX_POINTS_PER_SIDE, NULL, "100",          \
      "edge points sampled per side of the rectangle")                                        \
    X(control_socket, STR, NULL, 0, 0, "none", "auto",                                        \
      "control socket path (mode 0600); auto: $RUNTIME_DIRECTORY/control under systemd, "     \
      "else none; none: no socket")                                                           \
    X(log_level, ENUM, log_levels, 0, 0, NULL, "info", "error, warning, info or debug")        \
    X(reopen_max_s, DBL, NULL, 0.01, 3600, NULL, "10",                                        \
      "longest wait between attempts to reopen a device that went away, seconds")            \
    X(stats, BOOL, NULL, 0, 0, NULL, "no",                                                    \
      "yes: log per-frame processing time and CPU use when stopping")

#define CFG_FIELD_STR_ char
#define CFG_FIELD_DIM_STR_ [CFG_STR_MAX]
#define CFG_FIELD_INT_ int
#define CFG_FIELD_DIM_INT_
#define CFG_FIELD_DBL_ double
#define CFG_FIELD_DIM_DBL_
#define CFG_FIELD_ASPECT_ double
#define CFG_FIELD_DIM_ASPECT_
#define CFG_FIELD_BOOL_ int
#define CFG_FIELD_DIM_BOOL_
#define CFG_FIELD_ENUM_ int
#define CFG_FIELD_DIM_ENUM_

#define CFG_FIELD_(key, kind, choices, lo, hi, zero, def, doc)                                \
    CFG_FIELD_##kind##_ key CFG_FIELD_DIM_##kind##_;
#define CFG_KEY_ENUM_(key, kind, choices, lo, hi, zero, def, doc) CFG_KEY_##key,

typedef enum { CFG_KEY_LIST(CFG_KEY_ENUM_) CFG_KEY_COUNT } cfg_key_t;

typedef struct {
    CFG_KEY_LIST(CFG_FIELD_)
    /* Where each key got its value: the config file's path and line, or
     * "command line" and 0, or NULL for the default. */
    const char *origin[CFG_KEY_COUNT];
    int origin_line[CFG_KEY_COUNT];
    char config_path[CFG_STR_MAX]; /* the file loaded, "" for none */
} cfg_t;

#undef CFG_FIELD_

/* Every key at its default. */
void cfg_defaults(cfg_t *c);

/* Sets key to value (text as in the file). where/line say where it came
 * from, for messages and later checks (where must outlive c). A replay
 * directory set while source is still at its default also sets source =
 * replay (from the same place), as --replay DIR does. Returns 0, or -1
 * with a message "WHERE:LINE: ..." in err. */
int cfg_set(cfg_t *c, const char *key, const char *value, const char *where, int line,
            char *err, size_t err_size);

/* Reads a config file over c. 0, or -1 with "PATH:LINE: what is wrong"
 * (or "PATH: <strerror>") in err. */
int cfg_load(cfg_t *c, const char *path, char *err, size_t err_size);

/* Checks the keys against each other (max_views >= views, a replay
 * directory when source = replay, ...). 0 or -1 with a message. */
int cfg_check(const cfg_t *c, char *err, size_t err_size);

/* A replay directory set where the source is not replay is not played (the
 * source is v4l2 unless chosen: only source = replay or --replay DIR plays
 * a recording). Returns 1 with the warning to give, naming the line ("F:2:
 * replay = DIR ignored: source is v4l2 (the default); set source = replay
 * to play the recording"), or 0: none set, or the command line chose
 * another source over a config file's recording. */
int cfg_replay_ignored(const cfg_t *c, char *msg, size_t size);

/* Checks what the settings name on the file system, before any frame is
 * taken, so a boot that would collect every view and then fail says so at
 * once: that files can be created in the output prefix's directory (it
 * exists, is a directory, and access(W_OK | X_OK) allows it), that a V4L2
 * device that exists is a device node (one not there yet is waited for),
 * and that the control socket's path, if any, fits a Unix socket address
 * (107 bytes) and its directory can take it. Each is -1 with a message
 * naming the key's origin, the directory and what to do; except that with
 * at_start 0 (--check-config, typically before systemd has made the units'
 * StateDirectory and RuntimeDirectory) a directory that cannot take the
 * files is a warning: the return is then the number of warnings, their
 * messages in err one per line. 0: all good. */
int cfg_check_paths(const cfg_t *c, int at_start, char *err, size_t err_size);

/* Under systemd ($INVOCATION_ID set) and for e == EROFS (ProtectSystem=strict
 * keeps all but the unit's directories read-only): " (under systemd:
 * systemctl edit rectcald and add ReadWritePaths=DIR)" for path's directory
 * into buf, returning 1; else buf "" and 0. */
int cfg_systemd_hint(int e, const char *path, char *buf, size_t size);

/* The name of user uid into buf, or "uid N" when it has none: for the
 * messages that say whose a file is and who rectcald runs as. */
void cfg_user_name(unsigned long uid, char *buf, size_t size);

/* Writes every key with its value as a config file (comments carry the
 * documentation and where a value came from); cfg_load reads it back with
 * the same meaning (a replay directory that is not played is written
 * commented out). */
void cfg_print(const cfg_t *c, FILE *out);

/* The key's name, its documentation and its default (for --help). */
const char *cfg_key_name(cfg_key_t k);
const char *cfg_key_doc(cfg_key_t k);
const char *cfg_key_default(cfg_key_t k);

/* The control socket's path into buf: control_socket itself, or for
 * "auto" $RUNTIME_DIRECTORY/control (the first directory, when systemd set
 * it). Returns 1 with a path, 0 when there is none. */
int cfg_control_path(const cfg_t *c, char *buf, size_t size);

/* Enumerated values by name, for the code that uses them. */
const char *cfg_choice_name(cfg_key_t k, int value);

#endif /* RECTCALD_CONFIG_H */
