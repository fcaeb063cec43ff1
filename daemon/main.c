/*
 * main.c: rectcald's command line. Every flag is a config key (config.h)
 * set after the config file is read, so the command line overrides the
 * file; then the frame source is chosen and the event loop (loop.h) runs.
 */
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "capture.h"
#include "config.h"
#include "ctl.h"
#include "dlog.h"
#include "loop.h"
#include "tool_exit.h"

#define MAX_ASSIGN 64
#define DEFAULT_CONTROL "/run/rectcald/control" /* the unit's RuntimeDirectory */

typedef struct {
    const char *key, *value, *flag;
} assign_t;

enum {
    OPT_DEVICE = 256, OPT_LIBCAMERA, OPT_REPLAY, OPT_OUTPUT, OPT_ONESHOT, OPT_TIMEOUT, OPT_CONFIG,
    OPT_VIEWS, OPT_MAX_VIEWS, OPT_CONTROL, OPT_LOG_LEVEL, OPT_STATS, OPT_SET, OPT_PRINT_CONFIG,
    OPT_CHECK_CONFIG, OPT_SEND, OPT_HELP, OPT_VERSION
};

static const struct option options[] = {
    {"device", required_argument, NULL, OPT_DEVICE},
    {"libcamera", optional_argument, NULL, OPT_LIBCAMERA},
    {"replay", required_argument, NULL, OPT_REPLAY},
    {"output", required_argument, NULL, OPT_OUTPUT},
    {"oneshot", no_argument, NULL, OPT_ONESHOT},
    {"timeout", required_argument, NULL, OPT_TIMEOUT},
    {"config", required_argument, NULL, OPT_CONFIG},
    {"views", required_argument, NULL, OPT_VIEWS},
    {"max-views", required_argument, NULL, OPT_MAX_VIEWS},
    {"control", required_argument, NULL, OPT_CONTROL},
    {"log-level", required_argument, NULL, OPT_LOG_LEVEL},
    {"stats", no_argument, NULL, OPT_STATS},
    {"set", required_argument, NULL, OPT_SET},
    {"print-config", no_argument, NULL, OPT_PRINT_CONFIG},
    {"check-config", no_argument, NULL, OPT_CHECK_CONFIG},
    {"send", required_argument, NULL, OPT_SEND},
    {"help", no_argument, NULL, OPT_HELP},
    {"version", no_argument, NULL, OPT_VERSION},
    {NULL, 0, NULL, 0}};

static void usage(FILE *out)
{
    int k;
    fprintf(out,
            "usage: rectcald [options]\n"
            "Captures frames, collects good views of a rectangle (a sheet of paper, a screen),\n"
            "calibrates the camera and writes PREFIX.yaml (OpenCV), PREFIX.ros.yaml (ROS\n"
            "camera_info) and PREFIX.json.\n\n"
            "frame source (one of):\n"
            "  --device PATH       V4L2 device or /dev/v4l/by-id link (default /dev/video0)\n"
            "  --libcamera[=ID]    libcamera camera (default: the first)\n"
            "  --replay DIR        recorded frames (PNG, JPEG, PGM) in name order\n"
            "operation:\n"
            "  --output PREFIX     where the files go (default /var/lib/rectcald/camera)\n"
            "  --oneshot           exit 0 once the files are written, non-zero on failure\n"
            "  --timeout SEC       oneshot: give up after SEC seconds (default 120)\n"
            "  --views N           views to collect (default 3); --max-views N (default 8)\n"
            "  --config FILE       read settings from FILE; the command line overrides it\n"
            "  --set KEY=VALUE     any config key (see below)\n"
            "  --control PATH      control socket (0600); none: no socket\n"
            "  --log-level LEVEL   error, warning, info (default) or debug; -v: debug, -q: warning\n"
            "  --stats             log per-frame processing time and CPU use when stopping\n"
            "other:\n"
            "  --print-config      print the settings in effect as a config file and exit\n"
            "  --check-config      check the settings and exit (0 good, 2 bad)\n"
            "  --send COMMAND      send status or recalibrate to a running rectcald and print\n"
            "                      its reply\n"
            "  --help, --version\n\n"
            "Signals: SIGTERM, SIGINT stop; SIGHUP recalibrates.\n"
            "Exit status: 0 ok, 1 internal error, 2 bad usage or config, 3 ambiguous views,\n"
            "4 no solution, 5 timeout, 6 files not written, 7 source failed, 8 interrupted.\n\n"
            "config keys (key = value; defaults shown):\n");
    for (k = 0; k < CFG_KEY_COUNT; k++)
        fprintf(out, "  %-19s %s\n  %-19s   default: %s\n", cfg_key_name((cfg_key_t)k),
                cfg_key_doc((cfg_key_t)k), "", cfg_key_default((cfg_key_t)k));
    fprintf(out, "\nSee rectcald(8).\n");
}

