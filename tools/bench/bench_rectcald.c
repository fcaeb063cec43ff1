/*
 * bench_rectcald.c: what the daemon costs per frame and in CPU (the README's
 * daemon table; `make bench`). It runs the real build/rectcald with --stats
 * on 640x480 frames of the bundled recording (tests/data/rectcald-replay,
 * played round and round) and reads the daemon's own stats lines:
 *   - replay: 300 frames read from files (GREY), as fast as they come; the
 *     per-frame time is the daemon's processing (gray view, detection,
 *     gating), not the file decoding, which a camera does not need;
 *   - fakecam YUYV and MJPEG at 30 fps for 10 s (build/fakecam.so, the
 *     LD_PRELOAD fake camera): the CPU share of one core a live 30 fps
 *     camera costs, all included (MJPEG decoding too);
 * The daemon is told to collect 32 views so it never stops to calibrate:
 * every frame is judged. Runs on a shared machine vary; the median is the
 * figure to quote, p95 and max show the spread.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#define SET "tests/data/rectcald-replay"
#define REPLAY_FRAMES 300

typedef struct {
    double median, p95, max, cpu_median, cpu_p95, cpu_pct, cpu_per_frame;
    long frames, judged;
    int ok;
} stats_t;

/* Parses the daemon's "stats:" lines (loop.c, log_stats). */
static void parse(stats_t *st, const char *log_path)
{
    char line[1024];
    FILE *f = fopen(log_path, "r");
    memset(st, 0, sizeof(*st));
    if (!f)
        return;
    while (fgets(line, sizeof(line), f)) {
        const char *p;
        double cpu, wall;
        if ((p = strstr(line, "stats: ")) == NULL)
            continue;
        p += 7;
        if (sscanf(p, "%ld frames dequeued, %ld judged", &st->frames, &st->judged) == 2)
            continue;
        if ((p = strstr(line, "in CPU time: median ")) != NULL &&
            sscanf(p, "in CPU time: median %lf ms, p95 %lf ms", &st->cpu_median, &st->cpu_p95) == 2)
            continue;
        if ((p = strstr(line, "median ")) != NULL &&
            sscanf(p, "median %lf ms, p95 %lf ms, max %lf ms", &st->median, &st->p95,
                   &st->max) == 3) {
            st->ok = 1;
            continue;
        }
        if ((p = strstr(line, "stats: CPU ")) != NULL &&
            sscanf(p, "stats: CPU %lf s in %lf s wall (%lf%%", &cpu, &wall, &st->cpu_pct) == 3)
            continue;
        if ((p = strstr(line, "CPU per dequeued frame ")) != NULL)
            sscanf(p, "CPU per dequeued frame %lf ms", &st->cpu_per_frame);
    }
    fclose(f);
}

/* Runs rectcald with args and extra environment (NULL-terminated, "K=V",
 * modified in the child only),
 * stderr to log_path. Returns its exit status, or -1. */
