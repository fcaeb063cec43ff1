/*
 * scene_json.h: the scene file of DESIGN.md (`rectcal simulate SCENE`,
 * `rectcal render SCENE`) read into a scene_t (scene.h), and written back.
 *
 *   {
 *     "camera": {"fx": 600, "fy": 600, "u0": 450, "v0": 320,
 *                "width": 800, "height": 600},            pixels
 *     "k": [0.25, 0.04],           paper correction model, 0..2 terms
 *     "rectangle": [6, 8],         |AB|, |BC| in world units
 *     "views": [{"name": "1",      optional, [A-Za-z0-9._-]+, default "1", "2", ...
 *                "angles_deg": [105, 35, -45],  phi, psi, alpha:
 *                                  R = (Rz(phi) Ry(psi) Rx(alpha))^T (METHOD.md §9)
 *                "T": [0, 0.25, 10]}, ...],     world units, p_cam = R p + T
 *     "points_per_side": 501,      samples per side, vertices included, >= 2
 *     "noise": {"type": "uniform", "amplitude": 0.5},  "none" | "uniform"
 *                                  (+-amplitude px) | "gaussian" (sigma px)
 *     "seed": 1,                   integer 0 .. 2^53, for the noise
 *     "inverse": "newton",         optional: "newton" (default) or "paper15",
 *                                  how ideal points are distorted (model.h)
 *     "render": {...},             the renderer's settings: not read here
 *     "description": "..."         optional free text
 *     "truth": {...}               written by `rectcal render` beside its frames
 *                                  (render.h): not read here, so a truth file
 *                                  reads back as its scene
 *   }
 *
 * Required: camera, rectangle, views, points_per_side. Optional: k (none),
 * noise (none), seed (0), inverse, render, description, truth. Any other key,
 * a repeated key, a wrong type or a value out of range is an error naming
 * the file and line ("scene.json:7: camera.fx must be a number > 0 (pixels);
 * got -600"). Keys inside "render" are the renderer's to check: the parsed
 * tree stays in scene_file_t.root for it (json_get(sf.root, "render")).
 */
#ifndef RECTCAL_SCENE_JSON_H
#define RECTCAL_SCENE_JSON_H

#include <stddef.h>

#include "json.h"
#include "obs.h"
#include "scene.h"

#define SCENE_MAX_POINTS_PER_SIDE OBS_MAX_POINTS_PER_SIDE

typedef enum { SCENE_FILE_OK = 0, SCENE_FILE_IO, SCENE_FILE_PARSE } scene_file_status_t;

typedef struct {
    scene_t scene;
    char names[SCENE_MAX_VIEWS][OBS_NAME_MAX]; /* view names ("1", "2", ... by default) */
    json_value_t *root; /* the whole document, owned; NULL after scene_file_free */
    char err[OBS_PATH_MAX + 256]; /* "FILE:LINE: what; what to do" on error */
    int err_line;                 /* line of the error (0: the file as a whole) */
} scene_file_t;

/* Reads and checks path. On error returns the status and fills sf->err,
 * sf->root is NULL. Free with scene_file_free in every case. */
scene_file_status_t scene_file_load(scene_file_t *sf, const char *path);

/* The same from text (len bytes), named name in messages. */
scene_file_status_t scene_file_parse(scene_file_t *sf, const char *text, size_t len,
                                     const char *name);

void scene_file_free(scene_file_t *sf);

/* The view names as an array for obs_write (valid while sf lives). */
void scene_file_name_ptrs(const char *ptrs[SCENE_MAX_VIEWS], const scene_file_t *sf);

/*
 * Writes the scene's keys (camera, k, rectangle, views with names,
 * points_per_side, noise, seed, inverse) into the object w has open, so
 * a truth file can add its own keys around them. names may be NULL
 * (no "name" keys). Reading the output back gives the same scene.
 */
void scene_json_write_members(json_writer_t *w, const scene_t *s,
                              const char (*names)[OBS_NAME_MAX]);

#endif /* RECTCAL_SCENE_JSON_H */