static int add(assign_t *a, int *n, const char *key, const char *value, const char *flag)
{
    if (*n >= MAX_ASSIGN) {
        fprintf(stderr, "rectcald: too many options\n");
        return -1;
    }
    a[*n].key = key;
    a[*n].value = value;
    a[*n].flag = flag;
    ++*n;
    return 0;
}

/* What to do when the socket refuses this user: connecting needs write
 * permission on the socket (rectcald makes it 0600, its user's) and search
 * permission on every directory above it (the units' /run/rectcald is
 * 0750). Names the socket's owner when it can be seen. */
static void access_hint(const char *path, char *hint, size_t size)
{
    struct stat st;
    char owner[64];
    if (stat(path, &st) != 0) {
        snprintf(hint, size, "a directory on the way to the socket is closed to this user (the "
                 "units make /run/rectcald mode 0750): run --send as the user rectcald runs as "
                 "(rectcald under the units), or as root");
        return;
    }
    cfg_user_name(st.st_uid, owner, sizeof(owner));
    snprintf(hint, size, "the socket is %s's, mode %04o%s: run --send as %s, the user rectcald "
             "runs as%s", owner, (unsigned)(st.st_mode & 07777),
             st.st_mode & 077 ? "" : ", so only its owner may connect", owner,
             st.st_uid == 0 ? "" : ", or as root");
}

static int send_command(const cfg_t *c, const char *command)
{
    char path[CFG_STR_MAX], reply[CTL_REPLY_MAX];
    int rc;
    if (!cfg_control_path(c, path, sizeof(path))) {
        if (strcmp(c->control_socket, "auto") != 0) {
            fprintf(stderr, "rectcald: --send: control_socket is none; give --control PATH, "
                    "the socket rectcald was started with\n");
            return EXIT_USAGE;
        }
        snprintf(path, sizeof(path), "%s", DEFAULT_CONTROL);
    }
    rc = ctl_request(path, command, reply, sizeof(reply), 5000);
    if (rc < 0) {
        /* what to do: nobody listens there (no socket, or a dead daemon's),
         * the socket is another user's (0600), or the daemon is stuck */
        char hint[CFG_STR_MAX + 160];
        if (rc == -ENOENT || rc == -ECONNREFUSED || rc == -ENOTSOCK)
            snprintf(hint, sizeof(hint), "is rectcald running (systemctl status rectcald), "
                     "with its control socket at %s (--control PATH, control_socket)?", path);
        else if (rc == -EACCES || rc == -EPERM)
            access_hint(path, hint, sizeof(hint));
        else if (rc == -ENAMETOOLONG)
            snprintf(hint, sizeof(hint), "a Unix socket's path holds at most 107 bytes");
        else if (rc == -ETIMEDOUT || rc == -EAGAIN)
            /* ETIMEDOUT: connected (the kernel queues the connection), no
             * reply; EAGAIN: the queue is full, connect gave up after 5 s */
            snprintf(hint, sizeof(hint), "rectcald did not %s within 5 s: is it stopped or stuck "
                     "(systemctl status rectcald, journalctl -u rectcald)?",
                     rc == -ETIMEDOUT ? "answer" : "take the connection");
        else
            snprintf(hint, sizeof(hint), "check the path");
        fprintf(stderr, "rectcald: --send: %s: %s; %s\n", path, strerror(-rc), hint);
        return EXIT_INTERNAL;
    }
    printf("%s\n", reply);
    return rc == 0 ? EXIT_OK : EXIT_USAGE;
}

