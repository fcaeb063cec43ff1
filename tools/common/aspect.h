/*
 * aspect.h: the rectangle's known aspect ratio |AB|/|BC| as people write
 * it, for every place that takes one: `rectcal solve --aspect`, `rectcal
 * calibrate --aspect` and rectcald's `aspect` config key (--set aspect=).
 *
 * Accepted forms:
 *   a number        |AB|/|BC| itself, a C-locale decimal (cnum.h): 1.41421
 *   W:H             |AB|:|BC|, two positive numbers: 16:9, 8.5:11
 *   a preset        a rectangle with AB its long side: a3, a4, a5 (ISO 216,
 *                   1 : sqrt 2), letter (US, 8.5 x 11 in: 11/8.5), legal
 *                   (8.5 x 14 in: 14/8.5); "-landscape" says the same,
 *                   "-portrait" turns it so AB is the short side
 *                   (a4-portrait = 1/sqrt 2)
 * AB is the side from the first vertex to the second in the observation
 * files (the detector names AB the longer pair of sides in the image).
 */
#ifndef RECTCAL_ASPECT_H
#define RECTCAL_ASPECT_H

/* The forms in a few words, for messages and help texts. */
#define ASPECT_FORMS "a number > 0, W:H (e.g. 16:9), or a4, letter, legal (-portrait)"

/* 0 with *out = |AB|/|BC| (finite, > 0), or -1 (out untouched). */
int aspect_parse(const char *s, double *out);

#endif /* RECTCAL_ASPECT_H */
