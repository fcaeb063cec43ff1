/*
 * tool_exit.h: the programs' exit statuses (DESIGN.md), one place.
 *   0 ok; 2 bad usage, unreadable or malformed input; 3 ambiguous;
 *   4 no solution (degenerate views, no valid root, not converged).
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
