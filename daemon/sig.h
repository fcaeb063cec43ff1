/*
 * sig.h: signals for the event loop, the self-pipe way. The handlers only
 * set a flag and write one byte to a pipe the loop polls, so every signal
 * wakes poll() and is acted on in the loop, never in the handler:
 *   SIGTERM, SIGINT   stop cleanly (at any point: a write in progress
 *                     finishes first, since the loop acts between steps)
 *   SIGHUP            recalibrate
 *   SIGPIPE           ignored (a control client that hung up is an EPIPE)
 * Installed without SA_RESTART, so a blocking call the loop makes is
 * interrupted (EINTR) and the loop sees the flag soon. Module prefix: sig_.
 */
#ifndef RECTCALD_SIG_H
#define RECTCALD_SIG_H

#define SIG_STOP 1u        /* SIGTERM or SIGINT arrived */
#define SIG_RECALIBRATE 2u /* SIGHUP arrived */

/* Installs the handlers; the pipe's read end is *fd (non-blocking, to
 * poll for POLLIN). 0 or -errno. One set of handlers per process. */
int sig_init(int *fd);
/* Restores the previous dispositions and closes the pipe. */
void sig_fini(void);
/* Drains the pipe and returns the flags raised since the last call. */
unsigned sig_take(void);
/* The last stop signal's number (SIGTERM or SIGINT), 0 if none. */
int sig_stop_signal(void);

#endif /* RECTCALD_SIG_H */
