/*
 * render.h: frames of a rectangle through the exact camera and distortion
 * model (`rectcal render SCENE`, and the detector's accuracy tests).
 *
 * How a pixel gets its value: the pixel is a position in the DISTORTED
 * image; rectcal_correct (lib/model.c, paper eq. 6, closed form) maps it
 * to the ideal pixel, the view's homography H^-1 back-projects that to the
 * rectangle's plane (scene.h's world frame, z = 0), and the plane point is
 * tested against the target's regions. No inverse of the distortion is
 * needed, so the image is exactly the model the solver assumes.
 *
 * Coverage (the fraction of a pixel's square inside a region), per pixel:
 *   - the plane point and its Jacobian (a secant across the pixel) at the
 *     pixel centre linearise each side of the region into a half-plane in
 *     the image; pixels at least 0.75 px from every side are fully in or
 *     out; the others are the pixel square clipped by the nearby sides'
 *     half-planes, whose area is exact for straight edges (and corners),
 *     and off by the edge's sagitta, d^2 / (2 R) ~ 1e-4 px for a radius
 *     of curvature R >= 1000 px across a pixel, for curved ones;
 *   - pixels near a rounded corner, near the horizon or at the edge of
 *     the distortion's domain are supersampled instead (corner_samples^2
 *     exact point tests);
 *   - supersampling N > 0 in the settings replaces the analytic area by
 *     N x N exact point tests in every pixel near an edge (a reference).
 * Then, in this order: vignetting, Gaussian blur (the lens PSF on top of
 * the pixel's box aperture), Gaussian noise (scene_rng, seeded), rounding
 * to 8 bits, and, for JPEG output, a JPEG round trip at the quality.
 * Pixels past the radius where the correction stops being monotonic
 * (1 + 3 k1 r^2 + 5 k2 r^4 <= 0, METHOD.md §2) see nothing: background.
 *
 * Targets (all in the rectangle's plane, concentric; "the rectangle" is
 * the |AB| x |BC| one of the scene, whose sides the truth describes):
 *   sheet   a sheet at `level` on a surface at level - contrast;
 *   screen  a display at `level` inside a bezel at level - contrast,
 *           `border` wide, on a background;
 *   frame   a dark band at level - contrast, `border` wide, printed
 *           around the rectangle on paper at `level` with a `margin`, the
 *           rectangle being the band's inner edge (the paper's Fig. 15).
 * Rounded corners (corner_radius) round the rectangle itself; the truth's
 * vertices stay the meeting points of its straight sides.
 *
 * Determinism: no threads, a fixed order of operations and scene_rng
 * streams seeded from the seed and the view index: the same scene and
 * settings give byte-identical frames on every run.
 */
#ifndef RECTCAL_RENDER_H
#define RECTCAL_RENDER_H

#include <stddef.h>
#include <stdint.h>

#include "image.h"
#include "json.h"
#include "obs.h"
#include "scene.h"

/* X(ENUM, name, message) */
#define RENDER_STATUS_LIST(X)                                                  \
    X(RENDER_OK, "ok", "success")                                              \
    X(RENDER_ERR_SETTINGS, "bad_render_settings",                              \
      "a render setting is missing its meaning or out of range; see the "     \
      "README's renderer section")                                             \
    X(RENDER_ERR_SCENE, "bad_scene",                                           \
      "the scene cannot be rendered (a vertex behind the camera or outside "  \
      "the distortion's domain, or an image too large); change the view")    \
    X(RENDER_ERR_MEMORY, "out_of_memory", "not enough memory for the frame")   \
    X(RENDER_ERR_WRITE, "unwritable_file",                                     \
      "an output file cannot be written; check the directory and free space")

#define RENDER_STATUS_ENUM_(e, name, msg) e,
typedef enum { RENDER_STATUS_LIST(RENDER_STATUS_ENUM_) RENDER_STATUS_COUNT } render_status_t;
#undef RENDER_STATUS_ENUM_

const char *render_status_name(render_status_t s);
const char *render_status_str(render_status_t s);

