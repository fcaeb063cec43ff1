/*
 * loop.h: rectcald's one event loop. Module prefix: loop_.
 *
 * Modules come up in dependency order and go down in reverse:
 *   notify (sd_notify) -> signals (self-pipe) -> control socket ->
 *   frame source (opened, and reopened with backoff when it goes away) ->
 *   session (sized for the source's frames) -> files (written when done)
 * One poll() waits on the signal pipe, the control socket and its
 * clients, and the capture descriptor, with a timeout for the next timer
 * (watchdog ping, device reopen, oneshot deadline, progress summary).
 *
 * Device faults: -ENODEV, POLLERR/POLLHUP or any unexpected capture error
 * close the device and reopen it after 0.25 s, doubling to reopen_max_s;
 * -EAGAIN and -EINTR are retried; frames the driver flags as damaged and
 * corrupt MJPEG frames are skipped with a (rate-limited) warning; frames
 * of another size than the session's are refused with a message.
 *
 * loop_run returns the process exit status (tool_exit.h): 0 when the
 * files were written (oneshot) or on a clean stop (continuous), else the
 * reason's code.
 */
#ifndef RECTCALD_LOOP_H
#define RECTCALD_LOOP_H

#include "capture.h"
#include "config.h"

int loop_run(const cfg_t *cfg, const cap_ops_t *ops);

#endif /* RECTCALD_LOOP_H */
