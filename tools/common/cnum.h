/*
 * cnum.h: strict C-locale decimal numbers from text, for every parser the
 * tool and the daemon share (observation files, config files, options).
 *
 * Accepted: optional sign, digits with an optional fraction, optional
 * exponent ("-12", "0.5", ".5", "3e-2"). Refused: empty text, leading or
 * trailing junk or blanks, nan, inf, hex ("0x1p3"), a decimal comma, and
 * values out of range (overflow to inf, or an int past its limits).
 * The program's locale is never consulted beyond strtod's C-locale
 * behaviour, which the tools keep (they never call setlocale).
 */
#ifndef RECTCAL_CNUM_H
#define RECTCAL_CNUM_H

/* 0 and *out set, or -1 (out untouched). */
int cnum_double(const char *s, double *out);
/* A decimal integer (no fraction, no exponent) within [lo, hi]: 0 or -1. */
int cnum_long(const char *s, long lo, long hi, long *out);

#endif /* RECTCAL_CNUM_H */