static int run(const char *rectcald, char *const args[], char *const env[], const char *log_path)
{
    pid_t pid = fork();
    int status, i;
    if (pid < 0)
        return -1;
    if (pid == 0) {
        FILE *log = freopen(log_path, "w", stderr);
        char *argv[32];
        int n = 0;
        if (!log)
            _exit(127);
        argv[n++] = (char *)rectcald;
        for (i = 0; args[i] && n < 31; i++)
            argv[n++] = args[i];
        argv[n] = NULL;
        for (i = 0; env && env[i]; i++) {
            char *eq = strchr(env[i], '=');
            if (eq) {
                *eq = '\0';
                setenv(env[i], eq + 1, 1);
            }
        }
        execv(rectcald, argv);
        _exit(127);
    }
    if (waitpid(pid, &status, 0) != pid)
        return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/* A recording of n frames: the bundled one's 24, round and round (links). */
static int make_recording(char *dir, size_t size, int n)
{
    char cwd[4096], src[4200], dst[4200];
    int i;
    if (!getcwd(cwd, sizeof(cwd)))
        return -1;
    snprintf(dir, size, "/tmp/rectcal-bench-XXXXXX");
    if (!mkdtemp(dir))
        return -1;
    for (i = 0; i < n; i++) {
        snprintf(src, sizeof(src), "%s/" SET "/%04d.jpg", cwd, i % 24 + 1);
        snprintf(dst, sizeof(dst), "%s/%04d.jpg", dir, i + 1);
        if (symlink(src, dst) != 0)
            return -1;
    }
    return 0;
}

static void remove_recording(const char *dir, int n)
{
    char path[4200];
    int i;
    for (i = 0; i < n; i++) {
        snprintf(path, sizeof(path), "%s/%04d.jpg", dir, i + 1);
        unlink(path);
    }
    rmdir(dir);
}

static void row(const char *what, const stats_t *st, const char *note)
{
    if (!st->ok) {
        printf("| %s | (no stats: the run failed) | | | | | | |\n", what);
        return;
    }
    printf("| %s | %ld | %.2f ms | %.2f ms | %.2f / %.2f ms | %.2f ms | %.0f%% | %s |\n", what,
           st->judged, st->cpu_median, st->cpu_p95, st->median, st->p95, st->max, st->cpu_pct,
           note);
}

int main(int argc, char **argv)
{
    char build[2048], rectcald[2100], fakecam[4200], dir[64], log[128], out[128];
    char frames_env[200];
    struct stat sb;
    stats_t st;
    char *slash;
    int have_fakecam;
    (void)argc;

    snprintf(build, sizeof(build), "%s", argv[0]);
    slash = strrchr(build, '/');
    if (slash)
        *slash = '\0';
    else
        snprintf(build, sizeof(build), ".");
    snprintf(rectcald, sizeof(rectcald), "%s/rectcald", build);
    snprintf(fakecam, sizeof(fakecam), "%s/fakecam.so", build);
    if (access(rectcald, X_OK) != 0 || stat(SET "/0001.jpg", &sb) != 0) {
        fprintf(stderr, "bench_rectcald: needs %s and " SET " (run from the repository root)\n",
                rectcald);
        return 1;
    }
    if (fakecam[0] != '/') { /* LD_PRELOAD wants a path the loader finds */
        char cwd[2048];
        if (getcwd(cwd, sizeof(cwd)))
            snprintf(fakecam, sizeof(fakecam), "%s/%s/fakecam.so", cwd, build);
    }
    have_fakecam = access(fakecam, R_OK) == 0;
    snprintf(log, sizeof(log), "/tmp/rectcal-bench-%ld.log", (long)getpid());
    snprintf(out, sizeof(out), "/tmp/rectcal-bench-%ld-out", (long)getpid());

    printf("rectcald: per-frame processing and CPU at 640x480 (the daemon's --stats)\n\n");
    printf("| source | frames judged | CPU median | CPU p95 | wall median / p95 | wall max | "
           "process CPU, one core | what it includes |\n");
    printf("|---|---|---|---|---|---|---|---|\n");

    if (make_recording(dir, sizeof(dir), REPLAY_FRAMES) != 0) {
        fprintf(stderr, "bench_rectcald: cannot make the recording: %s\n", strerror(errno));
        return 1;
    }
    {
        char *args[] = {"--replay", dir,     "--oneshot", "--views", "32",   "--max-views", "32",
                        "--output", out,     "--control", "none",    "--stats", NULL};
        run(rectcald, args, NULL, log); /* exit 7 at the end of the recording: expected */
        parse(&st, log);
        row("replay, GREY files", &st, "processing only; CPU also decodes the JPEG files");
    }
    remove_recording(dir, REPLAY_FRAMES);

    if (have_fakecam) {
        static const char *const formats[] = {"YUYV", "MJPG"};
        char preload[4300], fmt_env[64];
        int i;
        snprintf(preload, sizeof(preload), "LD_PRELOAD=%s", fakecam);
        snprintf(frames_env, sizeof(frames_env), "FAKECAM_FRAMES=%s", SET);
        for (i = 0; i < 2; i++) {
            char fps_env[] = "FAKECAM_FPS=30";
            char *env[] = {preload, frames_env, fmt_env, fps_env, NULL};
            char *args[] = {"--device",  "/dev/video0", "--oneshot", "--timeout", "10",
                            "--views",   "32",          "--max-views", "32",      "--output",
                            out,         "--control",   "none",      "--stats",   NULL};
            snprintf(fmt_env, sizeof(fmt_env), "FAKECAM_FORMATS=%s", formats[i]);
            run(rectcald, args, env, log); /* exit 5 at the timeout: expected */
            parse(&st, log);
            row(i == 0 ? "fakecam YUYV, 30 fps" : "fakecam MJPEG, 30 fps", &st,
                i == 0 ? "everything, 10 s of a live camera" : "everything, MJPEG decoding too");
        }
    } else {
        printf("| fakecam | (build/fakecam.so missing: make tests) | | | | | | |\n");
    }
    unlink(log);
    printf("\nPer-frame processing: the gray view, detection and gating of one frame, in the\n"
           "daemon's own thread CPU time (what the frame costs) and wall time (what it took\n"
           "on this machine, with whatever else ran). Target: <= 10 ms, 30 fps with room\n"
           "to spare on one core.\n");
    return 0;
}
