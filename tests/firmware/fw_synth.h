/*
 * fw_synth.h: synthetic camera frames for the firmware test and the
 * example firmware under qemu, made on the target itself (no files there):
 * a bright rectangle on a dark surface seen through the scene's camera
 * and distortion (tools/common/scene.h), 8 x 8 point samples in the
 * pixels its edges cross, then a Gaussian blur of sigma 0.8 px. Integer
 * arithmetic after the point tests, so host and target frames are
 * byte-identical when rectcal_correct is (it is closed form).
 *
 * (tools/common/render.c renders far more realistically, but with stdio
 * and malloc; this is the part a firmware test can carry.)
 */
#ifndef RECTCAL_FW_SYNTH_H
#define RECTCAL_FW_SYNTH_H

#include <stdint.h>

#include "scene.h"

#define FW_SYNTH_INSIDE 160  /* grey level of the rectangle */
#define FW_SYNTH_OUTSIDE 60  /* grey level around it: 100 levels of contrast */
#define FW_SYNTH_MAX_WIDTH 4096

/* The detection scene: 640 x 480, f = 520 px, k1 = 0.1 (paper model), an
 * 8 x 6 rectangle in three views tilted 35 degrees about different axes,
 * every vertex at least 35 px inside the frame. */
void fw_synth_scene(scene_t *s);

/* Renders view i of s into gray (s->width x s->height bytes, row stride
 * s->width) using work (s->width x s->height uint16_t). 0, or -1 when a
 * pixel's ray misses the rectangle's plane in front of the camera. */
int fw_synth_render(uint8_t *gray, uint16_t *work, const scene_t *s, int view);

/* FNV-1a hash of n bytes (frames compared between host and target). */
uint32_t fw_synth_hash(const uint8_t *p, long n);

#endif /* RECTCAL_FW_SYNTH_H */
