/*
 * tool_exit.h: the programs' exit statuses (DESIGN.md), one place.
 *   0 ok; 2 bad usage, unreadable or malformed input; 3 ambiguous;
 *   4 no solution (degenerate views, no valid root, not converged), and
 *     with -o: solved, but no calibration file can hold the result (no
 *     OpenCV form: solve_cli_write_files).
 * Daemon-only outcomes (timeout, output not writable) use 5 and up and
 * are documented in rectcald(8).
 */
#ifndef RECTCAL_TOOL_EXIT_H
#define RECTCAL_TOOL_EXIT_H

#include "rectcal.h"

#define EXIT_OK 0
#define EXIT_USAGE 2
#define EXIT_AMBIGUOUS 3
#define EXIT_NO_SOLUTION 4

/* rectcald only (rectcald(8) "EXIT STATUS"); 1 is an internal error
 * (out of memory, a system call that cannot fail did). */
#define EXIT_INTERNAL 1
#define EXIT_TIMEOUT 5     /* oneshot: no calibration within --timeout */
#define EXIT_OUTPUT 6      /* the calibration files could not be written */
#define EXIT_SOURCE 7      /* the frame source failed for good (replay ended, no backend) */
#define EXIT_INTERRUPTED 8 /* oneshot: SIGTERM or SIGINT before the files were written */

static inline int tool_exit_for_status(rectcal_status_t s)
{
    switch (rectcal_status_class(s)) {
    case RECTCAL_CLASS_OK: return EXIT_OK;
    case RECTCAL_CLASS_AMBIGUOUS: return EXIT_AMBIGUOUS;
    case RECTCAL_CLASS_SOLUTION: return EXIT_NO_SOLUTION;
    default: return EXIT_USAGE;
    }
}

#endif /* RECTCAL_TOOL_EXIT_H */