/* X(ENUM, name in the settings) */
#define RENDER_TARGET_LIST(X)                                                  \
    X(RENDER_TARGET_SHEET, "sheet")                                            \
    X(RENDER_TARGET_SCREEN, "screen")                                          \
    X(RENDER_TARGET_FRAME, "frame")
#define RENDER_BACKGROUND_LIST(X)                                              \
    X(RENDER_BACKGROUND_FLAT, "flat")                                          \
    X(RENDER_BACKGROUND_GRADIENT, "gradient")                                  \
    X(RENDER_BACKGROUND_TEXTURE, "texture")

#define RENDER_ENUM_(e, name) e,
typedef enum { RENDER_TARGET_LIST(RENDER_ENUM_) RENDER_TARGET_COUNT } render_target_t;
typedef enum { RENDER_BACKGROUND_LIST(RENDER_ENUM_) RENDER_BACKGROUND_COUNT } render_background_t;
#undef RENDER_ENUM_

/*
 * Render settings (the scene file's "render" object, README.md). The
 * defaults are issue 3's accuracy conditions: a sheet, 100 grey levels of
 * edge contrast, blur sigma 0.8 px, noise sigma 2 grey levels, PNG.
 */
typedef struct {
    render_target_t target;   /* "target": sheet */
    double level;             /* "level": grey level inside the rectangle, 0..255; 200 */
    double contrast;          /* "contrast": inside minus just outside the rectangle's edge,
                                 grey levels; negative for a dark rectangle; 100 */
    double blur_px;           /* "blur_px": Gaussian PSF sigma, pixels, 0..20; 0.8 */
    double noise;             /* "noise": Gaussian sensor noise sigma, grey levels, 0..50; 2 */
    double vignetting;        /* "vignetting": fraction of light lost at the image corner
                                 farthest from the principal point, quadratic in the
                                 radius, 0..0.9; 0 */
    double corner_radius;     /* "corner_radius": the rectangle's corners, world units,
                                 < min(|AB|, |BC|) / 2; 0 */
    double border;            /* "border": bezel (screen) or printed band (frame) width,
                                 world units; < 0 means 0.08 min(|AB|, |BC|) */
    double margin;            /* "margin": frame's paper beyond the band, world units;
                                 < 0 means 0.1 min(|AB|, |BC|) */
    render_background_t background; /* "background": {"type": flat} */
    double background_level;  /* "background.level": the surface beyond a screen's
                                 bezel or a frame's paper, grey levels; 60. A sheet's
                                 surface is level - contrast. */
    double background_amplitude; /* "background.amplitude": gradient half-range or
                                    texture amplitude, grey levels; 20 */
    double background_scale_px;  /* "background.scale_px": texture cell size, px; 24 */
    int clutter;              /* "clutter": other shapes around the target, 0..64; 0 */
    int supersampling;        /* "supersampling": 0 analytic coverage, or N (1..64) for
                                 N x N point samples in edge pixels; 0 */
    int corner_samples;       /* "corner_samples": N x N samples at rounded corners and
                                 other pixels the analytic area cannot take, 2..64; 16 */
    image_format_t format;    /* "format": "png" | "jpeg" | "pgm"; png */
    int jpeg_quality;         /* "jpeg_quality": 1..100; 90 */
    int has_seed;             /* "seed": the image noise's seed; default the scene's */
    uint64_t seed;
} render_params_t;

void render_params_default(render_params_t *p);

/*
 * Reads a "render" object (NULL: all defaults) over the defaults. Unknown
 * keys, wrong types and values out of range are RENDER_ERR_SETTINGS with
 * "FILE:LINE: render.KEY ..." in err and the line in *err_line (may be
 * NULL). s gives the sizes that some checks need (corner radius against
 * the rectangle); it may be NULL to skip them.
 */
render_status_t render_params_from_json(render_params_t *p, const json_value_t *render,
                                        const scene_t *s, const char *file, char *err,
                                        size_t err_size, int *err_line);
