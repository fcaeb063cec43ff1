/*
 * synth_camera.c: the camera of the example firmware (tools/firmware/
 * example_main.c) under qemu: camera_grab() returns the three views of
 * fw_synth.h's scene in turn, then reports that no frame is left.
 */
#include "board.h"
#include "fw_synth.h"

int camera_grab(uint8_t *gray, int width, int height);

static uint16_t work[640 * 480] BOARD_PSRAM;

int camera_grab(uint8_t *gray, int width, int height)
{
    static int next;
    scene_t s;
    fw_synth_scene(&s);
    if (width != s.width || height != s.height || next >= s.n_views)
        return -1;
    return fw_synth_render(gray, work, &s, next++);
}
