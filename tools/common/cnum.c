/*
 * cnum.c: strict C-locale decimal numbers (see cnum.h).
 */
#include "cnum.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>

/* Length of the decimal number at the start of s by the grammar of cnum.h,
 * or 0 when there is none. *integral is set when it has no '.' or exponent. */
static int decimal_span(const char *s, int *integral)
{
    int i = 0, digits = 0;
    *integral = 1;
    if (s[i] == '+' || s[i] == '-')
        i++;
    while (s[i] >= '0' && s[i] <= '9')
        i++, digits++;
    if (s[i] == '.') {
        *integral = 0;
        i++;
        while (s[i] >= '0' && s[i] <= '9')
            i++, digits++;
    }
    if (digits == 0)
        return 0;
    if (s[i] == 'e' || s[i] == 'E') {
        int j = i + 1, exp_digits = 0;
        *integral = 0;
        if (s[j] == '+' || s[j] == '-')
            j++;
        while (s[j] >= '0' && s[j] <= '9')
            j++, exp_digits++;
        if (exp_digits == 0)
            return 0;
        i = j;
    }
    return i;
}

int cnum_double(const char *s, double *out)
{
    int integral, n = decimal_span(s, &integral);
    char *end;
    double v;
    if (n == 0 || s[n] != '\0')
        return -1;
    errno = 0;
    v = strtod(s, &end);
    /* ERANGE with a finite result is underflow to a tiny number: keep it. */
    if (end != s + n || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

int cnum_long(const char *s, long lo, long hi, long *out)
{
    int integral, n = decimal_span(s, &integral);
    char *end;
    long v;
    if (n == 0 || s[n] != '\0' || !integral)
        return -1;
    errno = 0;
    v = strtol(s, &end, 10);
    if (end != s + n || errno == ERANGE || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}
