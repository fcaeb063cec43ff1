/*
 * lsolve.h (internal to librectcal): the paper's linear solve for the
 * intrinsics from the rectangle's vertices in every view (METHOD.md §5 for
 * a known pixel ratio, §6 for an unknown one), with the labelling search of
 * §1/§5 and the user's knowledge (aspect ratio, principal point) honoured.
 *
 * One call is one "linear solve" of the alternation (METHOD.md §7): the
 * vertices come from the distortion-corrected points of the current round.
 */
#ifndef RECTCAL_LSOLVE_H
#define RECTCAL_LSOLVE_H

#include "rectcal/core.h"
#include "vanish.h"

/* Most solutions one search returns: two labellings x two roots (§5). */
#define RECTCAL_LSOLVE_MAX_SOLS 4

typedef struct {
    double C;      /* cos 2 alpha in view 0's (consistent) labelling */
    double u0, v0; /* principal point, raw pixels */
    double f;      /* fx, pixels */
    double Lam;    /* lambda^2, lambda = dy/dx (fy = f / lambda) */
    double cost;   /* sum of squared normalised line residuals, square px^2 */
    unsigned mask; /* bit i: view i's labels shifted by one (B, C, D, A) */
} rectcal_lsol_t;

typedef struct {
    int n;                       /* views, 1..RECTCAL_MAX_VIEWS */
    const double (*quad)[4][2];  /* (n) vertices A..D, corrected raw pixels, input labelling */
    int lambda_known;
    double lambda;               /* dy/dx when known */
    int C_known;
    double C;                    /* from the user's aspect ratio */
    int pp_known;
    double u0, v0;               /* raw pixels, when known */
} rectcal_lprob_t;

/* Bytes of work memory for n views (both labellings' geometry per view). */
size_t rectcal_lsolve_work_size(int n);

/* The fewest views the problem's unknowns need: 3 for an unknown pixel
 * ratio, 1 when the principal point is known, else 2. */
int rectcal_lsolve_min_views(const rectcal_lprob_t *pb);

/*
 * The full search (round 0): every physically valid solution (|C| < 1,
 * Lam > 0, f^2 > 0 in every view). With a known pixel ratio, an unknown C
 * and two views, all valid roots of both labellings of view 1 (up to 4:
 * the views can be truly ambiguous); otherwise the one labelling (view 0
 * fixed unless C is known) and solution of least cost. Returns RECTCAL_OK
 * with *nsol >= 1, or RECTCAL_ERR_PARALLEL_SIDES / DEGENERATE_QUAD (with
 * *bad_view, *bad_pair), RECTCAL_ERR_IDENTICAL_VIEWS (*bad_view: the later
 * of the two), RECTCAL_ERR_NO_ROOT, RECTCAL_ERR_NO_SOLUTION,
 * RECTCAL_ERR_TOO_FEW_VIEWS, RECTCAL_ERR_MEMORY.
 */
rectcal_status_t rectcal_lsolve_search(rectcal_lsol_t sols[RECTCAL_LSOLVE_MAX_SOLS], int *nsol,
                                       int *bad_view, int *bad_pair, const rectcal_lprob_t *pb,
                                       void *work, size_t work_size);

/*
 * A later round: the solution with prev's labelling that continues prev
 * (two views: the valid root nearest prev's C; more: least squares from
 * prev). Errors as for the search.
 */
rectcal_status_t rectcal_lsolve_track(rectcal_lsol_t *sol, int *bad_view, int *bad_pair,
                                      const rectcal_lprob_t *pb, const rectcal_lsol_t *prev,
                                      void *work, size_t work_size);

#endif /* RECTCAL_LSOLVE_H */