int main(int argc, char **argv)
{
    static cfg_t cfg; /* large (string fields): not on the stack */
    assign_t as[MAX_ASSIGN];
    const char *config = NULL, *send = NULL, *source_flag = NULL;
    char err[4 * CFG_STR_MAX + 1600];
    int n = 0, opt, i, nwarn, nrep, print_config = 0, check_config = 0;
    const cap_ops_t *ops;

    dlog_init(stderr, DLOG_INFO);
    while ((opt = getopt_long(argc, argv, "vqh", options, NULL)) != -1) {
        int rc = 0;
        const char *src = NULL;
        switch (opt) {
        case OPT_DEVICE:
            src = "--device";
            rc = add(as, &n, "source", "v4l2", src) || add(as, &n, "device", optarg, src);
            break;
        case OPT_LIBCAMERA:
            src = "--libcamera";
            rc = add(as, &n, "source", "libcamera", src) ||
                 add(as, &n, "camera_id", optarg ? optarg : "first", src);
            break;
        case OPT_REPLAY:
            src = "--replay";
            rc = add(as, &n, "source", "replay", src) || add(as, &n, "replay", optarg, src);
            break;
        case OPT_OUTPUT: rc = add(as, &n, "output", optarg, "--output"); break;
        case OPT_ONESHOT: rc = add(as, &n, "oneshot", "yes", "--oneshot"); break;
        case OPT_TIMEOUT: rc = add(as, &n, "timeout", optarg, "--timeout"); break;
        case OPT_VIEWS: rc = add(as, &n, "views", optarg, "--views"); break;
        case OPT_MAX_VIEWS: rc = add(as, &n, "max_views", optarg, "--max-views"); break;
        case OPT_CONTROL: rc = add(as, &n, "control_socket", optarg, "--control"); break;
        case OPT_LOG_LEVEL: rc = add(as, &n, "log_level", optarg, "--log-level"); break;
        case 'v': rc = add(as, &n, "log_level", "debug", "-v"); break;
        case 'q': rc = add(as, &n, "log_level", "warning", "-q"); break;
        case OPT_STATS: rc = add(as, &n, "stats", "yes", "--stats"); break;
        case OPT_SET: {
            char *eq = strchr(optarg, '=');
            if (!eq) {
                fprintf(stderr, "rectcald: --set %s: expected KEY=VALUE\n", optarg);
                return EXIT_USAGE;
            }
            *eq = '\0';
            rc = add(as, &n, optarg, eq + 1, "--set");
            break;
        }
        case OPT_CONFIG: config = optarg; break;
        case OPT_PRINT_CONFIG: print_config = 1; break;
        case OPT_CHECK_CONFIG: check_config = 1; break;
        case OPT_SEND: send = optarg; break;
        case 'h':
        case OPT_HELP: usage(stdout); return EXIT_OK;
        case OPT_VERSION: printf("rectcald %s\n", RECTCAL_VERSION_STRING); return EXIT_OK;
        default:
            fprintf(stderr, "rectcald: try --help\n");
            return EXIT_USAGE;
        }
        if (rc)
            return EXIT_USAGE;
        if (src) {
            if (source_flag && strcmp(source_flag, src) != 0) {
                fprintf(stderr, "rectcald: %s and %s: choose one frame source\n", source_flag,
                        src);
                return EXIT_USAGE;
            }
            source_flag = src;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "rectcald: unexpected argument '%s' (try --help)\n", argv[optind]);
        return EXIT_USAGE;
    }

    cfg_defaults(&cfg);
    if (config && cfg_load(&cfg, config, err, sizeof(err)) != 0) {
        fprintf(stderr, "rectcald: %s\n", err);
        return EXIT_USAGE;
    }
    for (i = 0; i < n; i++)
        if (cfg_set(&cfg, as[i].key, as[i].value, as[i].flag, 0, err, sizeof(err)) != 0) {
            fprintf(stderr, "rectcald: %s\n", err);
            return EXIT_USAGE;
        }
    if (cfg_check(&cfg, err, sizeof(err)) != 0) {
        fprintf(stderr, "rectcald: %s\n", err);
        return EXIT_USAGE;
    }
    dlog_set_level((dlog_level_t)cfg.log_level);

    if (print_config) {
        cfg_print(&cfg, stdout);
        return EXIT_OK;
    }
    if (send && !check_config)
        return send_command(&cfg, send);
    /* What would fail only once the views are collected (the files'
     * directory) or at start as an internal error (the socket's path):
     * refused before any capture. At --check-config a directory that
     * cannot take the files is a warning: systemd makes the units'
     * StateDirectory and RuntimeDirectory only when they start. */
    nrep = cfg_replay_ignored(&cfg, err, sizeof(err));
    if (nrep) {
        if (check_config)
            fprintf(stderr, "rectcald: warning: %s\n", err);
        else
            dlog(DLOG_WARNING, "%s", err);
    }
    nwarn = cfg_check_paths(&cfg, !check_config, err, sizeof(err));
    if (nwarn < 0) {
        fprintf(stderr, "rectcald: %s\n", err);
        return EXIT_USAGE;
    }
    if (check_config) {
        char *line = err, *nl;
        for (i = 0; i < nwarn; i++, line = nl + 1) {
            nl = strchr(line, '\n');
            if (nl)
                *nl = '\0';
            fprintf(stderr, "rectcald: warning: %s\n", line);
            if (!nl)
                break;
        }
        printf("rectcald: the settings are good%s\n",
               nwarn + nrep ? ", but see the warnings" : "");
        return EXIT_OK;
    }

    switch (cfg.source) {
    case CFG_SOURCE_REPLAY: ops = &cap_replay_ops; break;
    case CFG_SOURCE_LIBCAMERA:
        ops = cap_libcamera_ops();
        if (!ops) {
            dlog(DLOG_ERROR, "this rectcald was built without libcamera (install libcamera-dev "
                 "and rebuild), use --device for a V4L2 camera");
            return EXIT_SOURCE;
        }
        break;
    default: ops = &cap_v4l2_ops; break;
    }
    return loop_run(&cfg, ops);
}
