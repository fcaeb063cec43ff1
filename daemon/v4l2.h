/*
 * v4l2.h: the syscalls the V4L2 backend (cap_v4l2_ops) makes, as a table
 * of function pointers, after v4l-utils' struct v4l_fd. In normal use the
 * table is cap_sys_real (the libc calls); a unit test puts an in-process
 * fake device behind it (cap_config_t.sys). Every entry has the libc
 * function's contract (-1 and errno on failure) with ctx first. This is
 * the whole list: the backend makes no other call on the device, which is
 * also what lets the LD_PRELOAD fake camera (tests/fakecam) stand in for
 * the kernel under the unmodified daemon.
 */
#ifndef RECTCAL_V4L2_H
#define RECTCAL_V4L2_H

#include <poll.h>
#include <stddef.h>
#include <sys/stat.h>
#include <sys/types.h>

#include "capture.h"

typedef struct cap_sys {
    void *ctx;
    int (*open)(void *ctx, const char *path, int flags);
    int (*close)(void *ctx, int fd);
    int (*ioctl)(void *ctx, int fd, unsigned long request, void *arg);
    void *(*mmap)(void *ctx, void *addr, size_t length, int prot, int flags, int fd,
                  off_t offset);
    int (*munmap)(void *ctx, void *addr, size_t length);
    int (*poll)(void *ctx, struct pollfd *fds, nfds_t nfds, int timeout_ms);
    int (*fstat)(void *ctx, int fd, struct stat *st);
    /* realpath(3) into resolved (PATH_MAX bytes): resolves /dev/v4l/by-id links. */
    char *(*realpath)(void *ctx, const char *path, char *resolved);
} cap_sys_t;

extern const cap_sys_t cap_sys_real;

/* Most buffers the backend takes from a driver (VIDEO_MAX_FRAME). */
#define CAP_V4L2_MAX_BUFFERS 32

#endif /* RECTCAL_V4L2_H */