/* Writes the settings as a "render" object's members into w's open object,
 * defaults resolved against s (border, margin, seed). */
void render_params_write_json(json_writer_t *w, const render_params_t *p, const scene_t *s);

/*
 * Renders view i of s into gray (allocated, 8-bit, s->width x s->height).
 * The frame is what the output file decodes to (JPEG round trip included
 * when p->format is JPEG). err gets the reason on failure.
 */
render_status_t render_view(image_t *gray, const scene_t *s, int view, const render_params_t *p,
                            char *err, size_t err_size);

/* The frame before noise and rounding ((height, width) grey levels, row-major,
 * caller memory of s->width * s->height doubles): coverage, vignetting, blur. */
render_status_t render_view_linear(double *out, const scene_t *s, int view,
                                   const render_params_t *p, char *err, size_t err_size);

/* ---- the geometry, for truth and tests ---------------------------------- */

/* One view's mapping from distorted pixels to the rectangle's plane. */
typedef struct {
    rectcal_camera_t cam;
    rectcal_distortion_t dist;
    double Hinv[9];    /* ideal pixel (u, v, 1) -> plane (X, Y, 1) / depth, row-major */
    double r2_max;     /* normalised r^2 where the correction stops being monotonic */
} render_geom_t;

render_status_t render_geom_init(render_geom_t *g, const scene_t *s, int view);

/* Plane point (world X, Y; z = 0) seen by distorted pixel (ud, vd). Returns 0,
 * or -1 when the pixel sees no plane point (its ray misses the plane in front
 * of the camera, or the pixel lies past the distortion's domain). */
int render_plane_point(double *X, double *Y, const render_geom_t *g, double ud, double vd);

/* Fraction of pixel (x, y)'s square inside the rectangle of half-sizes hx
 * (along world x, |BC|/2) and hy (|AB|/2) with corner radius rc, centred on
 * the origin: the analytic area (samples == 0) or samples^2 point tests.
 * corner_samples is used where the analytic area cannot be. */
double render_pixel_coverage(const render_geom_t *g, double hx, double hy, double rc, int x, int y,
                             int samples, int corner_samples);

/* ---- truth --------------------------------------------------------------- */

/* The rectangle's true vertices A, B, C, D in the distorted image of view i,
 * uv (4,2) pixels. RENDER_ERR_SCENE when one is behind the camera or cannot
 * be distorted. Always the exact (Newton) inverse, whatever s->inverse says. */
render_status_t render_true_vertices(double uv[8], const scene_t *s, int view);

/* Point at t in [0, 1] along side `side` (0..3: AB, BC, CD, DA, from its
 * first vertex), in the distorted image. */
render_status_t render_edge_point(double *ud, double *vd, const scene_t *s, int view, int side,
                                  double t);

/*
 * Distance from pixel (u, v) to the true distorted edge of side `side` of
 * view i: the curve the segment becomes, its nearest point found by a
 * 65-point scan then golden-section search on t to 1e-12. Signed: > 0 when
 * (u, v) lies outside the rectangle's side (the half-plane away from the
 * rectangle), < 0 inside. *t_nearest (may be NULL) gets the parameter of
 * the nearest point; it is 0 or 1 when (u, v) lies beyond an end.
 */
render_status_t render_edge_distance(double *dist, double *t_nearest, const scene_t *s, int view,
                                     int side, double u, double v);

/* 1 when every point of the rectangle's outline (200 per side) lies inside
 * the image, at least margin px from its border; 0 otherwise. */
int render_rectangle_in_view(const scene_t *s, int view, double margin);

/*
 * The truth file (README.md): the scene's keys (so it reads back as a
 * scene), the effective "render" settings, and per view the file, the true
 * distorted vertices, the pose and whether the rectangle is in view.
 * names (may be NULL) and files (may be NULL) are per view.
 */
render_status_t render_write_truth(const char *path, const scene_t *s, const render_params_t *p,
                                   const char (*names)[OBS_NAME_MAX], const char *const *files, char *err,
                                   size_t err_size);

#endif /* RECTCAL_RENDER_H */
