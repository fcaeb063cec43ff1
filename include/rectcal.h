/*
 * rectcal.h: camera self-calibration from views of one rectangle.
 *
 * librectcal is C99 and libm only. It never allocates, prints, exits or
 * keeps global state: every object lives in memory the caller provides.
 * See rectcal/core.h for the conventions shared by every header.
 */
#ifndef RECTCAL_H
#define RECTCAL_H

#include "rectcal/core.h"
#include "rectcal/model.h"
#include "rectcal/nm.h"
#include "rectcal/calib.h"
#include "rectcal/detect.h"
#include "rectcal/opencv.h"

#endif /* RECTCAL_H */
